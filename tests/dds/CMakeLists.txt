# DDS layer tests. Multi-process tests start rhid_dds_probe as the writer in a child process;
# every test owns its DDS domain ids (dds_test_support.hpp), so ctest -j runs them side by side.
set(RHID_DDS_TEST_TARGETS test_dds_layer test_dds_interop test_dds_loopback)
rhid_add_gtest(test_dds_layer LABEL "dds" SOURCES test_dds_layer.cpp LIBS rhid_dds TIMEOUT 120)
rhid_add_gtest(test_dds_interop LABEL "dds" SOURCES test_dds_interop.cpp LIBS rhid_dds TIMEOUT 120)
rhid_add_gtest(test_dds_loopback LABEL "dds" SOURCES test_dds_loopback.cpp LIBS rhid_dds rhid_launch_lib TIMEOUT 120)
foreach(t ${RHID_DDS_TEST_TARGETS})
  target_compile_definitions(${t} PRIVATE RHID_DDS_PROBE_EXE="$<TARGET_FILE:rhid_dds_probe>")
  add_dependencies(${t} rhid_dds_probe)
endforeach()
