#pragma once
// The RHID controller (35)-(37) and its PD baseline: levels in the configured order (default
// e_l > e_c > e_xi > e_p), then the posture level; model terms from the nominal model;
// torque distribution (79)-(80) with saturation at the actuator limits.

#include <optional>

#include "rhid/control/controller.hpp"
#include "rhid/control/disturbance_observer.hpp"
#include "rhid/control/hierarchy.hpp"
#include "rhid/control/tasks/joint_limit_task.hpp"
#include "rhid/control/tasks/obstacle_avoidance_task.hpp"
#include "rhid/control/tasks/orientation_task.hpp"
#include "rhid/control/tasks/position_task.hpp"
#include "rhid/control/tasks/posture_task.hpp"

namespace rhid {

enum class TaskKind { kJointLimits, kObstacles, kOrientation, kPosition };
// "joint_limits", "obstacles", "orientation", "position"
TaskKind taskKindFromName(const std::string& name);
std::string taskKindName(TaskKind kind);

struct RhidControllerConfig {
  std::vector<TaskKind> hierarchy{TaskKind::kJointLimits, TaskKind::kObstacles, TaskKind::kOrientation,
                                  TaskKind::kPosition};
  ControlLaw law = ControlLaw::kSuperTwisting;
  int tbg_order = 5;
  double dt = 0.001;
  double rank_threshold = 1e-8;
  double conflict_threshold = 1e-2;
  IntermediateValue intermediate_value = IntermediateValue::kFull;
  // A goal that follows an active goal keeps the position and orientation STC integrators
  // (the perturbation estimate: a held object's weight, model error) instead of resetting them.
  bool keep_integrals_on_new_goal = true;
  PositionTaskConfig position;
  OrientationTaskConfig orientation;
  JointLimitTaskConfig joint_limits;
  ObstacleAvoidanceTaskConfig obstacles;
  PostureTaskConfig posture;
  DisturbanceObserverConfig disturbance_observer;  // off by default: the paper's law exactly
};

class RhidController final : public Controller {
 public:
  RhidController(const Model& model, const RhidControllerConfig& config);

  std::string name() const override { return config_.law == ControlLaw::kSuperTwisting ? "rhid" : "pd"; }
  void setGoal(const EndEffectorGoal& goal) override;
  void clearGoal() override;
  void setObstacles(const Obstacle* obstacles, int count) override { obstacles_.setObstacles(obstacles, count); }
  void setPostureReference(const VecN& q_ref) override { posture_.setReference(q_ref); }
  const ControlOutput& step(double t, const VecN& q, const VecN& qd, const Pose* measured_ee) override;
  void reportAppliedTorques(const VecA& tau_a, bool contiguous) override;
  std::vector<std::string> controlPointNames() const override;

  // The levels from the next step on, highest priority first: any subset of the four tasks in
  // any order (a mission state's task stack); the posture level stays last. Orientation and
  // position rows also need an active goal. Throws rhid::Error on a repeated task. No heap.
  void setTaskStack(const TaskKind* stack, int count);
  int taskStack(TaskKind* out) const;

  const Hierarchy& hierarchy() const { return hierarchy_; }
  const RhidControllerConfig& config() const { return config_; }
  const Data& data() const { return data_; }
  // What the last step passed to the hierarchy (for benchmarks and tests): A^-1 and the levels'
  // rows, as many as the ControlOutput::num_levels step() returned, the posture level last.
  const MatN& inverseInertia() const { return Ainv_; }
  const LevelRows* levelRows() const { return levels_.data(); }

 private:
  void safeTorque(const VecN& q, const VecN& qd);
  const Model& model_;
  RhidControllerConfig config_;
  Data data_;
  Hierarchy hierarchy_;
  PositionTask position_;
  OrientationTask orientation_;
  JointLimitTask joint_limits_;
  ObstacleAvoidanceTask obstacles_;
  PostureTask posture_;
  DisturbanceObserver observer_;
  double last_yaw_ = 0.0;  // the base heading of the last step (where its torque was applied)
  VecA effort_limits_;
  std::optional<EndEffectorGoal> pending_goal_;
  EndEffectorGoal goal_;
  bool goal_active_ = false;
  std::array<TaskKind, 4> stack_{};
  int stack_size_ = 0;
  std::array<LevelRows, kMaxLevels> levels_;
  MatN Ainv_ = MatN::Identity();
  FrameCache frames_;  // per-step frame terms shared by the tasks
  ControlOutput out_;
  VecN last_safe_tau_ = VecN::Zero();
  // The last state a step was solved in; the safe torque for a state that is not usable is
  // formed from it only when needed (safeTorque), not on every good step.
  VecN last_good_q_ = VecN::Zero(), last_good_qd_ = VecN::Zero();
  bool have_last_good_ = false;
};

}  // namespace rhid
