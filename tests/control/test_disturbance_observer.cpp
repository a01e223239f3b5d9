// The joint disturbance observer: it follows a disturbance the model does not know at its
// bandwidth; with it on, a controller sends exactly its law's torque minus the estimate; a
// non-finite state resets it; a step allocates nothing.

#include <gtest/gtest.h>

#include <cmath>

#include "counting_allocator.hpp"
#include "model_plant.hpp"
#include "random_state.hpp"
#include "rhid/common/error.hpp"
#include "rhid/control/disturbance_observer.hpp"
#include "rhid/control/hqp_controller.hpp"
#include "rhid/control/rhid_controller.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/base_kinematics.hpp"

using namespace rhid;

namespace {

VecN startPose() {
  VecN q;
  q << 0.1, -0.2, 0.3, 2.95, 1.1, -2.3, 1.9, 2.9;
  return q;
}

RhidControllerConfig paperGains(double observer_gain) {
  RhidControllerConfig c;
  c.position.gains.stc = {8, 4, 30};
  c.orientation.gains.stc = {8, 4, 35};
  c.joint_limits.gains.stc = {1, 0.1, 25};
  c.disturbance_observer.gain = observer_gain;
  return c;
}

EndEffectorGoal someGoal() {
  EndEffectorGoal goal;
  goal.p = Vec3(0.8, 0.4, 0.45);
  goal.R = Quat(Eigen::AngleAxisd(0.5, Vec3::UnitZ()));
  goal.t_f = 2.0;
  return goal;
}

// The nominal model as the plant, plus a constant generalized torque d the observer is not
// told of. The plant is held by b(q, qd) - A(q) kv qd - d^ (inverse dynamics of a damped stop);
// d^ must follow d as a first-order lag of bandwidth K (with the one-step delay of a discrete
// residual), after which the plant stops as if there were no d.
TEST(DisturbanceObserver, FollowsAConstantDisturbanceAtItsBandwidth) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  const double dt = 1e-3, K = 20.0, kv = 5.0;
  DisturbanceObserver obs({K}, dt);
  test::ModelPlant plant(model, startPose(), dt);
  Data data(model);
  VecN d;
  d << 3.0, -2.0, 0.5, 0.3, -0.4, 0.2, 0.05, 0.01;  // N, N, N m, then N m at the arm joints
  const int at_tau = static_cast<int>(std::lround(1.0 / K / dt));  // one time constant
  const int settled = 10 * at_tau;
  for (int k = 0; k <= settled; ++k) {
    computeAllTerms(model, data, plant.q(), plant.qd());
    const VecN& est = obs.update(data.A, data.b, plant.qd());
    if (k == at_tau) {
      // d (1 - (1 - K dt)^(k - 1)): 0.63 of the way after one time constant, to 1 %.
      const double expected = 1.0 - std::pow(1.0 - K * dt, at_tau - 1);
      for (int i = 0; i < kNv; ++i) EXPECT_NEAR(est[i] / d[i], expected, 0.01) << "coordinate " << i;
    }
    const VecN tau = data.b - data.A * (kv * plant.qd()) - est;
    obs.applied(tau);
    plant.step(distributeTorque(model.base, plant.q()[2], tau + d));
  }
  const VecN& est = obs.estimate();
  // To 0.5 %: the residual takes A and b at the end of each period, the plant integrates across it.
  for (int i = 0; i < kNv; ++i) EXPECT_NEAR(est[i], d[i], 5e-3 * std::abs(d[i])) << "coordinate " << i;
  // Compensated, the damped stop is the nominal one: the speed the transient left decays at kv.
  const double speed = plant.qd().cwiseAbs().maxCoeff();
  for (int k = 0; k < 1000; ++k) {
    computeAllTerms(model, data, plant.q(), plant.qd());
    const VecN tau = data.b - data.A * (kv * plant.qd()) - obs.update(data.A, data.b, plant.qd());
    obs.applied(tau);
    plant.step(distributeTorque(model.base, plant.q()[2], tau + d));
  }
  // (Uncompensated, d would hold the arm joints at A^-1 d / kv, several rad/s.)
  EXPECT_LT(plant.qd().cwiseAbs().maxCoeff(), 1.5 * std::exp(-kv * 1.0) * speed);
}

TEST(DisturbanceObserver, RejectsGainsOutsideItsRange) {
  EXPECT_NO_THROW(DisturbanceObserver({0.0}, 1e-3));
  EXPECT_NO_THROW(DisturbanceObserver({0.1}, 1e-3));
  EXPECT_NO_THROW(DisturbanceObserver({200.0}, 1e-3));
  EXPECT_THROW(DisturbanceObserver({-1.0}, 1e-3), Error);
  EXPECT_THROW(DisturbanceObserver({0.05}, 1e-3), Error);
  EXPECT_THROW(DisturbanceObserver({200.5}, 1e-3), Error);
  EXPECT_THROW(DisturbanceObserver({std::nan("")}, 1e-3), Error);
  EXPECT_THROW(DisturbanceObserver({20.0}, 0.0), Error);
}

// With the observer on, the torque is the law's torque minus the estimate, to rounding: the
// observer changes nothing inside the law. Both controllers see the same states (those of a
// plant with the true parameters driven by the one without the observer).
template <typename Make>
void expectLawMinusEstimate(const Make& make) {
  const Model nominal = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  const Model truth = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true");
  auto off = make(nominal, 0.0);
  auto on = make(nominal, 20.0);
  for (Controller* c : {off.get(), on.get()}) {
    c->setPostureReference(startPose());
    c->setGoal(someGoal());
  }
  test::ModelPlant plant(truth, startPose());
  double largest = 0.0;
  for (int k = 0; k < 300; ++k) {
    const ControlOutput& a = off->step(k * 1e-3, plant.q(), plant.qd(), nullptr);
    const ControlOutput& b = on->step(k * 1e-3, plant.q(), plant.qd(), nullptr);
    ASSERT_TRUE(a.ok && b.ok);
    EXPECT_TRUE(a.disturbance.isZero(0.0));
    const double scale = 1.0 + a.tau.cwiseAbs().maxCoeff();
    EXPECT_LT((b.tau - (a.tau - b.disturbance)).cwiseAbs().maxCoeff(), 1e-12 * scale) << "step " << k;
    largest = std::max(largest, b.disturbance.cwiseAbs().maxCoeff());
    plant.step(a.tau_a);
  }
  EXPECT_GT(largest, 1e-3) << "the true plant differs from the model: the estimate must not stay 0";
}

TEST(DisturbanceObserver, RhidSendsItsLawMinusTheEstimate) {
  expectLawMinusEstimate([](const Model& m, double gain) { return std::make_unique<RhidController>(m, paperGains(gain)); });
}

TEST(DisturbanceObserver, HqpSendsItsLawMinusTheEstimate) {
  expectLawMinusEstimate([](const Model& m, double gain) {
    HqpControllerConfig c;
    c.disturbance_observer.gain = gain;
    return std::make_unique<HqpController>(m, c);
  });
}

// A state that cannot be used gets the safe torque; the estimate is kept (not a step back to 0
// on the next good state), the period the bad step started is not explained, and the one after
// it is again.
template <typename Make>
void expectABadStateSkipsOnePeriod(const Make& make) {
  const Model nominal = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  const Model truth = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true");
  auto ctl = make(nominal, 20.0);
  ctl->setPostureReference(startPose());
  ctl->setGoal(someGoal());
  test::ModelPlant plant(truth, startPose());
  for (int k = 0; k < 100; ++k) plant.step(ctl->step(k * 1e-3, plant.q(), plant.qd(), nullptr).tau_a);
  const VecN kept = ctl->step(0.1, plant.q(), plant.qd(), nullptr).disturbance;
  ASSERT_GT(kept.cwiseAbs().maxCoeff(), 1e-3);
  plant.step(ctl->step(0.1, plant.q(), plant.qd(), nullptr).tau_a);
  VecN bad = plant.qd();
  bad[4] = std::nan("");
  const ControlOutput& o = ctl->step(0.101, plant.q(), bad, nullptr);
  EXPECT_FALSE(o.ok);
  EXPECT_TRUE(o.tau_a.allFinite());
  const VecN at_bad = o.disturbance;
  EXPECT_TRUE(at_bad.allFinite());
  plant.step(o.tau_a);
  const ControlOutput& o2 = ctl->step(0.102, plant.q(), plant.qd(), nullptr);
  EXPECT_TRUE(o2.ok);
  EXPECT_EQ(o2.disturbance, at_bad) << "no period to explain: the estimate stays";
  plant.step(o2.tau_a);
  const ControlOutput& o3 = ctl->step(0.103, plant.q(), plant.qd(), nullptr);
  EXPECT_TRUE(o3.ok);
  EXPECT_NE(o3.disturbance, at_bad) << "the period after the good step is explained again";
  // One update moves the estimate by K dt = 2 % of its distance to the residual.
  EXPECT_LT((o3.disturbance - at_bad).cwiseAbs().maxCoeff(), 0.2 * kept.cwiseAbs().maxCoeff());
}

TEST(DisturbanceObserver, ABadStateSkipsOnePeriodInRhid) {
  expectABadStateSkipsOnePeriod([](const Model& m, double gain) { return std::make_unique<RhidController>(m, paperGains(gain)); });
}

TEST(DisturbanceObserver, ABadStateSkipsOnePeriodInHqp) {
  expectABadStateSkipsOnePeriod([](const Model& m, double gain) {
    HqpControllerConfig c;
    c.disturbance_observer.gain = gain;
    return std::make_unique<HqpController>(m, c);
  });
}

// The observer is told the torque applied after saturation: on a plant that is the model itself
// there is nothing to estimate, saturated or not. (Told the law's torque before saturation, it
// would take the part cut off for a disturbance and push further into the limit.)
TEST(DisturbanceObserver, SaturationIsNotTakenForADisturbance) {
  Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  for (int i = kNumBaseDof; i < kNv; ++i) model.limits[i].effort = 0.4;  // the shoulder's gravity torque is more
  RhidController ctl(model, paperGains(20.0));
  ctl.setPostureReference(startPose());
  ctl.setGoal(someGoal());
  test::ModelPlant plant(model, startPose());
  int saturated = 0;
  double largest_cut = 0.0, largest_estimate = 0.0;
  for (int k = 0; k < 300; ++k) {
    const ControlOutput& o = ctl.step(k * 1e-3, plant.q(), plant.qd(), nullptr);
    saturated += o.saturated > 0;
    largest_cut = std::max(largest_cut, (o.tau_a_raw - o.tau_a).cwiseAbs().maxCoeff());
    largest_estimate = std::max(largest_estimate, o.disturbance.cwiseAbs().maxCoeff());
    plant.step(o.tau_a);
  }
  ASSERT_GT(saturated, 100);
  ASSERT_GT(largest_cut, 0.5);
  // What remains is the residual's one-step discretization against the plant's four substeps while
  // the arm falls through its weak actuators (1.1 % of the cut in this run).
  EXPECT_LT(largest_estimate, 0.03 * largest_cut);
}

// A plant that applies each command a step late (as sim_world over DDS in lockstep) and reports
// what it applied: with the report the observer pairs each period with its real torque, and on a
// plant that is the model itself finds next to nothing; paired with its own command instead it
// takes the one-step lag for a disturbance. A report marked not contiguous skips the period.
TEST(DisturbanceObserver, ADelayedPlantReportsWhatItApplied) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  auto largestEstimate = [&](bool report) {
    RhidController ctl(model, paperGains(20.0));
    ctl.setPostureReference(startPose());
    ctl.setGoal(someGoal());
    test::ModelPlant plant(model, startPose());
    VecA pending = VecA::Zero();
    double largest = 0.0;
    DisturbanceObserverCounts counts;
    for (int k = 0; k < 1000; ++k) {
      const ControlOutput& o = ctl.step(k * 1e-3, plant.q(), plant.qd(), nullptr);
      largest = std::max(largest, o.disturbance.cwiseAbs().maxCoeff());
      counts = o.observer_counts;
      const VecA applied = pending;  // the command of the step before
      pending = o.tau_a;
      plant.step(applied);
      if (report) ctl.reportAppliedTorques(applied, true);
    }
    EXPECT_EQ(counts.updates, 999);
    EXPECT_EQ(counts.from_reports, report ? 999 : 0);
    EXPECT_EQ(counts.skipped, 0);
    return largest;
  };
  const double paired = largestEstimate(true), own = largestEstimate(false);
  std::printf("largest estimate on the model plant, one step late: %.4g with the report, %.4g without\n", paired, own);
  EXPECT_LT(paired, 0.05 * own);

  RhidController ctl(model, paperGains(20.0));
  ctl.setPostureReference(startPose());
  ctl.setGoal(someGoal());
  const Model truth = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true");
  test::ModelPlant plant(truth, startPose());
  for (int k = 0; k < 50; ++k) {
    const ControlOutput& o = ctl.step(k * 1e-3, plant.q(), plant.qd(), nullptr);
    plant.step(o.tau_a);
    ctl.reportAppliedTorques(o.tau_a, true);
  }
  const VecN before = ctl.step(0.05, plant.q(), plant.qd(), nullptr).disturbance;
  ctl.reportAppliedTorques(VecA::Zero(), false);  // samples missed: the next period is not explained
  const ControlOutput& after = ctl.step(0.06, plant.q(), plant.qd(), nullptr);
  EXPECT_EQ(after.disturbance, before);
  EXPECT_EQ(after.observer_counts.skipped, 1);
}

TEST(DisturbanceObserver, AStepAllocatesNothing) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  RhidController ctl(model, paperGains(20.0));
  ctl.setPostureReference(startPose());
  ctl.setGoal(someGoal());
  ctl.step(0.0, startPose(), VecN::Zero(), nullptr);
  const long before = test::allocationCount();
  for (int k = 1; k < 200; ++k) ctl.step(k * 1e-3, startPose(), VecN::Constant(0.01), nullptr);
  EXPECT_EQ(test::allocationCount() - before, 0);
  EXPECT_GT(ctl.step(0.2, startPose(), VecN::Zero(), nullptr).disturbance.cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
