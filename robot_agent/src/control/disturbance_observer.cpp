#include "rhid/control/disturbance_observer.hpp"

#include <cmath>
#include <string>

#include "rhid/common/error.hpp"

namespace rhid {

DisturbanceObserver::DisturbanceObserver(const DisturbanceObserverConfig& config, double dt)
    : config_(config), dt_(dt) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw Error("disturbance observer: dt must be > 0");
  if (config.gain == 0.0) return;
  if (!(config.gain > 0.0) || !(config.gain * dt <= kMaxGainTimesDt))
    throw Error("disturbance observer: gain must be 0 (off) or in (0, " + std::to_string(kMaxGainTimesDt / dt) +
                "] 1/s at dt = " + std::to_string(dt) + " s, got " + std::to_string(config.gain));
}

const VecN& DisturbanceObserver::update(const MatN& A, const VecN& b, const VecN& qd) {
  if (!enabled()) return d_;
  if (have_prev_ && have_applied_) {
    const VecN residual = A * ((qd - qd_prev_) / dt_) + b - tau_prev_;
    d_ += (config_.gain * dt_) * (residual - d_);
    if (!d_.allFinite()) d_.setZero();
  }
  qd_prev_ = qd;
  have_prev_ = qd.allFinite();
  have_applied_ = false;
  if (!have_prev_) d_.setZero();
  return d_;
}

void DisturbanceObserver::applied(const VecN& tau) {
  if (!enabled() || !have_prev_) return;
  tau_prev_ = tau;
  have_applied_ = tau.allFinite();
}

void DisturbanceObserver::reset() {
  d_.setZero();
  have_prev_ = have_applied_ = false;
}

}  // namespace rhid
