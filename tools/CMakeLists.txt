# The launcher (rhid_launch) and the code it shares with the multi-process test harness.
add_subdirectory(launcher)
add_subdirectory(alloc_probe)
