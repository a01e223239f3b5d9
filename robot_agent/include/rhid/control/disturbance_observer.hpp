#pragma once
// A joint-space disturbance observer, the layer between a control law and the actuators that
// real geared torque-controlled arms need and the paper does not write down: it estimates what
// the nominal model does not explain, d in  A~(q) qdd + b~(q, qd) = tau + d  (joint friction,
// rotor inertia, mass errors), and the controller sends tau_law - d^ instead of tau_law.
//
// Why (docs/experiments.md, "Why the orientation misses"): the super-twisting proof needs a
// perturbation with a bounded derivative (k2 > eta); Coulomb friction jumps at every velocity
// reversal, and at the light wrist the paper's k2 builds torque far too slowly to break a
// stuck joint free. The observer turns that jump into a first-order lag, which is the smooth
// perturbation the STC is made for. It needs no friction figures; its one parameter is its
// bandwidth.
//
// Discrete form, per control step k (the first-order low-pass of the torque residual; the
// generalized-momentum observer written for exact velocity samples):
//   d_k = d_{k-1} + K dt (A~_k (qd_k - qd_{k-1}) / dt + b~_k - tau_{k-1} - d_{k-1}),
// where tau_{k-1} is the torque that was applied over the last period: the saturated actuator
// torques taken back through (79)'s left inverse, so saturation does not wind the estimate up.
// Off (gain 0) the controller is the paper's law exactly. Fixed-size state: no heap.

#include "rhid/model/types.hpp"

namespace rhid {

struct DisturbanceObserverConfig {
  double gain = 0.0;  // K, 1/s (the estimate's bandwidth); 0: off
};

class DisturbanceObserver {
 public:
  // Throws rhid::Error unless gain is 0 or 0 < gain * dt <= kMaxGainTimesDt.
  DisturbanceObserver(const DisturbanceObserverConfig& config, double dt);

  static constexpr double kMaxGainTimesDt = 0.2;  // a time constant of at least 5 control periods

  bool enabled() const { return config_.gain > 0.0; }
  // The estimate at step k from the nominal terms at (q_k, qd_k) and qd_k; the first call after
  // construction or reset() returns 0 (there is no last period to explain). A non-finite
  // estimate resets the observer and returns 0.
  const VecN& update(const MatN& A, const VecN& b, const VecN& qd);
  // The generalized torque applied over the period that update() started (after saturation).
  void applied(const VecN& tau);
  // Forget the state: the next update() starts over (after a step with an unusable state).
  void reset();
  const VecN& estimate() const { return d_; }
  const DisturbanceObserverConfig& config() const { return config_; }

 private:
  DisturbanceObserverConfig config_;
  double dt_;
  VecN d_ = VecN::Zero();
  VecN qd_prev_ = VecN::Zero();
  VecN tau_prev_ = VecN::Zero();
  bool have_prev_ = false;     // qd_prev_ is a sample of the last step
  bool have_applied_ = false;  // tau_prev_ is what was applied after it
};

}  // namespace rhid
