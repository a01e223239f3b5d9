// The feasibility check: the shipped example passes, the deliberately infeasible mission is
// rejected with its reason, the TBG peaks come from the generator (1.875 and ~5.77 for r = 5),
// unreachable targets are named, and rhid_mission check prints the table and exits non-zero.

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "mission_test_support.hpp"
#include "rhid/mission/feasibility.hpp"
#include "rhid/model/algorithms.hpp"
#include "run_command.hpp"

using namespace rhid;
using namespace rhid::mission;
using rhid::test::ordered_json;

namespace {

using Command = rhid::test::CommandResult;
using rhid::test::runCommand;

const StateCheck& row(const FeasibilityReport& r, const std::string& robot, const std::string& state) {
  for (const StateCheck& s : r.states)
    if (s.robot == robot && s.state == state) return s;
  throw std::runtime_error("no row " + robot + "/" + state);
}

TEST(MissionCheck, TbgPeaksComeFromTheGenerator) {
  const TbgPeaks p = tbgPeaks(5);
  EXPECT_NEAR(p.dh1, 1.875, 1e-6);           // 15/8 at t_f / 2
  EXPECT_NEAR(p.ddh1, 10.0 / std::sqrt(3.0), 1e-4);  // 5.7735 at (3 -+ sqrt 3) / 6 t_f
  const TbgPeaks p7 = tbgPeaks(7);
  EXPECT_GT(p7.dh1, 0.0);
}

TEST(MissionCheck, TheShippedExampleIsFeasible) {
  const Mission m = loadMission(test::exampleMissionPath());
  const FeasibilityReport r = checkFeasibility(m);
  ASSERT_EQ(r.states.size(), 12u);
  for (const StateCheck& s : r.states) EXPECT_TRUE(s.feasible) << s.robot << " " << s.state << ": " << s.reason;
  EXPECT_TRUE(r.feasible());
  // Peak speed and acceleration of the profile for A: 1.875 d / t_d and 5.77 d / t_d^2.
  const StateCheck& a = row(r, "robot1", "A");
  EXPECT_NEAR(a.peak_speed, 1.875 * a.distance / 12.0, 1e-6);
  EXPECT_NEAR(a.peak_accel, 5.7735 * a.distance / 144.0, 1e-4);
  EXPECT_GT(a.velocity_ratio, 0.0);
  EXPECT_LT(a.velocity_ratio, 1.0);
  EXPECT_GT(a.torque_ratio, 0.0);
  EXPECT_FALSE(row(r, "robot1", "E").motion);
  // robot2's H starts where robot1's gripper is planned to be: 20 cm in front of it.
  EXPECT_NEAR(row(r, "robot2", "I").distance, 0.12, 1e-3);
}

TEST(MissionCheck, ATooShortTdIsRejectedWithTheReason) {
  const Mission m = loadMission(test::sourcePath("configs/missions/infeasible_too_fast.json"));
  const FeasibilityReport r = checkFeasibility(m);
  EXPECT_FALSE(r.feasible());
  const StateCheck& a = row(r, "robot1", "A");
  EXPECT_FALSE(a.feasible);
  EXPECT_GT(a.velocity_ratio, 1.0);
  EXPECT_NE(a.reason.find("wheel_"), std::string::npos) << a.reason;
  EXPECT_NE(a.reason.find("rad/s > limit 10.00 rad/s (t_d too short for this motion)"), std::string::npos) << a.reason;
  EXPECT_TRUE(row(r, "robot1", "B").feasible);
}

TEST(MissionCheck, AnArmJointTooSlowForItsTdIsNamed) {
  // B's 12 cm descent in 0.2 s instead of 4 s: the wrist cannot turn that fast.
  ordered_json j = test::exampleMission();
  j["robots"]["robot1"]["states"][1]["t_d"] = 0.2;
  j["robots"]["robot1"]["states"][1]["t_w"] = 5.8;
  const Mission m = loadMission(test::writeMission("fast_arm.json", j));
  const FeasibilityReport report = checkFeasibility(m);
  const StateCheck& b = row(report, "robot1", "B");
  EXPECT_FALSE(b.feasible);
  EXPECT_NE(b.reason.find("arm_joint_"), std::string::npos) << b.reason;
}

TEST(MissionCheck, TargetsOutOfTheWorkspaceAreNamed) {
  ordered_json j = test::exampleMission();
  j["frames"]["meeting_point"]["pose"]["xyz"] = {0.0, 0.0, 1.2};  // above any reach
  j["frames"]["bin"]["nominal_pose"]["xyz"] = {1.3, 0.9, -0.4};   // K: below the floor
  const Mission m = loadMission(test::writeMission("out_of_reach.json", j));
  const FeasibilityReport r = checkFeasibility(m);
  const StateCheck& d = row(r, "robot1", "D");
  EXPECT_FALSE(d.feasible);
  EXPECT_NE(d.reason.find("unreachable height z = 1.200 m (the end effector reaches"), std::string::npos) << d.reason;
  EXPECT_TRUE(d.out_of_reach);
  const StateCheck& k = row(r, "robot2", "K");
  EXPECT_FALSE(k.feasible);
  EXPECT_NE(k.reason.find("target below the floor"), std::string::npos) << k.reason;
  EXPECT_TRUE(k.out_of_reach);
}

TEST(MissionCheck, TheHighestReachIsTheArmStraightUp) {
  // The pitch joints' grid is refined to the extremum: the highest point is the candle pose
  // (every pitch link vertical), which lies between the grid's points. The candle's joint
  // values are known to 4 decimals, a few mrad from straight: 1e-5 m below the top.
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  Data data(model);
  VecN candle;
  candle << 0, 0, 0, 2.9496, 1.1345, -2.5482, 1.7890, 2.9234;
  forwardKinematics(model, data, candle);
  const double z_candle = framePose(model, data, model.frameIndex("end_effector")).p.z();
  const HeightRange r = reachableHeights(model);
  EXPECT_GE(r.max, z_candle);
  EXPECT_LT(r.max - z_candle, 2e-5);
  EXPECT_LT(r.min, -0.08);
  EXPECT_EQ(heightProblem(r, r.max, 0.0), "");
  EXPECT_NE(heightProblem(r, r.max + 1e-5, 0.0).find("unreachable height"), std::string::npos);
  EXPECT_NE(heightProblem(r, -0.01, 0.0).find("below the floor"), std::string::npos);
}

TEST(MissionCheck, AnUnreachableOrientationIsFoundByTheInverseKinematics) {
  // The gripper pointing straight up at 0.2 m: the arm cannot fold that way.
  ordered_json j = test::exampleMission();
  j["robots"]["robot1"]["states"][0]["target"]["rpy"] = {0.0, 0.0, 0.0};
  j["robots"]["robot1"]["states"][0]["target"]["xyz"] = {0.0, 0.0, 0.17};
  const Mission m = loadMission(test::writeMission("upside_down.json", j));
  const FeasibilityReport report = checkFeasibility(m);
  const StateCheck& a = row(report, "robot1", "A");
  EXPECT_FALSE(a.feasible);
  EXPECT_NE(a.reason.find("no configuration within the joint limits reaches the target"), std::string::npos) << a.reason;
}

TEST(MissionCheck, TheInverseKinematicsReachesAPlainTarget) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  VecN q;
  q << 0, 0, 0, 2.96706, 1.5, -1.2, 1.6, 2.923426;
  Pose target;
  target.p = Vec3(1.0, 0.5, 0.1);
  target.R = rpyToMatrix(Vec3(0.0, 3.14159265, 0.0));
  const ReachResult r = solveReach(model, q, target, true, q);
  EXPECT_TRUE(r.converged);
  Data data(model);
  forwardKinematics(model, data, r.q);
  const Pose P = framePose(model, data, model.frameIndex("end_effector"));
  EXPECT_LT((P.p - target.p).norm(), 1e-3);
  for (int i = kNumBaseDof; i < kNv; ++i) {
    EXPECT_GE(r.q[i], model.limits[i].lower);
    EXPECT_LE(r.q[i], model.limits[i].upper);
  }
}

TEST(MissionCheckCli, PrintsTheTableAndExitsWithTheVerdict) {
  const std::string exe = RHID_MISSION_EXE;
  const Command ok = runCommand(exe + " check " + test::exampleMissionPath().string());
  EXPECT_EQ(ok.status, 0) << ok.out;
  EXPECT_NE(ok.out.find("robot    state    t_0[s]  t_d[s]"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("feasible: every state is within the limits"), std::string::npos) << ok.out;
  const Command bad = runCommand(exe + " check " + test::sourcePath("configs/missions/infeasible_too_fast.json"));
  EXPECT_EQ(bad.status, 1) << bad.out;
  EXPECT_NE(bad.out.find("INFEASIBLE wheel_"), std::string::npos) << bad.out;
  EXPECT_NE(bad.out.find("t_d too short for this motion"), std::string::npos) << bad.out;
  // An invalid file: exit 2 and the loader's one-line message.
  ordered_json j = test::exampleMission();
  j["robots"]["robot1"]["states"][0]["t_d"] = -1;
  const std::filesystem::path file = test::writeMission("cli_bad.json", j);
  const Command invalid = runCommand(exe + " check " + file.string());
  EXPECT_EQ(invalid.status, 2);
  EXPECT_NE(invalid.out.find("error: " + file.string() + ":"), std::string::npos) << invalid.out;
  EXPECT_NE(invalid.out.find("/robots/robot1/states/0/t_d: expected a time in seconds > 0"), std::string::npos)
      << invalid.out;
  // Options out of range, NaN included: exit 3 (usage), naming the option.
  for (const std::string option : {"--limit-fraction nan", "--limit-fraction -1", "--floor nan", "--tbg-order 4"}) {
    const Command o = runCommand(exe + " check " + test::exampleMissionPath().string() + " " + option);
    EXPECT_EQ(o.status, 3) << option << ": " << o.out;
    EXPECT_NE(o.out.find(option.substr(0, option.find(' '))), std::string::npos) << option << ": " << o.out;
  }
  const Command help = runCommand(exe + " check --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("--tbg-order"), std::string::npos);
  const Command usage = runCommand(exe);
  EXPECT_NE(usage.status, 0);
  // Usage errors are one line naming the program (they were CLI11's two, and a misspelt
  // subcommand read "A subcommand is required").
  const Command typo = runCommand(exe + " chekc " + test::exampleMissionPath().string());
  EXPECT_EQ(typo.status, 3) << typo.out;
  EXPECT_NE(typo.out.find("rhid_mission: unknown subcommand \"chekc\" (expected validate, schedule or check"), std::string::npos)
      << typo.out;
  EXPECT_EQ(std::count(typo.out.begin(), typo.out.end(), '\n'), 1) << typo.out;
  const Command no_file = runCommand(exe + " check");
  EXPECT_EQ(no_file.status, 3) << no_file.out;
  EXPECT_NE(no_file.out.find("rhid_mission: FILE is required"), std::string::npos) << no_file.out;
  EXPECT_EQ(std::count(no_file.out.begin(), no_file.out.end(), '\n'), 1) << no_file.out;
}

}  // namespace
