#include "rhid/control/hqp_controller.hpp"

#include <libalglib/optimization.h>

#include <cmath>
#include <limits>

#include "rhid/common/error.hpp"
#include "rhid/control/tasks/orientation_task.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/base_kinematics.hpp"

namespace rhid {

namespace {
constexpr int kVars = 2 * kNv;  // [qdd; tau]
}

struct HqpController::Solver {
  // Solves min 1/2 x^T H x + c^T x s.t. rows al <= C x <= au and box lo <= x <= hi.
  // Returns ALGLIB's termination type (> 0 on success).
  int solve(int n, const Eigen::MatrixXd& H, const Eigen::VectorXd& c, const Eigen::MatrixXd& C,
            const Eigen::VectorXd& al, const Eigen::VectorXd& au, const Eigen::VectorXd& lo,
            const Eigen::VectorXd& hi, Eigen::VectorXd& x) {
    alglib::minqpstate state;
    alglib::minqpcreate(n, state);
    alglib::real_2d_array h, cm;
    alglib::real_1d_array cv, alv, auv, lov, hiv, scale, xs;
    h.setlength(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) h(i, j) = H(i, j);
    cv.setlength(n);
    lov.setlength(n);
    hiv.setlength(n);
    scale.setlength(n);
    for (int i = 0; i < n; ++i) {
      cv[i] = c[i];
      lov[i] = std::isfinite(lo[i]) ? lo[i] : alglib::fp_neginf;
      hiv[i] = std::isfinite(hi[i]) ? hi[i] : alglib::fp_posinf;
      scale[i] = 1.0;
    }
    const int k = static_cast<int>(C.rows());
    cm.setlength(k, n);
    alv.setlength(k);
    auv.setlength(k);
    for (int r = 0; r < k; ++r) {
      for (int j = 0; j < n; ++j) cm(r, j) = C(r, j);
      alv[r] = al[r];
      auv[r] = au[r];
    }
    alglib::minqpsetquadraticterm(state, h, true);
    alglib::minqpsetlinearterm(state, cv);
    alglib::minqpsetbc(state, lov, hiv);
    alglib::minqpsetlc2dense(state, cm, alv, auv, k);
    alglib::minqpsetscale(state, scale);
    alglib::minqpsetalgodenseipm(state, 1e-10);
    alglib::minqpoptimize(state);
    alglib::minqpreport rep;
    alglib::minqpresults(state, xs, rep);
    x.resize(n);
    for (int i = 0; i < n; ++i) x[i] = xs[i];
    return static_cast<int>(rep.terminationtype);
  }
};

HqpController::HqpController(const Model& model, const HqpControllerConfig& config)
    : model_(model), config_(config), data_(model), solver_(std::make_unique<Solver>()),
      effort_limits_(actuatorEffortLimits(model)),
      observer_(config.disturbance_observer, config.dt) {
  model.frameIndex(config.frame);
  if (!(config.joint_limit_horizon > 0.0) || !(config.joint_limit_buffer > 0.0) || !(config.regularization > 0.0))
    throw Error("hqp controller: joint_limit_horizon, joint_limit_buffer and regularization must be > 0");
}

HqpController::~HqpController() = default;

void HqpController::reportAppliedTorques(const VecA& tau_a, bool contiguous) {
  observer_.reportedActuators(model_.base, last_yaw_, tau_a, contiguous);
}

void HqpController::setGoal(const EndEffectorGoal& goal) {
  if (!goal.p.allFinite() || !goal.R.coeffs().allFinite()) throw Error("hqp controller: goal must be finite");
  goal_ = goal;
  has_pending_ = true;
}

const ControlOutput& HqpController::step(double t, const VecN& q, const VecN& qd, const Pose* measured_ee) {
  out_.ok = true;
  out_.saturated = 0;
  out_.num_levels = 2;
  if (!q.allFinite() || !qd.allFinite() || (measured_ee && !(measured_ee->p.allFinite() && measured_ee->R.allFinite()))) {
    out_.ok = false;
    out_.tau.setZero();
    out_.tau_a.setZero();
    observer_.skip();
    out_.disturbance = observer_.estimate();
    out_.observer_counts = observer_.counts();
    return out_;
  }
  computeAllTerms(model_, data_, q, qd);
  const int frame = model_.frameIndex(config_.frame);
  const Pose ee = measured_ee ? *measured_ee : framePose(model_, data_, frame);
  if (has_pending_) {
    has_pending_ = false;
    goal_active_ = true;
    t0_ = t;
    target_R_ = goal_.R.normalized();
    if (orientationError(Quat(ee.R), target_R_).eta < 0) target_R_.coeffs() = -target_R_.coeffs();
  }
  Mat6N J6;
  frameJacobian(model_, data_, frame, J6);
  const Vec6 jd = frameJdotQd(model_, data_, frame);

  // Level 2 rows: position (3) and orientation (3) with exponential convergence.
  Eigen::MatrixXd Jt(0, kNv);
  Eigen::VectorXd at(0);
  if (goal_active_) {
    int rows = (goal_.position ? 3 : 0) + (goal_.orientation ? 3 : 0);
    Jt.resize(rows, kNv);
    at.resize(rows);
    int r = 0;
    if (goal_.position) {
      out_.e_p = ee.p - goal_.p;
      const Vec3 de = J6.topRows<3>() * qd;
      Jt.middleRows(r, 3) = J6.topRows<3>();
      at.segment(r, 3) = -config_.kp_position * out_.e_p - config_.kd_position * de - jd.head<3>();
      r += 3;
    }
    if (goal_.orientation) {
      const OrientationError err = orientationError(Quat(ee.R), target_R_);
      out_.e_o = err.e;
      const Vec3 omega = J6.bottomRows<3>() * qd;
      const Vec3 de = err.L * omega;
      const double deta = -0.5 * omega.dot(err.e);
      const Vec3 drift = err.L * jd.tail<3>() + 0.5 * (deta * omega - de.cross(omega));
      Jt.middleRows(r, 3) = err.L * J6.bottomRows<3>();
      at.segment(r, 3) = -config_.kp_orientation * err.e - config_.kd_orientation * de - drift;
    }
  }

  // Objective over x = [qdd; tau].
  const double w = config_.regularization;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kVars, kVars);
  Eigen::VectorXd c = Eigen::VectorXd::Zero(kVars);
  H.topLeftCorner(kNv, kNv) = Jt.transpose() * Jt + w * Eigen::MatrixXd::Identity(kNv, kNv);
  c.head(kNv) = -Jt.transpose() * at + w * config_.posture_kd * qd;
  for (int i = 0; i < kNv; ++i) {
    const double s = model_.limits[i].effort;
    H(kNv + i, kNv + i) = w * 1e-2 / (s * s);
  }
  // Level 1: equations of motion, wheel torque limits (eq. 79), joint-limit inequalities.
  const int n_rows = kNv + kNumWheels;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n_rows, kVars);
  Eigen::VectorXd al(n_rows), au(n_rows);
  C.block(0, 0, kNv, kNv) = data_.A;
  C.block(0, kNv, kNv, kNv) = -Eigen::MatrixXd::Identity(kNv, kNv);
  al.head(kNv) = -data_.b;
  au.head(kNv) = -data_.b;
  const Mat43 Jbp = wheelTorqueMap(model_.base);
  const double cy = std::cos(q[2]), sy = std::sin(q[2]);
  Eigen::Matrix3d Rt;  // generalized base torque -> base-frame wrench
  Rt << cy, sy, 0, -sy, cy, 0, 0, 0, 1;
  C.block(kNv, kNv, kNumWheels, 3) = Jbp * Rt;
  al.tail(kNumWheels).setConstant(-model_.base.wheel_effort);
  au.tail(kNumWheels).setConstant(model_.base.wheel_effort);
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(kVars, -INFINITY), hi = Eigen::VectorXd::Constant(kVars, INFINITY);
  const double T = config_.joint_limit_horizon;
  for (int i = kNumBaseDof; i < kNv; ++i) {
    const JointLimits& l = model_.limits[i];
    hi[i] = 2.0 * ((l.upper - config_.joint_limit_buffer) - q[i] - qd[i] * T) / (T * T);
    lo[i] = 2.0 * ((l.lower + config_.joint_limit_buffer) - q[i] - qd[i] * T) / (T * T);
    lo[kNv + i] = -l.effort;
    hi[kNv + i] = l.effort;
  }
  Eigen::VectorXd x;
  int status = solver_->solve(kVars, H, c, C, al, au, lo, hi, x);
  last_slack_ = 0.0;
  if (status <= 0) {
    // Level 1 infeasible: minimise the joint-limit violation first (slack s on each arm bound),
    // then solve level 2 with that violation fixed.
    const int ns = kNumArmDof;
    const int n = kVars + ns;
    Eigen::MatrixXd C1 = Eigen::MatrixXd::Zero(n_rows + 2 * ns, n);
    Eigen::VectorXd al1(n_rows + 2 * ns), au1(n_rows + 2 * ns);
    C1.topLeftCorner(n_rows, kVars) = C;
    al1.head(n_rows) = al;
    au1.head(n_rows) = au;
    Eigen::VectorXd lo1 = Eigen::VectorXd::Constant(n, -INFINITY), hi1 = Eigen::VectorXd::Constant(n, INFINITY);
    lo1.head(kVars) = lo;
    hi1.head(kVars) = hi;
    for (int j = 0; j < ns; ++j) {
      const int i = kNumBaseDof + j;
      lo1[i] = -INFINITY;
      hi1[i] = INFINITY;
      lo1[kVars + j] = 0.0;
      // qdd_i - s_j <= hi_i and qdd_i + s_j >= lo_i
      C1(n_rows + 2 * j, i) = 1.0;
      C1(n_rows + 2 * j, kVars + j) = -1.0;
      al1[n_rows + 2 * j] = -INFINITY;
      au1[n_rows + 2 * j] = hi[i];
      C1(n_rows + 2 * j + 1, i) = 1.0;
      C1(n_rows + 2 * j + 1, kVars + j) = 1.0;
      al1[n_rows + 2 * j + 1] = lo[i];
      au1[n_rows + 2 * j + 1] = INFINITY;
    }
    for (int r = n_rows; r < n_rows + 2 * ns; ++r) {
      if (!std::isfinite(al1[r])) al1[r] = -1e20;
      if (!std::isfinite(au1[r])) au1[r] = 1e20;
    }
    Eigen::MatrixXd H1 = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd c1 = Eigen::VectorXd::Zero(n);
    H1.diagonal().head(kVars).setConstant(1e-9);
    H1.diagonal().tail(ns).setOnes();
    Eigen::VectorXd x1;
    status = solver_->solve(n, H1, c1, C1, al1, au1, lo1, hi1, x1);
    if (status > 0) {
      const Eigen::VectorXd s = x1.tail(ns);
      last_slack_ = s.norm();
      Eigen::MatrixXd H2 = Eigen::MatrixXd::Zero(n, n);
      H2.topLeftCorner(kVars, kVars) = H;
      H2.diagonal().tail(ns).setConstant(1e-9);
      Eigen::VectorXd c2 = Eigen::VectorXd::Zero(n);
      c2.head(kVars) = c;
      for (int j = 0; j < ns; ++j) {
        lo1[kVars + j] = s[j];
        hi1[kVars + j] = s[j] + 1e-9;
      }
      status = solver_->solve(n, H2, c2, C1, al1, au1, lo1, hi1, x1);
      if (status > 0) x = x1.head(kVars);
    }
  }
  if (status <= 0 || !x.allFinite()) {
    ++failed_solves_;
    out_.ok = false;
    out_.tau = data_.g - data_.A * (config_.posture_kd * qd);
    observer_.skip();
  } else {
    out_.tau = x.tail(kNv);
    if (observer_.enabled()) out_.tau -= observer_.update(data_.A, data_.b, qd);
  }
  out_.goal_active = goal_active_;
  out_.t_goal = goal_active_ ? t - t0_ : 0.0;
  out_.tau_a_raw = distributeTorque(model_.base, q[2], out_.tau);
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
  if (observer_.enabled()) observer_.applied(generalizedTorque(model_.base, q[2], out_.tau_a));
  last_yaw_ = q[2];
  for (int j = 0; j < kNumArmDof; ++j) {
    const int i = kNumBaseDof + j;
    const JointLimits& l = model_.limits[i];
    const double depth = std::max(q[i] - (l.upper - config_.joint_limit_buffer), (l.lower + config_.joint_limit_buffer) - q[i]);
    out_.joint_limit_activation[j] = depth > 0 ? 1.0 : 0.0;
  }
  return out_;
}

}  // namespace rhid
