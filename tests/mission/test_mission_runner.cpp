// The timed mission FSM: tick-exact starts (first tick with t >= t_0, no off-by-one at the
// first tick or at any transition), controller commands only at motion-state starts (no
// hidden reset: a state without a target leaves the TBG running), guards (met, met late,
// timeout -> hold, timeout -> abort), gripper times, the per-state summary, and no heap
// allocation in tick()/observe().

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "counting_allocator.hpp"
#include "mission_test_support.hpp"
#include "model_plant.hpp"
#include "rhid/control/rhid_controller.hpp"
#include "rhid/mission/runner.hpp"
#include "rhid/model/algorithms.hpp"

using namespace rhid;
using namespace rhid::mission;
using rhid::test::ordered_json;

namespace {

constexpr long kTicksPerSecond = 1000;
constexpr MissionTime at(long tick) { return tick * kTickNs; }

// Records the runner's calls in a fixed array (no heap), with the tick they came at.
struct FakePort final : ControllerPort {
  struct Call {
    char kind;  // 'S' task stack, 'G' goal, 'C' clear
    long tick;
    int stack_size;
    EndEffectorGoal goal;
  };
  std::array<Call, 64> calls{};
  int n = 0;
  long now = 0;
  void setTaskStack(const TaskKind*, int count) override { push({'S', now, count, {}}); }
  void setGoal(const EndEffectorGoal& g) override { push({'G', now, 0, g}); }
  void clearGoal() override { push({'C', now, 0, {}}); }
  void push(const Call& c) {
    if (n < static_cast<int>(calls.size())) calls[n++] = c;
  }
  std::vector<long> ticksOf(char kind) const {
    std::vector<long> out;
    for (int i = 0; i < n; ++i)
      if (calls[i].kind == kind) out.push_back(calls[i].tick);
    return out;
  }
};

const Model& youbot() {
  static const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  return model;
}

void setNominalFrames(const Mission& m, FrameInputs& frames) {
  for (std::size_t f = 0; f < m.frames.size(); ++f) {
    if (m.frames[f].kind == FrameKind::kGripper) {
      Data data(youbot());
      forwardKinematics(youbot(), data, m.robots[m.frames[f].robot].start_q);
      frames.set(static_cast<int>(f), framePose(youbot(), data, youbot().frameIndex("end_effector")));
    } else {
      frames.set(static_cast<int>(f), m.frames[f].pose);
    }
  }
}

ControllerFeedback smallErrors() {
  ControllerFeedback f;
  f.valid = true;
  f.goal_active = true;
  f.position_error = 0.001;
  f.orientation_error = 0.001;
  f.num_levels = 5;
  return f;
}

// Peers that satisfy every guard of the example at once.
std::vector<PeerStatus> agreeablePeers(const Mission& m) {
  std::vector<PeerStatus> peers(m.robots.size());
  for (PeerStatus& p : peers) {
    p.valid = true;
    p.state_index = 100;
    p.started = p.reached = p.settled = true;
    p.gripper_closed = true;
  }
  return peers;
}

struct Trace {
  std::vector<long> entered, started, close, open, finished;
};

// Runs one robot of a mission tick by tick from tick `first` to `last`; peers(k) may change
// the peers' statuses before tick k.
template <typename PeerFn>
Trace run(MissionRunner& runner, FakePort& port, FrameInputs& frames, std::vector<PeerStatus>& peers, long first, long last,
          PeerFn&& peerFn) {
  Trace tr;
  bool was_finished = false;
  for (long k = first; k <= last; ++k) {
    peerFn(k, peers);
    port.now = k;
    const TickOutput& out = runner.tick(at(k), frames, peers);
    if (out.state_entered) tr.entered.push_back(k);
    if (out.state_started) tr.started.push_back(k);
    if (out.gripper == GripperCommand::kClose) tr.close.push_back(k);
    if (out.gripper == GripperCommand::kOpen) tr.open.push_back(k);
    runner.observe(smallErrors());
    if (runner.finished() && !was_finished) tr.finished.push_back(k);
    was_finished = runner.finished();
  }
  return tr;
}
auto noChange = [](long, std::vector<PeerStatus>&) {};

TEST(MissionRunner, EveryStateStartsOnTheFirstTickWithTAtLeastItsT0) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  {
    FakePort port;
    MissionRunner r1(m, "robot1", youbot(), port);
    const Trace tr = run(r1, port, frames, peers, 0, 60 * kTicksPerSecond, noChange);
    EXPECT_EQ(tr.entered, (std::vector<long>{0, 13000, 19000, 23000, 51000}));
    EXPECT_EQ(tr.started, tr.entered);  // guards met at once
    // Commands only at the motion states' first ticks, none at E (no target).
    EXPECT_EQ(port.ticksOf('G'), (std::vector<long>{0, 13000, 19000, 23000}));
    EXPECT_EQ(port.ticksOf('S'), port.ticksOf('G'));
    EXPECT_TRUE(port.ticksOf('C').empty());
    EXPECT_EQ(tr.close, (std::vector<long>{17500}));  // B: t_0 13 s + 4.5 s
    EXPECT_EQ(tr.open, (std::vector<long>{52000}));   // E: t_0 51 s + 1 s
    EXPECT_EQ(tr.finished, (std::vector<long>{54000}));
    EXPECT_EQ(r1.status().phase, Phase::kDone);
  }
  {
    FakePort port;
    MissionRunner r2(m, "robot2", youbot(), port);
    const Trace tr = run(r2, port, frames, peers, 0, 75 * kTicksPerSecond, noChange);
    EXPECT_EQ(tr.entered, (std::vector<long>{0, 26000, 38000, 44000, 48000, 53000, 68000}));
    EXPECT_EQ(port.ticksOf('G'), (std::vector<long>{0, 26000, 38000, 44000, 53000}));
    EXPECT_EQ(tr.close, (std::vector<long>{49000}));
    EXPECT_EQ(tr.open, (std::vector<long>{72000}));
    EXPECT_EQ(tr.finished, (std::vector<long>{74000}));
  }
}

TEST(MissionRunner, PhasesAndStatusAroundATransition) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  for (long k = 0; k <= 12999; ++k) {
    r.tick(at(k), frames, peers);
    r.observe(smallErrors());
    if (k == 11999) {
      EXPECT_EQ(r.status().phase, Phase::kMoving);
    }
    if (k == 12000) {
      EXPECT_EQ(r.status().phase, Phase::kIdle);  // t - start = t_d
    }
  }
  EXPECT_EQ(r.status().state_id, "A");
  EXPECT_TRUE(r.status().reached);
  EXPECT_DOUBLE_EQ(r.status().time_in_state, 12.999);
  r.tick(at(13000), frames, peers);
  EXPECT_EQ(r.status().state_id, "B");
  EXPECT_EQ(r.status().state_index, 1);
  EXPECT_EQ(r.status().phase, Phase::kMoving);
  EXPECT_FALSE(r.status().reached);
  EXPECT_DOUBLE_EQ(r.status().time_in_state, 0.0);
  EXPECT_EQ(r.status().state_t0, at(13000));
  EXPECT_EQ(r.status().t_d, at(4000));
  const PeerStatus p = peerStatus(r.status());
  EXPECT_TRUE(p.valid && p.started && !p.reached);
}

TEST(MissionRunner, NoOffByOneAtTheFirstTickOfALateFirstState) {
  ordered_json j = test::exampleMission();
  j["robots"]["robot1"]["states"][0]["t_0"] = 0.5;
  const Mission m = loadMission(test::writeMission("late_first.json", j));
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  const Trace tr = run(r, port, frames, peers, 0, 600, noChange);
  EXPECT_EQ(tr.entered, (std::vector<long>{500}));
  EXPECT_EQ(port.ticksOf('G'), (std::vector<long>{500}));
  // Before it: pending, nothing issued.
  FakePort port2;
  MissionRunner r2(m, "robot1", youbot(), port2);
  r2.tick(at(499), frames, peers);
  EXPECT_EQ(r2.status().phase, Phase::kPending);
  EXPECT_EQ(r2.status().state_index, -1);
  EXPECT_EQ(port2.n, 0);
}

TEST(MissionRunner, ACoarseOrOffsetClockStartsStatesAtTheFirstTickPastT0) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  std::vector<MissionTime> entered;
  // A 3 ms clock offset by 0.4 ms: ticks at 0.4, 3.4, 6.4, ... ms.
  for (MissionTime t = 400'000; t < 55 * kNsPerSecond; t += 3 * kTickNs)
    if (r.tick(t, frames, peers).state_entered) entered.push_back(t);
  const MissionTime t0s[] = {0, 13 * kNsPerSecond, 19 * kNsPerSecond, 23 * kNsPerSecond, 51 * kNsPerSecond};
  ASSERT_EQ(entered.size(), 5u);
  for (int k = 1; k < 5; ++k) {
    EXPECT_GE(entered[k], t0s[k]) << k;
    EXPECT_LT(entered[k] - 3 * kTickNs, t0s[k]) << k;  // the tick before was still earlier
  }
}

// A single robot: A moves (3 s), B has no target (1 s, closes the gripper), C moves again.
ordered_json threeStates() {
  ordered_json j = test::exampleMission();
  j["robots"].erase("robot2");
  ordered_json& st = j["robots"]["robot1"]["states"];
  ordered_json a = st[0], b = st[4], c = st[2];
  a["tasks"] = ordered_json::array({"joint_limits", "obstacles", "position"});
  a["target"]["xyz"] = {-0.117, 0.5, 0.295};  // 0.36 m from the start pose
  a["target"].erase("rpy");
  a["t_d"] = 3.0;
  a["t_w"] = 0.0;
  b["id"] = "B";
  b.erase("t_0");
  b.erase("guards");
  b["t_d"] = 1.0;
  b["t_w"] = 0.0;
  b["gripper"] = ordered_json::array({{{"at", 0.5}, {"action", "close"}}});
  c["id"] = "C";
  c["t_d"] = 2.0;
  c["t_w"] = 1.0;
  st = ordered_json::array({a, b, c});
  return j;
}

TEST(MissionRunner, AStateWithoutTargetLeavesTheControllerGoalAndTbgRunning) {
  const Mission m = loadMission(test::writeMission("three_states.json", threeStates()));
  const Model& model = youbot();
  RhidControllerConfig config;
  config.position.gains.stc = {8, 4, 30};
  config.orientation.gains.stc = {8, 4, 35};
  config.joint_limits.gains.stc = {1, 0.1, 25};
  RhidController controller(model, config);
  RhidControllerPort port(controller);
  const VecN q0 = m.robots[0].start_q;
  controller.setPostureReference(q0);
  test::ModelPlant plant(model, q0);
  MissionRunner runner(m, "robot1", model, port);
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  const int gripper = m.robots[0].gripper_frame;
  const int ee = model.frameIndex("end_effector");
  std::vector<PeerStatus> peers(1);
  double prev_t_goal = -1.0;
  Vec3 prev_e = Vec3::Zero();
  for (long k = 0; k <= 7000; ++k) {  // C's window ends at 7 s
    frames.set(gripper, plant.framePose(ee));
    const TickOutput& out = runner.tick(at(k), frames, peers);
    const ControlOutput& c = controller.step(k * 1e-3, plant.q(), plant.qd(), nullptr);
    runner.observe(feedbackFrom(c));
    plant.step(c.tau_a);
    if (k == 0 || k == 4000) {
      // A motion state's first tick: the TBG restarts here, from e(0) sampled now.
      EXPECT_TRUE(out.goal_set) << k;
      EXPECT_DOUBLE_EQ(c.t_goal, 0.0) << k;
      EXPECT_LT((c.e_p_desired - c.e_p).norm(), 1e-12) << k;
    } else if (k > 0) {
      EXPECT_FALSE(out.goal_set) << k;
      // Everywhere else, including B's first tick (3000): the same goal, its clock running on.
      // The tasks' start() is the only place their TBG and super-twisting integrators are
      // reset (rhid/control/task.hpp), so an unchanged start time proves neither was.
      EXPECT_NEAR(c.t_goal, prev_t_goal + 1e-3, 1e-9) << k;
      if (k == 3000) {
        EXPECT_LT((c.e_p - prev_e).norm(), 1e-3) << "no jump at B's start";
      }
    }
    if (k == 3000) {
      EXPECT_TRUE(out.state_entered);
      EXPECT_EQ(runner.status().state_id, "B");
      EXPECT_EQ(runner.status().phase, Phase::kGripping);
    }
    if (k == 3500) {
      EXPECT_EQ(out.gripper, GripperCommand::kClose);
    }
    prev_t_goal = c.t_goal;
    prev_e = c.e_p;
  }
  // The mission converged on the ideal plant: A and C settled before their t_d, B held.
  const auto& sum = runner.summary();
  ASSERT_EQ(sum.size(), 3u);
  EXPECT_TRUE(sum[0].pass) << sum[0].note;
  EXPECT_LE(sum[0].settle_time, 3.0);
  EXPECT_TRUE(sum[1].pass) << sum[1].note;
  EXPECT_TRUE(sum[2].pass) << sum[2].note;
  EXPECT_LT(sum[2].final_position_error, 1e-3);
  EXPECT_EQ(runner.status().phase, Phase::kDone);
  std::printf("A settled at %.3f s (t_d 3), C at %.3f s (t_d 2); C final |e_p| %.2e m\n", sum[0].settle_time,
              sum[2].settle_time, sum[2].final_position_error);
}

TEST(MissionRunner, TheGoalIsSampledFromTheTargetFrameAtTheStateStart) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  const int object = frames.index("object");
  Pose moved = m.frames[object].pose;
  for (long k = 0; k <= 13000; ++k) {
    if (k == 12999) {
      moved.p = Vec3(-0.9, -0.25, 0.04);  // the object was measured elsewhere just before B
      frames.set(object, moved);
    }
    port.now = k;
    r.tick(at(k), frames, peers);
  }
  ASSERT_EQ(port.ticksOf('G').size(), 2u);
  const EndEffectorGoal& b = port.calls[3].goal;  // S, G (A), S, G (B)
  EXPECT_LT((b.p - moved.p).norm(), 1e-12);  // B's offset is zero
  EXPECT_DOUBLE_EQ(b.t_f, 4.0);
  EXPECT_TRUE(b.orientation);
  const Quat expected(Mat3(moved.R * rpyToMatrix(Vec3(0, 3.14159265, 0))));
  EXPECT_LT(b.R.angularDistance(expected), 1e-9);
  EXPECT_EQ(port.calls[2].stack_size, 4);
}

TEST(MissionRunner, AGuardMetLateDelaysOnlyItsStateAndShiftsItsGripperActions) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers(2);
  FakePort port;
  MissionRunner r1(m, "robot1", youbot(), port);
  // robot2's gripper closes at 51.2 s: E (t_0 51 s) starts then, its open moves to 52.2 s.
  const Trace tr = run(r1, port, frames, peers, 0, 56000, [](long k, std::vector<PeerStatus>& p) {
    p[1].valid = true;
    p[1].gripper_closed = k >= 51200;
  });
  EXPECT_EQ(tr.entered.back(), 51000);
  EXPECT_EQ(tr.started.back(), 51200);
  EXPECT_EQ(tr.open, (std::vector<long>{52200}));
  EXPECT_EQ(tr.finished, (std::vector<long>{54000}));  // the window end does not move
  EXPECT_DOUBLE_EQ(r1.summary()[4].guard_delay, 0.2);
  EXPECT_TRUE(r1.summary()[4].pass);
}

TEST(MissionRunner, AGuardOnAStateIsMetAtItsFirstTickAndNotBefore) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers(2);
  FakePort port;
  MissionRunner r2(m, "robot2", youbot(), port);
  // H (t_0 38 s) waits for robot1 to have reached D; robot1 reports it from 38.4 s on.
  const Trace tr = run(r2, port, frames, peers, 0, 44500, [](long k, std::vector<PeerStatus>& p) {
    p[0].valid = true;
    p[0].state_index = 3;
    p[0].started = true;
    p[0].reached = k >= 38400;
    p[0].settled = k >= 38400;
  });
  EXPECT_EQ(tr.entered, (std::vector<long>{0, 26000, 38000, 44000}));
  EXPECT_EQ(tr.started, (std::vector<long>{0, 26000, 38400, 44000}));
  EXPECT_EQ(port.ticksOf('G'), (std::vector<long>{0, 26000, 38400, 44000}));
}

TEST(MissionRunner, AGuardTimeoutWithHoldStopsTheMissionSafely) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers(2);
  FakePort port;
  MissionRunner r2(m, "robot2", youbot(), port);
  // robot1 stays in C: H's guard (D reached, timeout 1 s) can't be met.
  const auto stuck = [](long, std::vector<PeerStatus>& p) {
    p[0].valid = true;
    p[0].state_index = 2;
    p[0].started = p[0].reached = true;
  };
  run(r2, port, frames, peers, 0, 38999, stuck);
  EXPECT_EQ(r2.status().phase, Phase::kGuardWait);  // until the last tick before the timeout
  EXPECT_FALSE(r2.finished());
  const Trace tr = run(r2, port, frames, peers, 39000, 75000, stuck);
  EXPECT_EQ(tr.finished, (std::vector<long>{39000}));
  EXPECT_EQ(r2.status().phase, Phase::kHolding);
  EXPECT_EQ(r2.status().health, Health::kHold);
  EXPECT_EQ(r2.status().state_id, "H");
  EXPECT_TRUE(tr.entered.empty());
  // G's goal keeps being regulated: no new goal, no clear.
  EXPECT_EQ(port.ticksOf('G'), (std::vector<long>{0, 26000}));
  EXPECT_TRUE(port.ticksOf('C').empty());
  const auto& sum = r2.summary();
  EXPECT_TRUE(sum[1].pass);
  EXPECT_FALSE(sum[2].pass);
  EXPECT_EQ(sum[2].note, "guard timeout: holding");
  for (int k = 3; k < 7; ++k) {
    EXPECT_FALSE(sum[k].entered);
    EXPECT_FALSE(sum[k].pass);
    EXPECT_EQ(sum[k].note, "not run: the mission stopped in an earlier state");
  }
}

TEST(MissionRunner, AGuardTimeoutWithAbortClearsTheGoal) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers(2);
  FakePort port;
  MissionRunner r2(m, "robot2", youbot(), port);
  // robot1 reaches D but never settles: I's guard (D settled, timeout 1 s, abort) expires at 45 s.
  const Trace tr = run(r2, port, frames, peers, 0, 50000, [](long, std::vector<PeerStatus>& p) {
    p[0].valid = true;
    p[0].state_index = 3;
    p[0].started = p[0].reached = true;
    p[0].settled = false;
  });
  EXPECT_EQ(tr.finished, (std::vector<long>{45000}));
  EXPECT_EQ(r2.status().phase, Phase::kAborted);
  EXPECT_EQ(r2.status().health, Health::kAbort);
  EXPECT_EQ(port.ticksOf('C'), (std::vector<long>{45000}));
  EXPECT_EQ(r2.summary()[3].note, "guard timeout: aborted");
}

TEST(MissionRunner, AMissingTargetFrameHoldsInsteadOfMovingSomewhere) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  frames.invalidate(frames.index("object"));
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  // State A (t_0 = 0, t_w = 1 s) waits for its frame like a guard, for at most t_w.
  for (long k = 0; k < 1000; ++k) {
    r.tick(at(k), frames, peers);
    ASSERT_EQ(r.status().phase, Phase::kGuardWait) << "tick " << k;
  }
  r.tick(at(1000), frames, peers);
  EXPECT_EQ(r.status().phase, Phase::kHolding);
  EXPECT_EQ(r.status().message, "target frame not received within t_w of the state's t_0: holding");
  EXPECT_EQ(port.n, 0);
}

TEST(MissionRunner, ATargetMeasuredOutOfReachHoldsInsteadOfChasingIt) {
  // State A's target is measured at 1.2 m, 0.5 m or 5 cm under the floor when the state starts:
  // above or below every height the arm reaches (-0.087 to 0.727 m), or under the floor, so no
  // goal is sent and the robot holds; at its nominal place the goal goes out.
  const Mission m = loadMission(test::exampleMissionPath());
  std::vector<PeerStatus> peers = agreeablePeers(m);
  const StateSpec& a = m.robots[m.robotIndex("robot1")].states[0];
  for (const double z : {1.2, -0.5, -0.05}) {  // of the target (the object moved with it)
    FrameInputs frames(m);
    setNominalFrames(m, frames);
    Pose up = frames.pose(frames.index("object"));
    up.p.z() += z - applyOffset(up, a.target.offset).p.z();
    frames.set(frames.index("object"), up);
    ASSERT_NEAR(applyOffset(up, a.target.offset).p.z(), z, 1e-12);
    FakePort port;
    MissionRunner r(m, "robot1", youbot(), port);
    EXPECT_FALSE(r.tick(at(0), frames, peers).goal_set);
    EXPECT_EQ(r.status().phase, Phase::kHolding) << "z " << z;
    EXPECT_EQ(r.status().health, Health::kHold);
    EXPECT_EQ(r.status().message, "target under the floor or outside the heights the end effector reaches: holding");
    EXPECT_EQ(port.n, 0);
    EXPECT_TRUE(r.finished());
  }
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  EXPECT_TRUE(r.tick(at(0), frames, peers).goal_set);
  EXPECT_EQ(r.status().phase, Phase::kMoving);
}

TEST(MissionRunner, ATargetFrameThatArrivesLateStartsTheStateLate) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  const Pose object = frames.pose(frames.index("object"));
  frames.invalidate(frames.index("object"));
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  for (long k = 0; k < 6; ++k) EXPECT_FALSE(r.tick(at(k), frames, peers).goal_set);
  frames.set(frames.index("object"), object);
  EXPECT_TRUE(r.tick(at(6), frames, peers).goal_set);
  EXPECT_EQ(r.status().phase, Phase::kMoving);
  EXPECT_DOUBLE_EQ(r.summary()[0].guard_delay, 0.006);
}

TEST(MissionRunner, AFirstTickPastSeveralWindowsSkipsThem) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  const TickOutput& out = r.tick(at(20000), frames, peers);  // inside C's window
  EXPECT_TRUE(out.goal_set);
  EXPECT_EQ(r.status().state_id, "C");
  EXPECT_TRUE(r.summary()[0].skipped);
  EXPECT_TRUE(r.summary()[1].skipped);
  EXPECT_FALSE(r.summary()[1].pass);
  EXPECT_EQ(port.n, 2);  // only C's commands
}

TEST(MissionRunner, TheSummaryMeasuresSettleTimeFinalErrorsAndConflicts) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  FakePort port;
  MissionRunner r(m, "robot1", youbot(), port);
  // A (0-13 s, t_d 12): |e_p| falls linearly from 0.5 m to 0 at 11 s; a 2 cm disturbance at
  // 11.5 s. B (13-19 s, t_d 4): settles at 2.5 s; the orientation level loses rank once.
  // C (19-23 s, t_d 3): settles at 3.2 s (late); only the posture level loses rank.
  // D: orientation never under 0.02.
  auto errorAt = [](long k, ControllerFeedback& f) {
    const double t = k * 1e-3;
    f.position_error = 0.001;
    f.orientation_error = 0.001;
    if (t < 13.0) {
      f.position_error = t < 11.0 ? 0.5 * (1.0 - t / 11.0) : 0.002;
      if (k == 11500) f.position_error = 0.02;
    } else if (t < 19.0) {
      f.position_error = t < 15.5 ? 0.05 : 0.003;
      if (k == 14000) f.lost_rank[2] = 1;
    } else if (t < 23.0) {
      f.position_error = t < 22.2 ? 0.05 : 0.004;
      f.lost_rank[4] = 1;
    } else {
      f.orientation_error = 0.05;
    }
  };
  for (long k = 0; k <= 54000; ++k) {
    r.tick(at(k), frames, peers);
    ControllerFeedback f = smallErrors();
    errorAt(k, f);
    r.observe(f);
  }
  const auto& sum = r.summary();
  EXPECT_DOUBLE_EQ(sum[0].settle_time, 11.501);  // the first tick after the disturbance
  EXPECT_TRUE(sum[0].pass);
  EXPECT_DOUBLE_EQ(sum[0].final_position_error, 0.002);
  EXPECT_FALSE(sum[0].conflict);
  EXPECT_DOUBLE_EQ(sum[1].settle_time, 2.5);
  EXPECT_TRUE(sum[1].conflict);
  EXPECT_TRUE(sum[1].pass);
  EXPECT_NEAR(sum[2].settle_time, 3.2, 1e-9);
  EXPECT_FALSE(sum[2].pass);
  EXPECT_EQ(sum[2].note, "settled later than t_d");
  EXPECT_FALSE(sum[2].conflict);  // the posture level is not one of the state's tasks
  EXPECT_TRUE(std::isnan(sum[3].settle_time));
  EXPECT_FALSE(sum[3].pass);
  EXPECT_EQ(sum[3].note, "errors did not settle under the tolerances");
  EXPECT_DOUBLE_EQ(sum[3].final_orientation_error, 0.05);
  // E (no target) regulates D's goal: its errors count, and D's orientation never settled.
  EXPECT_FALSE(sum[4].pass);
  EXPECT_TRUE(sum[4].regulates_orientation);
  EXPECT_FALSE(r.status().settled);
  // As the launcher reads it.
  const nlohmann::json j = summaryJson(sum);
  ASSERT_EQ(j.size(), 5u);
  EXPECT_EQ(j[0]["name"], "A");
  EXPECT_DOUBLE_EQ(j[0]["t_d"].get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j[0]["settle_time"].get<double>(), 11.501);
  EXPECT_EQ(j[0]["passed"], true);
  EXPECT_TRUE(j[3]["settle_time"].is_null());
  EXPECT_EQ(j[2]["note"], "settled later than t_d");
  EXPECT_EQ(j[1]["conflict"], true);
  EXPECT_FALSE(missionPassed(sum));
}

TEST(MissionRunner, FrameInputsByName) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  EXPECT_EQ(frames.size(), 5);
  EXPECT_GE(frames.index("robot2/gripper"), 0);
  EXPECT_EQ(frames.index("robot3/gripper"), -1);
  const int bin = frames.index("bin");
  EXPECT_FALSE(frames.valid(bin));
  Pose p;
  p.p = Vec3(1, 2, 3);
  frames.set(bin, p);
  EXPECT_TRUE(frames.valid(bin));
  p.p.x() = std::nan("");
  frames.set(bin, p);
  EXPECT_FALSE(frames.valid(bin));
}

TEST(MissionRunner, TickAndObserveDoNotAllocate) {
  const Mission m = loadMission(test::exampleMissionPath());
  FrameInputs frames(m);
  setNominalFrames(m, frames);
  std::vector<PeerStatus> peers = agreeablePeers(m);
  // The runner with the real controller behind its port, as in the agent.
  RhidController controller(youbot(), RhidControllerConfig{});
  RhidControllerPort port(controller);
  MissionRunner r(m, "robot2", youbot(), port);
  const VecN q = m.robots[1].start_q;
  const VecN qd = VecN::Zero();
  const long before = test::allocationCount();
  for (long k = 0; k <= 75 * kTicksPerSecond; ++k) {
    r.tick(at(k), frames, peers);
    const ControlOutput& c = controller.step(k * 1e-3, q, qd, nullptr);
    r.observe(feedbackFrom(c));
  }
  const long allocations = test::allocationCount() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(r.status().phase, Phase::kDone);
  std::printf("75 000 ticks of runner + controller: %ld heap allocations\n", allocations);
}

}  // namespace
