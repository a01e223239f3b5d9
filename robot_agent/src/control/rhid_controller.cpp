#include "rhid/control/rhid_controller.hpp"

#include <cmath>

#include "rhid/common/error.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/base_kinematics.hpp"
#include "rhid/model/spd_inverse.hpp"

namespace rhid {

TaskKind taskKindFromName(const std::string& name) {
  if (name == "joint_limits") return TaskKind::kJointLimits;
  if (name == "obstacles") return TaskKind::kObstacles;
  if (name == "orientation") return TaskKind::kOrientation;
  if (name == "position") return TaskKind::kPosition;
  throw Error("unknown task \"" + name + "\": expected joint_limits, obstacles, orientation or position");
}

std::string taskKindName(TaskKind kind) {
  switch (kind) {
    case TaskKind::kJointLimits: return "joint_limits";
    case TaskKind::kObstacles: return "obstacles";
    case TaskKind::kOrientation: return "orientation";
    case TaskKind::kPosition: return "position";
  }
  return "?";
}

RhidController::RhidController(const Model& model, const RhidControllerConfig& config)
    : model_(model),
      config_(config),
      data_(model),
      hierarchy_(config.rank_threshold, config.intermediate_value, config.conflict_threshold),
      position_(model, config.position),
      orientation_(model, config.orientation),
      joint_limits_(model, config.joint_limits),
      obstacles_(model, config.obstacles),
      posture_(config.posture),
      observer_(config.disturbance_observer, config.dt),
      effort_limits_(actuatorEffortLimits(model)) {
  setTaskStack(config.hierarchy.data(), static_cast<int>(config.hierarchy.size()));
  if (!(config.dt > 0.0)) throw Error("controller: dt must be > 0");
  TimeBaseGenerator(config.tbg_order, 1.0);  // validates the order
}

void RhidController::setTaskStack(const TaskKind* stack, int count) {
  if (count < 0 || count > static_cast<int>(stack_.size()))
    throw Error("controller: a task stack has at most 4 tasks, got " + std::to_string(count));
  for (int i = 0; i < count; ++i)
    for (int j = 0; j < i; ++j)
      if (stack[i] == stack[j]) throw Error("controller: task \"" + taskKindName(stack[i]) + "\" appears twice in the task stack");
  for (int i = 0; i < count; ++i) stack_[i] = stack[i];
  stack_size_ = count;
}

int RhidController::taskStack(TaskKind* out) const {
  for (int i = 0; i < stack_size_; ++i) out[i] = stack_[i];
  return stack_size_;
}

std::vector<std::string> RhidController::controlPointNames() const {
  std::vector<std::string> names;
  for (const auto& p : config_.obstacles.points) names.push_back(p.name);
  return names;
}

void RhidController::setGoal(const EndEffectorGoal& goal) {
  if (!(goal.t_f > 0.0) || !goal.p.allFinite() || !goal.R.coeffs().allFinite() || goal.R.norm() < 0.5)
    throw Error("controller: goal needs t_f > 0, a finite position and a unit quaternion");
  pending_goal_ = goal;
}

void RhidController::clearGoal() {
  pending_goal_.reset();
  goal_active_ = false;
}

void RhidController::safeTorque(const VecN& q, const VecN& qd) {
  // Gravity compensation and joint damping from the model, or the last such torque when the
  // state itself is not usable.
  const bool usable = q.allFinite() && qd.allFinite();
  if (usable || have_last_good_) {
    const VecN& qs = usable ? q : last_good_q_;
    const VecN& qds = usable ? qd : last_good_qd_;
    computeAllTerms(model_, data_, qs, qds);
    last_safe_tau_ = data_.g - data_.A * (config_.posture.kd * qds);
    if (!last_safe_tau_.allFinite()) last_safe_tau_.setZero();
    have_last_good_ = false;  // formed: keep it until the next good step
  }
  out_.tau = last_safe_tau_;
  out_.ok = false;
  observer_.skip();
}

const ControlOutput& RhidController::step(double t, const VecN& q, const VecN& qd, const Pose* measured_ee) {
  out_.ok = true;
  out_.saturated = 0;
  const bool finite_measurement = !measured_ee || (measured_ee->p.allFinite() && measured_ee->R.allFinite());
  if (!q.allFinite() || !qd.allFinite() || !std::isfinite(t) || !finite_measurement) {
    safeTorque(q, qd);
  } else {
    computeAllTerms(model_, data_, q, qd);
    inverseSpd(data_.A, Ainv_);  // not positive definite: NaN, and the hierarchy refuses the step
    const MatN& Ainv = Ainv_;
    frames_.clear();
    const Pose ee = measured_ee ? *measured_ee : frames_.get(model_, data_, position_.frame()).pose;
    const TaskContext ctx{model_, data_, q, qd, t, config_.dt, &frames_};
    if (pending_goal_) {
      const bool had_position = goal_active_ && goal_.position, had_orientation = goal_active_ && goal_.orientation;
      goal_ = *pending_goal_;
      pending_goal_.reset();
      const TimeBaseGenerator tbg(config_.tbg_order, goal_.t_f);
      const bool keep = config_.keep_integrals_on_new_goal;
      if (goal_.position) position_.start(ctx, ee, goal_.p, tbg, keep && had_position);
      if (goal_.orientation) orientation_.start(ctx, ee, goal_.R, tbg, keep && had_orientation);
      goal_active_ = true;
    }
    int count = 0;
    for (int level = 0; level < stack_size_; ++level) {
      const TaskKind kind = stack_[level];
      LevelRows& rows = levels_[count];
      rows.clear();
      switch (kind) {
        case TaskKind::kJointLimits: joint_limits_.compute(ctx, config_.law, rows); break;
        case TaskKind::kObstacles: obstacles_.compute(ctx, config_.law, rows); break;
        case TaskKind::kOrientation:
          if (goal_active_ && goal_.orientation) orientation_.compute(ctx, ee, config_.law, rows);
          break;
        case TaskKind::kPosition:
          if (goal_active_ && goal_.position) position_.compute(ctx, ee, config_.law, rows);
          break;
      }
      ++count;
    }
    levels_[count].clear();
    posture_.compute(ctx, levels_[count]);
    ++count;
    if (!hierarchy_.solve(data_.A, Ainv, data_.b, levels_.data(), count, out_.tau)) {
      safeTorque(q, qd);
    } else {
      last_good_q_ = q;
      last_good_qd_ = qd;
      have_last_good_ = true;
      if (observer_.enabled()) out_.tau -= observer_.update(data_.A, data_.b, qd);
    }
    out_.num_levels = count;
    for (int i = 0; i < count; ++i) {
      const LevelReport& r = hierarchy_.report(i);
      out_.levels[i] = {r.rows, r.rank, r.lost_rank};
    }
    // Telemetry.
    out_.goal_active = goal_active_;
    out_.t_goal = goal_active_ ? t - (goal_.position ? position_.tracker().startTime() : orientation_.tracker().startTime()) : 0.0;
    if (goal_active_ && goal_.position) {
      out_.e_p = position_.error();
      out_.e_p_desired = position_.desiredError();
      out_.s_p = position_.slidingVariables();
    }
    if (goal_active_ && goal_.orientation) {
      out_.e_o = orientation_.error();
      out_.e_o_desired = orientation_.desiredError();
      out_.s_o = orientation_.slidingVariables();
    }
    out_.joint_limit_activation = joint_limits_.activation();
    out_.joint_limit_sliding = joint_limits_.slidingVariables();
    for (int i = 0; i < obstacles_.numPoints() && i < 8; ++i) {
      out_.obstacle_activation[i] = obstacles_.activation(i);
      out_.obstacle_evasion[i] = obstacles_.evasion(i);
    }
    out_.min_obstacle_distance = obstacles_.minDistance();
  }
  // (79)-(80) and saturation at the actuator limits.
  const double yaw = std::isfinite(q[2]) ? q[2] : 0.0;
  out_.tau_a_raw = distributeTorque(model_.base, yaw, out_.tau);
  for (int k = 0; k < kNumActuators; ++k) {
    double v = out_.tau_a_raw[k];
    if (!std::isfinite(v)) {
      v = 0.0;
      out_.ok = false;
    }
    if (std::abs(v) > effort_limits_[k]) {
      v = std::copysign(effort_limits_[k], v);
      ++out_.saturated;
    }
    out_.tau_a[k] = v;
  }
  out_.disturbance = observer_.estimate();
  out_.observer_counts = observer_.counts();
  if (observer_.enabled()) observer_.applied(generalizedTorque(model_.base, yaw, out_.tau_a));
  last_yaw_ = yaw;
  return out_;
}

void RhidController::reportAppliedTorques(const VecA& tau_a, bool contiguous) {
  observer_.reportedActuators(model_.base, last_yaw_, tau_a, contiguous);
}

}  // namespace rhid
