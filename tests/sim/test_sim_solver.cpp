// The constraint solver's accuracy with and without warm starting. With joint Coulomb friction
// and rotor gears every step solves about 19 coupled rows by sequential impulses; a stuck joint
// moves while the rows have not converged. Along one run (gravity compensation plus slow sines
// that stop and restart the joints, so friction sticks and slips), each step of the world under
// test is repeated from the same state by a 2000-iteration cold solve, and the velocity
// difference after the step is that step's solver error. docs/sim-world.md, "Solver and stepping".

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "sim_support.hpp"

using namespace rhid;

namespace {

VecN startQ() { return (VecN() << 0.3, -0.2, 0.7, 2.9, 1.0, -2.0, 1.5, 2.9).finished(); }

sim::RobotSpec frictionSpec() {
  sim::RobotSpec spec = test::youbotSpec("r", "true", startQ());
  spec.joint_friction = true;
  spec.rotor_inertia = true;
  spec.joint_hard_stops = false;
  return spec;
}

std::unique_ptr<sim::World> makeWorld(int iterations, bool warm) {
  sim::WorldConfig cfg;
  cfg.floor = false;
  cfg.solver_iterations = iterations;
  cfg.solver_warm_start = warm;
  auto w = std::make_unique<sim::World>(cfg);
  w->addRobot(frictionSpec());
  return w;
}

// Gravity compensation plus two sines per coordinate: a fast one of about 0.3 m/s^2 (rad/s^2),
// and a slow one of 2 N on the base and 0.05 N m on the arm, below most joints' Coulomb friction
// (4 N; 0.02-0.2 N m): joints stick for long stretches and slip again.
VecN command(const Model& model, Data& data, const VecN& a, double t, const VecN& q) {
  VecN tau = computeGeneralizedGravity(model, data, q);
  for (int k = 0; k < kNv; ++k)
    tau[k] += a[k] * std::sin(2.0 * M_PI * (0.3 + 0.1 * k) * t + 0.7 * k) +
              (k < 3 ? 2.0 : 0.05) * std::sin(2.0 * M_PI * 0.5 * t + k);
  return tau;
}

struct StepError {
  double max = 0.0, mean = 0.0, p99 = 0.0;
  int above_1e5 = 0;  // steps whose error exceeds 1e-5 rad/s
};

StepError perStepError(int iterations, bool warm, int steps) {
  auto world = makeWorld(iterations, warm);
  auto ref = makeWorld(2000, false);
  const Model& model = world->plantModel(0);
  Data data(model);
  const VecN a = 0.3 * crba(model, data, startQ()).diagonal();
  std::vector<double> d;
  for (int i = 0; i < steps; ++i) {
    const sim::RobotState s = world->robotState(0);
    const auto torques = distributeTorque(model.base, s.q[2], command(model, data, a, i * 1e-3, s.q));
    ref->setRobotState(0, s.q, s.qd);
    ref->setActuatorTorques(0, torques);
    world->setActuatorTorques(0, torques);
    ref->step();
    world->step();
    d.push_back((world->robotState(0).qd - ref->robotState(0).qd).cwiseAbs().maxCoeff());
  }
  StepError e;
  for (double x : d) {
    e.max = std::max(e.max, x);
    e.mean += x / steps;
    e.above_1e5 += x > 1e-5;
  }
  std::sort(d.begin(), d.end());
  e.p99 = d[d.size() * 99 / 100];
  return e;
}

// The typical step is much closer to the converged solve with warm starting; the worst single
// step (where a joint breaks loose and the stored friction impulse is the wrong one) is not
// better, only comparable.
TEST(SimSolver, WarmStartIsCloserToTheConvergedSolveThanColdAtTheSameIterations) {
  const int steps = 3000;
  const StepError cold = perStepError(50, false, steps);
  const StepError warm = perStepError(50, true, steps);
  for (const auto& [name, e] : {std::pair{"cold", cold}, std::pair{"warm", warm}})
    std::printf("50 iterations, %s: per-step |dqd| vs 2000 cold iterations over %d steps: "
                "max %.2e, mean %.2e, p99 %.2e, %d steps above 1e-5 rad/s\n",
                name, steps, e.max, e.mean, e.p99, e.above_1e5);
  ASSERT_TRUE(std::isfinite(cold.max) && std::isfinite(warm.max));
  // The cold solve has not converged at 50 iterations while joints stick (else there is
  // nothing to compare).
  EXPECT_GT(cold.p99, 1e-5);
  EXPECT_LT(warm.mean, 0.1 * cold.mean);
  EXPECT_LT(warm.p99, 0.1 * cold.p99);
  EXPECT_LT(warm.above_1e5, cold.above_1e5 / 10);
  EXPECT_LT(warm.max, 2.0 * cold.max);
}

// A state set from outside starts without the impulses of the run before it: the step from it
// is a fresh world's step from the same state. Measured: 8e-11 rad/s apart (the fingers, which
// setRobotState leaves where they are, differ between the two worlds); 4e-6 when the stored
// impulses are kept.
TEST(SimSolver, SetRobotStateForgetsTheStoredImpulses) {
  auto run = makeWorld(50, true);
  const Model& model = run->plantModel(0);
  Data data(model);
  const VecN a = 0.3 * crba(model, data, startQ()).diagonal();
  for (int i = 0; i < 300; ++i) {
    const sim::RobotState s = run->robotState(0);
    run->setActuatorTorques(0, distributeTorque(model.base, s.q[2], command(model, data, a, i * 1e-3, s.q)));
    run->step();
  }
  const sim::RobotState s = run->robotState(0);
  auto fresh = makeWorld(50, true);
  const auto torques = distributeTorque(model.base, s.q[2], command(model, data, a, 0.3, s.q));
  for (auto* w : {run.get(), fresh.get()}) {
    w->setRobotState(0, s.q, s.qd);
    w->setActuatorTorques(0, torques);
    w->step();
  }
  const sim::RobotState x = run->robotState(0), y = fresh->robotState(0);
  EXPECT_LT((x.qd - y.qd).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((x.q - y.q).cwiseAbs().maxCoeff(), 1e-11);
}

}  // namespace

