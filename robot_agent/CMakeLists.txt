# The RHID core: model and dynamics (rhid_model_lib), and later the controller and the agent.

add_library(rhid_common STATIC
  src/common/json_reader.cpp)
target_include_directories(rhid_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_common PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
rhid_target_defaults(rhid_common)

add_library(rhid_model_lib STATIC
  src/model/parameters.cpp
  src/model/model.cpp
  src/model/algorithms.cpp
  src/model/base_kinematics.cpp
  src/model/spd_inverse.cpp
  src/model/sincos.cpp)
target_include_directories(rhid_model_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_model_lib PUBLIC rhid_common Eigen3::Eigen PRIVATE PkgConfig::URDFDOM)
rhid_target_defaults(rhid_model_lib)

# The controller: TBG, STC, tasks, hierarchy, RHID/PD and HQP controllers.
add_library(rhid_control STATIC
  src/control/time_base_generator.cpp
  src/control/obstacle.cpp
  src/control/hierarchy.cpp
  src/control/rhid_controller.cpp
  src/control/disturbance_observer.cpp
  src/control/tasks/position_task.cpp
  src/control/tasks/orientation_task.cpp
  src/control/tasks/joint_limit_task.cpp
  src/control/tasks/obstacle_avoidance_task.cpp
  src/control/hqp_controller.cpp
  src/control/controller_config.cpp)
find_package(ALGLIB REQUIRED)
target_include_directories(rhid_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${ALGLIB_INCLUDE_DIRS}/..)
target_link_libraries(rhid_control PUBLIC rhid_model_lib PRIVATE ${ALGLIB_LIB})
rhid_target_defaults(rhid_control)

add_executable(rhid_model apps/rhid_model.cpp)
target_link_libraries(rhid_model PRIVATE rhid_model_lib CLI11::CLI11)
rhid_target_defaults(rhid_model)

# What every process shares: options, ready signal, stop handling, logs, result file.
find_package(spdlog REQUIRED)
add_library(rhid_process STATIC src/process/process.cpp)
target_include_directories(rhid_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rhid_process PUBLIC CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json PRIVATE ${CMAKE_DL_LIBS})
rhid_target_defaults(rhid_process)

# The agent process.
add_executable(robot_agent src/agent/robot_agent.cpp src/agent/agent_tasks.cpp)
target_link_libraries(robot_agent PRIVATE rhid_control rhid_mission rhid_process rhid_dds)
rhid_target_defaults(robot_agent)
