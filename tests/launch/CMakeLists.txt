# Launcher and multi-process harness tests (label "launch"). They start rhid_launch and the
# fake process (rhid_fake_process, playing sim_world / hub / robot_agent by the process
# contract of docs/processes.md); every test owns a DDS domain from 180..230 through the
# harness, so ctest -j runs them side by side.
find_package(spdlog REQUIRED)

add_library(rhid_process_harness STATIC ${RHID_SOURCE_DIR}/tests/support/process_harness.cpp)
target_include_directories(rhid_process_harness PUBLIC ${RHID_SOURCE_DIR}/tests/support)
target_link_libraries(rhid_process_harness PUBLIC rhid_launch_lib GTest::gtest)
rhid_target_defaults(rhid_process_harness)

add_executable(rhid_fake_process fake_process.cpp)
target_link_libraries(rhid_fake_process PRIVATE rhid_launch_lib rhid_dds rhid_common CLI11::CLI11 spdlog::spdlog)
rhid_target_defaults(rhid_fake_process)

rhid_add_gtest(test_process_harness LABEL "launch" SOURCES test_process_harness.cpp LIBS rhid_process_harness TIMEOUT 120)
rhid_add_gtest(test_launcher LABEL "launch" SOURCES test_launcher.cpp LIBS rhid_process_harness TIMEOUT 300)
foreach(t test_process_harness test_launcher)
  target_compile_definitions(${t} PRIVATE RHID_LAUNCH_EXE="$<TARGET_FILE:rhid_launch>"
                                          RHID_FAKE_PROCESS_EXE="$<TARGET_FILE:rhid_fake_process>")
  add_dependencies(${t} rhid_launch rhid_fake_process)
endforeach()

# The heap-allocation probe: the "Preloaded" cases with tools/alloc_probe in LD_PRELOAD, the
# "Absent" ones without it (two ctest entries of one binary).
add_executable(test_alloc_probe test_alloc_probe.cpp)
target_link_libraries(test_alloc_probe PRIVATE rhid_process rhid_common GTest::gtest GTest::gtest_main)
rhid_target_defaults(test_alloc_probe)
add_dependencies(test_alloc_probe rhid_alloc_probe)
add_test(NAME AllocProbe.Preloaded COMMAND test_alloc_probe --gtest_filter=Preloaded.*)
add_test(NAME AllocProbe.Absent COMMAND test_alloc_probe --gtest_filter=Absent.*)
set_tests_properties(AllocProbe.Preloaded PROPERTIES LABELS "launch" TIMEOUT 60
                     ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:rhid_alloc_probe>")
set_tests_properties(AllocProbe.Absent PROPERTIES LABELS "launch" TIMEOUT 60 ENVIRONMENT_MODIFICATION "LD_PRELOAD=unset:")
