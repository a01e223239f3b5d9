# The Bullet plant (rhid_sim): youBots, obstacles, objects, floor. Bullet stays private: the
# public headers need only Eigen and the model library.
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)

add_library(rhid_sim STATIC
  src/world.cpp
  src/robot_builder.cpp)
target_include_directories(rhid_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_sim PUBLIC rhid_model_lib PRIVATE PkgConfig::BULLET64 PkgConfig::URDFDOM ${CMAKE_DL_LIBS})
rhid_target_defaults(rhid_sim)

# Single-process experiments (controller + plant) and the sim_world executable.
add_library(rhid_scenario STATIC src/scenario.cpp)
target_include_directories(rhid_scenario PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_scenario PUBLIC rhid_sim rhid_control PRIVATE rhid_mission)
rhid_target_defaults(rhid_scenario)

# The world of a distributed run on DDS.
add_library(rhid_sim_dds STATIC src/world_file.cpp src/dds_sim.cpp)
target_include_directories(rhid_sim_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_sim_dds PUBLIC rhid_scenario rhid_process rhid_dds)
rhid_target_defaults(rhid_sim_dds)

add_executable(sim_world apps/sim_world.cpp)
target_link_libraries(sim_world PRIVATE rhid_sim_dds CLI11::CLI11)
rhid_target_defaults(sim_world)
