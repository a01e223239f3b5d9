#include "rhid/control/disturbance_observer.hpp"

#include <cmath>
#include <cstdio>

#include "rhid/common/error.hpp"
#include "rhid/model/base_kinematics.hpp"

namespace rhid {

DisturbanceObserver::DisturbanceObserver(const DisturbanceObserverConfig& config, double dt)
    : config_(config), dt_(dt) {
  if (config.gain == 0.0) return;
  if (!(dt > 0.0) || !std::isfinite(dt)) throw Error("disturbance observer: dt must be > 0");
  if (!(config.gain >= kMinGain) || !(config.gain * dt <= kMaxGainTimesDt)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "disturbance observer: gain must be 0 (off) or in [%g, %g] 1/s at dt = %g s, got %g",
                  kMinGain, kMaxGainTimesDt / dt, dt, config.gain);
    throw Error(buf);
  }
}

const VecN& DisturbanceObserver::update(const MatN& A, const VecN& b, const VecN& qd) {
  if (!enabled()) return d_;
  if (have_prev_ && have_applied_) {
    const VecN residual = A_prev_ * ((qd - qd_prev_) / dt_) + b_prev_ - tau_prev_;
    d_ += (config_.gain * dt_) * (residual - d_);
    if (!d_.allFinite()) d_.setZero();
    ++counts_.updates;
    if (from_report_) ++counts_.from_reports;
  }
  have_prev_ = A.allFinite() && b.allFinite() && qd.allFinite();
  if (have_prev_) {
    A_prev_ = A;
    b_prev_ = b;
    qd_prev_ = qd;
  }
  have_applied_ = from_report_ = false;
  return d_;
}

void DisturbanceObserver::applied(const VecN& tau) {
  if (!enabled() || !have_prev_) return;
  tau_prev_ = tau;
  have_applied_ = tau.allFinite();
  from_report_ = false;
}

void DisturbanceObserver::reported(const VecN& tau) {
  if (!enabled() || !have_prev_) return;
  tau_prev_ = tau;
  have_applied_ = from_report_ = tau.allFinite();
}

void DisturbanceObserver::reportedActuators(const BaseGeometry& base, double yaw, const VecA& tau_a, bool contiguous) {
  if (!enabled()) return;
  if (contiguous)
    reported(generalizedTorque(base, yaw, tau_a));
  else
    skip();
}

void DisturbanceObserver::skip() {
  if (enabled()) ++counts_.skipped;
  have_prev_ = have_applied_ = from_report_ = false;
}

}  // namespace rhid
