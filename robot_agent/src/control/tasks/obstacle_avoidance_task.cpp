#include "rhid/control/tasks/obstacle_avoidance_task.hpp"

#include <algorithm>
#include <string>

#include "rhid/common/error.hpp"
#include "rhid/model/algorithms.hpp"

namespace rhid {

ObstacleAvoidanceTask::ObstacleAvoidanceTask(const Model& model, const ObstacleAvoidanceTaskConfig& config)
    : config_(config) {
  if (!(config.d_m >= 0.0) || !(config.d_M > config.d_m))
    throw Error("obstacle avoidance task: expected 0 <= d_m < d_M, got d_m " + std::to_string(config.d_m) +
                ", d_M " + std::to_string(config.d_M));
  if (config.points.size() > static_cast<std::size_t>(kMaxPoints))
    throw Error("obstacle avoidance task: at most " + std::to_string(kMaxPoints) + " control points");
  for (const auto& p : config.points) {
    if (!(p.radius >= 0.0)) throw Error("obstacle avoidance task: control point " + p.name + ": radius must be >= 0");
    points_.push_back({model.frameIndex(p.frame), p.offset, p.radius, p.gains});
  }
}

void ObstacleAvoidanceTask::setObstacles(const Obstacle* obstacles, int count) {
  if (count > kMaxObstacles)
    throw Error("obstacle avoidance task: " + std::to_string(count) + " obstacles, at most " +
                std::to_string(kMaxObstacles) + " supported");
  // A pair's integrator follows the obstacle's id, not its slot.
  for (int k = 0; k < count; ++k) {
    const bool same = k < num_obstacles_ && obstacles_[k].id == obstacles[k].id;
    if (!same)
      for (auto& per_point : stc_) per_point[k].reset();
    obstacles_[k] = obstacles[k];
  }
  num_obstacles_ = count;
}

void ObstacleAvoidanceTask::compute(const TaskContext& ctx, ControlLaw law, LevelRows& rows) {
  struct Candidate {
    double d, e, de, jdqd, f;
    int point, obstacle;
    Eigen::Matrix<double, 1, kNv> row;
  };
  std::array<Candidate, kMaxPoints * kMaxObstacles> cand;
  int n = 0;
  min_distance_ = 1e9;
  const double width = config_.d_M - config_.d_m;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Point& cp = points_[i];
    activation_[i] = 0.0;
    evasion_[i] = 0.0;
    // The distances first, from the point's position alone; the frame's Jacobian and
    // velocity terms only for a point with a pair inside the outer shell.
    const Pose P = framePose(ctx.model, ctx.data, cp.frame);
    const Vec3 r = P.R * cp.offset;
    const Vec3 c = P.p + r;
    const int first = n;
    // Each candidate's distance gradient and Hessian (not initialized: only the candidates' are set).
    Eigen::Matrix<double, 3, kMaxObstacles> normals;
    std::array<Mat3, kMaxObstacles> hessians;
    for (int k = 0; k < num_obstacles_; ++k) {
      const PointDistance pd = pointDistance(obstacles_[k], c);
      const double d = pd.distance - cp.radius;
      min_distance_ = std::min(min_distance_, d);
      if (d >= config_.d_M) {
        stc_[i][k].reset();
        continue;
      }
      normals.col(n - first) = pd.normal;
      hessians[n - first] = pd.hessian;
      Candidate& cd = cand[n++];
      cd.d = d;
      cd.e = d - config_.d_M;  // (62)
      cd.f = smoothActivation((config_.d_M - d) / width);
      cd.point = static_cast<int>(i);
      cd.obstacle = k;
    }
    if (n == first) continue;
    FrameTerms scratch;
    const FrameTerms& frame = ctx.frameTerms(cp.frame, scratch);
    const Mat6N& J6 = frame.J;
    const Vec6& jd6 = frame.jdot_qd;
    const Vec3 omega = frame.velocity.tail<3>();
    Mat3 rx;
    rx << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    const Mat3N Jc = J6.topRows<3>() - rx * J6.bottomRows<3>();  // point velocity = v_o + omega x r
    const Vec3 jdqd_c = jd6.head<3>() + jd6.tail<3>().cross(r) + omega.cross(omega.cross(r));
    const Vec3 vc = Jc * ctx.qd;
    for (int j = first; j < n; ++j) {
      Candidate& cd = cand[j];
      const Vec3 normal = normals.col(j - first);
      const Vec3 w = vc - obstacles_[cd.obstacle].velocity;
      cd.de = normal.dot(w);
      cd.row = normal.transpose() * Jc;
      cd.jdqd = normal.dot(jdqd_c) + w.dot(hessians[j - first] * w);
    }
  }
  // Keep the closest pairs if more are active than a level holds.
  dropped_rows_ = std::max(0, n - kMaxLevelRows);
  if (n > kMaxLevelRows) {
    std::partial_sort(cand.begin(), cand.begin() + kMaxLevelRows, cand.begin() + n,
                      [](const Candidate& a, const Candidate& b) { return a.d < b.d; });
    for (int j = kMaxLevelRows; j < n; ++j) stc_[cand[j].point][cand[j].obstacle].reset();
    n = kMaxLevelRows;
  }
  active_rows_ = n;
  for (int j = 0; j < n; ++j) {
    const Candidate& cd = cand[j];
    const TaskGains& g = points_[cd.point].gains;
    SuperTwisting& stc = stc_[cd.point][cd.obstacle];
    const double u = law == ControlLaw::kSuperTwisting ? stc.update(g.stc, cd.e, cd.de, 0.0, ctx.dt)
                                                       : -g.kp * cd.e - g.kd * cd.de;
    rows.push(cd.row, cd.jdqd, u, cd.f);
    if (cd.f >= activation_[cd.point]) {
      activation_[cd.point] = cd.f;
      evasion_[cd.point] = u;
    }
  }
  rows.blend = true;
}

}  // namespace rhid
