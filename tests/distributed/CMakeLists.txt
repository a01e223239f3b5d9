# The distributed system end to end (label "distributed"): rhid_launch with the real sim_world,
# hub and robot_agent on the distributed Exp. 1, every vendor pairing, determinism, signals,
# a killed agent, real-time mode. Each test owns a DDS domain through the process harness.
rhid_add_gtest(test_distributed LABEL "distributed" SOURCES test_distributed.cpp LIBS rhid_process_harness TIMEOUT 600)
target_compile_definitions(test_distributed PRIVATE RHID_LAUNCH_EXE="$<TARGET_FILE:rhid_launch>"
                           SIM_WORLD_EXE="$<TARGET_FILE:sim_world>" HUB_EXE="$<TARGET_FILE:hub>"
                           ROBOT_AGENT_EXE="$<TARGET_FILE:robot_agent>"
                           RHID_ALLOC_PROBE="$<TARGET_FILE:rhid_alloc_probe>"
                           RHID_DDS_PROBE_EXE="$<TARGET_FILE:rhid_dds_probe>")
add_dependencies(test_distributed rhid_launch sim_world hub robot_agent rhid_alloc_probe rhid_dds_probe)

# The paper's Exp. 5 (two robots, the shipped mission) on Cyclone DDS and across vendors.
rhid_add_gtest(test_exp5 LABEL "distributed" SOURCES test_exp5.cpp LIBS rhid_process_harness TIMEOUT 1200)
target_compile_definitions(test_exp5 PRIVATE RHID_LAUNCH_EXE="$<TARGET_FILE:rhid_launch>"
                           RHID_ALLOC_PROBE="$<TARGET_FILE:rhid_alloc_probe>")
add_dependencies(test_exp5 rhid_launch sim_world hub robot_agent rhid_alloc_probe)

# Bad world, hub and agent configs: each process names the file, the field and what it expected.
rhid_add_gtest(test_config_errors LABEL "launch" SOURCES test_config_errors.cpp LIBS rhid_process_harness TIMEOUT 120)
target_compile_definitions(test_config_errors PRIVATE SIM_WORLD_EXE="$<TARGET_FILE:sim_world>"
                           HUB_EXE="$<TARGET_FILE:hub>" ROBOT_AGENT_EXE="$<TARGET_FILE:robot_agent>"
                           RHID_LAUNCH_EXE="$<TARGET_FILE:rhid_launch>")
add_dependencies(test_config_errors sim_world hub robot_agent rhid_launch)

# Two hosts as two network namespaces the test creates and removes (root and iproute2; skipped
# without them): the distributed Exp. 1 with the shipped two-host DDS configs, every pairing.
rhid_add_gtest(test_two_hosts LABEL "distributed" SOURCES test_two_hosts.cpp LIBS rhid_process_harness TIMEOUT 600)
target_compile_definitions(test_two_hosts PRIVATE SIM_WORLD_EXE="$<TARGET_FILE:sim_world>" HUB_EXE="$<TARGET_FILE:hub>"
                           ROBOT_AGENT_EXE="$<TARGET_FILE:robot_agent>")
add_dependencies(test_two_hosts sim_world hub robot_agent)
