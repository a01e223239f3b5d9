# mission_fsm: mission files (format: docs/missions.md, schema: configs/mission.schema.json),
# their loader and semantic checks, the feasibility check and the timed FSM runtime.

add_library(rhid_mission STATIC
  src/mission.cpp
  src/feasibility.cpp
  src/runner.cpp)
target_include_directories(rhid_mission PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_mission PUBLIC rhid_control rhid_common)
rhid_target_defaults(rhid_mission)

add_executable(rhid_mission_cli apps/rhid_mission.cpp)
set_target_properties(rhid_mission_cli PROPERTIES OUTPUT_NAME rhid_mission)
target_link_libraries(rhid_mission_cli PRIVATE rhid_mission rhid_process CLI11::CLI11)
rhid_target_defaults(rhid_mission_cli)
