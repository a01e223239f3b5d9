#pragma once
// The robot model: built once from a robot description (URDF) and a parameter set, then never
// changed. Every algorithm takes it by const reference together with a per-user Data
// (rhid/model/data.hpp), so one Model can serve the hub, several agents and the tests.
//
// Generalized coordinates (eq. 78): q = [x, y, yaw, q1 .. q5]. The loader adds the planar base
// (prismatic x, prismatic y, revolute yaw about z, all in the world frame) under the URDF's
// root link, and takes the five movable joints on the path from the root to the tip link
// (end_effector) as the arm. Links attached by fixed joints, and movable joints off that path
// (wheels, fingers, frozen at q = 0), are lumped into the body that carries them.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "rhid/model/parameters.hpp"
#include "rhid/model/types.hpp"

namespace rhid {

class JsonObject;

enum class JointType { kPrismatic, kRevolute };

// One moving body per generalized coordinate; bodies form a chain (parent = index - 1).
struct Body {
  std::string joint_name;  // base_x, base_y, base_yaw, then the URDF arm joint names
  std::string link_name;   // the URDF link whose frame is the body frame
  int parent = -1;         // -1: the world
  Pose placement;          // parent body frame -> joint frame, at q = 0
  JointType type = JointType::kRevolute;
  Vec3 axis = Vec3::UnitZ();  // unit vector in the joint (= body) frame
  LinkInertial inertial;      // everything the body carries, in the body frame
};

struct JointLimits {
  double lower = -1e300;     // rad or m (base x, y, yaw: unbounded)
  double upper = 1e300;
  double velocity = 0.0;     // rad/s or m/s
  double effort = 0.0;       // N*m or N (generalized; for the base: what four wheels give)
};

// A named frame rigidly attached to a body (every URDF link is one).
struct Frame {
  std::string name;
  int body = 0;
  Pose placement;  // in the body frame
};

// Mecanum base, eqs. (79)-(80): wheel radius r, half wheelbase l, half track d.
struct BaseGeometry {
  double wheel_radius = 0.0;
  double half_length = 0.0;  // l
  double half_width = 0.0;   // d
  double wheel_effort = 0.0;    // N*m per wheel
  double wheel_velocity = 0.0;  // rad/s per wheel
};

class Model {
 public:
  std::string name;                  // the URDF robot name
  std::filesystem::path urdf_file;
  RobotParameters parameters;        // the set it was built with
  std::array<Body, kNv> bodies;
  std::array<JointLimits, kNv> limits;
  std::array<JointActuation, kNv> actuation;
  VecN armature = VecN::Zero();      // reflected rotor inertia I_r N^2 per coordinate
  std::vector<Frame> frames;
  BaseGeometry base;
  std::string root_link;
  Vec3 gravity{0.0, 0.0, -9.81};
  // The gripper's widest opening [m]: twice the smallest upper limit of the frozen prismatic
  // (finger) joints, each finger opening by half; 0 for a robot without fingers.
  double gripper_max_opening = 0.0;

  // Index of a frame by link name; throws rhid::Error naming the model and the known frames.
  int frameIndex(const std::string& frame_name) const;
  bool hasFrame(const std::string& frame_name) const;
  // Index of a generalized coordinate by joint name (base_x, ..., arm_joint_5); throws.
  int coordinateIndex(const std::string& joint_name) const;
  double totalMass() const;
};

// Loads a URDF with urdfdom and applies the parameter set. Throws rhid::Error on a missing
// file, a description that is not the project's robot class, or a parameter that names no
// link or joint of it.
Model loadModel(const std::filesystem::path& urdf, const RobotParameters& parameters,
                const std::string& tip_link = "end_effector");

// Same, with the parameter set given as "nominal", "true" or a file path.
Model loadModel(const std::filesystem::path& urdf, const std::string& parameter_set,
                const std::string& tip_link = "end_effector");

// Same, for a description a config file names: a description the loader refuses (a UrdfError) is
// an error of that file's field (`config`'s key `urdf_key`), with the loader's message after it;
// an error of the parameter set names the parameter file, as it does without a config.
Model loadModel(JsonObject& config, const std::string& urdf_key, const std::filesystem::path& urdf,
                const RobotParameters& parameters);

// What is wrong with q as a start state, or "" if nothing: the base within kMaxDistance of the
// origin and its yaw within one turn, every arm joint inside its hard limits.
std::string startStateProblem(const Model& model, const VecN& q);

}  // namespace rhid
