#pragma once
// The simulated plant: a Bullet btMultiBodyDynamicsWorld (double precision) holding youBots
// built from their URDF and *true* parameter set, static and scripted obstacles, graspable
// objects and the floor. docs/sim-world.md describes how each part is modelled.
//
// Units SI, angles rad. Robot coordinates follow the control model (rhid/model/model.hpp):
// q = [x, y, yaw, q1..q5], world-frame base coordinates of base_footprint. Actuator torques
// follow eq. (79) (rhid/model/base_kinematics.hpp): [wheel FL, FR, BR, BL, arm 1..5].
//
// Bullet headers are not exposed: users need only Eigen and the model library.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "rhid/model/model.hpp"

namespace rhid::sim {

struct WorldConfig {
  double dt = 1e-3;                  // fixed step, s
  Vec3 gravity{0.0, 0.0, -9.81};
  int solver_iterations = 50;        // sequential-impulse iterations per step (at most)
  // The solver stops early once the squared impulse change of an iteration falls below this
  // (N^2 s^2); 0 always runs every iteration.
  double solver_residual_threshold = 1e-18;
  // Each joint constraint row (Coulomb friction, brakes, rotor gears, finger servos, hard stops)
  // starts from its impulse of the step before (Bullet's articulated warm starting, factor 1)
  // rather than from zero; so does the normal impulse of a contact with a robot link (Bullet
  // scales it by the change of the row's right-hand side and drops it when that changed by more
  // than 2x; contact friction starts from zero). A state set from outside (setRobotState,
  // setObjectPose) clears the stored impulses of the robot's rows and drops its contact points.
  // docs/sim-world.md, "Solver and stepping".
  bool solver_warm_start = true;
  double collision_margin = 0.001;   // m, every shape (Bullet's 0.04 default is larger than a finger)
  bool floor = true;                 // a static floor whose top is z = 0
  double floor_friction = 0.8;
};

// Per-robot options. Defaults give the physical plant; tests switch parts off.
struct RobotSpec {
  std::string name;
  std::filesystem::path urdf;
  RobotParameters parameters;        // the *true* set (link inertials, friction, rotor inertia)
  VecN q0 = VecN::Zero();
  double gripper_opening0 = 0.0;     // gap between the finger inner faces, m (0 .. 0.023)
  bool joint_friction = true;        // viscous + Coulomb from parameters.joints
  bool rotor_inertia = true;         // gear-coupled rotor links (armature) from parameters.joints
  bool joint_hard_stops = true;      // URDF arm joint limits as unilateral stops
  double finger_friction = 1.0;      // Coulomb coefficient of the finger pads (rubber)
  double finger_force = 0.0;         // max squeeze per finger, N; 0: the URDF effort limit
  double finger_speed = 0.0;         // max finger speed, m/s; 0: the URDF velocity limit
};

enum class ShapeType { kBox, kCylinder };

// A primitive: box with half extents, or cylinder (axis = local z) with radius and half height.
struct Shape {
  ShapeType type = ShapeType::kBox;
  Vec3 half_extents = Vec3::Constant(0.05);
  double radius = 0.05;
  double half_height = 0.05;
  static Shape box(const Vec3& half_extents) { return {ShapeType::kBox, half_extents, 0.0, 0.0}; }
  static Shape cylinder(double radius, double half_height) {
    return {ShapeType::kCylinder, Vec3::Zero(), radius, half_height};
  }
};

struct ObstacleSpec {
  std::string name;
  std::vector<std::pair<Shape, Pose>> parts;  // shapes and their poses in the obstacle frame
  Pose pose;                                  // obstacle frame in the world
  bool kinematic = false;                     // pose scripted each step (setObstaclePose / trajectory)
  double friction = 0.8;
};

struct ObjectSpec {
  std::string name;
  Shape shape = Shape::box(Vec3::Constant(0.01));
  Pose pose;
  double mass = 0.05;       // kg
  double friction = 0.8;    // combined with a contact partner's coefficient by product
};

struct RobotState {
  VecN q = VecN::Zero();
  VecN qd = VecN::Zero();
  std::array<double, 2> finger_q{0.0, 0.0};   // left, right joint positions (m; 0 = closed)
  std::array<double, 2> finger_qd{0.0, 0.0};
  double gripperOpening() const { return finger_q[0] + finger_q[1]; }
};

// Telemetry of the actuator command path.
struct ActuatorStats {
  std::array<std::int64_t, kNumActuators> saturated{};  // steps an actuator was clipped at its limit
  std::array<std::int64_t, kNumActuators> rejected{};   // NaN/inf commands replaced by zero
  std::int64_t commands = 0;                            // setActuatorTorques calls
  std::int64_t rejected_commands = 0;                   // calls with at least one non-finite entry
  std::int64_t rejected_gripper_commands = 0;           // non-finite gripper targets (ignored)
};

struct DistanceResult {
  bool valid = false;                                  // false: nothing within max_distance
  double distance = std::numeric_limits<double>::infinity();  // signed; < 0 when penetrating
  Vec3 point_on_robot = Vec3::Zero();                 // world; on robot a
  Vec3 point_on_other = Vec3::Zero();                 // world; on the obstacle / robot b
  int robot_link = -1;                                // link id (linkName) on robot a
  int other_link = -1;                                // link id on robot b (robot-robot only)
};

// Contacts found in the last step (points closer than a contact tolerance of 0.1 mm).
struct ContactReport {
  int obstacle_points = 0;   // robot links touching static or kinematic obstacles
  int robot_points = 0;      // touching another robot
  int floor_points = 0;      // arm links touching the floor
  int object_points = 0;     // touching a dynamic object
};

struct GraspState {
  bool left_contact = false;
  bool right_contact = false;
  bool held = false;                  // both fingers touch the object
  double left_force = 0.0;            // normal force, N (last step)
  double right_force = 0.0;
  Vec3 object_in_ee = Vec3::Zero();   // object origin in the end_effector frame, m
  double slip = 0.0;                  // displacement in the EE frame since the grasp began, m
  // Displacement relative to the finger pads (their midpoint, EE axes) since the grasp began:
  // friction slip proper. slip also counts the clamped object and both fingers shifting
  // together along the closing axis, which two independent force-limited fingers allow.
  double pad_slip = 0.0;
};

class World {
 public:
  explicit World(const WorldConfig& config = {});
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // ---- building (allocates; not for the control loop) -------------------------------
  // Builds the robot from its URDF with the parameter overrides. Throws rhid::Error.
  int addRobot(const RobotSpec& spec);
  int addObstacle(const ObstacleSpec& spec);
  int addStaticBox(const std::string& name, const Vec3& half_extents, const Pose& pose);
  int addStaticCylinder(const std::string& name, double radius, double half_height, const Pose& pose);
  // An open box (floor plate + four walls), outer footprint 2*half_xy, wall height and thickness;
  // pose is the centre of its floor's underside.
  int addBin(const std::string& name, const Pose& pose, const Eigen::Vector2d& outer_half_xy, double height,
             double wall_thickness);
  int addObject(const ObjectSpec& spec);

  // ---- commands ---------------------------------------------------------------------
  // Eq. (79) actuator torques, held until the next call. Each entry is clipped at its URDF
  // effort limit (counted); non-finite entries become zero (counted). Ends holdRobot().
  void setActuatorTorques(int robot, const VecA& tau_a);
  // Finger servo to a gap between the inner faces (clamped to 0 .. 2 * finger stroke).
  void setGripper(int robot, double opening);
  void openGripper(int robot);
  void closeGripper(int robot);
  // Safe hold: gravity compensation from the true model plus a bounded brake on every joint
  // and the base, until the next setActuatorTorques. For a robot whose commands stopped.
  void holdRobot(int robot);
  bool isHolding(int robot) const;

  // Teleports (tests, scenario resets): sets the state and zeroes contacts' history.
  void setRobotState(int robot, const VecN& q, const VecN& qd);
  void setObjectPose(int object, const Pose& pose);
  // Kinematic obstacles: pose for the coming step (velocity from the previous pose).
  void setObstaclePose(int obstacle, const Pose& pose);
  // Or a script evaluated at the start of each step with the simulation time (must not allocate).
  void setObstacleTrajectory(int obstacle, std::function<Pose(double)> trajectory);

  // Advances one dt.
  void step();
  double time() const;
  std::int64_t stepCount() const;
  const WorldConfig& config() const;

  // ---- queries ----------------------------------------------------------------------
  int numRobots() const;
  int numObstacles() const;
  int numObjects() const;
  int robotIndex(const std::string& name) const;  // throws rhid::Error
  const std::string& robotName(int robot) const;
  // The plant's own model (true parameters, armature): gravity compensation, tests.
  const Model& plantModel(int robot) const;

  RobotState robotState(int robot) const;
  // Torques actually applied at the last step (after saturation / hold), tau_a order.
  VecA appliedActuatorTorques(int robot) const;
  const ActuatorStats& actuatorStats(int robot) const;
  // World pose of any URDF link (frame as in the URDF). linkId avoids the name lookup.
  int linkId(int robot, const std::string& link) const;  // throws rhid::Error
  const std::string& linkName(int robot, int link_id) const;
  Pose linkPose(int robot, int link_id) const;
  Pose linkPose(int robot, const std::string& link) const;

  Pose objectPose(int object) const;
  Vec6 objectVelocity(int object) const;  // [v; omega], world
  Pose obstaclePose(int obstacle) const;
  const std::string& obstacleName(int obstacle) const;

  // Closest points between a robot's collision shapes and an obstacle / another robot, by
  // GJK (EPA when penetrating). Shape pairs whose bounding boxes are farther apart than
  // max_distance are skipped; valid = false if no pair is within it.
  DistanceResult distanceToObstacle(int robot, int obstacle,
                                    double max_distance = std::numeric_limits<double>::infinity()) const;
  DistanceResult distanceBetweenRobots(int robot_a, int robot_b,
                                       double max_distance = std::numeric_limits<double>::infinity()) const;
  // The same from an object's shape to another body: a robot, an obstacle (a bin is one),
  // another object, or the floor (index not used; invalid when the world has none), taken as
  // the half-space z <= 0: the distance is the height of the object's lowest point. Here
  // point_on_robot is the point on the object and robot_link is -1; other_link is the robot's
  // link when the other body is a robot.
  enum class BodyKind { kRobot, kObstacle, kObject, kFloor };
  DistanceResult distanceFromObject(int object, BodyKind other, int index,
                                    double max_distance = std::numeric_limits<double>::infinity()) const;

  const ContactReport& contacts(int robot) const;
  GraspState grasp(int robot, int object) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rhid::sim
