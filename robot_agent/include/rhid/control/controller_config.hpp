#pragma once
// Controller configuration from JSON (scenario files and agent configs share it), and the
// factory that builds the configured controller. Strict: unknown fields and gains that the
// chosen law does not use are errors naming the file and the field.
//
//   "controller": {
//     "type": "rhid" | "pd" | "hqp",
//     "hierarchy": ["joint_limits", "obstacles", "orientation", "position"],
//     "tbg_order": 5, "rank_threshold": 1e-8, "intermediate_value": "full" or "paper",
//     "new_goal_integrals": "keep" (default: a goal after a goal keeps the STC integrators) or "reset",
//     "position":     {"frame": "end_effector", "k1": 8, "k2": 4, "k3": 30},   (pd/hqp: "kp", "kd")
//     "orientation":  {"frame": "end_effector", "k1": 8, "k2": 4, "k3": 35},
//     "joint_limits": {"buffer": 0.15, "ramp": 0.05, "k1": 1, "k2": 0.1, "k3": 25},
//     "obstacles":    {"d_m": 0.05, "d_M": 0.25, "control_points": [
//                        {"name": "ee", "frame": "end_effector", "offset": [0, 0, 0], "radius": 0.05,
//                         "k1": 5, "k2": 0.5, "k3": 15}]},
//     "posture":      {"kp": 4, "kd": 8},
//     "hqp":          {"joint_limit_horizon": 0.2, "regularization": 1e-4},     (hqp only)
//     "disturbance_observer": {"gain": 20}    (any type; absent: off, the law alone)
//   }

#include <memory>

#include "rhid/common/json_reader.hpp"
#include "rhid/control/hqp_controller.hpp"
#include "rhid/control/rhid_controller.hpp"

namespace rhid {

struct ControllerConfig {
  std::string type = "rhid";  // rhid, pd, hqp
  RhidControllerConfig rhid;  // rhid and pd
  HqpControllerConfig hqp;    // hqp
};

ControllerConfig readControllerConfig(JsonObject& json);

// Where the measured end-effector pose is the `end_effector` link's (mocap, the plant's link,
// the agent's forward kinematics), the regulated frames must be that link: throws an Error
// naming json's file and `<pointer>/position/frame` (or orientation) otherwise. `json` is the
// controller object readControllerConfig read.
void requireEndEffectorFrames(const ControllerConfig& config, const JsonObject& json, const std::string& why);

// Every frame the controller names (position, orientation, the obstacle task's control points)
// must be a link of the model: throws an Error naming json's file and the frame's pointer
// otherwise (the model's own error would name only its URDF). `json` as above.
void requireKnownFrames(const ControllerConfig& config, const Model& model, const JsonObject& json);

// The joint-limit buffer (rhid, pd and hqp) must be below half of every arm joint's range (the
// two buffers of a joint must not meet): throws an Error naming json's file and
// `<pointer>/joint_limits` otherwise.
void requireBufferFitsTheJoints(const ControllerConfig& config, const Model& model, const JsonObject& json);

std::unique_ptr<Controller> makeController(const Model& model, const ControllerConfig& config);

}  // namespace rhid
