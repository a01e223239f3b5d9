#pragma once
// Single-process closed-loop experiments: a scenario file names the robot, the nominal and
// true parameter sets, the payload, the start state, the goal, the obstacles (static, or
// moving along a scripted path), t_f, the run's duration, the controller and its gains, and the
// acceptance thresholds. runScenario runs controller and Bullet plant at 1 kHz in one process
// and writes a run folder (telemetry.csv, result.json). docs/experiments.md has the format.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rhid/common/json_reader.hpp"
#include "rhid/control/controller_config.hpp"
#include "rhid/model/parameters.hpp"

namespace rhid::sim {

struct Waypoint {
  double t = 0.0;
  Vec3 position = Vec3::Zero();
};

struct ScenarioObstacle {
  std::string name;
  ObstacleShape shape = ObstacleShape::kBox;  // box or (vertical) cylinder
  Vec3 center = Vec3::Zero();
  double yaw = 0.0;
  Vec3 size = Vec3::Zero();  // box: half extents; cylinder: (radius, half height, -)
  std::vector<Waypoint> path;  // empty: static; else piecewise linear in time, held at the ends

  Vec3 positionAt(double t) const;
  Vec3 velocityAt(double t) const;
};

class World;
struct DistanceResult;
// Adds the obstacle to the world, static or moving along its path (kinematic); returns its id.
int addScenarioObstacle(World& world, const ScenarioObstacle& ob);

// "" when the distance is positive; otherwise what overlaps at the start, for a config error:
// "its base_link overlaps by 87.5 mm".
std::string startOverlap(const World& world, int robot, const DistanceResult& d);

struct Acceptance {
  std::optional<double> final_position_error_m = 0.005;  // at t_f; unset: reported only
  double final_orientation_error = 0.01;   // |e_xi| (71) at t_f
  std::optional<std::array<double, 2>> settle_fraction;  // settle_time_s / t_f within [lo, hi]
  std::optional<double> min_obstacle_distance_m;         // Bullet distance must stay above
  bool joint_limits = true;                              // arm joints stay within their hard limits
  bool joint_speed_limits = false;  // every coordinate within its speed limit (unset in a file: reported only)
};

struct Scenario {
  std::string file, name, description;
  std::filesystem::path urdf, nominal, truth;
  std::optional<Payload> payload;  // carried by the plant (the controller does not know it)
  VecN q0 = VecN::Zero();
  EndEffectorGoal goal;  // goal.t_f is the scenario's t_f
  double duration = 0.0;
  std::vector<ScenarioObstacle> obstacles;
  ControllerConfig controller;
  bool measure_from_plant = true;  // task errors from the plant's end-effector pose (ideal mocap)
  Acceptance acceptance;
};

// Reads a scenario; paths are relative to the file's folder. Throws rhid::Error naming the
// file and the field.
Scenario loadScenario(const std::filesystem::path& file);

// Runs the scenario's controller with the joint disturbance observer at gain (1/s): the
// --disturbance-observer option. Throws rhid::Error when the gain is out of range or the
// scenario's controller sets an observer itself (one of the two would be ignored).
void setDisturbanceObserver(Scenario& s, double gain);

// One obstacle object of a scenario or world file: {"name", "shape": "box"|"cylinder",
// "center", "half_extents" | "radius" + "half_height", "yaw"?, "path"?: [{"t", "position"}]}.
ScenarioObstacle readObstacle(JsonObject& o);
// A pose object: {"position": [3], "quaternion_wxyz": [4] | "rpy": [3]}.
Pose readPose(JsonObject& o);

struct ScenarioCheck {
  std::string name;
  double value, threshold_low, threshold_high;
  bool passed;
};

struct ScenarioResult {
  std::string scenario, controller;  // controller: its type, "+observer" when the disturbance observer is on
  double observer_gain = 0;          // the disturbance observer's gain, 1/s (0: off)
  double t_f = 0, duration = 0, initial_distance_m = 0;
  double final_position_error_m = 0, final_orientation_error = 0;
  double end_position_error_m = 0, end_orientation_error = 0;
  double settle_time_s = 0;
  std::optional<double> min_obstacle_distance_m;
  double max_tracking_error_m = 0;
  int obstacle_contact_steps = 0;
  double min_joint_limit_margin_rad = 0;  // smallest distance of an arm joint to a hard limit
  std::string min_margin_joint;
  double max_joint_limit_activation = 0;
  // The largest speed / speed limit over the run, of the arm joints (|qd_i| against the URDF
  // velocity) and of the four wheels (the base's motion through the mecanum kinematics,
  // against the wheels' URDF velocity); which joint or wheel, when, and its speed (rad/s).
  // The plant does not enforce these limits: a ratio above 1 is a motion the robot's motors
  // could not make.
  double max_speed_ratio = 0, max_speed = 0, max_speed_time_s = 0;
  std::string max_speed_coordinate;
  long saturation_steps = 0, controller_error_steps = 0;
  double wall_time_s = 0;
  std::vector<ScenarioCheck> checks;
  bool passed = false;
};

// Runs the scenario and writes out_dir/telemetry.csv and out_dir/result.json.
ScenarioResult runScenario(const Scenario& scenario, const std::filesystem::path& out_dir);

// One line for logs: "<name> <controller>: ... PASS|FAIL".
std::string summaryLine(const ScenarioResult& r);

}  // namespace rhid::sim
