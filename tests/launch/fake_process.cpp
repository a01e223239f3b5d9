// rhid_fake_process: a stand-in for sim_world, hub and robot_agent in the launcher's tests. It
// takes the command line of the process contract (docs/processes.md) and plays one of the
// three roles; its --config is a behaviour file that tells it what to do:
//
//   {
//     "ready_after": 0.2,          // s before it signals ready (default 0)
//     "ready": "signal",           // "signal" | "never" (keeps the fd open) | "close" (closes it unsent)
//     "exit_after": 1.0,           // s after ready: exit with "exit_code" (default: never)
//     "exit_code": 3,
//     "crash_after": 1.0,          // s after ready: kill itself with "crash_signal" (default SIGSEGV)
//     "crash_signal": "SIGSEGV",
//     "ignore_sigterm": false,     // SIGTERM is ignored (the launcher must SIGKILL it)
//     "grandchild": {              // fork a child that sleeps until killed
//       "ignore_sigterm": false, "new_session": false, "parent_death_signal": true },
//     "dds": true,                 // create a participant: sim_world publishes SimClock, agents
//                                  // publish AgentStatus, hub/agents read SimClock
//     "wait_for_readers": 0,       // sim_world: SimClock readers to wait for before the clock starts
//     "end_run": true,             // sim_world: end the run at --duration (final SimClock, exit 0)
//     "end_with_run": true,        // hub/agents: exit when they see the run end, with
//     "end_exit_code": 0,          //   this code (an agent whose acceptance failed: 1)
//     "states": ["approach"],      // agents: state names published in AgentStatus, one per
//     "state_duration": 1.0,       //   state_duration of sim time
//     "result": {"passed": true},  // written as <out>/<name>.result.json at a normal exit
//     "touch_mb": 64               // allocate and write this many MB before ready, kept to the end
//   }
//
// Every field is optional; unknown fields are errors (exit 2). The process names itself like
// the real ones: sim_world (when --clock is given), robot_agent_<id> (--robot), else hub. At
// start it writes the CPUs it may run on to <out>/<name>.cpus ("0,1").

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/dds/participant.hpp"
#include "rhid/launch/process.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<int> g_stop_signal{0};
void onStop(int sig) { g_stop_signal.store(sig); }

struct Behaviour {
  double ready_after = 0;
  std::string ready = "signal";
  std::optional<double> exit_after;
  int exit_code = 0;
  std::optional<double> crash_after;
  int crash_signal = SIGSEGV;
  bool ignore_sigterm = false;
  bool grandchild = false;
  bool grandchild_ignore_sigterm = false;
  bool grandchild_new_session = false;
  bool grandchild_death_signal = true;
  bool dds = true;
  int wait_for_readers = 0;
  bool end_run = true;
  bool end_with_run = true;
  int end_exit_code = 0;
  std::vector<std::string> states = {"idle"};
  double state_duration = 1.0;
  nlohmann::json result = {{"passed", true}};
  int touch_mb = 0;
};

Behaviour readBehaviour(const std::string& file) {
  const nlohmann::json doc = rhid::readJsonFile(file);
  rhid::JsonObject o(doc, file, "");
  Behaviour b;
  if (o.has("ready_after")) b.ready_after = o.nonNegative("ready_after");
  if (o.has("ready")) b.ready = o.choice("ready", {"signal", "never", "close"});
  if (o.has("exit_after")) b.exit_after = o.nonNegative("exit_after");
  if (o.has("exit_code")) b.exit_code = o.integer("exit_code");
  if (o.has("crash_after")) b.crash_after = o.nonNegative("crash_after");
  if (o.has("crash_signal")) {
    const auto s = rhid::launch::parseSignal(o.string("crash_signal"));
    if (!s) o.fail("crash_signal", "a signal name like \"SIGSEGV\"");
    b.crash_signal = *s;
  }
  if (o.has("ignore_sigterm")) b.ignore_sigterm = o.boolean("ignore_sigterm");
  if (o.has("grandchild")) {
    b.grandchild = true;
    rhid::JsonObject g = o.object("grandchild");
    if (g.has("ignore_sigterm")) b.grandchild_ignore_sigterm = g.boolean("ignore_sigterm");
    if (g.has("new_session")) b.grandchild_new_session = g.boolean("new_session");
    if (g.has("parent_death_signal")) b.grandchild_death_signal = g.boolean("parent_death_signal");
    g.finish();
  }
  if (o.has("dds")) b.dds = o.boolean("dds");
  if (o.has("wait_for_readers")) b.wait_for_readers = o.integer("wait_for_readers");
  if (o.has("end_run")) b.end_run = o.boolean("end_run");
  if (o.has("end_with_run")) b.end_with_run = o.boolean("end_with_run");
  if (o.has("end_exit_code")) b.end_exit_code = o.integer("end_exit_code", 0, 255);
  if (o.has("states")) {
    const auto& s = o.raw("states");
    if (!s.is_array() || s.empty()) o.fail("states", "a non-empty array of state names", &s);
    b.states.clear();
    for (const auto& n : s) {
      if (!n.is_string()) o.fail("states", "an array of strings", &s);
      b.states.push_back(n.get<std::string>());
    }
  }
  if (o.has("state_duration")) b.state_duration = o.positive("state_duration");
  if (o.has("result")) {
    b.result = o.raw("result");
    if (!b.result.is_object()) o.fail("result", "an object", &b.result);
  }
  if (o.has("touch_mb")) b.touch_mb = o.integer("touch_mb", 0, 4096);
  o.finish();
  return b;
}

void sleepFor(double s) {
  if (s <= 0) return;
  timespec ts{static_cast<time_t>(s), static_cast<long>((s - std::floor(s)) * 1e9)};
  while (nanosleep(&ts, &ts) != 0 && errno == EINTR && g_stop_signal.load() == 0) {
  }
}

// A child of the fake that sleeps until it is killed (the "grandchild" of the launcher).
pid_t startGrandchild(const Behaviour& b) {
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // Only async-signal-safe calls from here: the fake has no threads yet, but be strict anyway.
  if (b.grandchild_death_signal) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(0);
  }
  if (b.grandchild_new_session) setsid();
  struct sigaction sa {};
  sa.sa_handler = b.grandchild_ignore_sigterm ? SIG_IGN : SIG_DFL;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  close(rhid::launch::kChildReadyFd);  // the ready pipe belongs to the parent
  for (;;) pause();
}

// SimClock.finished exists in newer IDL versions only.
template <class C>
void setFinished(C& c, bool v) {
  if constexpr (requires { c.finished; }) c.finished = v;
}
template <class C>
bool finishedFlag(const C& c) {
  if constexpr (requires { c.finished; }) {
    return c.finished;
  } else {
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rhid_fake_process: plays sim_world, hub or robot_agent for the launcher's tests"};
  std::string config, dds_name = "cyclone", dds_config, out = ".", clock;
  int domain = 0, ready_fd = -1, robot = -1;
  double duration = 0;
  long long seed = 0;
  app.add_option("--config", config)->required();
  app.add_option("--domain", domain)->check(CLI::Range(0, 230));
  app.add_option("--dds", dds_name)->check(CLI::IsMember({"cyclone", "fast"}));
  app.add_option("--dds-config", dds_config);
  app.add_option("--out", out);
  app.add_option("--ready-fd", ready_fd);
  app.add_option("--robot", robot);
  app.add_option("--clock", clock)->check(CLI::IsMember({"lockstep", "real_time"}));
  app.add_option("--duration", duration);
  app.add_option("--seed", seed);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  const bool is_sim = !clock.empty();
  const bool is_agent = robot >= 0;
  const std::string name = is_sim ? "sim_world" : is_agent ? "robot_agent_" + std::to_string(robot) : "hub";

  fs::create_directories(out);
  auto file_sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>((fs::path(out) / (name + ".log")).string(), true);
  auto log = std::make_shared<spdlog::logger>(
      name, spdlog::sinks_init_list{std::make_shared<spdlog::sinks::stderr_sink_mt>(), file_sink});
  log->set_pattern("[%H:%M:%S.%e] [" + name + "] [%l] %v");
  log->flush_on(spdlog::level::info);
  log->info("fake {} (pid {}, group {}): domain {}, dds {}, config {}", name, getpid(), getpgrp(), domain, dds_name,
            config);

  Behaviour b;
  try {
    b = readBehaviour(config);
  } catch (const rhid::Error& e) {
    log->error("{}", e.what());
    return 2;
  }
  const fs::path result_file = fs::path(out) / (name + ".result.json");
  {
    // The CPUs it may run on, for the launcher's affinity test: <out>/<name>.cpus, "0,1".
    std::string cpus;
    for (int c : rhid::launch::allowedCpus()) {
      if (!cpus.empty()) cpus += ',';
      cpus += std::to_string(c);
    }
    std::ofstream(fs::path(out) / (name + ".cpus")) << cpus << '\n';
  }
  auto writeResult = [&](nlohmann::json r) { std::ofstream(result_file) << r.dump(2) << '\n'; };

  struct sigaction sa {};
  sa.sa_handler = onStop;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  if (b.ignore_sigterm) {
    signal(SIGTERM, SIG_IGN);
    log->info("ignoring SIGTERM");
  } else {
    sigaction(SIGTERM, &sa, nullptr);
  }

  if (b.grandchild) {
    const pid_t g = startGrandchild(b);
    std::ofstream(fs::path(out) / (name + ".grandchild.pid")) << g << '\n';
    log->info("started a grandchild, pid {}", g);
  }

  // DDS endpoints first, then the ready signal (the contract's order).
  std::unique_ptr<rhid::dds::Participant> participant;
  rhid::dds::Writer<rhid::msg::SimClock> clock_writer;
  rhid::dds::Reader<rhid::msg::SimClock> clock_reader;
  rhid::dds::Writer<rhid::msg::AgentStatus> status_writer;
  if (b.dds) {
    participant = rhid::dds::makeParticipant(dds_name, domain, {dds_config, name});
    if (is_sim) {
      auto spec = rhid::dds::defaultTopic<rhid::msg::SimClock>();
      if (clock == "lockstep") spec.qos = rhid::dds::qos::forLockstep(spec.qos);
      clock_writer = participant->createWriter<rhid::msg::SimClock>(spec);
    } else {
      // Asks for no deadline and an infinite lease: matches sim_world in either clock mode.
      auto spec = rhid::dds::defaultTopic<rhid::msg::SimClock>();
      spec.qos.deadline = rhid::dds::kInfinite;
      spec.qos.lease = rhid::dds::kInfinite;
      clock_reader = participant->createReader<rhid::msg::SimClock>(spec);
      if (is_agent) status_writer = participant->createWriter<rhid::msg::AgentStatus>();
    }
  }

  // Resident memory the launcher's peak-RSS figure must see: every page written.
  std::vector<char> ballast(static_cast<std::size_t>(b.touch_mb) << 20);
  for (std::size_t i = 0; i < ballast.size(); i += 4096) ballast[i] = static_cast<char>(i >> 12);
  long ballast_sum = 0;  // read back and logged, so that the writes cannot be optimized away
  for (std::size_t i = 0; i < ballast.size(); i += 4096) ballast_sum += ballast[i];
  if (b.touch_mb > 0) log->info("holding {} MB (checksum {})", b.touch_mb, ballast_sum);
  sleepFor(b.ready_after);
  if (ready_fd >= 0) {
    if (b.ready == "signal") {
      const char line[] = "ready\n";
      [[maybe_unused]] const ssize_t n = write(ready_fd, line, sizeof line - 1);
      close(ready_fd);
      log->info("ready");
    } else if (b.ready == "close") {
      close(ready_fd);
      log->info("closed the ready fd without signalling ready");
    } else {
      log->info("configured never to become ready");
    }
  }

  if (is_sim && b.wait_for_readers > 0 && clock_writer) {
    if (!clock_writer.waitForMatched(b.wait_for_readers, std::chrono::seconds(30))) {
      log->error("missing peers: only {} of {} SimClock readers matched within 30 s", clock_writer.status().matched,
                 b.wait_for_readers);
      return 1;
    }
  }

  const auto t_ready = Clock::now();
  auto since = [&] { return std::chrono::duration<double>(Clock::now() - t_ready).count(); };
  std::uint64_t step = 0;
  const std::int64_t step_ns = 20'000'000;  // 50 Hz clock, real time
  double last_status = -1;
  double latest_sim_time = 0;
  bool sim_seen = false;

  for (;;) {
    if (const int sig = g_stop_signal.load(); sig != 0) {
      log->info("stopping on {}", rhid::launch::signalName(sig));
      nlohmann::json r = b.result;
      r["error"] = "terminated by " + rhid::launch::signalName(sig);
      writeResult(r);
      return 128 + sig;
    }
    const double t = since();
    if (b.crash_after && t >= *b.crash_after) {
      log->info("crashing with {}", rhid::launch::signalName(b.crash_signal));
      signal(b.crash_signal, SIG_DFL);
      raise(b.crash_signal);
      return 99;  // not reached for fatal signals
    }
    if (b.exit_after && t >= *b.exit_after) {
      log->info("exiting with code {} as configured", b.exit_code);
      writeResult(b.result);
      return b.exit_code;
    }
    if (is_sim) {
      const std::int64_t sim_ns = static_cast<std::int64_t>(t * 1e9);
      const bool last = b.end_run && sim_ns >= static_cast<std::int64_t>(duration * 1e9);
      if (clock_writer) {
        rhid::msg::SimClock c;
        step = static_cast<std::uint64_t>(sim_ns / step_ns);
        c.step = step;
        c.sim_time_ns = last ? static_cast<std::int64_t>(duration * 1e9) : sim_ns;
        c.step_ns = step_ns;
        c.mode = clock == "lockstep" ? rhid::msg::ClockMode::Lockstep : rhid::msg::ClockMode::RealTime;
        c.real_time_factor = 1.0;
        setFinished(c, last);
        clock_writer.write(c);
      }
      if (last) {
        if (clock_writer) clock_writer.waitForAcknowledgments(std::chrono::seconds(2));
        log->info("run ended at {} s", duration);
        writeResult(b.result);
        return 0;
      }
    } else if (clock_reader) {
      rhid::msg::SimClock c;
      bool finished = false;
      while (clock_reader.takeLatest(c)) {
        sim_seen = true;
        latest_sim_time = static_cast<double>(c.sim_time_ns) * 1e-9;
        finished = finished || finishedFlag(c);
      }
      const bool sim_gone = sim_seen && clock_reader.status().matched == 0;
      if (b.end_with_run && (finished || sim_gone)) {
        log->info("the run ended ({}) at sim time {} s", finished ? "final SimClock" : "sim_world left", latest_sim_time);
        writeResult(b.result);
        return b.end_exit_code;
      }
      if (status_writer && t - last_status >= 0.1) {
        last_status = t;
        rhid::msg::AgentStatus s;
        s.robot_id = robot;
        s.stamp_ns = static_cast<std::int64_t>(latest_sim_time * 1e9);
        const auto k = static_cast<std::size_t>(latest_sim_time / b.state_duration);
        s.state_index = static_cast<std::int32_t>(std::min(k, b.states.size() - 1));
        s.state_name.assignTruncated(b.states[static_cast<std::size_t>(s.state_index)]);
        s.phase = rhid::msg::AgentPhase::Moving;
        s.position_error = 0.1 * std::exp(-latest_sim_time);
        s.orientation_error = 0.01 * std::exp(-latest_sim_time);
        s.health = rhid::msg::Health::Ok;
        status_writer.write(s);
      }
    }
    sleepFor(0.01);
  }
}
