# Every scenario in configs/scenarios/ as one ctest (label "scenarios"): sim_world runs it in
# one process and exits 0 only when the scenario's acceptance holds; its result line is printed.
#
# Known failures, asserted as such (WILL_FAIL: the test fails if the scenario starts passing, so
# the list and docs/experiments.md are revisited). All four miss only the orientation
# criterion (|e_xi(t_f)| <= 0.01): Coulomb friction of the true plant holds arm joints 1 and 5
# still once the motion slows, and the super-twisting terms with the paper's gains give less
# torque than the breakaway torque on those (nominally light) joints. docs/experiments.md has
# the numbers and the analysis. With the joint disturbance observer (below) all four pass.
set(RHID_SCENARIOS_KNOWN_FAILING exp1_b_tf8 exp1_c exp1_c_tf4 exp1_c_tf8)
# The observer's bandwidth, 1/s: a 50 ms time constant, 50 control periods, below the
# sliding surfaces' k3 of 25-35 1/s (docs/experiments.md has the runs at 10, 20, 50 and 100).
set(RHID_OBSERVER_GAIN 20)

file(GLOB scenario_files ${RHID_SOURCE_DIR}/configs/scenarios/*.json)
foreach(file ${scenario_files})
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME scenario_${name}
           COMMAND sim_world --scenario ${file} --out ${CMAKE_BINARY_DIR}/runs/scenarios/${name})
  set_tests_properties(scenario_${name} PROPERTIES LABELS "scenarios" TIMEOUT 300)
  if(name IN_LIST RHID_SCENARIOS_KNOWN_FAILING)
    set_tests_properties(scenario_${name} PROPERTIES WILL_FAIL TRUE)
  endif()
  # The same scenario with the joint disturbance observer under the same law and gains
  # (rhid/control/disturbance_observer.hpp; docs/experiments.md, "With the disturbance
  # observer"). Its bandwidth is one value for every scenario; none is expected to fail.
  add_test(NAME scenario_observer_${name}
           COMMAND sim_world --scenario ${file} --disturbance-observer ${RHID_OBSERVER_GAIN}
                   --out ${CMAKE_BINARY_DIR}/runs/scenarios_observer/${name})
  set_tests_properties(scenario_observer_${name} PROPERTIES LABELS "scenarios;observer" TIMEOUT 300)
endforeach()
