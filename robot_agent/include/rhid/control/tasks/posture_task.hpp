#pragma once
// The lowest level: what is left of the 8 DoF after the paper's tasks (the end effector takes
// 6) is not controlled by the paper's law. This task keeps it from drifting: J = I,
// u = kp (q_ref - q) - kd qd, solved in the remaining null space. kp is applied to the arm
// joints only (the base has no preferred place); kd to every coordinate.
// Row order: the arm joints first, then the base. The level always loses rank (8 rows, 2 DoF
// left), and of equal pivots the factorization keeps the first row (TruncatedLdlt): base yaw
// and arm joint 1 tie there, and keeping the yaw row (damping only) instead of arm joint 1's
// (a reference) leaves the remaining null space free to drift (Exp. 2 then runs arm joint 4
// into its limit).

#include "rhid/control/task.hpp"

namespace rhid {

struct PostureTaskConfig {
  double kp = 25.0;  // 1/s^2, arm joints
  double kd = 10.0;  // 1/s, every coordinate
};

class PostureTask {
 public:
  explicit PostureTask(const PostureTaskConfig& config) : config_(config) {}
  void setReference(const VecN& q_ref) { q_ref_ = q_ref; }
  const VecN& reference() const { return q_ref_; }
  void compute(const TaskContext& ctx, LevelRows& rows) const {
    rows.conflict_test = false;
    for (int r = 0; r < kNv; ++r) {
      const int i = (r + kNumBaseDof) % kNv;  // arm joints 3..7, then base 0..2
      Eigen::Matrix<double, 1, kNv> row = Eigen::Matrix<double, 1, kNv>::Zero();
      row[i] = 1.0;
      const double kp = i < kNumBaseDof ? 0.0 : config_.kp;
      rows.push(row, 0.0, kp * (q_ref_[i] - ctx.q[i]) - config_.kd * ctx.qd[i], 1.0);
    }
  }
  const PostureTaskConfig& config() const { return config_; }

 private:
  PostureTaskConfig config_;
  VecN q_ref_ = VecN::Zero();
};

}  // namespace rhid
