// rhid_launch against fake processes (rhid_fake_process) that keep the process contract of
// docs/processes.md: a run that passes, a process that never gets ready, one that dies during
// the run (exit code, signal), SIGINT / SIGTERM / SIGKILL to the launcher, bad configs.
// Every check that a process is gone reads /proc. Timeouts are generous and nothing is timed.

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process_harness.hpp"
#include "read_files.hpp"

namespace rhid::test {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
namespace fs = std::filesystem;

bool gone(pid_t pid) {
  const auto info = launch::processInfo(pid);
  return !info || info->zombie();
}

json readJson(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return json::parse(in);
  } catch (...) {
    return nullptr;
  }
}

// A run: behaviours for the fakes and the launcher's config, written into the harness's dir.
struct RunSpec {
  json sim = json::object();
  json hub = json::object();
  std::vector<json> agents = {json::object(), json::object()};
  std::vector<std::string> vendors = {"cyclone", "fast", "cyclone", "fast"};  // sim, hub, agents...
  std::string clock = "lockstep";
  double duration = 3.0;
  json domain;  // null: the harness's domain
  json extra = json::object();

  fs::path write(const ProcessHarness& h) const {
    const fs::path dir = h.dir();
    auto behaviour = [&](const std::string& name, const json& b) {
      std::ofstream(dir / (name + ".behaviour.json")) << b.dump(2);
      return name + ".behaviour.json";
    };
    json c = {{"name", "launch_test"},
              {"clock", clock},
              {"duration", duration},
              {"domain", domain.is_null() ? json(h.domain()) : domain},
              {"sim_world", {{"config", behaviour("sim", sim)}, {"dds", vendors[0]}, {"executable", RHID_FAKE_PROCESS_EXE}}},
              {"hub", {{"config", behaviour("hub", hub)}, {"dds", vendors[1]}, {"executable", RHID_FAKE_PROCESS_EXE}}},
              {"agents", json::array()}};
    for (std::size_t i = 0; i < agents.size(); ++i) {
      c["agents"].push_back({{"robot", static_cast<int>(i + 1)},
                             {"config", behaviour("agent" + std::to_string(i + 1), agents[i])},
                             {"dds", vendors[std::min(i + 2, vendors.size() - 1)]},
                             {"executable", RHID_FAKE_PROCESS_EXE}});
    }
    for (auto it = extra.begin(); it != extra.end(); ++it) c[it.key()] = it.value();
    const fs::path file = dir / "run.json";
    std::ofstream(file) << c.dump(2);
    return file;
  }
};

json agentResult(bool passed) {
  return {{"passed", passed},
          {"mission",
           {{"states",
             {{{"name", "approach_object"}, {"t_d", 1.0}, {"settle_time", 0.97}, {"position_error", 1.2e-3},
               {"orientation_error", 4.0e-4}, {"passed", true}},
              {{"name", "grasp"}, {"t_d", 0.5}, {"settle_time", nullptr}, {"position_error", 3.0e-2},
               {"orientation_error", 1.0e-3}, {"passed", passed}}}}}}};
}

// The fakes exit within milliseconds of SIGTERM: a grace of 10 s costs a passing test nothing
// and keeps a fake stalled by a loaded machine from being SIGKILLed (the tests check exits).
Process& startLauncher(ProcessHarness& h, const fs::path& config, std::vector<std::string> extra = {},
                       const std::string& timeout_ready = "60", const std::string& grace = "10") {
  std::vector<std::string> argv = {RHID_LAUNCH_EXE, config.string(), "--out", (h.dir() / "run").string(),
                                   "--timeout-ready", timeout_ready, "--grace", grace};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return h.start({"rhid_launch", argv});
}

json summaryOf(const ProcessHarness& h) { return readJson(h.dir() / "run" / "summary.json"); }

const json* processIn(const json& summary, const std::string& name) {
  if (!summary.is_object()) return nullptr;
  for (const auto& p : summary["processes"])
    if (p["name"] == name) return &p;
  return nullptr;
}

TEST(Launcher, RunsSimHubAndTwoAgentsToTheEndAndPasses) {
  ProcessHarness h;
  RunSpec run;
  run.sim = {{"wait_for_readers", 4}};  // hub, both agents and the launcher's monitor
  run.hub = {{"result", {{"passed", true}, {"frames", 360}}}};
  // 3 s per state, so that at least two of the launcher's once-a-second progress lines fall in
  // the first state even when start-up on a loaded machine is late.
  run.duration = 6.0;
  for (auto& a : run.agents) a = {{"states", {"approach_object", "grasp"}}, {"state_duration", 3.0}, {"result", agentResult(true)}};
  run.agents[0]["touch_mb"] = 96;  // robot 1's agent holds 96 MB more than the others
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->success()) << l.diagnostics();

  // Progress lines from DDS: sim time and each robot's state.
  const std::string out = l.stdoutText();
  EXPECT_NE(out.find("sim "), std::string::npos) << out;
  EXPECT_NE(out.find("robot 1: approach_object"), std::string::npos) << out;
  EXPECT_NE(out.find("robot 2: "), std::string::npos) << out;
  EXPECT_NE(out.find("PASSED"), std::string::npos) << out;
  // The table: one row per robot and state, from the agents' result files.
  EXPECT_NE(out.find("approach_object  1.000"), std::string::npos) << out;
  EXPECT_NE(out.find("never"), std::string::npos) << out;  // grasp did not settle

  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object()) << l.diagnostics();
  EXPECT_EQ(s["outcome"], "passed");
  EXPECT_EQ(s["domain"], h.domain());
  ASSERT_EQ(s["processes"].size(), 4U);
  for (const auto& p : s["processes"]) {
    EXPECT_EQ(p["exit"], json({{"code", 0}})) << p.dump();
    EXPECT_TRUE(p["ready"].get<bool>()) << p.dump();
    EXPECT_FALSE(p["terminated_by_launcher"].get<bool>()) << p.dump();
    for (const char* suffix : {".log", ".result.json"})
      EXPECT_TRUE(fs::exists(h.dir() / "run" / (p["name"].get<std::string>() + suffix))) << p["name"] << suffix;
  }
  // Peak resident memory and CPU time per process, from wait4 (also on the process lines).
  double agent1_mb = 0, others_max_mb = 0;
  for (const auto& p : s["processes"]) {
    ASSERT_TRUE(p["peak_rss_mb"].is_number()) << p.dump();
    EXPECT_GT(p["peak_rss_mb"].get<double>(), 1.0) << p.dump();
    EXPECT_GE(p["cpu_user_s"].get<double>(), 0.0) << p.dump();
    EXPECT_GE(p["cpu_system_s"].get<double>(), 0.0) << p.dump();
    if (p["name"] == "robot_agent_1") agent1_mb = p["peak_rss_mb"];
    else others_max_mb = std::max(others_max_mb, p["peak_rss_mb"].get<double>());
  }
  EXPECT_GE(agent1_mb, 96.0);
  EXPECT_GE(agent1_mb, others_max_mb + 80.0) << "robot_agent_1 " << agent1_mb << " MB, the others at most " << others_max_mb;
  EXPECT_NE(out.find("peak RSS "), std::string::npos) << out;
  ASSERT_EQ(s["robots"].size(), 2U);
  EXPECT_EQ(s["robots"][0]["states"][0]["name"], "approach_object");
  EXPECT_EQ(s["robots"][0]["states"][0]["settle_time"], 0.97);
  EXPECT_TRUE(fs::exists(h.dir() / "run" / "launcher.log"));
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(Launcher, SimWorldOwnCpuPinsSimWorldApartFromTheOthers) {
  const std::vector<int> cpus = launch::allowedCpus();
  if (cpus.size() < 2) GTEST_SKIP() << "needs 2 CPUs, this process may use " << cpus.size();
  ProcessHarness h;
  RunSpec run;
  run.sim = {{"wait_for_readers", 4}};
  for (auto& a : run.agents) a = {{"result", agentResult(true)}};
  run.hub = {{"result", {{"passed", true}}}};
  run.extra = {{"sim_world_own_cpu", true}};
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value() && e->success()) << l.diagnostics();
  auto list = [](const std::vector<int>& v) {
    std::string s;
    for (int c : v) {
      if (!s.empty()) s += ',';
      s += std::to_string(c);
    }
    return s + "\n";
  };
  const std::string sim_cpu = list({cpus.back()}), others = list({cpus.begin(), cpus.end() - 1});
  EXPECT_EQ(readFile(h.dir() / "run" / "sim_world.cpus"), sim_cpu);
  for (const char* name : {"hub", "robot_agent_1", "robot_agent_2"})
    EXPECT_EQ(readFile(h.dir() / "run" / (std::string(name) + ".cpus")), others) << name;
  const std::string log = readFile(h.dir() / "run" / "launcher.log");
  EXPECT_NE(log.find("sim_world_own_cpu: sim_world on CPU " + std::to_string(cpus.back())), std::string::npos) << log;
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(Launcher, AutoDomainIsPickedFromTheLauncherRange) {
  ProcessHarness h;
  RunSpec run;
  run.domain = "auto";
  run.agents = {json::object()};
  run.vendors = {"cyclone", "cyclone", "cyclone"};
  run.duration = 1.5;
  run.sim = {{"wait_for_readers", 3}};
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->success()) << l.diagnostics();
  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object());
  EXPECT_TRUE(s["domain_auto"].get<bool>());
  EXPECT_GE(s["domain"].get<int>(), launch::kAutoDomainFirst);
  EXPECT_LE(s["domain"].get<int>(), launch::kAutoDomainLast);
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty());
}

TEST(Launcher, AnAgentThatDoesNotPassFailsTheRun) {
  ProcessHarness h;
  RunSpec run;
  run.sim = {{"wait_for_readers", 4}};
  run.duration = 1.5;
  run.agents[0] = {{"result", agentResult(true)}};
  run.agents[1] = {{"result", agentResult(false)}};
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited);
  EXPECT_EQ(e->code, 1) << l.diagnostics();
  EXPECT_NE(l.stdoutText().find("robot_agent_2 did not pass"), std::string::npos) << l.diagnostics();
  EXPECT_NE(l.stdoutText().find("FAIL"), std::string::npos);
  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["outcome"], "failed");
  EXPECT_EQ(s["robots"][1]["passed"], false);
}

TEST(Launcher, AProcessThatNeverGetsReadyIsNamedWithItsLastLogLines) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  run.hub = {{"ready", "never"}};
  auto& l = startLauncher(h, run.write(h), {}, "15");
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_EQ(e->code, 1) << l.diagnostics();
  const std::string err = l.stderrText();
  EXPECT_NE(err.find("hub did not signal ready within 15.0 s"), std::string::npos) << err;
  EXPECT_NE(err.find("configured never to become ready"), std::string::npos) << err;  // its last log lines
  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["failed_process"], "hub");
  EXPECT_FALSE((*processIn(s, "hub"))["ready"].get<bool>());
  EXPECT_TRUE((*processIn(s, "sim_world"))["terminated_by_launcher"].get<bool>());
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(Launcher, AProcessThatClosesItsReadyFdUnsentIsNamed) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  run.agents[0] = {{"ready", "close"}};
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_EQ(e->code, 1);
  EXPECT_NE(l.stderrText().find("robot_agent_1 closed its ready fd without writing \"ready\""), std::string::npos)
      << l.diagnostics();
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty());
}

TEST(Launcher, AnAgentExitingWithAnErrorIsReportedAndTheRestTornDown) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  run.agents[1] = {{"exit_after", 1.0}, {"exit_code", 3}};
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_EQ(e->code, 1);
  EXPECT_NE(l.stderrText().find("robot_agent_2 exited with code 3 during the run"), std::string::npos)
      << l.diagnostics();
  EXPECT_NE(l.stdoutText().find("failure: robot_agent_2 exited with code 3"), std::string::npos) << l.diagnostics();
  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["failed_process"], "robot_agent_2");
  EXPECT_EQ((*processIn(s, "robot_agent_2"))["exit"], json({{"code", 3}}));
  for (const char* other : {"sim_world", "hub", "robot_agent_1"}) {
    const json& p = *processIn(s, other);
    EXPECT_TRUE(p["terminated_by_launcher"].get<bool>()) << p.dump();
    EXPECT_EQ(p["exit"], json({{"code", 128 + SIGTERM}})) << p.dump();  // the fakes exit 143 on SIGTERM
  }
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// At the run end the hub and the agents exit within milliseconds of each other; when one of
// them fails (an agent whose acceptance failed exits 1), the teardown starts while the others
// are exiting. Every process's exit must still be collected and reported: a child that became
// a zombie between the teardown's first reap and its scan of the process table used to be left
// unreaped (the teardown returned when nothing was live), and its summary line said "not
// started". That was seen once in a real Exp. 5 run; these fakes did not hit the window in 25
// rounds of the old code, so this checks the outcome, not the window.
TEST(Launcher, ProcessesExitingAsTheTeardownStartsAreReapedAndReported) {
  for (int round = 0; round < 5; ++round) {
    ProcessHarness h;
    RunSpec run;
    run.sim = {{"wait_for_readers", 4}};  // the launcher's monitor sees the final step too
    run.duration = 0.5;
    run.agents[0] = {{"end_exit_code", 1}, {"result", agentResult(false)}};
    auto& l = startLauncher(h, run.write(h));
    const auto e = l.waitExit(120s);
    ASSERT_TRUE(e.has_value()) << l.diagnostics();
    EXPECT_TRUE(e->exited && e->code == 1) << l.diagnostics();
    const json s = summaryOf(h);
    ASSERT_TRUE(s.is_object()) << l.diagnostics();
    for (const auto& p : s["processes"]) {
      EXPECT_TRUE(p["exit"].is_object()) << "round " << round << ": " << p.dump();
      EXPECT_TRUE(p["peak_rss_mb"].is_number()) << "round " << round << ": " << p.dump();
    }
    EXPECT_EQ(l.stdoutText().find("exit not collected"), std::string::npos) << l.stdoutText();
    // It failed at the run end, not during it.
    EXPECT_NE(l.stdoutText().find("failure: robot_agent_1 exited with code 1 after the run end"), std::string::npos)
        << l.stdoutText();
    EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
  }
}

TEST(Launcher, AHubKilledBySignalIsReportedWithTheSignal) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  run.hub = {{"crash_after", 1.0}, {"crash_signal", "SIGSEGV"}};
  auto& l = startLauncher(h, run.write(h));
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_EQ(e->code, 1);
  EXPECT_NE(l.stderrText().find("hub killed by signal SIGSEGV (11)"), std::string::npos) << l.diagnostics();
  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s["failed_process"], "hub");
  EXPECT_EQ((*processIn(s, "hub"))["exit"]["signal"], "SIGSEGV");
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(Launcher, AHubThatDoesNotExitAfterTheRunEndIsNamed) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 1.0;
  run.sim = {{"wait_for_readers", 4}};
  run.hub = {{"end_with_run", false}};
  auto& l = startLauncher(h, run.write(h), {"--timeout-exit", "10"});
  const auto e = l.waitExit(180s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_EQ(e->code, 1);
  // The line names the processes still running: the hub, and an agent too if a loaded machine
  // kept one from exiting within the 10 s.
  const std::string err = l.stderrText();
  const auto at = err.find(" did not exit within 10.0 s after sim_world ended the run");
  ASSERT_NE(at, std::string::npos) << l.diagnostics();
  const std::string line = err.substr(err.rfind('\n', at) + 1, at - err.rfind('\n', at) - 1);
  EXPECT_NE(line.find("hub"), std::string::npos) << line;
  EXPECT_EQ(line.find("sim_world"), std::string::npos) << line;
  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ((*processIn(s, "sim_world"))["exit"], json({{"code", 0}}));
  EXPECT_TRUE((*processIn(s, "hub"))["terminated_by_launcher"].get<bool>());
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty());
}

TEST(Launcher, AnExecutableThatCannotRunIsReportedByName) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  const fs::path bogus = h.dir() / "not_a_program";
  std::ofstream(bogus) << "\x7f garbage, not an ELF file and no #! line\n";
  fs::permissions(bogus, fs::perms::owner_all);
  fs::path file = run.write(h);
  json cfg = readJson(file);
  cfg["hub"]["executable"] = bogus.string();
  std::ofstream(file) << cfg.dump(2);
  auto& l = startLauncher(h, file);
  const auto e = l.waitExit(120s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_EQ(e->code, 1);
  EXPECT_NE(l.stderrText().find("cannot start hub: cannot execute " + bogus.string()), std::string::npos)
      << l.diagnostics();
  EXPECT_TRUE(h.waitNoLeftovers(10s).empty()) << ProcessHarness::describe(h.leftovers());
}

// SIGINT and SIGTERM to the launcher in the middle of a run: nothing survives, including a
// child that ignores SIGTERM, a grandchild that ignores it and one that left for its own session.
class LauncherSignal : public ::testing::TestWithParam<int> {};

TEST_P(LauncherSignal, MidRunLeavesNoProcessBehind) {
  const int sig = GetParam();
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  run.hub = {{"ignore_sigterm", true}};
  run.agents[0] = {{"grandchild", {{"ignore_sigterm", true}}}};
  run.agents[1] = {{"grandchild", {{"new_session", true}, {"parent_death_signal", false}}}};
  auto& l = startLauncher(h, run.write(h), {}, "60", "2");  // the hub ignores SIGTERM: SIGKILL after 2 s
  ASSERT_TRUE(l.waitForOutput("all 4 processes are ready", 120s)) << l.diagnostics();
  ASSERT_TRUE(l.waitForOutput("robot 2: ", 60s)) << l.diagnostics();  // a progress line of the running phase

  // Everything the launcher started, from /proc: 4 children and 2 grandchildren.
  const auto table = launch::listProcesses();
  const auto family = launch::descendantsOf(l.pid(), table);
  std::set<pid_t> groups{l.pid()};
  for (const auto& p : family) groups.insert(p.pgrp);
  ASSERT_GE(family.size(), 6U) << ProcessHarness::describe({l.pid()});
  for (const char* name : {"robot_agent_1", "robot_agent_2"}) {
    std::ifstream in(h.dir() / "run" / (std::string(name) + ".grandchild.pid"));
    pid_t g = 0;
    ASSERT_TRUE(in >> g) << name;
    EXPECT_TRUE(std::any_of(family.begin(), family.end(), [&](const auto& p) { return p.pid == g; })) << g;
  }

  l.signal(sig);
  const auto e = l.waitExit(120s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited);
  EXPECT_EQ(e->code, 128 + sig) << l.diagnostics();

  for (const auto& p : family) EXPECT_TRUE(gone(p.pid)) << ProcessHarness::describe({p.pid});
  for (pid_t g : groups) EXPECT_TRUE(ProcessHarness::groupMembers(g).empty()) << "group " << g;
  EXPECT_TRUE(h.leftovers().empty()) << ProcessHarness::describe(h.leftovers());

  const json s = summaryOf(h);
  ASSERT_TRUE(s.is_object()) << l.diagnostics();
  EXPECT_EQ(s["outcome"], "interrupted");
  EXPECT_EQ(s["interrupted_by"], launch::signalName(sig));
  EXPECT_TRUE((*processIn(s, "hub"))["killed_after_grace"].get<bool>());
  EXPECT_EQ((*processIn(s, "hub"))["exit"]["signal"], "SIGKILL");
  EXPECT_FALSE(s["left_behind"].empty());  // the grandchildren
  EXPECT_TRUE(s["not_stopped"].empty());
}

INSTANTIATE_TEST_SUITE_P(Launcher, LauncherSignal, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& info) { return launch::signalName(info.param).substr(3); });

TEST(Launcher, SigkillToTheLauncherTakesItsChildrenWithIt) {
  ProcessHarness h;
  RunSpec run;
  run.duration = 600;
  run.hub = {{"ignore_sigterm", true}};
  run.agents[0] = {{"grandchild", {{"ignore_sigterm", true}}}};  // with a parent-death signal, as the contract asks
  auto& l = startLauncher(h, run.write(h));
  ASSERT_TRUE(l.waitForOutput("all 4 processes are ready", 120s)) << l.diagnostics();
  const auto family = launch::descendantsOf(l.pid(), launch::listProcesses());
  ASSERT_GE(family.size(), 5U);
  l.signal(SIGKILL);
  ASSERT_TRUE(l.waitExit(60s).has_value());
  // The children get SIGKILL from the kernel (PR_SET_PDEATHSIG), the grandchild from its own.
  EXPECT_TRUE(h.waitNoLeftovers(30s).empty()) << ProcessHarness::describe(h.leftovers());
  for (const auto& p : family) EXPECT_TRUE(gone(p.pid)) << ProcessHarness::describe({p.pid});
}

// A bad config: one line on stderr naming the file and the field, exit code 2, nothing started.
struct BadConfig {
  std::string name;
  std::function<void(json&)> edit;
  std::string field;     // JSON pointer expected in the message
  std::string expected;  // and this text
};

void PrintTo(const BadConfig& c, std::ostream* os) { *os << c.name; }

class LauncherBadConfig : public ::testing::TestWithParam<BadConfig> {};

TEST_P(LauncherBadConfig, GivesOneClearErrorAndExitCode2) {
  const BadConfig& c = GetParam();
  ProcessHarness h;
  RunSpec run;
  fs::path file = run.write(h);
  json cfg = readJson(file);
  ASSERT_TRUE(cfg.is_object());
  c.edit(cfg);
  if (c.name == "MalformedJson") {
    std::ofstream(file) << "{\n  \"name\": \"x\",\n  \"clock\" \"lockstep\"\n}\n";
  } else {
    std::ofstream(file) << cfg.dump(2);
  }
  auto& l = startLauncher(h, file);
  const auto e = l.waitExit(60s);
  ASSERT_TRUE(e.has_value()) << l.diagnostics();
  EXPECT_TRUE(e->exited);
  EXPECT_EQ(e->code, 2) << l.diagnostics();
  const std::string err = l.stderrText();
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find(file.string()), std::string::npos) << err;
  EXPECT_NE(err.find(c.field), std::string::npos) << err;
  EXPECT_NE(err.find(c.expected), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(h.dir() / "run")) << "nothing may start on a bad config";
  EXPECT_TRUE(h.leftovers().empty());
}

INSTANTIATE_TEST_SUITE_P(
    Launcher, LauncherBadConfig,
    ::testing::Values(
        BadConfig{"MissingDuration", [](json& c) { c.erase("duration"); }, "/duration", "missing"},
        BadConfig{"UnknownClock", [](json& c) { c["clock"] = "fast_forward"; }, "/clock",
                  "one of \"lockstep\", \"real_time\""},
        BadConfig{"UnknownVendor", [](json& c) { c["agents"][1]["dds"] = "opendds"; }, "/agents/1/dds",
                  "one of \"cyclone\", \"fast\""},
        BadConfig{"UnknownField", [](json& c) { c["durations"] = 3; }, "/durations", "unknown field"},
        BadConfig{"MissingFile", [](json& c) { c["sim_world"]["config"] = "no_such_world.json"; },
                  "/sim_world/config", "no_such_world.json does not exist"},
        BadConfig{"DuplicateRobot", [](json& c) { c["agents"][1]["robot"] = 1; }, "/agents/1/robot",
                  "not used by another agent"},
        BadConfig{"DomainOutOfRange", [](json& c) { c["domain"] = 500; }, "/domain", "0..230 or \"auto\""},
        BadConfig{"OwnCpuNotABoolean", [](json& c) { c["sim_world_own_cpu"] = "yes"; }, "/sim_world_own_cpu",
                  "true or false"},
        BadConfig{"NegativeDuration", [](json& c) { c["duration"] = -1; }, "/duration", "a time in seconds, at least 0.001"},
        BadConfig{"DurationBeyondTheLongestRun", [](json& c) { c["duration"] = 1e300; }, "/duration",
                  "a time in seconds, at least 0.001 (one control step) and at most 1e6"},
        BadConfig{"RobotZero", [](json& c) { c["agents"][0]["robot"] = 0; }, "/agents/0/robot",
                  "an integer from 1 to 999"},
        BadConfig{"RobotIdThatWrapsAround", [](json& c) { c["agents"][0]["robot"] = 4294967297LL; },
                  "/agents/0/robot", "an integer from 1 to 999, got the number 4294967297"},
        BadConfig{"NegativeSeed", [](json& c) { c["seed"] = -1; }, "/seed", "an integer from 0 to 2147483647"},
        BadConfig{"NotExecutable", [](json& c) { c["hub"]["executable"] = "hub.behaviour.json"; },
                  "/hub/executable", "not executable"},
        BadConfig{"ClockDisagreesWithTheHubsFile",
                  [](json& c) {
                    c["clock"] = "real_time";
                    c["hub"]["config"] = std::string(RHID_SOURCE_DIR) + "/configs/distributed/exp1/hub.json";
                  },
                  "/hub", "has \"clock\": \"lockstep\""},
        BadConfig{"MalformedJson", [](json&) {}, ":3:", "malformed JSON"}),
    [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace rhid::test
