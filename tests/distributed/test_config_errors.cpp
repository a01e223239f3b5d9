// Bad run configuration files: sim_world, hub and robot_agent each exit 2 with one line naming
// the file and the JSON pointer of the field and what was expected, before any DDS entity
// exists. The broken files are the shipped Exp. 5 configs with one change each, written with
// absolute paths into a temporary folder.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>
#include <unistd.h>

#include "rhid/launch/domain.hpp"
#include "run_command.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kSource = RHID_SOURCE_DIR;
const fs::path kExp5 = kSource / "configs/distributed/exp5";

using Outcome = rhid::test::CommandResult;

Outcome run(const std::string& exe, const std::string& args) { return rhid::test::runCommand(exe + " " + args); }

json readJson(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// An agent's single-goal task: the end effector to (1, 0, z), position only, t_f = 5 s.
json positionTask(double z) {
  return {{"goal", {{"position", {1, 0, z}}, {"orientation", false}}},
          {"t_f", 5.0},
          {"start_s", 0.0},
          {"acceptance", {{"final_position_error_m", 0.005}}}};
}

class ConfigErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rhid_config_errors_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
    claim_ = rhid::launch::claimDomain(rhid::launch::hashName(dir_.string()), rhid::launch::kTestDomainFirst,
                                       rhid::launch::kTestDomainLast);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  // The shipped world with absolute paths, changed by `edit`.
  fs::path world(const std::function<void(json&)>& edit = {}) {
    json w = readJson(kExp5 / "world.json");
    for (auto& r : w["robots"]) {
      r["urdf"] = (kExp5 / r["urdf"].get<std::string>()).lexically_normal().string();
      r["parameters"] = (kExp5 / r["parameters"].get<std::string>()).lexically_normal().string();
    }
    if (edit) edit(w);
    return write("world.json", w);
  }
  fs::path hub(const std::function<void(json&)>& edit = {}) {
    json h = readJson(kExp5 / "hub.json");
    h["world"] = world().string();
    if (edit) edit(h);
    return write("hub.json", h);
  }
  fs::path agent(const std::function<void(json&)>& edit = {}) {
    json a = readJson(kExp5 / "agent_robot1.json");
    for (const char* k : {"urdf", "parameters"})
      a["robot"][k] = (kExp5 / a["robot"][k].get<std::string>()).lexically_normal().string();
    a["mission"] = (kExp5 / a["mission"].get<std::string>()).lexically_normal().string();
    if (edit) edit(a);
    return write("agent.json", a);
  }
  // A shipped scenario (configs/scenarios/NAME.json) with absolute paths, changed by `edit`.
  fs::path scenario(const std::string& name, const std::function<void(json&)>& edit) {
    json sc = readJson(kSource / "configs/scenarios" / (name + ".json"));
    for (const char* k : {"urdf", "nominal", "true"})
      sc["robot"][k] = (kSource / "configs/scenarios" / sc["robot"][k].get<std::string>()).lexically_normal().string();
    edit(sc);
    return write("scenario.json", sc);
  }
  fs::path write(const std::string& name, const json& j) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << j.dump(2);
    return p;
  }
  std::string common(const fs::path& config) const {
    return "--config " + config.string() + " --domain " + std::to_string(claim_.domain()) + " --dds cyclone --out " +
           (dir_ / "out").string();
  }
  // Exit 2, one line naming the file, the field and what was expected; no result file.
  void expectError(const Outcome& o, const fs::path& file, const std::string& pointer, const std::string& expected) {
    EXPECT_EQ(o.status, 2) << o.out;
    EXPECT_NE(o.out.find(file.string()), std::string::npos) << o.out;
    EXPECT_NE(o.out.find(pointer), std::string::npos) << "expected the field " << pointer << " in: " << o.out;
    EXPECT_NE(o.out.find(expected), std::string::npos) << "expected \"" << expected << "\" in: " << o.out;
    EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << o.out;
    for (const auto& e : fs::directory_iterator(dir_ / "out"))  // nothing written: the loaders run first
      EXPECT_EQ(e.path().string().find(".result.json"), std::string::npos) << e.path();
  }
  fs::path dir_;
  rhid::launch::DomainClaim claim_;
};

TEST_F(ConfigErrors, TheUnchangedCopiesLoad) {
  // The fixture itself: each process accepts its unchanged copy and then, alone on its domain,
  // reports its peers missing (exit 3) after the half second it is given.
  const Outcome w = run(SIM_WORLD_EXE, common(world([](json& j) { j["peer_timeout_s"] = 0.5; })) + " --clock lockstep");
  EXPECT_EQ(w.status, 3) << w.out;
  const Outcome h = run(HUB_EXE, common(hub([](json& j) { j["peer_timeout_s"] = 0.5; })));
  EXPECT_EQ(h.status, 3) << h.out;
  const Outcome a = run(ROBOT_AGENT_EXE, "--robot 1 " + common(agent([](json& j) { j["peer_timeout_s"] = 0.5; })));
  EXPECT_EQ(a.status, 3) << a.out;
}

TEST_F(ConfigErrors, WorldRobotNameTooLongForTheWire) {
  const fs::path f = world([](json& w) { w["robots"][0]["name"] = "robot_with_a_long_name"; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/0/name", "at most 18 characters");
}

TEST_F(ConfigErrors, WorldUnknownField) {
  const fs::path f = world([](json& w) { w["gravity"] = -9.81; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "gravity", "unknown field");
}

TEST_F(ConfigErrors, WorldCommandDelayOutOfRange) {
  const fs::path f = world([](json& w) { w["lockstep_command_delay_steps"] = 2; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/lockstep_command_delay_steps", "0 (a step applies");
}

TEST_F(ConfigErrors, WorldSolverWarmStartNotABoolean) {
  const fs::path f = world([](json& w) { w["solver_warm_start"] = 1; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/solver_warm_start", "true or false");
}

TEST_F(ConfigErrors, WorldMocapRateNotANumber) {
  const fs::path f = world([](json& w) { w["mocap"]["rate_hz"] = "fast"; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/mocap/rate_hz", "expected");
}

TEST_F(ConfigErrors, WorldMissingUrdf) {
  const fs::path f = world([](json& w) { w["robots"][1]["urdf"] = "/nonexistent/youbot.urdf"; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/1/urdf", "an existing file");
}

TEST_F(ConfigErrors, WorldPayloadInertiaNotPhysical) {
  const fs::path f = world([](json& w) {
    w["robots"][0]["payload"] = {{"link", "gripper_palm_link"}, {"mass", 0.1}, {"com", {0, 0, 0.05}},
                                 {"inertia", {-1e-4, 1e-4, 1e-4, 0, 0, 0}}};
  });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/0/payload/inertia", "a positive definite inertia");
}

TEST_F(ConfigErrors, MissingConfigFileIsNamed) {
  const fs::path f = dir_ / "nowhere.json";
  for (const std::string& exe : {std::string(SIM_WORLD_EXE), std::string(HUB_EXE)}) {
    const Outcome o = run(exe, common(f) + (exe == SIM_WORLD_EXE ? " --clock lockstep" : ""));
    EXPECT_EQ(o.status, 2) << o.out;
    EXPECT_NE(o.out.find(f.string()), std::string::npos) << o.out;
  }
  const Outcome a = run(ROBOT_AGENT_EXE, "--robot 1 " + common(f));
  EXPECT_EQ(a.status, 2) << a.out;
  EXPECT_NE(a.out.find(f.string()), std::string::npos) << a.out;
}

TEST_F(ConfigErrors, HubFrameNameTooLongForTheWire) {
  const fs::path f = hub([](json& h) { h["frames"][0]["name"] = std::string(32, 'f'); });
  expectError(run(HUB_EXE, common(f)), f, "/frames/0/name", "at most 31 characters");
}

// The hub adds "<robot>/gripper" itself; a configured frame of that name went out twice.
TEST_F(ConfigErrors, HubFrameNamedLikeAGripperFrame) {
  const fs::path f = hub([](json& h) { h["frames"][0]["name"] = "robot1/gripper"; });
  expectError(run(HUB_EXE, common(f)), f, "/frames/0/name", "a name other than \"robot1/gripper\", the frame the hub adds");
}

TEST_F(ConfigErrors, HubFrameOnABodyTheMocapDoesNotTrack) {
  const fs::path f = hub([](json& h) { h["frames"][0]["body"] = "cup"; });
  const Outcome o = run(HUB_EXE, common(f));
  expectError(o, f, "/frames/0/body", "a body the world's mocap tracks");
  EXPECT_NE(o.out.find("got the string \"cup\""), std::string::npos) << o.out;
}

TEST_F(ConfigErrors, HubSmoothingOutOfRange) {
  const fs::path f = hub([](json& h) { h["velocity_smoothing"] = 2.0; });
  expectError(run(HUB_EXE, common(f)), f, "/velocity_smoothing", "a weight in (0, 1]");
}

TEST_F(ConfigErrors, HubMissingRequiredField) {
  const fs::path f = hub([](json& h) { h.erase("bins_as_obstacles"); });
  expectError(run(HUB_EXE, common(f)), f, "bins_as_obstacles", "expected");
}

TEST_F(ConfigErrors, AgentTbgOrderBelowFive) {
  const fs::path f = agent([](json& a) { a["controller"]["tbg_order"] = 4; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/tbg_order", "an integer from 5 to 15");
}

TEST_F(ConfigErrors, AgentConflictThresholdOutsideZeroToOne) {
  for (const double bad : {1.0, -0.01}) {
    const fs::path f = agent([bad](json& a) { a["controller"]["conflict_threshold"] = bad; });
    expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/conflict_threshold",
                "a number in [0, 1)");
  }
}

TEST_F(ConfigErrors, AgentTbgOrderAboveFifteen) {
  const fs::path f = agent([](json& a) { a["controller"]["tbg_order"] = 20; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/tbg_order", "an integer from 5 to 15");
}

TEST_F(ConfigErrors, AgentJointLimitRampLongerThanTheBuffer) {
  const fs::path f = agent([](json& a) { a["controller"]["joint_limits"]["ramp"] = 0.3; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/joint_limits/ramp", "no longer than the buffer");
}

TEST_F(ConfigErrors, AgentTooManyControlPoints) {
  const fs::path f = agent([](json& a) {
    json& pts = a["controller"]["obstacles"]["control_points"];
    while (pts.size() < 9) {
      json p = pts[0];
      p["name"] = "extra_" + std::to_string(pts.size());
      pts.push_back(p);
    }
  });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/obstacles/control_points/8/name",
              "at most 8 control points");
}

TEST_F(ConfigErrors, AgentTaskAndMissionTogether) {
  const fs::path f = agent([](json& a) {
    a["task"] = positionTask(0.3);
  });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/task", "exactly one of");
}

// Targets out of the arm's reach: the youBot's end effector reaches heights of -0.087 to
// 0.727 m whatever the base does; a goal at 0.95 m is refused at load, not chased.
TEST_F(ConfigErrors, ScenarioGoalAboveTheReach) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["goal"]["position"][2] = 0.95; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f,
              "/goal/position", "unreachable height z = 0.950 m (the end effector reaches -0.087 to 0.727 m)");
}

TEST_F(ConfigErrors, ScenarioDisturbanceObserverGainAndFields) {
  const std::string out = " --out " + (dir_ / "out").string();
  fs::path f = scenario("exp1_a", [](json& sc) { sc["controller"]["disturbance_observer"] = {{"gain", 500}}; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + out), f, "/controller/disturbance_observer/gain",
              "a bandwidth in 1/s from 0.1 to 200");
  f = scenario("exp1_a", [](json& sc) { sc["controller"]["disturbance_observer"] = {{"gain", 20}, {"cutoff", 3}}; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + out), f, "/controller/disturbance_observer/cutoff",
              "unknown field");
  // The option and the field together: one of them would be ignored.
  f = scenario("exp1_a", [](json& sc) { sc["controller"]["disturbance_observer"] = {{"gain", 20}}; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --disturbance-observer 50" + out), f,
              "/controller/disturbance_observer", "is set already (20 1/s); give one of the two");
  // The option out of its range names itself.
  f = scenario("exp1_a", [](json&) {});
  for (const char* bad : {"0", "0.05", "-5", "201"}) {
    const Outcome o = run(SIM_WORLD_EXE, "--scenario " + f.string() + " --disturbance-observer " + bad + out);
    EXPECT_EQ(o.status, 2) << o.out;
    EXPECT_NE(o.out.find("--disturbance-observer: expected a bandwidth in 1/s from 0.1 to 200, got " +
                         std::string(bad)), std::string::npos) << o.out;
    EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << o.out;
  }
}

TEST_F(ConfigErrors, AgentTaskGoalAboveTheReach) {
  const fs::path f = agent([](json& a) {
    a.erase("mission");
    a["task"] = positionTask(0.95);
  });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/task/goal/position", "unreachable height z = 0.950 m");
}

TEST_F(ConfigErrors, AgentMissionTargetAboveTheReach) {
  // The shipped mission with robot 1's first target (the bar, 0.335 m up) raised by 1 m.
  const fs::path mission_src = kSource / "configs/missions/pick_and_place.json";
  json m = readJson(mission_src);
  for (auto& [id, robot] : m["robots"].items())
    robot["urdf"] = (mission_src.parent_path() / robot["urdf"].get<std::string>()).lexically_normal().string();
  m["robots"]["robot1"]["states"][0]["target"]["xyz"][2] = 1.045;
  const fs::path mission_file = write("mission.json", m);
  const fs::path f = agent([&](json& a) { a["mission"] = mission_file.string(); });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), mission_file, "/robots/robot1/states/0/target",
              "(state A) unreachable height z = 1.335 m");
}

// The measured pose is the end_effector link's (mocap, the plant's link, the agent's forward
// kinematics): a task on another frame would compare two different frames, so it is refused.
TEST_F(ConfigErrors, AgentOrientationFrameNotTheEndEffector) {
  const fs::path f = agent([](json& a) { a["controller"]["orientation"]["frame"] = "arm_link_5"; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/orientation/frame",
              "expected \"end_effector\" (the agent measures the end_effector link");
}

TEST_F(ConfigErrors, ScenarioPlantMeasurementOfAnotherFrame) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["controller"]["position"]["frame"] = "arm_link_5"; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f,
              "/controller/position/frame", "got \"arm_link_5\"");
  scenario("exp1_a", [](json& sc) {  // forward kinematics measures at the task's frame: accepted
    sc["controller"]["position"]["frame"] = "arm_link_5";
    sc["measurement"] = "forward_kinematics";
  });
  const Outcome o = run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string());
  EXPECT_NE(o.status, 2) << o.out;  // it loads and runs (its acceptance is another matter)
  EXPECT_EQ(o.out.find("/controller/position/frame"), std::string::npos) << o.out;
}

// Integers are range-checked before they are narrowed: 4294967297 is not 1, nor 4294967301 5.
TEST_F(ConfigErrors, WorldRobotIdThatWrapsAround) {
  const fs::path f = world([](json& w) { w["robots"][0]["id"] = 4294967297LL; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/0/id",
              "an integer from 1 to 999, got the number 4294967297");
}

TEST_F(ConfigErrors, AgentTbgOrderThatWrapsAround) {
  const fs::path f = agent([](json& a) { a["controller"]["tbg_order"] = 4294967301LL; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/tbg_order", "an integer from 5 to 15, got the number 4294967301");
}

TEST_F(ConfigErrors, WorldNegativeMocapSeed) {
  const fs::path f = world([](json& w) { w["mocap"]["seed"] = -1; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/mocap/seed", "an integer from 0 to 2147483647");
}

TEST_F(ConfigErrors, WorldObjectWithAZeroHalfExtent) {
  const fs::path f = world([](json& w) { w["objects"][0]["half_extents"] = {0.02, 0.0, 0.05}; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/objects/0/half_extents",
              "three half extents in m, each at least 1e-6 and at most 1000");
}

TEST_F(ConfigErrors, WorldBinWallThickerThanTheBin) {
  const fs::path f = world([](json& w) { w["bins"][0]["wall_thickness"] = 1.0; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/bins/0/outer_half_xy",
              "half sizes > wall_thickness");
}

TEST_F(ConfigErrors, WorldTimeoutBeyondTheLongestRun) {
  const fs::path f = world([](json& w) { w["agent_timeout_s"] = 1e300; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/agent_timeout_s", "at most 1e6");
}

TEST_F(ConfigErrors, AgentControlPointOnAnUnknownLink) {
  const fs::path f = agent([](json& a) { a["controller"]["obstacles"]["control_points"][0]["frame"] = "arm_link_9"; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/obstacles/control_points/0/frame",
              "expected a link of");
}

TEST_F(ConfigErrors, ScenarioDurationBeyondTheLongestRun) {
  // Before the bound, 1e300 s overflowed the step count to a negative one: no step ran, and
  // the zero-initialised errors passed the acceptance.
  const fs::path f = scenario("exp4_rhid", [](json& sc) { sc["duration"] = 1e300; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f, "/duration",
              "a time in seconds, at least 0.001 (one control step) and at most 1e6");
}

// Options: NaN and the infinities are refused (CLI11's own range checks let NaN through), and a
// scenario takes no option of a distributed run. Exit 2 and one line naming the option.
TEST_F(ConfigErrors, OptionsThatAreNotFiniteOrDoNotApply) {
  const fs::path w = world();
  for (const std::string value : {"nan", "inf", "1e300", "-1", "x"}) {
    const Outcome o = run(SIM_WORLD_EXE, common(w) + " --clock lockstep --duration " + value);
    EXPECT_EQ(o.status, 2) << value << ": " << o.out;
    EXPECT_NE(o.out.find("--duration"), std::string::npos) << value << ": " << o.out;
    EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << o.out;
  }
  // An underflow is named as one (it used to read as "not a finite number").
  const Outcome tiny = run(SIM_WORLD_EXE, common(w) + " --clock lockstep --duration 1e-400");
  EXPECT_EQ(tiny.status, 2) << tiny.out;
  EXPECT_NE(tiny.out.find("got 1e-400, which is too close to 0 for a double"), std::string::npos) << tiny.out;
  for (const std::string domain : {"0x10", "160.0", "231"}) {  // "0x10" ran on domain 16
    const Outcome d = run(SIM_WORLD_EXE, "--config " + w.string() + " --dds cyclone --out " + (dir_ / "out").string() +
                                             " --clock lockstep --domain " + domain);
    EXPECT_EQ(d.status, 2) << d.out;
    EXPECT_NE(d.out.find("--domain: expected a domain id, an integer from 0 to 230 in decimal digits, got \"" + domain),
              std::string::npos) << d.out;
  }
  const Outcome seed = run(SIM_WORLD_EXE, common(w) + " --clock lockstep --seed -5");
  EXPECT_EQ(seed.status, 2) << seed.out;
  EXPECT_NE(seed.out.find("--seed"), std::string::npos) << seed.out;
  const fs::path sc = kSource / "configs/scenarios/exp1_a.json";
  const Outcome both = run(SIM_WORLD_EXE, "--scenario " + sc.string() + " --duration 60 --out " + (dir_ / "out").string());
  EXPECT_EQ(both.status, 2) << both.out;
  EXPECT_NE(both.out.find("--duration"), std::string::npos) << both.out;
  // --timeout and --grace take 0 ("no limit", "at once") or a time of at least one step.
  for (const std::string option : {"--timeout-ready nan", "--grace nan", "--timeout inf", "--timeout-exit -1",
                                   "--timeout 1e-300", "--grace 0.0001"}) {
    const Outcome o = run(RHID_LAUNCH_EXE, w.string() + " --out " + (dir_ / "launch").string() + " " + option);
    EXPECT_EQ(o.status, 2) << option << ": " << o.out;
    EXPECT_NE(o.out.find(option.substr(0, option.find(' '))), std::string::npos) << option << ": " << o.out;
    EXPECT_FALSE(fs::exists(dir_ / "launch")) << option;
  }
}

// The launcher checks the agents' robots against the world's before it starts anything.
TEST_F(ConfigErrors, LaunchAgentsAndWorldRobotsDisagree) {
  auto launchFile = [&](const std::function<void(json&)>& edit) {
    json l = readJson(kExp5 / "launch_cyclone.json");
    for (const char* role : {"sim_world", "hub"}) l[role]["config"] = (kExp5 / l[role]["config"].get<std::string>()).string();
    for (json& a : l["agents"]) a["config"] = (kExp5 / a["config"].get<std::string>()).string();
    edit(l);
    return write("launch.json", l);
  };
  const std::string out = " --out " + (dir_ / "launch").string();
  const fs::path stranger = launchFile([](json& l) { l["agents"][1]["robot"] = 3; });
  expectError(run(RHID_LAUNCH_EXE, stranger.string() + out), stranger, "/agents/1/robot",
              "expected a robot of " + (kExp5 / "world.json").string() + " (1, 2), got the number 3");
  const fs::path missing = launchFile([](json& l) { l["agents"].erase(1); });
  expectError(run(RHID_LAUNCH_EXE, missing.string() + out), missing, "/agents",
              "an agent for every robot of " + (kExp5 / "world.json").string() + " (1, 2); robot 2 has none");
  EXPECT_FALSE(fs::exists(dir_ / "launch"));
}

TEST_F(ConfigErrors, HubRepeatedKey) {
  const fs::path f = dir_ / "hub.json";
  json h = readJson(kExp5 / "hub.json");
  h["world"] = world().string();
  std::string text = h.dump(2);
  text.insert(text.find('{') + 1, "\n  \"clock\": \"real_time\",");  // a second "clock"
  std::ofstream(f) << text;
  expectError(run(HUB_EXE, common(f)), f, "/clock", "appears twice");
}

TEST_F(ConfigErrors, AgentMalformedJsonGetsTheLine) {
  const fs::path f = dir_ / "agent.json";
  std::ofstream(f) << "{\n  \"clock\": \"lockstep\",\n  \"robot\": {\n}\n";
  const Outcome o = run(ROBOT_AGENT_EXE, "--robot 1 " + common(f));
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find(f.string() + ":"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("malformed JSON"), std::string::npos) << o.out;
}

}  // namespace

// A scenario's speed check: the arm joints' |qd| against their URDF speed and the base's
// motion through the mecanum wheels against theirs, reported in result.json and judged only
// when "joint_speed_limits" is true.
TEST_F(ConfigErrors, ScenarioSpeedLimitsAreMeasuredAndJudgedWhenAsked) {
  // Exp. 1 B asks for 3.1 m in 5 s: the base goes faster than its 10 rad/s wheels allow.
  const fs::path f = scenario("exp1_b", [](json& sc) { sc["acceptance"]["joint_speed_limits"] = true; });
  const fs::path out = dir_ / "out" / "b";
  const Outcome o = run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + out.string());
  EXPECT_EQ(o.status, 1) << o.out;
  const json r = readJson(out / "result.json");
  EXPECT_FALSE(r["passed"].get<bool>());
  bool found = false;
  for (const auto& c : r["checks"])
    if (c["name"] == "max_speed_ratio") {
      found = true;
      EXPECT_FALSE(c["passed"].get<bool>());
      EXPECT_GT(c["value"].get<double>(), 1.0);
    }
  EXPECT_TRUE(found) << r.dump(2);
  EXPECT_NE(o.out.find("max speed"), std::string::npos) << o.out;

  // The figure, recomputed from telemetry.csv with the youBot's numbers: arm joints 1.570796
  // rad/s; a mecanum wheel turns at (+-v_x' +-v_y' + (l + d) w) / r in the base frame, so the
  // fastest of the four at (|v_x'| + |v_y'| + (l + d) |w|) / r, l + d = 0.235 + 0.15 m,
  // r = 0.0475 m, against 10 rad/s.
  std::ifstream csv(out / "telemetry.csv");
  std::string line;
  std::getline(csv, line);
  std::map<std::string, int> column;
  for (std::size_t start = 0, index = 0; start <= line.size(); ++index) {
    const std::size_t end = std::min(line.find(',', start), line.size());
    column[line.substr(start, end - start)] = static_cast<int>(index);
    start = end + 1;
  }
  for (const char* c : {"q_yaw", "qd_x", "qd_y", "qd_yaw", "qd_1", "qd_2", "qd_3", "qd_4", "qd_5"})
    ASSERT_TRUE(column.count(c)) << c << " in " << line;
  double ratio = 0.0, wheel_ratio = 0.0;
  std::vector<double> v;
  while (std::getline(csv, line)) {
    v.clear();
    for (std::size_t start = 0; start <= line.size();) {
      const std::size_t end = std::min(line.find(',', start), line.size());
      v.push_back(std::stod(line.substr(start, end - start)));
      start = end + 1;
    }
    const double yaw = v[column["q_yaw"]], vx = v[column["qd_x"]], vy = v[column["qd_y"]], w = v[column["qd_yaw"]];
    const double bx = std::cos(yaw) * vx + std::sin(yaw) * vy, by = -std::sin(yaw) * vx + std::cos(yaw) * vy;
    const double wheel = (std::abs(bx) + std::abs(by) + 0.385 * std::abs(w)) / 0.0475 / 10.0;
    wheel_ratio = std::max(wheel_ratio, wheel);
    ratio = std::max(ratio, wheel);
    for (const char* j : {"qd_1", "qd_2", "qd_3", "qd_4", "qd_5"}) ratio = std::max(ratio, std::abs(v[column[j]]) / 1.570796);
  }
  EXPECT_NEAR(r["max_speed_ratio"].get<double>(), ratio, 3e-4 * ratio);  // telemetry.csv keeps 5 digits
  EXPECT_EQ(ratio, wheel_ratio) << "Exp. 1 B's fastest motion is the base's";
  EXPECT_EQ(r["max_speed_coordinate"].get<std::string>().rfind("wheel_", 0), 0u) << r.dump(2);
  EXPECT_NEAR(r["max_speed"].get<double>(), 10.0 * r["max_speed_ratio"].get<double>(), 1e-9);  // rad/s of that wheel

  // Exp. 4 stays well inside every limit: the same check passes.
  const fs::path g = scenario("exp4_rhid", [](json& sc) { sc["acceptance"]["joint_speed_limits"] = true; });
  const Outcome p = run(SIM_WORLD_EXE, "--scenario " + g.string() + " --out " + (dir_ / "out" / "d").string());
  EXPECT_EQ(p.status, 0) << p.out;
  EXPECT_LT(readJson(dir_ / "out" / "d" / "result.json")["max_speed_ratio"].get<double>(), 1.0);
}

TEST_F(ConfigErrors, ScenarioExp2KeepsToItsPathSpeedWithTheConflictTest) {
  // Exp. 2 as shipped (conflict_threshold 0.01): when the wrist's obstacle row enters, the
  // position level's direction along it is dropped, not driven through the 2-4 mm lever of arm
  // joint 5. The fastest motion is then the base's own path (the TBG's peak speed, 1.26x the
  // wheels' 10 rad/s measured), with no saturated step. Without the test (0) the run still
  // passes its acceptance but base yaw and arm joint 1 spin up (22.7x measured).
  const fs::path f = scenario("exp2", [](json&) {});
  const Outcome o = run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out" / "with").string());
  EXPECT_EQ(o.status, 0) << o.out;
  const json with = readJson(dir_ / "out" / "with" / "result.json");
  EXPECT_LT(with["max_speed_ratio"].get<double>(), 1.5) << with.dump(2);
  EXPECT_EQ(with["max_speed_coordinate"].get<std::string>().rfind("wheel_", 0), 0u) << with.dump(2);
  EXPECT_EQ(with["saturation_steps"].get<int>(), 0);
  EXPECT_GT(with["min_obstacle_distance_m"].get<double>(), 0.0);

  const fs::path g = scenario("exp2", [](json& sc) { sc["controller"]["conflict_threshold"] = 0.0; });
  const Outcome p = run(SIM_WORLD_EXE, "--scenario " + g.string() + " --out " + (dir_ / "out" / "without").string());
  EXPECT_EQ(p.status, 0) << p.out;
  const json without = readJson(dir_ / "out" / "without" / "result.json");
  EXPECT_GT(without["max_speed_ratio"].get<double>(), 10.0) << without.dump(2);
  EXPECT_GT(without["saturation_steps"].get<int>(), 0);
}

// A name too long for the file system (a filesystem_error once escaped as an internal error),
// and a directory where a file belongs.
TEST_F(ConfigErrors, WorldUrdfNameTooLongForTheFileSystem) {
  const fs::path f = world([](json& w) { w["robots"][0]["urdf"] = std::string(300, 'y') + ".urdf"; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/0/urdf", "an existing file");
}

TEST_F(ConfigErrors, HubWorldIsADirectory) {
  const fs::path f = hub([&](json& h) { h["world"] = dir_.string(); });
  expectError(run(HUB_EXE, common(f)), f, "/world", "an existing world file");
}

TEST_F(ConfigErrors, AConfigThatIsADirectoryIsNamed) {
  const Outcome o = run(SIM_WORLD_EXE, "--scenario " + dir_.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find(dir_.string() + ": expected a file, found a directory"), std::string::npos) << o.out;
  const Outcome h = run(HUB_EXE, common(dir_));
  EXPECT_EQ(h.status, 2) << h.out;
  EXPECT_NE(h.out.find(dir_.string() + ": expected a file, found a directory"), std::string::npos) << h.out;
}

// Finite but absurd values (a fuzzing pass found them simulated, ending in inf or NaN errors):
// a start outside the joint limits or 1e308 m away, a goal 1e308 m away, a gain of 1e308.
TEST_F(ConfigErrors, ScenarioStartOutsideTheJointLimits) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["robot"]["q0"][4] = -1.0; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f, "/robot/q0",
              "arm_joint_2 (q[4]) is -1 rad, outside its limits");
}

TEST_F(ConfigErrors, ScenarioGoalFarAway) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["goal"]["position"][0] = 1e308; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f,
              "/goal/position", "each within 1000 m of the origin");
}

TEST_F(ConfigErrors, ScenarioGainAboveTheBound) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["controller"]["position"]["k1"] = 1e308; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f,
              "/controller/position/k1", "a gain > 0 and at most 1e6");
}

TEST_F(ConfigErrors, WorldStartFarAway) {
  const fs::path f = world([](json& w) { w["robots"][0]["q0"][0] = 1e308; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/0/q0", "more than 1000 m from the origin");
}

TEST_F(ConfigErrors, WorldMocapLatencyAboveASecond) {
  const fs::path f = world([](json& w) { w["mocap"]["latency_s"] = 1e308; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/mocap/latency_s", "a latency of at most 1 s");
}

TEST_F(ConfigErrors, ParameterFileMassAndGearAbsurd) {
  json params = readJson(kSource / "configs/robots/youbot_true.json");
  params["links"]["base_link"]["mass"] = 1e308;
  const fs::path bad_mass = write("true_mass.json", params);
  const fs::path f = scenario("exp1_a", [&](json& sc) { sc["robot"]["true"] = bad_mass.string(); });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), bad_mass,
              "/links/base_link/mass", "at most 1000 kg");
  params = readJson(kSource / "configs/robots/youbot_true.json");
  params["joints"]["arm_joint_1"]["gear_ratio"] = 1e308;
  const fs::path bad_gear = write("true_gear.json", params);
  const fs::path g = scenario("exp1_a", [&](json& sc) { sc["robot"]["true"] = bad_gear.string(); });
  expectError(run(SIM_WORLD_EXE, "--scenario " + g.string() + " --out " + (dir_ / "out").string()), bad_gear,
              "/joints/arm_joint_1/gear_ratio", "at most 1e4");
}

TEST_F(ConfigErrors, ScenarioSpeedLimitsNotABoolean) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["acceptance"]["joint_speed_limits"] = 1; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f,
              "/acceptance/joint_speed_limits", "true or false");
}

// Finite but absurd sizes and thresholds (1e308 was simulated, or silently clamped, before).
TEST_F(ConfigErrors, AgentControlPointRadiusAndShellBeyondTheBound) {
  const fs::path f = agent([](json& a) { a["controller"]["obstacles"]["control_points"][0]["radius"] = 1e308; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/controller/obstacles/control_points/0/radius",
              "a length in m, >= 0 and at most 1000");
  const fs::path g = agent([](json& a) { a["controller"]["obstacles"]["d_M"] = 1e308; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(g)), g, "/controller/obstacles/d_M",
              "a length in m, at least 1e-6 and at most 1000");
  const fs::path h = agent([](json& a) { a["controller"]["obstacles"]["control_points"][0]["offset"] = {0, 1e308, 0}; });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(h)), h, "/controller/obstacles/control_points/0/offset",
              "each within [-1000, 1000]");
}

TEST_F(ConfigErrors, AgentTaskThresholdsBeyondWhatAnErrorCanBe) {
  const fs::path f = agent([](json& a) {
    a.erase("mission");
    a["task"] = positionTask(0.3);
    a["task"]["acceptance"]["final_position_error_m"] = 1e308;
  });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), f, "/task/acceptance/final_position_error_m",
              "a length in m, at least 1e-6 and at most 1000");
}

TEST_F(ConfigErrors, ScenarioThresholdsAndObstacleSizesBeyondTheBound) {
  const auto sim = [&](const fs::path& f) {
    return run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string());
  };
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["acceptance"]["final_orientation_error"] = 2.0; });
  expectError(sim(f), f, "/acceptance/final_orientation_error", "a threshold > 0 and at most 1");
  const fs::path g = scenario("exp1_a", [](json& sc) { sc["acceptance"]["settle_fraction"] = {0.8, 1e308}; });
  expectError(sim(g), g, "/acceptance/settle_fraction", "0 <= low <= high <= 1000");
  const fs::path h = scenario("exp2", [](json& sc) { sc["obstacles"][0]["radius"] = 1e308; });
  expectError(sim(h), h, "/obstacles/0/radius", "a length in m, at least 1e-6 and at most 1000");
}

TEST_F(ConfigErrors, HubRobotRadiusBeyondTheBound) {
  const fs::path f = hub([](json& h) { h["robots_as_obstacles"]["base_radius"] = 1e308; });
  expectError(run(HUB_EXE, common(f)), f, "/robots_as_obstacles/base_radius", "a length in m, at least 1e-6 and at most 1000");
}

// The opening was clamped to the fingers' travel without a word.
TEST_F(ConfigErrors, WorldGripperOpeningBeyondTheFingers) {
  const fs::path f = world([](json& w) { w["robots"][0]["gripper_opening"] = 0.5; });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/robots/0/gripper_opening",
              "an opening in m within [0, ");
}

// What the second fuzzing pass found accepted (2026-12-19).
TEST_F(ConfigErrors, JointLimitBufferWiderThanAJointNamesTheField) {
  const auto sim = [&](const fs::path& f) {
    return run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string());
  };
  // The hqp controller ran with it (and "passed"); rhid refused it without naming the file.
  for (const char* name : {"exp4_hqp", "exp2"}) {
    const fs::path f = scenario(name, [](json& sc) { sc["controller"]["joint_limits"]["buffer"] = 1.5; });
    expectError(sim(f), f, "/controller/joint_limits/buffer", "a joint-limit buffer below half of every arm joint's range");
  }
}

TEST_F(ConfigErrors, TimesAndRatesBelowOneStep) {
  const fs::path f = scenario("exp1_a", [](json& sc) { sc["t_f"] = 1e-300; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string()), f, "/t_f",
              "at least 0.001 (one control step)");
  const fs::path w = world([](json& j) { j["mocap"]["rate_hz"] = 1e-300; });
  expectError(run(SIM_WORLD_EXE, common(w) + " --clock lockstep"), w, "/mocap/rate_hz", "a rate of at least 1 Hz");
}

// Positive but vanishing values (1e-300 s timeouts, lengths and masses) were accepted.
TEST_F(ConfigErrors, VanishingTimesLengthsAndMassesAreRefused) {
  const fs::path t = world([](json& w) { w["agent_timeout_s"] = 1e-300; });
  expectError(run(SIM_WORLD_EXE, common(t) + " --clock lockstep"), t, "/agent_timeout_s",
              "a time in seconds, at least 0.001 (one control step) and at most 1e6");
  const fs::path l = hub([](json& h) { h["robots_as_obstacles"]["base_radius"] = 1e-300; });
  expectError(run(HUB_EXE, common(l)), l, "/robots_as_obstacles/base_radius", "a length in m, at least 1e-6 and at most 1000");
  const fs::path m = world([](json& w) { w["objects"][0]["mass"] = 1e-300; });
  expectError(run(SIM_WORLD_EXE, common(m) + " --clock lockstep"), m, "/objects/0/mass",
              "a mass in kg, at least 1e-4 and at most 1000");
  const fs::path p = world([](json& w) {
    w["robots"][0]["payload"] = {{"link", "gripper_palm_link"}, {"mass", 1e-300}, {"com", {0, 0, 0.05}},
                                 {"inertia", {1e-4, 1e-4, 1e-4, 0, 0, 0}}};
  });
  expectError(run(SIM_WORLD_EXE, common(p) + " --clock lockstep"), p, "/robots/0/payload/mass",
              "a mass of at least 1e-4 and at most 1000 kg");
  const Outcome o = run(SIM_WORLD_EXE, common(world()) + " --clock lockstep --duration 1e-300");
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find("--duration"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("0.001"), std::string::npos) << o.out;
}

// A description urdfdom cannot read is an error of the field that names it, with urdfdom's
// reason on the same line (its lines used to precede the error; a mass="nan" was dropped and
// the base simulated without its 22 kg).
TEST_F(ConfigErrors, ABrokenUrdfIsAnErrorOfTheFieldNamingIt) {
  std::ifstream in(kSource / "configs/robots/youbot.urdf");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("<mass value=\"22.0\"/>");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("<mass value=\"22.0\"/>").size(), "<mass value=\"nan\"/>");
  const fs::path urdf = dir_ / "youbot.urdf";
  std::ofstream(urdf) << text;
  const std::string reason = urdf.string() + ": not a valid URDF: Inertial: mass [nan] is not a float";
  const fs::path w = world([&](json& j) { j["robots"][1]["urdf"] = urdf.string(); });
  expectError(run(SIM_WORLD_EXE, common(w) + " --clock lockstep"), w, "/robots/1/urdf", reason);
  const fs::path a = agent([&](json& j) { j["robot"]["urdf"] = urdf.string(); });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(a)), a, "/robot/urdf", reason);
  const fs::path sc = scenario("exp1_a", [&](json& j) { j["robot"]["urdf"] = urdf.string(); });
  expectError(run(SIM_WORLD_EXE, "--scenario " + sc.string() + " --out " + (dir_ / "out").string()), sc, "/robot/urdf",
              reason);
}

// A payload on a link the robot does not have is an error of the payload's own field (it was
// reported as an error of the URDF field and of the parameter file); an error of the parameter
// file names that file, not the URDF field.
TEST_F(ConfigErrors, APayloadLinkAndAParameterErrorNameTheirOwnFields) {
  const json payload = {{"link", "no_such_link"}, {"mass", 0.1}, {"com", {0, 0, 0}}, {"inertia", {1e-4, 1e-4, 1e-4, 0, 0, 0}}};
  const fs::path w = world([&](json& j) { j["robots"][0]["payload"] = payload; });
  const Outcome wo = run(SIM_WORLD_EXE, common(w) + " --clock lockstep");
  expectError(wo, w, "/robots/0/payload/link", "the name of a link of");
  EXPECT_EQ(wo.out.find("/urdf"), std::string::npos) << wo.out;
  const fs::path sc = scenario("exp1_a", [&](json& j) { j["robot"]["payload"] = payload; });
  const Outcome so = run(SIM_WORLD_EXE, "--scenario " + sc.string() + " --out " + (dir_ / "out").string());
  expectError(so, sc, "/robot/payload/link", "the name of a link of");
  EXPECT_EQ(so.out.find("/urdf"), std::string::npos) << so.out;

  json params = readJson(kSource / "configs/robots/youbot_true.json");
  params["links"]["arm_link_9"] = params["links"].begin().value();
  const fs::path pf = write("params.json", params);
  const fs::path w2 = world([&](json& j) { j["robots"][0]["parameters"] = pf.string(); });
  const Outcome po = run(SIM_WORLD_EXE, common(w2) + " --clock lockstep");
  EXPECT_EQ(po.status, 2) << po.out;
  EXPECT_NE(po.out.find(pf.string() + ": /links/arm_link_9: no link named"), std::string::npos) << po.out;
  EXPECT_EQ(po.out.find("/robots/0/urdf"), std::string::npos) << po.out;
}

// Found by fuzzing (2026-12-23), each accepted before: a file nested 100 000 deep (78 s and
// 10 GB before an error), a world obstacle that takes a robot's mocap body name, a scenario
// whose hierarchy lacks the goal's task, a scenario without a name, a ready descriptor that is
// not open, a run folder that is a file.
TEST_F(ConfigErrors, FuzzedInputsGetOneLineEach) {
  {
    std::string deep = R"({"name": "x", "zz": )";
    for (int i = 0; i < 100000; ++i) deep += '[';
    for (int i = 0; i < 100000; ++i) deep += ']';
    deep += "}\n";
    const fs::path f = dir_ / "deep.json";
    std::ofstream(f) << deep;
    const Outcome o = run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string());
    EXPECT_EQ(o.status, 2) << o.out;
    EXPECT_NE(o.out.find(f.string() + ":1: expected JSON nested at most 64 levels deep"), std::string::npos) << o.out;
    EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << o.out;
  }
  // A NUL in a string value: the message showed the value cut at it, with no closing quote.
  const fs::path nul = scenario("exp1_a", [](json& sc) { sc["name"] = std::string("exp\0xx", 6); });
  expectError(run(SIM_WORLD_EXE, "--scenario " + nul.string() + " --out " + (dir_ / "out").string()), nul, "/name",
              "got the string \"exp\\u0000xx\"");
  const fs::path w = world([](json& j) { j["obstacles"][0]["name"] = "robot1/base"; });
  expectError(run(SIM_WORLD_EXE, common(w) + " --clock lockstep"), w, "/obstacles/0/name", "a name without '/'");
  // Bodies that overlap at the start (an obstacle on the robot ran to errors of 1e27 m).
  const fs::path on = scenario("exp2", [](json& sc) { sc["obstacles"][1]["center"] = {0.0, 0.0, 0.5}; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + on.string() + " --out " + (dir_ / "out").string()), on, "/obstacles/1",
              "an obstacle clear of the robot at the start (its base_link overlaps by");
  const fs::path two = world([](json& j) { j["robots"][1]["q0"] = j["robots"][0]["q0"]; });
  expectError(run(SIM_WORLD_EXE, common(two) + " --clock lockstep"), two, "/robots/1/q0",
              "a start clear of robot \"robot1\" (its ");
  const fs::path wall = world([](json& j) { j["robots"][0]["q0"][0] = 0.0; });
  expectError(run(SIM_WORLD_EXE, common(wall) + " --clock lockstep"), wall, "/obstacles/0",
              "an obstacle clear of robot \"robot1\" at the start (its ");
  const std::string out = " --out " + (dir_ / "out").string();
  const fs::path h = scenario("exp1_a", [](json& sc) { sc["controller"]["hierarchy"] = {"joint_limits", "orientation"}; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + h.string() + out), h, "/controller/hierarchy", "a hierarchy with \"position\"");
  const fs::path o = scenario("exp1_a", [](json& sc) { sc["controller"]["hierarchy"] = {"joint_limits", "position"}; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + o.string() + out), o, "/controller/hierarchy", "a hierarchy with \"orientation\"");
  const fs::path n = scenario("exp1_a", [](json& sc) { sc["name"] = ""; });
  expectError(run(SIM_WORLD_EXE, "--scenario " + n.string() + out), n, "/name", "a non-empty name");
  const Outcome fd = run(SIM_WORLD_EXE, common(world()) + " --clock lockstep --ready-fd 99");
  EXPECT_EQ(fd.status, 2) << fd.out;
  EXPECT_NE(fd.out.find("--ready-fd"), std::string::npos) << fd.out;
  EXPECT_NE(fd.out.find("99 is not open"), std::string::npos) << fd.out;
  const fs::path file = dir_ / "a_file";
  std::ofstream(file) << "x\n";
  const Outcome of = run(SIM_WORLD_EXE, "--scenario " + (kSource / "configs/scenarios/exp1_a.json").string() + " --out " + file.string());
  EXPECT_EQ(of.status, 2) << of.out;
  EXPECT_NE(of.out.find("--out " + file.string() + ": expected a directory"), std::string::npos) << of.out;
  EXPECT_EQ(of.out.find("internal error"), std::string::npos) << of.out;
  EXPECT_EQ(std::count(of.out.begin(), of.out.end(), '\n'), 1) << of.out;
}

// The agent's reach check models its own robot from its config (urdf and parameters), not
// from the parameter file beside the mission's URDF; the other robots, with theirs.
TEST_F(ConfigErrors, AgentReachCheckUsesItsOwnModel) {
  fs::create_directories(dir_ / "lone");
  fs::copy_file(kSource / "configs/robots/youbot.urdf", dir_ / "lone/youbot.urdf");  // no parameters beside it
  const fs::path mission_file = kExp5 / readJson(kExp5 / "agent_robot1.json")["mission"].get<std::string>();
  json m = readJson(mission_file);
  m.erase("$schema");
  m["robots"]["robot1"]["urdf"] = (dir_ / "lone/youbot.urdf").string();
  m["robots"]["robot2"]["urdf"] = (kSource / "configs/robots/youbot.urdf").string();
  const fs::path mf = write("mission.json", m);
  // robot1's own config loads; alone on its domain it then reports its peers missing (exit 3).
  const fs::path own = agent([&](json& a) {
    a["mission"] = mf.string();
    a["peer_timeout_s"] = 0.5;
  });
  const Outcome o = run(ROBOT_AGENT_EXE, "--robot 1 " + common(own));
  EXPECT_EQ(o.status, 3) << o.out;
  // robot2 checks robot1's plan with the nominal model beside robot1's URDF, and finds none.
  const fs::path other = agent([&](json& a) {
    a["mission"] = mf.string();
    a["peer_timeout_s"] = 0.5;
  });
  const Outcome p = run(ROBOT_AGENT_EXE, "--robot 2 " + common(other));
  EXPECT_EQ(p.status, 2) << p.out;
  EXPECT_NE(p.out.find(mf.string() + ": /robots/robot1/urdf"), std::string::npos) << p.out;
}

// Names that telemetry and logs tell apart: empty or repeated ones were accepted.
TEST_F(ConfigErrors, ObstacleAndControlPointNamesAreNonEmptyAndUnique) {
  const auto sim = [&](const fs::path& f) {
    return run(SIM_WORLD_EXE, "--scenario " + f.string() + " --out " + (dir_ / "out").string());
  };
  const fs::path f = scenario("exp2", [](json& sc) { sc["obstacles"][1]["name"] = sc["obstacles"][0]["name"]; });
  expectError(sim(f), f, "/obstacles/1/name", "a name used once among the scenario's obstacles");
  const fs::path g = scenario("exp2", [](json& sc) { sc["obstacles"][0]["name"] = ""; });
  expectError(sim(g), g, "/obstacles/0/name", "a non-empty name");
  const fs::path h = agent([](json& a) {
    auto& points = a["controller"]["obstacles"]["control_points"];
    points[1]["name"] = points[0]["name"];
  });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(h)), h, "/controller/obstacles/control_points/1/name",
              "a name used once among the control points");
  const fs::path k = scenario("exp2", [](json& sc) { sc["controller"]["obstacles"]["control_points"][0]["name"] = ""; });
  expectError(sim(k), k, "/controller/obstacles/control_points/0/name", "a non-empty name");
}

// A mission start state outside the joint limits is one error line naming the field (a warning
// of the feasibility check came first).
TEST_F(ConfigErrors, AgentMissionStartOutsideTheLimitsIsOneLine) {
  const fs::path mission_file = kExp5 / readJson(kExp5 / "agent_robot1.json")["mission"].get<std::string>();
  json m = readJson(mission_file);
  m.erase("$schema");
  for (auto& [id, r] : m["robots"].items()) r["urdf"] = (kSource / "configs/robots/youbot.urdf").string();
  m["robots"]["robot1"]["start"]["q"][4] = 5.0;  // arm_joint_2, range [0, 2.705]
  const fs::path mf = write("mission.json", m);
  const fs::path a = agent([&](json& j) { j["mission"] = mf.string(); });
  const Outcome o = run(ROBOT_AGENT_EXE, "--robot 1 " + common(a));
  EXPECT_EQ(o.status, 2) << o.out;
  EXPECT_NE(o.out.find(mf.string() + ": /robots/robot1/start/q/4: expected arm_joint_2 within"), std::string::npos) << o.out;
  EXPECT_EQ(std::count(o.out.begin(), o.out.end(), '\n'), 1) << o.out;
}

// Two names that differ after a NUL arrive as one on the wire (DDS strings end at the NUL).
TEST_F(ConfigErrors, ANameWithAControlCharacter) {
  const fs::path f = world([](json& w) { w["obstacles"][0]["name"] = std::string("post\0a", 6); });
  expectError(run(SIM_WORLD_EXE, common(f) + " --clock lockstep"), f, "/obstacles/0/name",
              "a string without control characters");
}


// A 100 000-character name was echoed whole in the one-line message.
TEST_F(ConfigErrors, AVeryLongUnknownNameIsShortenedInTheMessage) {
  const fs::path f = agent([](json& a) {
    a["controller"]["obstacles"]["control_points"][0]["frame"] = std::string(100000, 'x');
  });
  const Outcome o = run(ROBOT_AGENT_EXE, "--robot 1 " + common(f));
  expectError(o, f, "/controller/obstacles/control_points/0/frame", "(100000 characters)");
  EXPECT_LT(o.out.size(), 4000u) << o.out.size();
}

// The mission's feasibility check loads each robot with the nominal parameters beside its
// URDF: without that file the error named only the missing file.
TEST_F(ConfigErrors, AgentMissionRobotWithoutNominalParametersNamesTheMission) {
  const fs::path mission_src = kSource / "configs/missions/pick_and_place.json";
  json m = readJson(mission_src);
  for (auto& [id, robot] : m["robots"].items())
    robot["urdf"] = (mission_src.parent_path() / robot["urdf"].get<std::string>()).lexically_normal().string();
  fs::create_directories(dir_ / "lone");
  fs::copy_file(m["robots"]["robot2"]["urdf"].get<std::string>(), dir_ / "lone/youbot.urdf");
  m["robots"]["robot2"]["urdf"] = (dir_ / "lone/youbot.urdf").string();
  const fs::path mission_file = write("mission.json", m);
  const fs::path f = agent([&](json& a) { a["mission"] = mission_file.string(); });
  expectError(run(ROBOT_AGENT_EXE, "--robot 1 " + common(f)), mission_file, "/robots/robot2/urdf",
              "expected a robot model the check can load with the nominal parameters beside it");
}

TEST_F(ConfigErrors, ObjectsAndBinsThatStartInsideAnotherBody) {
  // The shipped bar stands on the table (distance 0) and loads (TheUnchangedCopiesLoad); 20 mm
  // lower it starts inside the table.
  const fs::path table = world([](json& j) { j["objects"][0]["pose"]["position"][2] = 0.27; });
  expectError(run(SIM_WORLD_EXE, common(table) + " --clock lockstep"), table, "/objects/0/pose",
              "an object clear of obstacle \"table\" at the start (it is 20.00 mm into it;");
  const fs::path floor = world([](json& j) { j["objects"][0]["pose"]["position"] = {-1.5, 1.0, 0.05}; });
  expectError(run(SIM_WORLD_EXE, common(floor) + " --clock lockstep"), floor, "/objects/0/pose",
              "an object clear of the floor at the start (it is 20.00 mm into it;");
  // Far under the floor, more than the 10 mm the other checks look within: still under it.
  const fs::path deep = world([](json& j) { j["objects"][0]["pose"]["position"] = {-1.5, 1.0, -3.0}; });
  expectError(run(SIM_WORLD_EXE, common(deep) + " --clock lockstep"), deep, "/objects/0/pose",
              "an object clear of the floor at the start (it is 3070.00 mm into it;");
  const fs::path robot = world([](json& j) { j["objects"][0]["pose"]["position"] = {-2.0, 0.4, 0.12}; });
  expectError(run(SIM_WORLD_EXE, common(robot) + " --clock lockstep"), robot, "/objects/0/pose",
              "an object clear of robot \"robot1\" at the start (it is ");
  const fs::path bin = world([](json& j) {
    j["objects"][0]["pose"]["position"] = {1.3, 0.8, 0.075};  // its bottom 5 mm into the 10 mm floor plate
  });
  expectError(run(SIM_WORLD_EXE, common(bin) + " --clock lockstep"), bin, "/objects/0/pose",
              "an object clear of bin \"bin\" at the start (it is 5.00 mm into it;");
  const fs::path two = world([](json& j) {
    json second = j["objects"][0];
    second["name"] = "bar2";
    second["pose"]["position"][0] = -0.995;  // 15 mm into the first (both 20 mm wide)
    j["objects"].push_back(second);
  });
  expectError(run(SIM_WORLD_EXE, common(two) + " --clock lockstep"), two, "/objects/1/pose",
              "an object clear of object \"bar\" at the start (it is 15.00 mm into it;");
  const fs::path on_robot = world([](json& j) { j["bins"][0]["pose"]["position"] = {2.0, -0.4, 0.0}; });
  expectError(run(SIM_WORLD_EXE, common(on_robot) + " --clock lockstep"), on_robot, "/bins/0/pose",
              "a bin clear of robot \"robot2\" at the start (its ");
  // Within the 1 mm allowed for the rounding of a resting pose (0.5 mm into the table): loads.
  // Last: it gets past the loaders and writes its result file.
  const fs::path rounding = world([](json& j) {
    j["objects"][0]["pose"]["position"][2] = 0.2895;
    j["peer_timeout_s"] = 0.3;
  });
  const Outcome loads = run(SIM_WORLD_EXE, common(rounding) + " --clock lockstep");
  EXPECT_EQ(loads.status, 3) << loads.out;  // its peers are missing
}
