#pragma once
// Baseline (a): hierarchical quadratic programming as in the paper's Exp. 4.
// Variables x = [qdd; tau] (16). Level 1: the equations of motion A qdd - tau = -b (equality)
// and the joint limits as inequalities on qdd, plus actuator bounds on tau. Level 2: the
// reaching task with exponential convergence, J qdd + Jdot qd = -kp e - kd e', in least
// squares under level 1, with a small regularisation (joint damping in the remaining freedom).
// Solved by ALGLIB's dense interior-point QP (minqp, the dense QP solver Debian packages).
// When level 1 is infeasible (a joint already past its bound with too little torque to stop
// it), its inequalities are relaxed by slack variables whose norm level 1 minimises first.
//
// Joint-limit inequality: a joint must be able to stop at its security threshold q* within
// a horizon T: qdd <= 2 (q*_max - q - qd T) / T^2 and qdd >= 2 (q*_min - q - qd T) / T^2.

#include <memory>

#include "rhid/control/controller.hpp"
#include "rhid/control/disturbance_observer.hpp"
#include "rhid/model/data.hpp"

namespace rhid {

struct HqpControllerConfig {
  std::string frame = "end_effector";
  double kp_position = 25.0, kd_position = 10.0;        // level 2, exponential convergence
  double kp_orientation = 25.0, kd_orientation = 10.0;
  double joint_limit_buffer = 0.15;                     // beta, as the RHID joint-limit task
  double joint_limit_horizon = 0.2;                     // T (s)
  double regularization = 1e-4;                         // weight of ||qdd + kd_post qd||^2 and ||tau||^2 / scale
  double posture_kd = 8.0;
  double dt = 0.001;
  DisturbanceObserverConfig disturbance_observer;  // off by default
};

class HqpController final : public Controller {
 public:
  HqpController(const Model& model, const HqpControllerConfig& config);
  ~HqpController() override;
  std::string name() const override { return "hqp"; }
  void setGoal(const EndEffectorGoal& goal) override;
  void clearGoal() override { goal_active_ = false; has_pending_ = false; }
  void setObstacles(const Obstacle*, int) override {}
  void setPostureReference(const VecN&) override {}
  const ControlOutput& step(double t, const VecN& q, const VecN& qd, const Pose* measured_ee) override;
  void reportAppliedTorques(const VecA& tau_a, bool contiguous) override;
  std::vector<std::string> controlPointNames() const override { return {}; }
  // Level 1's slack norm in the last step (0 when the joint limits were satisfiable).
  double lastSlack() const { return last_slack_; }
  int failedSolves() const { return failed_solves_; }

 private:
  struct Solver;
  const Model& model_;
  HqpControllerConfig config_;
  Data data_;
  std::unique_ptr<Solver> solver_;
  EndEffectorGoal goal_;
  bool goal_active_ = false, has_pending_ = false;
  double t0_ = 0.0;
  Quat target_R_ = Quat::Identity();
  ControlOutput out_;
  VecA effort_limits_;
  DisturbanceObserver observer_;
  double last_yaw_ = 0.0;  // the base heading of the last step (where its torque was applied)
  double last_slack_ = 0.0;
  int failed_solves_ = 0;
};

}  // namespace rhid
