// The paper's Exp. 5 end to end: rhid_launch runs the shipped launch configs (sim_world, hub and
// two robot agents as processes, lockstep clock) on a domain of the test's own. Asserted, with
// numbers: every motion state of both robots settles by its t_d (|e_p| < 1 cm, |e_xi| < 0.02, the
// runner's tolerances) and ends with |e_p| <= 2 mm; the bar ends inside the bin; no robot touches
// an obstacle (the bin included); the robots never touch each other. Once with every process on
// Cyclone DDS, once with sim_world and robot1 on Fast DDS and the hub and robot2 on Cyclone DDS.
// And determinism with two robots: the first 43 s twice (through robot2's guards on robot1's
// status at 37 s and 41 s) give identical telemetry.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <csignal>

#include "loop_allocations.hpp"
#include "process_harness.hpp"
#include "read_files.hpp"
#include "rhid/launch/process.hpp"

namespace rhid::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kExp5 = fs::path(RHID_SOURCE_DIR) / "configs/distributed/exp5";

json readJson(const fs::path& p) { return readJsonOrNull(p); }

void checkRun(const std::string& config, const std::string& tag) {
  ProcessHarness h;
  const fs::path out = h.dir() / tag;
  // With the heap-allocation probe preloaded: the processes count their loops' allocations.
  auto& l = h.start({"rhid_launch_" + tag,
                     {RHID_LAUNCH_EXE, (kExp5 / config).string(), "--out", out.string(), "--domain",
                      std::to_string(h.domain()), "--grace", "3"},
                     {{"LD_PRELOAD", preloadWithProbe(RHID_ALLOC_PROBE)}}});
  const auto e = l.waitExit(900s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited && e->code == 0) << l.diagnostics();
  // 74 s at 1 kHz, grasps and the hand-over included: no heap allocation of the project's own in
  // the loops once warm (what Bullet allocates as new contact pairs appear is counted apart).
  for (const char* p : {"sim_world", "robot_agent_1", "robot_agent_2"})
    expectNoLoopAllocations(out / (std::string(p) + ".result.json"), tag, 70000);
  expectNoLoopAllocations(out / "hub.result.json", tag, 8000);

  // Every state of both robots.
  const json mission = readJson(fs::path(RHID_SOURCE_DIR) / "configs/missions/pick_and_place.json");
  ASSERT_TRUE(mission.is_object());
  for (int id : {1, 2}) {
    const json r = readJson(out / ("robot_agent_" + std::to_string(id) + ".result.json"));
    ASSERT_TRUE(r.is_object()) << l.diagnostics();
    const json& planned = mission["robots"]["robot" + std::to_string(id)]["states"];
    ASSERT_EQ(r["states"].size(), planned.size()) << r.dump();
    for (const json& s : r["states"]) {
      const std::string name = s["name"];
      EXPECT_TRUE(s["passed"].get<bool>()) << "robot" << id << " " << name << ": " << s.dump();
      if (!s["motion"].get<bool>()) continue;
      ASSERT_TRUE(s["settle_time"].is_number()) << "robot" << id << " " << name << " never settled: " << s.dump();
      const double settle = s["settle_time"], t_d = s["t_d"], ep = s["position_error"], eo = s["orientation_error"];
      EXPECT_LE(settle, t_d) << "robot" << id << " " << name;
      EXPECT_LE(ep, 0.002) << "robot" << id << " " << name;
      EXPECT_LE(eo, 0.02) << "robot" << id << " " << name;
      std::printf("[%s] robot%d %-3s t_d %5.1f s  settled %6.3f s  |e_p| %.2e m  |e_xi| %.2e\n", tag.c_str(), id,
                  name.c_str(), t_d, settle, ep, eo);
    }
  }

  // The bar in the bin, no contact.
  const json sim = readJson(out / "sim_world.result.json");
  ASSERT_TRUE(sim.is_object()) << l.diagnostics();
  const json world = readJson(kExp5 / "world.json");
  const json& bin = world["bins"][0];
  const double bx = bin["pose"]["position"][0], by = bin["pose"]["position"][1];
  const double hx = bin["outer_half_xy"][0], hy = bin["outer_half_xy"][1], height = bin["height"];
  const json& bar = sim["objects"][0];
  ASSERT_EQ(bar["name"], "bar");
  const double x = bar["position"][0], y = bar["position"][1], z = bar["position"][2];
  EXPECT_LT(std::abs(x - bx), hx) << "bar at x " << x;
  EXPECT_LT(std::abs(y - by), hy) << "bar at y " << y;
  EXPECT_LT(z, height) << "bar at z " << z;
  for (const json& r : sim["robots"]) {
    EXPECT_EQ(r["obstacle_contact_steps"], 0) << r.dump();
    EXPECT_GT(r["min_obstacle_distance_m"].get<double>(), 0.0) << r.dump();
    EXPECT_FALSE(r["held"].get<bool>()) << r.dump();
  }
  EXPECT_GT(sim["min_robot_robot_distance_m"].get<double>(), 0.0);
  std::printf("[%s] bar at (%.3f, %.3f, %.3f) m (bin at %.2f, %.2f); min obstacle distance %.3f / %.3f m; "
              "robot to robot %.3f m; lockstep x%.2f\n",
              tag.c_str(), x, y, z, bx, by, sim["robots"][0]["min_obstacle_distance_m"].get<double>(),
              sim["robots"][1]["min_obstacle_distance_m"].get<double>(),
              sim["min_robot_robot_distance_m"].get<double>(), sim["real_time_factor"].get<double>());
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(DistributedExp5, PickHandOverAndBinOnCycloneDds) { checkRun("launch_cyclone.json", "cyclone"); }

TEST(DistributedExp5, PickHandOverAndBinAcrossVendors) { checkRun("launch_fast_cyclone.json", "fast_cyclone"); }


TEST(DistributedExp5, TwoLockstepRunsAreIdenticalThroughThePeerGuards) {
  ProcessHarness h;
  json run = readJson(kExp5 / "launch_cyclone.json");
  ASSERT_TRUE(run.is_object());
  run["duration"] = 43.0;
  run["domain"] = h.domain();
  for (const char* role : {"sim_world", "hub"}) run[role]["config"] = (kExp5 / run[role]["config"].get<std::string>()).string();
  for (json& a : run["agents"]) a["config"] = (kExp5 / a["config"].get<std::string>()).string();
  std::ofstream(h.dir() / "run.json") << run.dump(2);
  for (const char* tag : {"first", "second"}) {
    auto& l = h.start({std::string("rhid_launch_") + tag,
                       {RHID_LAUNCH_EXE, (h.dir() / "run.json").string(), "--out", (h.dir() / tag).string(), "--grace", "3"}});
    const auto e = l.waitExit(600s);
    // The run ends mid-mission: the agents do not pass, the launcher exits 1.
    ASSERT_TRUE(e.has_value() && e->exited && e->code == 1) << l.diagnostics();
  }
  for (const char* file : {"robot_agent_1.csv", "robot_agent_2.csv", "sim_world.csv"}) {
    const std::string a = readFile(h.dir() / "first" / file), b = readFile(h.dir() / "second" / file);
    ASSERT_GT(a.size(), 10000U) << file;
    EXPECT_TRUE(a == b) << file << " differs between two lockstep runs with the same seed and vendors";
  }
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// The robots (1, 2) whose agent's log in `out` contains every one of `needles`; all the logs,
// for the failure message.
std::vector<int> agentsSaying(const fs::path& out, const std::vector<std::string>& needles, std::string& logs) {
  std::vector<int> said;
  for (int id : {1, 2}) {
    const std::string log = readFile(out / ("robot_agent_" + std::to_string(id) + ".log"));
    logs += log;
    if (std::all_of(needles.begin(), needles.end(), [&](const std::string& n) { return log.find(n) != std::string::npos; }))
      said.push_back(id);
  }
  return said;
}

// The shipped Exp. 5 run (Cyclone DDS, `duration` s) with its hub, mission and agent files
// copied into dir with absolute paths, after edit(hub, mission, agent) for each agent. Returns
// the run file.
fs::path editedExp5(const fs::path& dir, int domain, double duration,
                    const std::function<void(json& hub, json& mission, json& agent)>& edit) {
  const fs::path missions = fs::path(RHID_SOURCE_DIR) / "configs/missions";
  json run = readJson(kExp5 / "launch_cyclone.json"), hub = readJson(kExp5 / "hub.json"),
       mission = readJson(missions / "pick_and_place.json");
  run["duration"] = duration;
  run["domain"] = domain;
  run["sim_world"]["config"] = (kExp5 / "world.json").string();
  hub["world"] = (kExp5 / "world.json").string();
  for (auto& [id, robot] : mission["robots"].items())
    robot["urdf"] = (missions / robot["urdf"].get<std::string>()).lexically_normal().string();
  std::vector<json> agents;
  for (json& a : run["agents"]) {
    json agent = readJson(kExp5 / a["config"].get<std::string>());
    for (const char* key : {"urdf", "parameters"})
      agent["robot"][key] = (kExp5 / agent["robot"][key].get<std::string>()).lexically_normal().string();
    agent["mission"] = (dir / "mission.json").string();
    edit(hub, mission, agent);
    const fs::path file = dir / a["config"].get<std::string>();
    std::ofstream(file) << agent.dump(2);
    a["config"] = file.string();
  }
  std::ofstream(dir / "hub.json") << hub.dump(2);
  run["hub"]["config"] = (dir / "hub.json").string();
  std::ofstream(dir / "mission.json") << mission.dump(2);
  std::ofstream(dir / "run.json") << run.dump(2);
  return dir / "run.json";
}

// A fixed frame of the mission that the hub puts elsewhere: the mission's checks used the
// mission's pose, the run the hub's. An agent stops at its first step with the frame, naming
// the mission file, the frame and both poses; the launcher fails the run.
TEST(DistributedExp5, AFixedFrameTheHubPutsElsewhereIsAnError) {
  ProcessHarness h;
  const fs::path run = editedExp5(h.dir(), h.domain(), 5.0, [](json&, json& mission, json&) {
    mission["frames"]["meeting_point"]["pose"]["xyz"] = {0.0, 0.0, 0.40};  // the hub has 0.38
    mission["frames"]["meeting_point"]["pose"]["rpy"] = {0.1, -0.2, -0.5};  // the hub has none
  });
  auto& l = h.start({"rhid_launch_fixed", {RHID_LAUNCH_EXE, run.string(), "--out", (h.dir() / "out").string(), "--grace", "3"}});
  const auto e = l.waitExit(120s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited && e->code != 0) << l.diagnostics();
  // The first agent to fail stops the run (the launcher's default teardown), so the other may
  // be stopped before its own first step with the frame: one of them, at least, says it.
  std::string logs;
  const std::vector<int> said = agentsSaying(
      h.dir() / "out",
      {(h.dir() / "mission.json").string() + ": /frames/meeting_point/pose: the fixed frame \"meeting_point\" is at "
       "xyz (0, 0, 0.4) rpy (0.1, -0.2, -0.5) in the mission, but the hub publishes it at xyz (0, 0, 0.38) rpy (0, 0, 0)"},
      logs);
  EXPECT_FALSE(said.empty()) << logs;
  for (int id : said) {
    const json r = readJson(h.dir() / "out" / ("robot_agent_" + std::to_string(id) + ".result.json"));
    ASSERT_TRUE(r.is_object()) << l.diagnostics();
    EXPECT_EQ(r["error"], "mission and hub disagree on fixed frame meeting_point") << r.dump(2);
  }
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// A mission frame the hub does not publish: the agents' wait for it times out naming it (it
// used to say only "the hub's data for mocap frame N").
TEST(DistributedExp5, AMissionFrameTheHubDoesNotPublishIsNamed) {
  ProcessHarness h;
  const fs::path run = editedExp5(h.dir(), h.domain(), 8.0, [](json& hub, json&, json& agent) {
    json kept = json::array();
    for (const json& f : hub["frames"])
      if (f["name"] != "meeting_point") kept.push_back(f);
    hub["frames"] = kept;
    agent["peer_timeout_s"] = 3.0;
  });
  auto& l = h.start({"rhid_launch_frame", {RHID_LAUNCH_EXE, run.string(), "--out", (h.dir() / "out").string(), "--grace", "3"}});
  const auto e = l.waitExit(120s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited && e->code != 0) << l.diagnostics();
  // Both time out at the same step; the first stops the run, so one of them, at least, says it.
  std::string logs;
  EXPECT_FALSE(agentsSaying(h.dir() / "out",
                            {"inputs missing after 3 s (the hub's data for mocap frame",
                             "the mission's target frames \"meeting_point\" (never received); does the hub's config "
                             "publish them?"},
                            logs)
                   .empty())
      << logs;
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// The pid of the robot_agent started with --robot `id` among the launcher's children.
pid_t agentPid(pid_t launcher, int id) {
  for (const auto& p : launch::descendantsOf(launcher, launch::listProcesses())) {
    if (p.comm != "robot_agent") continue;
    const std::string cmdline = launch::readProcFile("/proc/" + std::to_string(p.pid) + "/cmdline").value_or("");
    if (cmdline.find(std::string("--robot") + '\0' + std::to_string(id) + '\0') != std::string::npos) return p.pid;
  }
  return 0;
}

TEST(DistributedExp5, AKilledAgentLeavesTheOtherRobotOnItsSchedule) {
  ProcessHarness h;
  json run = readJson(kExp5 / "launch_cyclone.json");
  ASSERT_TRUE(run.is_object());
  run["duration"] = 16.0;  // robot2 is in F (0-22 s, no guards) the whole time
  run["domain"] = h.domain();
  run["agent_failure"] = "continue";
  for (const char* role : {"sim_world", "hub"}) run[role]["config"] = (kExp5 / run[role]["config"].get<std::string>()).string();
  for (json& a : run["agents"]) a["config"] = (kExp5 / a["config"].get<std::string>()).string();
  std::ofstream(h.dir() / "run.json") << run.dump(2);
  auto& l = h.start({"rhid_launch_kill", {RHID_LAUNCH_EXE, (h.dir() / "run.json").string(), "--out", (h.dir() / "out").string(), "--grace", "3"}});
  ASSERT_TRUE(l.waitForOutput("robot 1: A", 120s)) << l.diagnostics();
  const pid_t agent1 = agentPid(l.pid(), 1);
  ASSERT_GT(agent1, 0) << ProcessHarness::describe({l.pid()});
  ASSERT_EQ(::kill(agent1, SIGKILL), 0);
  const auto e = l.waitExit(600s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited && e->code == 1) << l.diagnostics();  // the run fails, naming the dead agent
  const std::string said = l.stdoutText() + l.stderrText();
  EXPECT_NE(said.find("robot_agent_1 killed by signal SIGKILL"), std::string::npos) << said;
  // sim_world held robot 1 and went on to the end; robot 2 was not held.
  const json sim = readJson(h.dir() / "out" / "sim_world.result.json");
  ASSERT_TRUE(sim.is_object()) << l.diagnostics();
  EXPECT_EQ(sim["steps"], 16000);
  EXPECT_TRUE(sim["robots"][0]["held"].get<bool>()) << sim.dump(2);
  EXPECT_FALSE(sim["robots"][1]["held"].get<bool>()) << sim.dump(2);
  // robot 2's agent named the dead peer, did not give up waiting for it, and computed every step.
  const json r2 = readJson(h.dir() / "out" / "robot_agent_2.result.json");
  ASSERT_TRUE(r2.is_object()) << l.diagnostics();
  EXPECT_FALSE(r2.contains("error")) << r2.dump(2);
  EXPECT_EQ(r2["steps_computed"], 16001) << r2.dump(2);
  const std::string log2 = readFile(h.dir() / "out" / "robot_agent_2.log");
  EXPECT_NE(log2.find("robot_agent of robot 1 is gone"), std::string::npos) << log2;
  std::printf("robot_agent_1 killed; sim_world held robot 1 from step %lld; robot 2 computed %lld steps\n",
              sim["robots"][0]["held_at_step"].get<long long>(), r2["steps_computed"].get<long long>());
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

}  // namespace
}  // namespace rhid::test
