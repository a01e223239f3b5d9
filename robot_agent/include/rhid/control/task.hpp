#pragma once
// What a task hands to the hierarchy: its rows (Jacobian, Jdot*qd), the desired task
// acceleration u for each row, and each row's activation f in [0, 1] (1 for equality tasks;
// inequality tasks blend with the intermediate value of eqs. (61)/(69)). A task only computes
// this from the state; the hierarchy decides priority (TSID's task/formulation split).

#include <array>
#include <cmath>

#include "rhid/control/super_twisting.hpp"
#include "rhid/control/time_base_generator.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/data.hpp"

namespace rhid {

inline constexpr int kMaxLevelRows = 8;

using LevelJacobian = Eigen::Matrix<double, Eigen::Dynamic, kNv, Eigen::RowMajor, kMaxLevelRows, kNv>;
using LevelVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxLevelRows, 1>;

struct LevelRows {
  int m = 0;
  LevelJacobian J;
  LevelVector Jdot_qd;
  LevelVector u;
  LevelVector f;
  bool blend = false;  // rows with f < 1 use the intermediate value (61)/(69)
  // The hierarchy's conflict test applies to the level (hierarchy.hpp, "Conflict test"); the posture
  // level, which takes whatever is left, turns it off.
  bool conflict_test = true;

  void clear() {
    m = 0;
    J.resize(0, kNv);
    Jdot_qd.resize(0);
    u.resize(0);
    f.resize(0);
    blend = false;
    conflict_test = true;
  }
  // Appends one row; returns false (and appends nothing) when the level is full.
  bool push(const Eigen::Matrix<double, 1, kNv>& j, double jdot_qd, double u_row, double f_row) {
    if (m >= kMaxLevelRows) return false;
    ++m;
    J.conservativeResize(m, kNv);
    Jdot_qd.conservativeResize(m);
    u.conservativeResize(m);
    f.conservativeResize(m);
    J.row(m - 1) = j;
    Jdot_qd[m - 1] = jdot_qd;
    u[m - 1] = u_row;
    f[m - 1] = f_row;
    return true;
  }
};

// A frame's kinematics in one state, exactly as the model functions give them.
struct FrameTerms {
  Pose pose;        // framePose
  Mat6N J;          // frameJacobian
  Vec6 jdot_qd;     // frameJdotQd
  Vec6 velocity;    // frameVelocity
  void compute(const Model& model, const Data& data, int frame) {
    pose = framePose(model, data, frame);
    frameJacobian(model, data, frame, J);
    jdot_qd = frameJdotQd(model, data, frame);
    velocity = frameVelocity(model, data, frame);
  }
};

// Frame terms computed once per step and shared by the tasks that use the same frame (the
// position and orientation tasks and the end effector's control point all need the end
// effector's Jacobian). clear() at every new state. Fixed capacity, no heap.
class FrameCache {
 public:
  void clear() { n_ = 0; }
  const FrameTerms& get(const Model& model, const Data& data, int frame) {
    for (int k = 0; k < n_; ++k)
      if (frame_[k] == frame) return terms_[k];
    FrameTerms& t = n_ < kMaxFrames ? terms_[n_] : overflow_;
    t.compute(model, data, frame);
    if (n_ < kMaxFrames) frame_[n_++] = frame;
    return t;
  }

 private:
  static constexpr int kMaxFrames = 8;
  std::array<int, kMaxFrames> frame_{};
  std::array<FrameTerms, kMaxFrames> terms_;
  FrameTerms overflow_;
  int n_ = 0;
};

// The state every task reads.
struct TaskContext {
  const Model& model;
  const Data& data;  // after computeAllTerms(q, qd) with the controller's (nominal) model
  const VecN& q;
  const VecN& qd;
  double t;   // controller time (s)
  double dt;  // control period (s)
  FrameCache* frames = nullptr;  // per-step frame terms of this state; null: computed on each use

  // The terms of a frame: from the cache, or computed into `scratch` without one.
  const FrameTerms& frameTerms(int frame, FrameTerms& scratch) const {
    if (frames) return frames->get(model, data, frame);
    scratch.compute(model, data, frame);
    return scratch;
  }
};

// Which law produces u: the paper's TBG + super-twisting, or the PD baseline.
enum class ControlLaw { kSuperTwisting, kPd };

struct TaskGains {
  SuperTwistingGains stc;  // k1, k2, k3 (Sec. VI-B)
  double kp = 0.0, kd = 0.0;  // PD baseline
};

// C2 smoothstep 0 -> 1 on x in [0, 1]; the smooth transition function f of Sec. V.
inline double smoothActivation(double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  return x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
}

// Predefined-time tracking of an m-dimensional regulation task: samples e(0), e'(0) at start,
// follows e_d(t) = h1 e(0) + h2 e'(0) (24) with the STC (37), or regulates with PD.
template <int M>
class PredefinedTimeTracker {
 public:
  using Vec = Eigen::Matrix<double, M, 1>;

  // keep_integrals: a goal that follows another one keeps the STC integrators v (the estimate
  // of the perturbation, which does not depend on the goal) instead of restarting them at 0.
  void start(double t0, const TimeBaseGenerator& tbg, const Vec& e0, const Vec& de0, bool keep_integrals = false) {
    t0_ = t0;
    tbg_ = tbg;
    e0_ = e0;
    de0_ = de0;
    if (!keep_integrals || !started_)
      for (auto& s : stc_) s.reset();
    started_ = true;
  }
  bool started() const { return started_; }
  double startTime() const { return t0_; }
  double finalTime() const { return tbg_.finalTime(); }

  // Desired e, e', e'' at time t.
  void desired(double t, Vec& ed, Vec& ded, Vec& dded) const {
    const auto h = tbg_.evaluate(t - t0_);
    ed = h.h1 * e0_ + h.h2 * de0_;
    ded = h.dh1 * e0_ + h.dh2 * de0_;
    dded = h.ddh1 * e0_ + h.ddh2 * de0_;
  }

  // u for each coordinate; also leaves the sliding variables and the desired error.
  Vec control(ControlLaw law, const TaskGains& g, double t, double dt, const Vec& e, const Vec& de) {
    Vec u;
    desired(t, ed_, ded_, dded_);
    for (int k = 0; k < M; ++k) {
      if (law == ControlLaw::kSuperTwisting) {
        u[k] = stc_[k].update(g.stc, e[k] - ed_[k], de[k] - ded_[k], dded_[k], dt);
      } else {
        stc_[k].s = 0.0;
        u[k] = -g.kp * e[k] - g.kd * de[k];
      }
    }
    return u;
  }

  Vec slidingVariables() const {
    Vec s;
    for (int k = 0; k < M; ++k) s[k] = stc_[k].s;
    return s;
  }
  const Vec& desiredError() const { return ed_; }

 private:
  bool started_ = false;
  double t0_ = 0.0;
  TimeBaseGenerator tbg_;
  Vec e0_ = Vec::Zero(), de0_ = Vec::Zero();
  Vec ed_ = Vec::Zero(), ded_ = Vec::Zero(), dded_ = Vec::Zero();
  std::array<SuperTwisting, M> stc_{};
};

}  // namespace rhid
