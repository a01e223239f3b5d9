// The RHID controller in closed loop with an ideal plant (the nominal model itself): the end
// effector converges at the predefined time t_f for several t_f with the same gains; bad
// input gives finite torques and a reported error; a step allocates nothing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "counting_allocator.hpp"
#include "model_plant.hpp"
#include "random_state.hpp"
#include "rhid/common/error.hpp"
#include "rhid/control/rhid_controller.hpp"

using namespace rhid;

namespace {

RhidControllerConfig paperGains() {
  RhidControllerConfig c;
  c.position.gains.stc = {8, 4, 30};     // Exp. 1
  c.orientation.gains.stc = {8, 4, 35};
  c.joint_limits.gains.stc = {1, 0.1, 25};
  return c;
}

struct ReachResult {
  double error_at_tf, orientation_at_tf, settle_time;
};

ReachResult reach(const Model& model, double t_f, const Vec3& offset) {
  RhidController ctl(model, paperGains());
  VecN q0;
  q0 << 0, 0, 0, 2.95, 1.1, -2.3, 1.9, 2.9;
  test::ModelPlant plant(model, q0);
  ctl.setPostureReference(q0);
  const int ee = model.frameIndex("end_effector");
  const Pose p0 = plant.framePose(ee);
  EndEffectorGoal goal;
  goal.p = p0.p + offset;
  goal.R = Quat(Eigen::AngleAxisd(0.4, Vec3::UnitZ())) * Quat(p0.R);
  goal.t_f = t_f;
  ctl.setGoal(goal);
  ReachResult r{0, 0, 0};
  double last_outside = 0.0;
  const int steps = static_cast<int>((t_f + 1.0) * 1000);
  for (int k = 0; k <= steps; ++k) {
    const double t = k * 1e-3;
    const Pose P = plant.framePose(ee);
    const double err = (P.p - goal.p).norm();
    if (err >= 0.005) last_outside = t;
    if (k == static_cast<int>(t_f * 1000)) {
      r.error_at_tf = err;
      r.orientation_at_tf = orientationError(Quat(P.R), goal.R).e.norm();
    }
    const ControlOutput& out = ctl.step(t, plant.q(), plant.qd(), nullptr);
    EXPECT_TRUE(out.ok);
    plant.step(out.tau_a);
  }
  r.settle_time = last_outside;
  return r;
}

TEST(RhidController, ConvergesAtThePredefinedTimeOnTheIdealPlant) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  for (double t_f : {4.0, 5.0, 8.0}) {
    const ReachResult r = reach(model, t_f, Vec3(1.2, 0.9, -0.1));  // 1.5 m away
    EXPECT_LT(r.error_at_tf, 1e-4) << "t_f " << t_f;
    EXPECT_LT(r.orientation_at_tf, 1e-4) << "t_f " << t_f;
    EXPECT_GE(r.settle_time, 0.8 * t_f) << "t_f " << t_f;
    EXPECT_LE(r.settle_time, 1.0 * t_f) << "t_f " << t_f;
    std::printf("t_f %.0f s: |e_p(t_f)| %.2e m, |e_o(t_f)| %.2e, settled (5 mm) at %.3f s\n", t_f, r.error_at_tf,
                r.orientation_at_tf, r.settle_time);
  }
}

// Two goals in a row on a plant with the true parameters (masses, rotor inertias, friction the
// controller does not know): the second goal tracks its TBG profile more closely when the STC
// integrators (the perturbation estimate) are kept than when they restart at 0.
double secondGoalDeviation(bool keep) {
  const Model nominal = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  const Model truth = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true");
  RhidControllerConfig cfg = paperGains();
  cfg.keep_integrals_on_new_goal = keep;
  RhidController ctl(nominal, cfg);
  VecN q0;
  q0 << 0, 0, 0, 2.95, 1.1, -2.3, 1.9, 2.9;
  test::ModelPlant plant(truth, q0);
  ctl.setPostureReference(q0);
  const int ee = nominal.frameIndex("end_effector");
  const Pose p0 = plant.framePose(ee);
  EndEffectorGoal first;
  first.p = p0.p + Vec3(0.3, 0.2, 0.0);
  first.R = Quat(p0.R);
  first.t_f = 3.0;
  ctl.setGoal(first);
  double worst = 0.0;
  for (int k = 0; k <= 7000; ++k) {
    const double t = k * 1e-3;
    if (k == 4000) {  // at rest on the first goal: 22 cm further, same orientation
      EndEffectorGoal second = first;
      second.p = first.p + Vec3(-0.2, 0.1, 0.0);
      second.t_f = 2.0;
      ctl.setGoal(second);
    }
    const ControlOutput& out = ctl.step(t, plant.q(), plant.qd(), nullptr);
    EXPECT_TRUE(out.ok);
    if (k > 4000) worst = std::max({worst, (out.e_p - out.e_p_desired).norm(), (out.e_o - out.e_o_desired).norm()});
    plant.step(out.tau_a);
  }
  return worst;
}

TEST(RhidController, AGoalAfterAGoalKeepsTheIntegratorsAndTracksCloser) {
  const double kept = secondGoalDeviation(true), reset = secondGoalDeviation(false);
  std::printf("max |e - e_d| during the second goal: integrators kept %.2e, reset %.2e\n", kept, reset);
  EXPECT_LT(kept, 0.5 * reset);
}

TEST(RhidController, NonFiniteStateGivesFiniteTorqueAndReportsIt) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  RhidController ctl(model, paperGains());
  VecN q;
  q << 0.2, -0.1, 0.3, 2.95, 1.1, -2.3, 1.9, 2.9;
  EndEffectorGoal goal;
  goal.p = Vec3(1, 1, 0.5);
  ctl.setGoal(goal);
  const ControlOutput& ok = ctl.step(0.0, q, VecN::Zero(), nullptr);
  EXPECT_TRUE(ok.ok);
  VecN bad = q;
  bad[5] = std::nan("");
  const ControlOutput& o1 = ctl.step(0.001, bad, VecN::Zero(), nullptr);
  EXPECT_FALSE(o1.ok);
  EXPECT_TRUE(o1.tau_a.allFinite());
  // Neither this state nor the next is usable: both hold with the last good state's
  // g - A kd qd (qd = 0 there). (o1, o2 refer to the controller's one output.)
  Data d(model);
  computeAllTerms(model, d, q, VecN::Zero());
  const VecN hold = d.g;
  EXPECT_LT((o1.tau - hold).cwiseAbs().maxCoeff(), 1e-12);
  VecN qd_bad = VecN::Zero();
  qd_bad[0] = INFINITY;
  const ControlOutput& o2 = ctl.step(0.002, q, qd_bad, nullptr);
  EXPECT_FALSE(o2.ok);
  EXPECT_TRUE(o2.tau_a.allFinite());
  EXPECT_LT((o2.tau - hold).cwiseAbs().maxCoeff(), 1e-12);
  Pose p;
  p.p = Vec3(std::nan(""), 0, 0);
  const ControlOutput& o3 = ctl.step(0.003, q, VecN::Zero(), &p);
  EXPECT_FALSE(o3.ok);
  EXPECT_TRUE(o3.tau_a.allFinite());
  // Recovers on the next good state.
  const ControlOutput& o4 = ctl.step(0.004, q, VecN::Zero(), nullptr);
  EXPECT_TRUE(o4.ok);
}

TEST(RhidController, SingularAndDegenerateConfigurationsStayFinite) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  RhidController ctl(model, paperGains());
  // Arm straight up (the position Jacobian of the arm alone is singular), goal at the EE itself,
  // and a goal 100 m away (unreachable in t_f with the actuator limits: saturates, stays finite).
  VecN q;
  q << 0, 0, 0, 2.96706, 1.134464, -2.548181, 1.788962, 2.923426;
  for (const Vec3& goal_p : {Vec3(0.202, 0.0, 0.7265), Vec3(100, 0, 0.5)}) {
    EndEffectorGoal goal;
    goal.p = goal_p;
    goal.t_f = 1.0;
    ctl.setGoal(goal);
    for (int k = 0; k < 50; ++k) {
      const ControlOutput& out = ctl.step(k * 1e-3, q, VecN::Constant(k * 0.01), nullptr);
      ASSERT_TRUE(out.tau_a.allFinite());
      ASSERT_TRUE(out.ok);
    }
  }
}

TEST(RhidController, RejectsBadGoalsAndConfigurations) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  RhidController ctl(model, paperGains());
  EndEffectorGoal goal;
  goal.t_f = -1;
  EXPECT_THROW(ctl.setGoal(goal), Error);
  goal.t_f = 1;
  goal.p = Vec3(std::nan(""), 0, 0);
  EXPECT_THROW(ctl.setGoal(goal), Error);
  RhidControllerConfig c = paperGains();
  c.hierarchy = {TaskKind::kPosition, TaskKind::kPosition};
  EXPECT_THROW(RhidController(model, c), Error);
  c = paperGains();
  c.tbg_order = 4;
  EXPECT_THROW(RhidController(model, c), Error);
}

TEST(RhidController, AStepAllocatesNothing) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  RhidControllerConfig c = paperGains();
  ControlPointConfig ee;
  ee.name = "ee";
  ee.frame = "end_effector";
  ee.radius = 0.05;
  ee.gains.stc = {5, 0.5, 15};
  c.obstacles.points = {ee};
  RhidController ctl(model, c);
  Obstacle ob;
  ob.shape = ObstacleShape::kSphere;
  ob.center = Vec3(0.3, 0.0, 0.7);
  ob.size = Vec3(0.05, 0, 0);
  ctl.setObstacles(&ob, 1);
  VecN q;
  q << 0, 0, 0, 2.95, 0.12, -2.3, 1.9, 2.9;  // joint 2 inside its lower buffer: a joint-limit row
  EndEffectorGoal goal;
  goal.p = Vec3(1, 0.5, 0.5);
  ctl.setGoal(goal);
  ctl.step(0.0, q, VecN::Zero(), nullptr);
  const long before = test::allocationCount();
  for (int k = 1; k < 200; ++k) {
    if (k == 100) ctl.setGoal(goal);  // a goal started mid-run builds its TBG inside step()
    ctl.step(k * 1e-3, q, VecN::Constant(0.01), nullptr);
  }
  EXPECT_EQ(test::allocationCount() - before, 0);
  EXPECT_GT(ctl.step(0.2, q, VecN::Zero(), nullptr).levels[0].rows, 0) << "the joint-limit level was active";
}

}  // namespace

TEST(RhidController, TaskStackSelectsAndOrdersTheLevels) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  RhidController ctl(model, paperGains());
  VecN q;
  q << 0, 0, 0, 2.95, 1.1, -2.3, 1.9, 2.9;
  EndEffectorGoal goal;
  goal.p = Vec3(1, 0.5, 0.5);
  ctl.setGoal(goal);
  const TaskKind position_only[] = {TaskKind::kPosition};
  ctl.setTaskStack(position_only, 1);
  const ControlOutput& a = ctl.step(0.0, q, VecN::Zero(), nullptr);
  ASSERT_EQ(a.num_levels, 2);  // position, then posture
  EXPECT_EQ(a.levels[0].rows, 3);
  EXPECT_EQ(a.levels[1].rows, 8);
  EXPECT_EQ(a.levels[1].rank, 5);
  const TaskKind reordered[] = {TaskKind::kPosition, TaskKind::kOrientation};
  ctl.setTaskStack(reordered, 2);
  const ControlOutput& b = ctl.step(0.001, q, VecN::Zero(), nullptr);
  ASSERT_EQ(b.num_levels, 3);
  EXPECT_EQ(b.levels[0].rows, 3);
  EXPECT_EQ(b.levels[1].rows, 3);
  TaskKind out[4];
  ASSERT_EQ(ctl.taskStack(out), 2);
  EXPECT_EQ(out[0], TaskKind::kPosition);
  const TaskKind twice[] = {TaskKind::kPosition, TaskKind::kPosition};
  EXPECT_THROW(ctl.setTaskStack(twice, 2), Error);
}
