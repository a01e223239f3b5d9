#pragma once
// A joint-space disturbance observer, the layer between a control law and the actuators that
// real geared torque-controlled arms need and the paper does not write down: it estimates what
// the nominal model does not explain, d in  A~(q) qdd + b~(q, qd) = tau + d  (joint friction,
// rotor inertia, mass errors), and the controller sends tau_law - d^.
//
// Why (docs/experiments.md, "Why the orientation misses"): the super-twisting proof needs a
// perturbation with a bounded derivative (k2 > eta); Coulomb friction jumps at every velocity
// reversal, and at the light wrist the paper's k2 builds torque far too slowly to break a
// stuck joint free. The observer turns that jump into a first-order lag, which is the smooth
// perturbation the STC is made for. It needs no friction figures; its one parameter is its
// bandwidth.
//
// Discrete form, per control step k: a first-order low-pass of the torque residual over the
// last period, with the model terms of the period's start,
//   d_k = d_{k-1} + K dt (A~_{k-1} (qd_k - qd_{k-1}) / dt + b~_{k-1} - tau_{k-1} - d_{k-1}),
// where tau_{k-1} is the torque that was applied over that period: the saturated actuator
// torques taken back through (79)'s left inverse, so that saturation is not taken for a
// disturbance. It differences the velocity samples (they are the plant's own here); the
// generalized-momentum observer integrates instead and is the form for noisy encoders.
// Which torque was applied over a period: by default the controller's own command of the step
// that started it (the one-process scenario runner applies it there). A plant that applies a
// command later (sim_world over DDS: a step later in lockstep, whenever it arrives in real time)
// reports what it applied instead, and reported() takes that; robot_agent passes the joint
// state's tau_applied.
// Off (gain 0) the controller is the paper's law exactly. Fixed-size state: no heap.

#include "rhid/model/types.hpp"

namespace rhid {
struct BaseGeometry;
}

namespace rhid {

struct DisturbanceObserverConfig {
  double gain = 0.0;  // K, 1/s (the estimate's bandwidth); 0: off
};

// What the observer did since it was made: periods it explained (updated the estimate from),
// how many of those with the plant's reported torque, and periods it skipped.
struct DisturbanceObserverCounts {
  long updates = 0, from_reports = 0, skipped = 0;
};

class DisturbanceObserver {
 public:
  // Throws rhid::Error unless gain is 0 or kMinGain <= gain and gain * dt <= kMaxGainTimesDt.
  DisturbanceObserver(const DisturbanceObserverConfig& config, double dt);

  static constexpr double kMinGain = 0.1;         // 1/s: a time constant of at most 10 s
  static constexpr double kMaxGainTimesDt = 0.2;  // a time constant of at least 5 control periods

  bool enabled() const { return config_.gain > 0.0; }
  // The estimate at step k from the nominal terms at (q_k, qd_k) and qd_k. Without a period to
  // explain (the first step, or the step after skip()), the estimate is kept as it is. A
  // non-finite estimate is set to 0.
  const VecN& update(const MatN& A, const VecN& b, const VecN& qd);
  // The generalized torque applied over the period that update() started (after saturation).
  void applied(const VecN& tau);
  // The plant's report of the generalized torque applied over the period that ends at the next
  // update(): replaces what applied() recorded for it. Call between two update()s.
  void reported(const VecN& tau);
  // A controller's Controller::reportAppliedTorques: actuator torques taken back through (79)'s
  // left inverse at the heading `yaw` they were applied at, then reported(); not contiguous:
  // skip(). Nothing when off.
  void reportedActuators(const BaseGeometry& base, double yaw, const VecA& tau_a, bool contiguous);
  // This step's state was not usable (or no torque of the law was sent): the period it starts
  // is not explained; the estimate is kept for the next good step.
  void skip();
  const VecN& estimate() const { return d_; }
  const DisturbanceObserverCounts& counts() const { return counts_; }
  const DisturbanceObserverConfig& config() const { return config_; }

 private:
  DisturbanceObserverConfig config_;
  double dt_;
  VecN d_ = VecN::Zero();
  MatN A_prev_ = MatN::Zero();
  VecN b_prev_ = VecN::Zero(), qd_prev_ = VecN::Zero(), tau_prev_ = VecN::Zero();
  bool have_prev_ = false;     // A_prev_, b_prev_, qd_prev_ are the last step's
  bool have_applied_ = false;  // tau_prev_ is what was applied after it
  bool from_report_ = false;   // tau_prev_ came from reported()
  DisturbanceObserverCounts counts_;
};

}  // namespace rhid
