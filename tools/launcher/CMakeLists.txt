# rhid_launch: the launcher (docs/processes.md), and rhid_launch_lib, the process, domain and
# config code it shares with the multi-process test harness (tests/support/process_harness.*).
find_package(spdlog REQUIRED)

add_library(rhid_launch_lib STATIC
  src/process.cpp
  src/domain.cpp
  src/config.cpp
  src/monitor.cpp
  src/report.cpp
  src/launcher.cpp)
target_include_directories(rhid_launch_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_launch_lib PUBLIC rhid_common rhid_dds nlohmann_json::nlohmann_json PRIVATE spdlog::spdlog)
rhid_target_defaults(rhid_launch_lib)
# Where the launcher finds the real executables when a config does not name them: the
# targets of this build, if they exist (else next to rhid_launch, then PATH).
foreach(exe sim_world hub robot_agent)
  if(TARGET ${exe})
    string(TOUPPER ${exe} EXE_UPPER)
    target_compile_definitions(rhid_launch_lib PRIVATE RHID_${EXE_UPPER}_EXE="$<TARGET_FILE:${exe}>")
  endif()
endforeach()

add_executable(rhid_launch apps/rhid_launch.cpp)
target_link_libraries(rhid_launch PRIVATE rhid_launch_lib rhid_process CLI11::CLI11)
rhid_target_defaults(rhid_launch)
