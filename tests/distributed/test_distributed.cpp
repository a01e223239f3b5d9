// The distributed Exp. 1 through rhid_launch with the real processes: it passes (<= 5 mm and
// <= 0.01 at t_f, as in one process) with every vendor pairing in lockstep; two lockstep runs
// give identical telemetry; SIGINT and SIGTERM to the launcher leave no process; a killed agent
// is reported by name while sim_world holds its robot; a killed sim_world is named by the hub and
// the agent, a stalled one is waited for; real time runs and reports its deadline misses.
// Nothing is timed: timeouts are generous.

#include <signal.h>

#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "loop_allocations.hpp"
#include "process_harness.hpp"
#include "read_files.hpp"

namespace rhid::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kExp1 = fs::path(RHID_SOURCE_DIR) / "configs/distributed/exp1";

json readJson(const fs::path& p) { return readJsonOrNull(p); }


struct RunSpec {
  std::string sim = "cyclone", hub = "cyclone", agent = "cyclone";
  std::string clock = "lockstep";
  double duration = 7.0;
  std::string agent_failure = "teardown";
  int command_delay = -1;  // >= 0: the world file's lockstep_command_delay_steps, changed to this
  double observer_gain = 0.0;  // > 0: the agent's controller with the disturbance observer
  int decimation = 0;          // > 0: the agent's telemetry (and CSV) decimation, changed to this
  fs::path write(const ProcessHarness& h, const std::string& tag) const {
    json agent_cfg = readJson(kExp1 / "agent_robot1.json");
    agent_cfg["clock"] = clock;
    if (observer_gain > 0.0) agent_cfg["controller"]["disturbance_observer"] = {{"gain", observer_gain}};
    if (decimation > 0) agent_cfg["telemetry"]["decimation"] = decimation;
    agent_cfg["robot"]["urdf"] = (kExp1 / agent_cfg["robot"]["urdf"].get<std::string>()).string();
    agent_cfg["robot"]["parameters"] = (kExp1 / agent_cfg["robot"]["parameters"].get<std::string>()).string();
    json hub_cfg = readJson(kExp1 / "hub.json");
    hub_cfg["clock"] = clock;
    hub_cfg["world"] = (kExp1 / "world.json").string();
    const fs::path dir = h.dir() / tag;
    fs::create_directories(dir);
    std::ofstream(dir / "agent.json") << agent_cfg.dump(2);
    std::ofstream(dir / "hub.json") << hub_cfg.dump(2);
    fs::path world = kExp1 / "world.json";
    if (command_delay >= 0) {
      json w = readJson(world);
      w["lockstep_command_delay_steps"] = command_delay;
      for (json& r : w["robots"])
        for (const char* key : {"urdf", "parameters"}) r[key] = (kExp1 / r[key].get<std::string>()).string();
      world = dir / "world.json";
      std::ofstream(world) << w.dump(2);
    }
    json c = {{"name", "exp1_" + tag},
              {"clock", clock},
              {"duration", duration},
              {"domain", h.domain()},
              {"seed", 1},
              {"agent_failure", agent_failure},
              {"sim_world", {{"config", world.string()}, {"dds", sim}}},
              {"hub", {{"config", (dir / "hub.json").string()}, {"dds", hub}}},
              {"agents", json::array({{{"robot", 1}, {"config", (dir / "agent.json").string()}, {"dds", agent}}})}};
    std::ofstream(dir / "run.json") << c.dump(2);
    return dir / "run.json";
  }
};

// With probe, every process runs with the heap-allocation probe preloaded (tools/alloc_probe):
// their results then count their loops' allocations.
Process& launch(ProcessHarness& h, const fs::path& config, const std::string& tag, bool probe = false) {
  std::map<std::string, std::string> env;
  if (probe) env["LD_PRELOAD"] = preloadWithProbe(RHID_ALLOC_PROBE);
  return h.start({"rhid_launch_" + tag,
                  {RHID_LAUNCH_EXE, config.string(), "--out", (h.dir() / tag / "out").string(), "--grace", "3"},
                  env});
}

struct Pairing {
  const char* name;
  const char* sim_hub;
  const char* agent;
};
// What ctest shows after the test's name ("sim_world and hub on X, agent on Y").
void PrintTo(const Pairing& p, std::ostream* os) { *os << "sim_world and hub on " << p.sim_hub << ", agent on " << p.agent; }

class DistributedExp1 : public ::testing::TestWithParam<Pairing> {};

TEST_P(DistributedExp1, ReachesTheGoalAtTfInLockstep) {
  const Pairing p = GetParam();
  ProcessHarness h;
  RunSpec run;
  run.sim = run.hub = p.sim_hub;
  run.agent = p.agent;
  auto& l = launch(h, run.write(h, p.name), p.name, true);
  const auto e = l.waitExit(300s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited && e->code == 0) << l.diagnostics();
  const fs::path out = h.dir() / p.name / "out";
  // The 1 kHz loops (7000 steps, counted from step 200) and the hub's (120 Hz, from a frame
  // after its first monitor pass) made no heap allocation of their own.
  expectNoLoopAllocations(out / "sim_world.result.json", p.name, 6000);
  expectNoLoopAllocations(out / "robot_agent_1.result.json", p.name, 6000);
  expectNoLoopAllocations(out / "hub.result.json", p.name, 300);
  const json r = readJson(h.dir() / p.name / "out" / "robot_agent_1.result.json");
  ASSERT_TRUE(r.is_object()) << l.diagnostics();
  ASSERT_TRUE(r.contains("final_position_error_m")) << r.dump();
  const double ep = r["final_position_error_m"], eo = r["final_orientation_error"], settle = r["settle_time_s"];
  EXPECT_LE(ep, 0.005);
  EXPECT_LE(eo, 0.01);
  EXPECT_GE(settle, 0.8 * 5.0);
  EXPECT_LE(settle, 5.0);
  std::printf("[%s] |e_p(t_f)| %.2f mm, |e_xi(t_f)| %.4f, settled at %.3f s\n", p.name, 1e3 * ep, eo, settle);
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

INSTANTIATE_TEST_SUITE_P(AllVendorPairings, DistributedExp1,
                         ::testing::Values(Pairing{"cyclone", "cyclone", "cyclone"}, Pairing{"fast", "fast", "fast"},
                                           Pairing{"cyclone_to_fast", "cyclone", "fast"},
                                           Pairing{"fast_to_cyclone", "fast", "cyclone"}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Distributed, LockstepRunsAreIdentical) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 3.0;
  for (const char* tag : {"first", "second"}) {
    auto& l = launch(h, run.write(h, tag), tag);
    const auto e = l.waitExit(300s);
    ASSERT_TRUE(e.has_value() && e->exited && e->code == 1) << l.diagnostics();  // ends before t_f: agent does not pass
  }
  for (const char* file : {"robot_agent_1.csv", "sim_world.csv"}) {
    const std::string a = readFile(h.dir() / "first" / "out" / file), b = readFile(h.dir() / "second" / "out" / file);
    ASSERT_GT(a.size(), 1000U) << file;
    EXPECT_EQ(a, b) << file << " differs between two runs with the same seed and vendors";
  }
}

// The world's lockstep_command_delay_steps: 1 (the configs' setting, every other test here)
// applies the answer to the previous step's joint state, 0 the answer to the step's own. Both
// reach the goal; the runs differ, so the setting takes effect.
TEST(Distributed, LockstepWithAndWithoutTheCommandDelayReachesTheGoal) {
  ProcessHarness h;
  std::string csv[2];
  for (int delay : {0, 1}) {
    RunSpec run;
    run.command_delay = delay;
    const std::string tag = "delay" + std::to_string(delay);
    auto& l = launch(h, run.write(h, tag), tag);
    const auto e = l.waitExit(300s);
    ASSERT_TRUE(e.has_value()) << l.diagnostics();
    EXPECT_TRUE(e->exited && e->code == 0) << l.diagnostics();
    const json r = readJson(h.dir() / tag / "out" / "robot_agent_1.result.json");
    const json sim = readJson(h.dir() / tag / "out" / "sim_world.result.json");
    ASSERT_TRUE(r.is_object() && sim.is_object()) << l.diagnostics();
    EXPECT_EQ(sim["lockstep_command_delay_steps"], delay);
    EXPECT_EQ(sim["lockstep_unanswered_steps"], 0);
    EXPECT_LE(r["final_position_error_m"].get<double>(), 0.005);
    EXPECT_LE(r["final_orientation_error"].get<double>(), 0.01);
    csv[delay] = readFile(h.dir() / tag / "out" / "robot_agent_1.csv");
    std::printf("[delay %d] |e_p(t_f)| %.3f mm, |e_xi(t_f)| %.5f, %.2fx real time\n", delay,
                1e3 * r["final_position_error_m"].get<double>(), r["final_orientation_error"].get<double>(),
                sim["real_time_factor"].get<double>());
  }
  ASSERT_GT(csv[0].size(), 10000U);
  EXPECT_NE(csv[0], csv[1]) << "the command delay changed nothing";
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

class DistributedSignal : public ::testing::TestWithParam<int> {};

// A table of numbers with a header row (the agent's CSV): column -> values.
std::map<std::string, std::vector<double>> readCsvColumns(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> cols;
  if (!std::getline(in, line)) return cols;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) names.push_back(line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    for (std::size_t i = 0; i < names.size() && std::getline(ss, cell, ','); ++i) cols[names[i]].push_back(std::stod(cell));
  }
  return cols;
}

// The disturbance observer over DDS: sim_world reports in each joint state the torques it
// applied over the step before it, and the agent's observer pairs each period with that report
// (not with its own command of the period's start, which sim_world applies a step later in
// lockstep, or whenever it arrives in real time). Every step's report equals the command the
// agent sent `delay + 1` steps before, bit for bit, for both command delays; the goal is reached.
TEST(Distributed, TheObserverGetsTheTorquesSimWorldApplied) {
  ProcessHarness h;
  for (int delay : {0, 1}) {
    RunSpec run;
    run.command_delay = delay;
    run.observer_gain = 20.0;
    run.decimation = 1;
    const std::string tag = "observer_delay" + std::to_string(delay);
    auto& l = launch(h, run.write(h, tag), tag);
    const auto e = l.waitExit(300s);
    ASSERT_TRUE(e.has_value()) << l.diagnostics();
    EXPECT_TRUE(e->exited && e->code == 0) << l.diagnostics();
    const json r = readJson(h.dir() / tag / "out" / "robot_agent_1.result.json");
    ASSERT_TRUE(r.is_object()) << l.diagnostics();
    EXPECT_LE(r["final_position_error_m"].get<double>(), 0.005);
    EXPECT_LE(r["final_orientation_error"].get<double>(), 0.01);
    // The agent gave its controller every report: every period but the first was explained from
    // one, none skipped.
    ASSERT_TRUE(r.contains("disturbance_observer")) << r.dump();
    const json& dob = r["disturbance_observer"];
    const long computed = r["steps_computed"];
    EXPECT_EQ(dob["periods_explained"].get<long>(), computed - 1) << dob.dump();
    EXPECT_EQ(dob["periods_from_reports"].get<long>(), computed - 1) << dob.dump();
    EXPECT_EQ(dob["periods_skipped"].get<long>(), 0) << dob.dump();
    auto c = readCsvColumns(h.dir() / tag / "out" / "robot_agent_1.csv");
    for (const char* col : {"step", "tau_1", "tau_9", "tau_applied_1", "tau_applied_9", "dob_x", "dob_5"})
      ASSERT_EQ(c.count(col), 1U) << "no column " << col;
    const std::vector<double>& step = c.at("step");
    ASSERT_GT(step.size(), 6000U);
    for (const auto& [name, values] : c) ASSERT_EQ(values.size(), step.size()) << name;
    long compared = 0, mismatched = 0;
    double largest_estimate = 0.0;
    for (std::size_t k = static_cast<std::size_t>(delay) + 2; k < step.size(); ++k) {
      ASSERT_EQ(step[k], step[k - 1] + 1) << "every step is a row";
      const std::size_t sent = k - 1 - static_cast<std::size_t>(delay);
      for (int j = 1; j <= 9; ++j) {
        ++compared;
        if (c.at("tau_applied_" + std::to_string(j))[k] != c.at("tau_" + std::to_string(j))[sent]) ++mismatched;
      }
      for (const char* q : {"x", "y", "yaw", "1", "2", "3", "4", "5"})
        largest_estimate = std::max(largest_estimate, std::abs(c.at(std::string("dob_") + q)[k]));
    }
    EXPECT_EQ(mismatched, 0) << "of " << compared << " reported torques";
    EXPECT_GT(largest_estimate, 1e-3) << "the observer was on";
    std::printf("[delay %d] %ld reported torques equal the commands sent %d steps before; |e_p(t_f)| %.3f mm, "
                "|e_xi(t_f)| %.5f, largest estimate %.3f\n",
                delay, compared, delay + 1, 1e3 * r["final_position_error_m"].get<double>(),
                r["final_orientation_error"].get<double>(), largest_estimate);
  }
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST_P(DistributedSignal, LeavesNoProcessBehind) {
  const int sig = GetParam();
  ProcessHarness h;
  RunSpec run;
  run.duration = 600.0;
  auto& l = launch(h, run.write(h, "signal"), "signal");
  ASSERT_TRUE(l.waitForOutput("robot 1: goal", 120s)) << l.diagnostics();
  const auto family = launch::descendantsOf(l.pid(), launch::listProcesses());
  ASSERT_GE(family.size(), 3U);
  l.signal(sig);
  const auto e = l.waitExit(120s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited);
  EXPECT_EQ(e->code, 128 + sig) << l.diagnostics();
  for (const auto& p : family) {
    const auto info = launch::processInfo(p.pid);
    EXPECT_TRUE(!info || info->zombie()) << ProcessHarness::describe({p.pid});
  }
  EXPECT_TRUE(h.leftovers().empty()) << ProcessHarness::describe(h.leftovers());
}

INSTANTIATE_TEST_SUITE_P(Launcher, DistributedSignal, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& info) { return launch::signalName(info.param).substr(3); });

TEST(Distributed, AKilledAgentIsNamedAndItsRobotHeld) {
  ProcessHarness h;
  RunSpec run;
  // Long enough that the kill lands mid-run: one robot in lockstep runs at 5-8x real time.
  run.duration = 20.0;
  run.agent_failure = "continue";
  auto& l = launch(h, run.write(h, "kill"), "kill");
  ASSERT_TRUE(l.waitForOutput("robot 1: goal", 120s)) << l.diagnostics();
  pid_t agent = 0;
  for (const auto& p : launch::descendantsOf(l.pid(), launch::listProcesses()))
    if (p.comm == "robot_agent") agent = p.pid;
  ASSERT_GT(agent, 0) << ProcessHarness::describe({l.pid()});
  ASSERT_EQ(::kill(agent, SIGKILL), 0);
  const auto e = l.waitExit(300s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited && e->code == 1) << l.diagnostics();
  const std::string said = l.stdoutText() + l.stderrText();
  EXPECT_NE(said.find("robot_agent_1 killed by signal SIGKILL"), std::string::npos) << said;
  const json s = readJson(h.dir() / "kill" / "out" / "summary.json");
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["failed_process"], "robot_agent_1");
  const json sim = readJson(h.dir() / "kill" / "out" / "sim_world.result.json");
  ASSERT_TRUE(sim.is_object()) << l.diagnostics();
  EXPECT_EQ(sim["steps"], 20000) << "sim_world went on to the end of the run";
  EXPECT_TRUE(sim["robots"][0]["held"].get<bool>()) << sim.dump(2);
  std::printf("agent killed; sim_world held robot 1 from step %lld\n", sim["robots"][0]["held_at_step"].get<long long>());
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// sim_world killed mid-run, without the launcher (which would stop the others at once): the hub
// and the agent each notice it by its clock's liveliness, name it, and exit 4.
// The lockstep Exp. 1's sim_world, hub and agent started by the harness itself, without the
// launcher (which would stop the others as soon as one of them stops).
struct ThreeProcesses {
  Process *sim, *hub, *agent;
  fs::path out;
};
ThreeProcesses startWithoutTheLauncher(ProcessHarness& h, const std::string& tag, double duration) {
  RunSpec run;
  run.write(h, tag);  // agent.json and hub.json
  const fs::path dir = h.dir() / tag;
  const std::string common = " --domain " + std::to_string(h.domain()) + " --dds cyclone --out " + (dir / "out").string();
  auto argv = [](const std::string& exe, const std::string& args) {
    std::vector<std::string> v{exe};
    std::istringstream in(args);
    for (std::string a; in >> a;) v.push_back(a);
    return v;
  };
  ThreeProcesses p;
  p.out = dir / "out";
  p.sim = &h.start({"sim_world", argv(SIM_WORLD_EXE, "--config " + (kExp1 / "world.json").string() + common +
                                                         " --clock lockstep --duration " + std::to_string(duration))});
  p.hub = &h.start({"hub", argv(HUB_EXE, "--config " + (dir / "hub.json").string() + common)});
  p.agent = &h.start({"robot_agent", argv(ROBOT_AGENT_EXE, "--robot 1 --config " + (dir / "agent.json").string() + common)});
  return p;
}

// Until the hub has recorded the agent's telemetry for a while: the agent steps, so it has seen
// sim_world's clock, and so has the hub, whose monitor runs in the loop that records.
bool waitUntilRunning(const fs::path& out, Seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const fs::path csv = out / "telemetry_robot1.csv";
  std::error_code ec;
  while (std::chrono::steady_clock::now() < deadline) {
    if (fs::exists(csv, ec) && fs::file_size(csv, ec) > 4000) {
      std::this_thread::sleep_for(500ms);
      return true;
    }
    std::this_thread::sleep_for(50ms);
  }
  return false;
}

TEST(Distributed, AKilledSimWorldIsNamedByTheHubAndTheAgent) {
  ProcessHarness h;
  const ThreeProcesses p3 = startWithoutTheLauncher(h, "simkill", 600.0);
  Process &sim = *p3.sim, &hub = *p3.hub, &agent = *p3.agent;
  const fs::path dir = h.dir() / "simkill";
  ASSERT_TRUE(waitUntilRunning(p3.out, 120s)) << sim.diagnostics() << hub.diagnostics() << agent.diagnostics();
  ASSERT_TRUE(sim.running()) << sim.diagnostics();
  sim.signal(SIGKILL);
  for (Process* p : {&hub, &agent}) {
    const auto e = p->waitExit(60s);
    ASSERT_TRUE(e.has_value()) << p->diagnostics();
    EXPECT_TRUE(e->exited && e->code == 4) << p->diagnostics();
    EXPECT_NE(p->stderrText().find("sim_world is gone (its clock lost liveliness) before the run ended"), std::string::npos)
        << p->diagnostics();
    const json r = readJson(dir / "out" / (p->name() + (p == &agent ? "_1" : "") + ".result.json"));
    ASSERT_TRUE(r.is_object()) << p->diagnostics();
    EXPECT_FALSE(r["passed"].get<bool>()) << r.dump(2);
  }
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// sim_world stopped (SIGSTOP) for 3 s, longer than its clock's 2 s lockstep lease but shorter
// than the lease plus kGoneAfterLapse (5 s): a stalled process, as a loaded machine makes one.
// The hub and the agent wait for it, and the run ends normally.
TEST(Distributed, AStalledSimWorldIsNotTakenForADeadOne) {
  ProcessHarness h;
  const ThreeProcesses p3 = startWithoutTheLauncher(h, "simstall", 40.0);
  Process &sim = *p3.sim, &hub = *p3.hub, &agent = *p3.agent;
  ASSERT_TRUE(waitUntilRunning(p3.out, 120s)) << sim.diagnostics() << hub.diagnostics() << agent.diagnostics();
  ASSERT_TRUE(sim.running()) << sim.diagnostics();
  sim.signal(SIGSTOP);
  std::this_thread::sleep_for(3s);
  sim.signal(SIGCONT);
  for (Process* p : {&sim, &hub, &agent}) {
    const auto e = p->waitExit(300s);
    ASSERT_TRUE(e.has_value()) << p->diagnostics();
    EXPECT_TRUE(e->exited && e->code == 0) << p->diagnostics();
    EXPECT_EQ(p->stderrText().find("is gone"), std::string::npos) << p->diagnostics();
  }
  const json r = readJson(p3.out / "robot_agent_1.result.json");
  ASSERT_TRUE(r.is_object());
  EXPECT_TRUE(r["passed"].get<bool>()) << r.dump(2);
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(Distributed, RealTimeRunsAndReportsItsDeadlineMisses) {
  ProcessHarness h;
  RunSpec run;
  run.clock = "real_time";
  run.duration = 7.0;
  auto& l = launch(h, run.write(h, "realtime"), "realtime");
  const auto e = l.waitExit(300s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  const json agent = readJson(h.dir() / "realtime" / "out" / "robot_agent_1.result.json");
  const json sim = readJson(h.dir() / "realtime" / "out" / "sim_world.result.json");
  ASSERT_TRUE(agent.is_object() && sim.is_object()) << l.diagnostics();
  ASSERT_TRUE(agent.contains("deadline_misses"));
  ASSERT_TRUE(sim.contains("late_commands") && sim.contains("overruns"));
  EXPECT_EQ(sim["steps"], 7000);
  EXPECT_GT(agent["steps_computed"].get<long>(), 0);
  std::printf("real time: agent %ld deadline misses over %ld steps (worst step %.0f us); sim_world %ld late commands, "
              "%ld overruns, x%.2f real time; |e_p(t_f)| %s m\n",
              agent["deadline_misses"].get<long>(), agent["steps_computed"].get<long>(), agent["worst_compute_us"].get<double>(),
              sim["late_commands"].get<long>(), sim["overruns"].get<long>(), sim["real_time_factor"].get<double>(),
              agent.contains("final_position_error_m") ? std::to_string(agent["final_position_error_m"].get<double>()).c_str() : "-");
}

// A hub whose data never comes: a probe stands in for it (it reads the mocap frames, so
// sim_world steps, and writes nothing). After 5 s of waiting the agent creates its hub
// readers anew, once, saying so; at its peer timeout it names what is missing with the
// reader's counts, and exits 3.
TEST(Distributed, AgentCreatesSilentHubReadersAnewThenNamesWhatIsMissing) {
  ProcessHarness h;
  RunSpec run;
  run.write(h, "mutehub");
  const fs::path dir = h.dir() / "mutehub";
  json agent_cfg = readJson(dir / "agent.json");
  agent_cfg["peer_timeout_s"] = 8.0;
  std::ofstream(dir / "agent.json") << agent_cfg.dump(2);
  const std::string domain = std::to_string(h.domain());
  h.start({"fake_hub", {RHID_DDS_PROBE_EXE, "sub", "MocapFrame", "--lockstep", "--dds", "cyclone", "--domain", domain,
                        "--count", "0", "--timeout", "120", "--quiet"}});
  h.start({"sim_world", {SIM_WORLD_EXE, "--config", (kExp1 / "world.json").string(), "--domain", domain, "--dds",
                         "cyclone", "--out", (dir / "out").string(), "--clock", "lockstep", "--duration", "7"}});
  Process& agent = h.start({"robot_agent", {ROBOT_AGENT_EXE, "--robot", "1", "--config", (dir / "agent.json").string(),
                                            "--domain", domain, "--dds", "cyclone", "--out", (dir / "out").string()}});
  const auto e = agent.waitExit(120s);
  ASSERT_TRUE(e.has_value()) << agent.diagnostics();
  EXPECT_TRUE(e->exited && e->code == 3) << agent.diagnostics();
  const std::string err = agent.stderrText();
  for (const char* what : {"robot pose", "obstacle set"}) {
    const std::string line = std::string("no ") + what +
                             " from the hub after 5 s (its reader matched 0 writer(s) and took 0 sample(s)): "
                             "creating the reader anew";
    const std::size_t at = err.find(line);
    EXPECT_NE(at, std::string::npos) << line << "\n" << agent.diagnostics();
    EXPECT_EQ(err.find(line, at + 1), std::string::npos) << "more than once: " << line;  // once only
  }
  EXPECT_NE(err.find("inputs missing after 8 s (the hub's data for mocap frame"), std::string::npos) << err;
  EXPECT_NE(err.find("robot 1's pose; its reader matched 0 writer(s) and took 0 sample(s))"), std::string::npos) << err;
  const json r = readJson(dir / "out" / "robot_agent_1.result.json");
  ASSERT_TRUE(r.is_object()) << agent.diagnostics();
  EXPECT_FALSE(r["passed"].get<bool>());
  EXPECT_EQ(r["error"], "hub or peer missing");
  h.stopAll(5s);
}

}  // namespace
}  // namespace rhid::test
