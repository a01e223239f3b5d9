#pragma once
// The controllers the system can run, behind one interface: the paper's RHID (TBG + STC in the
// dynamically consistent hierarchy), the same hierarchy with PD (baseline b), and HQP (baseline
// a, rhid/control/hqp_controller.hpp). All take the state, an optional external measurement
// of the end-effector pose (mocap), the obstacles, and return actuator torques.

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "rhid/control/disturbance_observer.hpp"
#include "rhid/control/obstacle.hpp"
#include "rhid/model/types.hpp"

namespace rhid {

class Model;

// A regulation goal for the end effector, reached at t_f after it is started.
struct EndEffectorGoal {
  bool position = true;
  Vec3 p = Vec3::Zero();
  bool orientation = true;
  Quat R = Quat::Identity();
  double t_f = 5.0;
};

struct LevelTelemetry {
  int rows = 0, rank = 0, lost_rank = 0;
};

// Everything one step produces; fixed-size, reused every step.
struct ControlOutput {
  VecN tau = VecN::Zero();      // generalized torque (35)
  VecA tau_a = VecA::Zero();    // actuator torques after saturation (79)
  VecA tau_a_raw = VecA::Zero();
  VecN disturbance = VecN::Zero();  // the disturbance observer's estimate, subtracted from tau (0 when off)
  DisturbanceObserverCounts observer_counts;  // what the observer has done so far (all 0 when off)
  int saturated = 0;            // actuators at their limit this step
  bool ok = true;               // false: non-finite input or result, a safe torque was sent
  bool goal_active = false;
  double t_goal = 0.0;          // time since the goal started
  Vec3 e_p = Vec3::Zero(), e_p_desired = Vec3::Zero(), s_p = Vec3::Zero();
  Vec3 e_o = Vec3::Zero(), e_o_desired = Vec3::Zero(), s_o = Vec3::Zero();
  std::array<double, kNumArmDof> joint_limit_activation{}, joint_limit_sliding{};
  std::array<double, 8> obstacle_activation{}, obstacle_evasion{};  // per control point
  double min_obstacle_distance = 1e9;  // control model's view
  std::array<LevelTelemetry, 8> levels{};
  int num_levels = 0;
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  // The goal's TBG starts at the next step, from e and e' sampled then.
  virtual void setGoal(const EndEffectorGoal& goal) = 0;
  virtual void clearGoal() = 0;
  virtual void setObstacles(const Obstacle* obstacles, int count) = 0;
  virtual void setPostureReference(const VecN& q_ref) = 0;
  // One control step at time t (s). measured_ee: the end effector's pose from an external
  // measurement, or nullptr to use forward kinematics of q.
  virtual const ControlOutput& step(double t, const VecN& q, const VecN& qd, const Pose* measured_ee) = 0;
  // For the disturbance observer (when configured): the actuator torques the plant reports it
  // applied over the period that ends at the state of the next step() (after its own clamp), in
  // place of this controller's own last command. contiguous: false when the next step()'s state
  // does not directly follow the last step()'s (samples were missed): that period is skipped.
  virtual void reportAppliedTorques(const VecA& tau_a, bool contiguous) = 0;
  // Labels of the control points (obstacle telemetry columns).
  virtual std::vector<std::string> controlPointNames() const = 0;
};

}  // namespace rhid
