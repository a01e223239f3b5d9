#pragma once
// The world of a distributed run (sim_world --config WORLD.json): robots with their true
// parameters and start states, obstacles (static or scripted), graspable objects, bins, the
// virtual motion capture, the command timeout. docs/processes.md describes the format.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rhid/sim/scenario.hpp"
#include "rhid/sim/world.hpp"

namespace rhid::sim {

struct WorldRobot {
  int id = 0;
  std::string name;
  std::filesystem::path urdf;
  RobotParameters parameters;  // true set (+ payload)
  VecN q0 = VecN::Zero();
  double gripper_opening = 0.0;
};

struct WorldObject {
  std::string name;
  Shape shape;
  Pose pose;
  double mass = 0.05, friction = 0.8;
};

struct WorldBin {
  std::string name;
  Pose pose;  // centre of the floor plate's underside
  Eigen::Vector2d outer_half_xy = Eigen::Vector2d::Zero();
  double height = 0.0, wall_thickness = 0.0;
};

struct MocapConfig {
  double rate_hz = 120.0;
  double latency_s = 0.005;
  double position_noise_m = 0.0;
  double orientation_noise_rad = 0.0;
  unsigned seed = 1;
};

struct WorldFile {
  std::string file, name;
  std::vector<WorldRobot> robots;
  std::vector<ScenarioObstacle> obstacles;
  std::vector<WorldObject> objects;
  std::vector<WorldBin> bins;
  MocapConfig mocap;
  double command_timeout_s = 0.05;   // real time: hold a robot whose commands are older
  double agent_timeout_s = 5.0;      // lockstep: hold a robot whose agent stops answering
  double peer_timeout_s = 30.0;      // start: report missing peers after this long
  // Lockstep: 0, step k applies the agents' answers to step k's joint state; 1, their answers to
  // step k-1's (step 0's for k = 0), so Bullet and the agents work at the same time.
  int lockstep_command_delay_steps = 0;
  int solver_iterations = 50;
  bool solver_warm_start = true;
};

WorldFile loadWorldFile(const std::filesystem::path& file);

// Longest name a mocap body or target frame carries on the wire (idl/rhid.idl kNameLength; the
// DDS side checks the two agree). The loaders reject longer names, robots' with their suffixes.
inline constexpr std::size_t kWireNameLength = 31;

// Names of the tracked rigid bodies the virtual mocap publishes (and the hub reads):
// "<robot name>/base" (base_footprint), "<robot name>/end_effector", then every object,
// obstacle and bin by its own name.
std::string robotBaseBody(const WorldRobot& r);
std::string robotEndEffectorBody(const WorldRobot& r);

}  // namespace rhid::sim
