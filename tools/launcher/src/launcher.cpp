#include "rhid/launch/launcher.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "rhid/common/error.hpp"
#include "rhid/launch/config.hpp"
#include "rhid/launch/domain.hpp"
#include "rhid/launch/monitor.hpp"
#include "rhid/launch/process.hpp"
#include "rhid/launch/report.hpp"

namespace fs = std::filesystem;

namespace rhid::launch {

namespace {

using Clock = std::chrono::steady_clock;

sigset_t handledSignals() {
  sigset_t s;
  sigemptyset(&s);
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGCHLD}) sigaddset(&s, sig);
  return s;
}

std::string formatDouble(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

std::string indent(const std::string& text, const std::string& prefix) {
  std::string out;
  std::size_t start = 0;
  while (start < text.size()) {
    const auto nl = text.find('\n', start);
    out += prefix + text.substr(start, nl == std::string::npos ? std::string::npos : nl - start) + '\n';
    if (nl == std::string::npos) break;
    start = nl + 1;
  }
  return out;
}

struct Child {
  const ProcessEntry* entry = nullptr;
  std::vector<std::string> argv;
  fs::path console;  // the child's stdout + stderr, captured by the launcher
  fs::path log;      // the child's own log
  fs::path result;
  pid_t pid = -1;
  double started_at = 0;
  int ready_fd = -1;
  std::string ready_text;
  bool ready = false;
  double ready_at = -1;
  double ready_closed_at = -1;  // EOF on the ready pipe without "ready"
  std::optional<ExitStatus> exit;
  double exited_at = -1;
  // From wait4 when reaped: the process's peak resident set and its CPU time.
  std::optional<double> peak_rss_mb, cpu_user_s, cpu_system_s;
  bool exit_seen = false;       // the main loop has judged this exit
  bool terminated = false;      // the launcher sent SIGTERM while it ran
  bool killed = false;          // ... and SIGKILL after the grace period

  const std::string& name() const { return entry->name; }
  std::string outputTail(std::size_t lines) const {
    std::string t = tailOfFile(console, lines);
    if (t.empty()) t = tailOfFile(log, lines);
    return t;
  }
};

class Launch {
 public:
  Launch(const LaunchOptions& options, LaunchConfig config) : o_(options), c_(std::move(config)) {}
  ~Launch() {
    if (!torn_down_) emergencyStop();
    for (auto& ch : children_)
      if (ch.ready_fd >= 0) close(ch.ready_fd);
    if (sigfd_ >= 0) close(sigfd_);
  }

  int run();

 private:
  double now() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }
  void setupRunFolder();
  void setupLogging();
  void chooseDomain();
  void startAll();
  void pollOnce(double max_wait_s);
  void drainSignals();
  void readReady(Child& ch);
  void reap();
  void fail(const std::string& message, const Child* who);
  std::vector<ProcessInfo> liveProcesses() const;
  void teardown();
  void emergencyStop();
  void printProgress();
  void progress(const std::string& line);
  int finish();

  LaunchOptions o_;
  LaunchConfig c_;
  Clock::time_point t0_ = Clock::now();
  fs::path out_;
  int domain_ = -1;
  DomainClaim claim_;
  int sigfd_ = -1;
  int interrupt_ = 0;           // first stop signal received
  bool interrupt_again_ = false;
  std::vector<Child> children_;
  std::unique_ptr<RunMonitor> monitor_;
  std::shared_ptr<spdlog::logger> log_;
  std::shared_ptr<spdlog::logger> progress_log_;  // run folder only
  std::vector<std::string> failures_;             // first = the cause
  std::string failed_process_;
  std::vector<std::string> deferred_failures_;  // agents that died with agent_failure "continue"
  std::string deferred_failed_process_;
  bool all_ready_ = false;
  double all_ready_at_ = -1;
  double run_ended_at_ = -1;    // sim_world exited 0
  double next_progress_ = 0;
  std::vector<std::string> left_behind_;  // processes other than the children found at teardown
  std::vector<std::string> not_stopped_;  // still there after SIGKILL (should never happen)
  dds::Vendor monitor_vendor_ = dds::Vendor::Cyclone;
  bool qos_warned_ = false;
  bool torn_down_ = false;
};

void Launch::setupRunFolder() {
  std::error_code ec;
  fs::create_directories(o_.out, ec);
  if (ec) throw Error(o_.out.string() + ": cannot create the run folder (" + ec.message() + ")");
  out_ = fs::canonical(o_.out, ec);
  if (ec) throw Error(o_.out.string() + ": cannot resolve the run folder (" + ec.message() + ")");
  // Files a previous run left under the same names would be read as this run's.
  std::vector<fs::path> stale = {out_ / "summary.json", out_ / "launcher.log"};
  for (const auto* p : c_.processes()) {
    for (const char* suffix : {".log", ".console.log", ".result.json"}) stale.push_back(out_ / (p->name + suffix));
  }
  for (const auto& f : stale) fs::remove(f, ec);
}

void Launch::setupLogging() {
  auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>((out_ / "launcher.log").string(), true);
  auto err = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  log_ = std::make_shared<spdlog::logger>("rhid_launch", spdlog::sinks_init_list{err, file});
  log_->set_pattern("[%H:%M:%S.%e] [launch] [%l] %v");
  log_->flush_on(spdlog::level::info);
  progress_log_ = std::make_shared<spdlog::logger>("rhid_launch_progress", file);
  progress_log_->set_pattern("[%H:%M:%S.%e] [launch] [progress] %v");
  progress_log_->flush_on(spdlog::level::info);
}

void Launch::chooseDomain() {
  if (o_.domain) {
    domain_ = *o_.domain;
  } else if (c_.domain) {
    domain_ = *c_.domain;
  } else {
    claim_ = claimDomain(static_cast<std::uint64_t>(getpid()), kAutoDomainFirst, kAutoDomainLast);
    domain_ = claim_.domain();
  }
}

void Launch::startAll() {
  for (const ProcessEntry* p : c_.processes()) {
    Child ch;
    ch.entry = p;
    ch.console = out_ / (p->name + ".console.log");
    ch.log = out_ / (p->name + ".log");
    ch.result = out_ / (p->name + ".result.json");
    std::vector<std::string>& a = ch.argv;
    a.push_back(p->executable.string());
    if (p->role == Role::RobotAgent) {
      a.insert(a.end(), {"--robot", std::to_string(p->robot)});
    }
    a.insert(a.end(), {"--config", p->config.string(), "--domain", std::to_string(domain_), "--dds",
                       std::string(dds::vendorName(p->vendor))});
    if (auto it = c_.dds_config.find(p->vendor); it != c_.dds_config.end()) {
      a.insert(a.end(), {"--dds-config", it->second.string()});
    }
    if (p->role == Role::SimWorld) a.insert(a.end(), {"--clock", std::string(clockName(c_.clock))});
    a.insert(a.end(), {"--out", out_.string()});
    if (p->role == Role::SimWorld) {
      a.insert(a.end(), {"--duration", formatDouble(c_.duration)});
      if (c_.seed) a.insert(a.end(), {"--seed", std::to_string(*c_.seed)});
    }
    a.insert(a.end(), {"--ready-fd", std::to_string(kChildReadyFd)});
    children_.push_back(std::move(ch));
  }
  // CPU affinity: sim_world alone on the last allowed CPU, the others on the rest.
  std::vector<int> sim_cpus, other_cpus;
  if (c_.sim_world_own_cpu) {
    const std::vector<int> cpus = allowedCpus();
    if (cpus.size() >= 2) {
      sim_cpus = {cpus.back()};
      other_cpus.assign(cpus.begin(), cpus.end() - 1);
      log_->info("sim_world_own_cpu: sim_world on CPU {}, the other processes on the other {}", cpus.back(), other_cpus.size());
    } else {
      log_->warn("sim_world_own_cpu: the launcher may use {} CPU(s), at least 2 are needed: nothing pinned", cpus.size());
    }
  }
  for (auto& ch : children_) {
    const int console = open(ch.console.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_APPEND, 0644);
    if (console < 0) throw Error(ch.console.string() + ": cannot create (" + std::string(strerror(errno)) + ")");
    const Pipe ready = makePipe();
    SpawnOptions so;
    so.argv = ch.argv;
    so.cwd = out_;
    so.stdout_fd = console;
    so.stderr_fd = console;
    so.ready_fd = ready.write_fd;
    so.parent_death_signal = SIGKILL;
    so.cpus = ch.entry->role == Role::SimWorld ? sim_cpus : other_cpus;
    try {
      ch.pid = spawn(so);
    } catch (const SpawnError& e) {
      close(console);
      close(ready.read_fd);
      close(ready.write_fd);
      fail(std::string("cannot start ") + ch.name() + ": " + e.what(), &ch);
      return;
    }
    close(console);
    close(ready.write_fd);  // only the child holds it now: EOF tells us it closed or died
    ch.ready_fd = ready.read_fd;
    fcntl(ch.ready_fd, F_SETFL, fcntl(ch.ready_fd, F_GETFL) | O_NONBLOCK);
    ch.started_at = now();
    std::string cmd;
    for (const auto& s : ch.argv) cmd += (cmd.empty() ? "" : " ") + s;
    log_->info("started {} (pid {}): {}", ch.name(), ch.pid, cmd);
  }
}

void Launch::drainSignals() {
  signalfd_siginfo si{};
  while (read(sigfd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
    const int sig = static_cast<int>(si.ssi_signo);
    if (sig == SIGCHLD) continue;  // reap() runs after every poll
    if (interrupt_ == 0) {
      interrupt_ = sig;
      log_->warn("received {} (from pid {}): stopping the run", signalName(sig), si.ssi_pid);
    } else {
      interrupt_again_ = true;
      log_->warn("received {} again: killing without waiting for the grace period", signalName(sig));
    }
  }
}

void Launch::readReady(Child& ch) {
  char buf[256];
  for (;;) {
    const ssize_t n = read(ch.ready_fd, buf, sizeof buf);
    if (n > 0) {
      ch.ready_text.append(buf, static_cast<std::size_t>(n));
      if (!ch.ready && ch.ready_text.rfind("ready\n", 0) == 0) {
        ch.ready = true;
        ch.ready_at = now();
        log_->info("{} is ready ({} after its start)", ch.name(), seconds(ch.ready_at - ch.started_at));
      }
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
    // EOF (or an error): the child closed its end or died.
    if (!ch.ready && ch.ready_text == "ready") {
      ch.ready = true;
      ch.ready_at = now();
      log_->info("{} is ready ({} after its start)", ch.name(), seconds(ch.ready_at - ch.started_at));
    }
    if (!ch.ready) ch.ready_closed_at = now();
    close(ch.ready_fd);
    ch.ready_fd = -1;
    return;
  }
}

// A child's exit as the summary tells it; a started child whose exit was never collected says so.
std::string exitText(const Child& ch) {
  if (ch.exit) return ch.exit->describe();
  return ch.pid > 0 ? "exit not collected" : "not started";
}

void Launch::reap() {
  for (;;) {
    int status = 0;
    struct rusage ru {};
    const pid_t pid = wait4(-1, &status, WNOHANG, &ru);
    if (pid <= 0) return;
    bool ours = false;
    for (auto& ch : children_) {
      if (ch.pid != pid) continue;
      ours = true;
      ch.exit = ExitStatus::fromWaitStatus(status);
      ch.exited_at = now();
      ch.peak_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;  // Linux: kilobytes
      ch.cpu_user_s = static_cast<double>(ru.ru_utime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_utime.tv_usec);
      ch.cpu_system_s = static_cast<double>(ru.ru_stime.tv_sec) + 1e-6 * static_cast<double>(ru.ru_stime.tv_usec);
      auto level = ch.exit->success() || ch.terminated ? spdlog::level::info : spdlog::level::err;
      log_->log(level, "{} (pid {}) {}{}", ch.name(), pid, ch.exit->describe(),
                ch.terminated ? " after the launcher's SIGTERM" : "");
    }
    if (!ours) log_->info("reaped pid {} (a descendant that outlived its parent): {}", pid,
                          ExitStatus::fromWaitStatus(status).describe());
  }
}

void Launch::pollOnce(double max_wait_s) {
  std::vector<pollfd> fds;
  std::vector<Child*> who;
  fds.push_back({sigfd_, POLLIN, 0});
  who.push_back(nullptr);
  for (auto& ch : children_) {
    if (ch.ready_fd < 0) continue;
    fds.push_back({ch.ready_fd, POLLIN, 0});
    who.push_back(&ch);
  }
  const int ms = static_cast<int>(std::clamp(max_wait_s * 1000.0, 0.0, 1000.0));
  const int n = poll(fds.data(), fds.size(), ms);
  if (n > 0) {
    if (fds[0].revents != 0) drainSignals();
    for (std::size_t i = 1; i < fds.size(); ++i)
      if (fds[i].revents != 0) readReady(*who[i]);
  }
  reap();
}

void Launch::fail(const std::string& message, const Child* who) {
  if (failures_.empty() && who != nullptr) failed_process_ = who->name();
  failures_.push_back(message);
  log_->error("{}", message);
}

std::vector<ProcessInfo> Launch::liveProcesses() const {
  const auto table = listProcesses();
  std::set<pid_t> groups;
  for (const auto& ch : children_)
    if (ch.pid > 0) groups.insert(ch.pid);
  std::set<pid_t> desc;
  for (const auto& p : descendantsOf(getpid(), table)) desc.insert(p.pid);
  std::vector<ProcessInfo> out;
  for (const auto& p : table) {
    if (p.zombie() || p.pid == getpid()) continue;
    if (desc.count(p.pid) > 0 || groups.count(p.pgrp) > 0) out.push_back(p);
  }
  return out;
}

// Only when run() did not get to teardown() (an exception): kill everything at once.
void Launch::emergencyStop() {
  torn_down_ = true;
  for (const auto& ch : children_)
    if (ch.pid > 0) killpg(ch.pid, SIGKILL);
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  for (;;) {
    const auto live = liveProcesses();
    for (const auto& p : live) kill(p.pid, SIGKILL);
    while (waitpid(-1, nullptr, WNOHANG) > 0) {
    }
    if (descendantsOf(getpid(), listProcesses()).empty() || Clock::now() > deadline) break;
    usleep(10000);
  }
}

void Launch::teardown() {
  torn_down_ = true;
  reap();
  auto live = liveProcesses();
  std::set<pid_t> child_pids;
  for (const auto& ch : children_)
    if (ch.pid > 0) child_pids.insert(ch.pid);
  {
    // Name each extra process after the child it came from (its group, or its parents).
    const auto table = listProcesses();
    std::map<pid_t, pid_t> parent;
    for (const auto& p : table) parent[p.pid] = p.ppid;
    auto owner = [&](const ProcessInfo& p) -> std::string {
      for (const auto& ch : children_)
        if (ch.pid == p.pgrp) return ch.name();
      for (pid_t q = p.ppid, hops = 0; q > 1 && hops < 64; ++hops) {
        for (const auto& ch : children_)
          if (ch.pid == q) return ch.name();
        const auto it = parent.find(q);
        if (it == parent.end()) break;
        q = it->second;
      }
      return "an exited child";
    };
    for (const auto& p : live) {
      if (child_pids.count(p.pid) == 0)
        left_behind_.push_back(p.comm + " (pid " + std::to_string(p.pid) + ", group " + std::to_string(p.pgrp) +
                               ") from " + owner(p));
    }
  }
  // Signals the process group of every child; a child is flagged (terminated / killed) only if
  // it still runs itself: one that exited by itself and awaits reaping is judged on its own
  // exit and result.
  auto signalChildren = [&](int sig, bool Child::*flag) {
    std::set<pid_t> running;
    for (const auto& p : live) running.insert(p.pid);
    for (auto& ch : children_) {
      if (ch.pid <= 0) continue;
      if (!ch.exit && running.count(ch.pid)) ch.*flag = true;
      killpg(ch.pid, sig);
    }
  };
  // Nothing running (a child that exited between the reap above and the table scan is a
  // zombie, not live): no signal to send, but still the reaping below, or its exit would
  // go unreported.
  if (!live.empty()) {
    std::string names;
    for (const auto& p : live) names += (names.empty() ? "" : ", ") + p.comm + " " + std::to_string(p.pid);
    log_->info("stopping {} process(es): {} (SIGTERM, SIGKILL after {})", live.size(), names, seconds(o_.grace));
    // The whole process group of every child, then anything else that descends from us (a
    // grandchild that left its group).
    signalChildren(SIGTERM, &Child::terminated);
    std::set<pid_t> groups(child_pids.begin(), child_pids.end());
    for (const auto& p : live)
      if (groups.count(p.pgrp) == 0) kill(p.pid, SIGTERM);

    const double deadline = now() + o_.grace;
    while (!live.empty() && now() < deadline && !interrupt_again_) {
      pollOnce(std::min(0.05, deadline - now()));
      live = liveProcesses();
    }
    if (!live.empty()) {
      names.clear();
      for (const auto& p : live) names += (names.empty() ? "" : ", ") + p.comm + " " + std::to_string(p.pid);
      log_->warn("still running after {}: {}; sending SIGKILL", seconds(o_.grace), names);
      signalChildren(SIGKILL, &Child::killed);
      for (const auto& p : live) kill(p.pid, SIGKILL);
      const double kill_deadline = now() + 10.0;
      while (!live.empty() && now() < kill_deadline) {
        pollOnce(0.02);
        live = liveProcesses();
        for (const auto& p : live) kill(p.pid, SIGKILL);  // also any newly forked one
      }
    }
  }
  // Zombies of our own children and of orphans handed to us: reap them all.
  const double reap_deadline = now() + 2.0;
  while (!descendantsOf(getpid(), listProcesses()).empty() && now() < reap_deadline) pollOnce(0.02);
  for (const auto& p : liveProcesses())
    not_stopped_.push_back(p.comm + " (pid " + std::to_string(p.pid) + ", state " + p.state + ")");
  if (!not_stopped_.empty()) log_->error("processes still present after SIGKILL: {}", not_stopped_.size());
}

void Launch::progress(const std::string& line) {
  char prefix[48];
  std::snprintf(prefix, sizeof prefix, "[launch t+%6.1f s] ", now());
  std::cout << prefix << line << std::endl;
  progress_log_->info("{}", line);
}

void Launch::printProgress() {
  if (!all_ready_) {
    std::string waiting;
    for (const auto& ch : children_)
      if (!ch.ready && !ch.exit) waiting += (waiting.empty() ? "" : ", ") + ch.name();
    progress("waiting for the ready signal of: " + waiting);
    return;
  }
  std::vector<int> robots;
  for (const auto& a : c_.agents) robots.push_back(a.robot);
  if (!monitor_) {
    progress("running (no DDS monitor)");
    return;
  }
  const auto& snap = monitor_->update();
  std::string line = progressLine(snap, robots);
  std::string exited;
  for (const auto& ch : children_)
    if (ch.exit) exited += (exited.empty() ? "" : ", ") + ch.name();
  if (!exited.empty()) line += " | exited: " + exited;
  progress(line);
  if (!qos_warned_) {
    const auto bad = monitor_->incompatibleTopics();
    if (!bad.empty()) {
      qos_warned_ = true;
      std::string t;
      for (const auto& b : bad) t += (t.empty() ? "" : ", ") + b;
      log_->warn("the launcher's monitor found writers with incompatible QoS on: {}", t);
    }
  }
}

int Launch::run() {
  if (o_.vendor) {
    c_.sim_world.vendor = *o_.vendor;
    c_.hub.vendor = *o_.vendor;
    for (auto& a : c_.agents) a.vendor = *o_.vendor;
    c_.monitor_vendor = *o_.vendor;
  }
  monitor_vendor_ = c_.monitor_vendor.value_or(c_.sim_world.vendor);
  setupRunFolder();
  setupLogging();
  chooseDomain();
  sigset_t mask = handledSignals();
  sigfd_ = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  if (sigfd_ < 0) throw Error(std::string("signalfd failed: ") + strerror(errno));
  log_->info("run \"{}\" from {}: domain {}{}, clock {}, duration {} s, {} processes, run folder {}", c_.name,
             c_.file.string(), domain_, claim_.held() ? " (auto)" : "", clockName(c_.clock),
             formatDouble(c_.duration), c_.processes().size(), out_.string());

  // Children are forked before the monitor starts any middleware thread.
  startAll();
  if (failures_.empty()) {
    try {
      const auto it = c_.dds_config.find(monitor_vendor_);
      monitor_ = std::make_unique<RunMonitor>(monitor_vendor_, domain_,
                                              it == c_.dds_config.end() ? std::string() : it->second.string());
    } catch (const std::exception& e) {
      log_->warn("no progress from DDS: cannot create the launcher's participant ({})", e.what());
    }
  }
  next_progress_ = now() + o_.progress_period;

  while (failures_.empty() && interrupt_ == 0) {
    pollOnce(std::max(0.0, next_progress_ - now()));
    if (interrupt_ != 0) break;

    for (auto& ch : children_) {
      if (!ch.exit || ch.exit_seen) continue;
      ch.exit_seen = true;
      if (!ch.exit->success()) {
        // After the run end: sim_world has exited 0, or the launcher's monitor has seen its final
        // step (an agent that judges its acceptance at the final step may exit first).
        if (monitor_ && run_ended_at_ < 0) monitor_->update();
        const bool after_end = run_ended_at_ >= 0 || (monitor_ && monitor_->finalStepSeen());
        const char* when = !ch.ready ? " before signalling ready" : after_end ? " after the run end" : " during the run";
        const std::string what = ch.name() + " " + ch.exit->describe() + when + " (pid " + std::to_string(ch.pid) + ")";
        const std::string tail = ch.outputTail(8);
        if (c_.continue_on_agent_failure && ch.ready && ch.entry->role == Role::RobotAgent && run_ended_at_ < 0) {
          // The run goes on (or, after its final step, finishes): sim_world holds this robot;
          // the failure fails the run at the end.
          if (deferred_failures_.empty()) deferred_failed_process_ = ch.name();
          deferred_failures_.push_back(what);
          if (after_end)
            log_->error("{}; the others finish the run (agent_failure: continue)", what);
          else
            log_->error("{}; the run continues (agent_failure: continue), sim_world holds its robot", what);
          if (!tail.empty()) log_->error("last lines of {}:\n{}", ch.console.string(), indent(tail, "    "));
          continue;
        }
        fail(what, &ch);
        if (!tail.empty()) log_->error("last lines of {}:\n{}", ch.console.string(), indent(tail, "    "));
      } else if (!ch.ready) {
        fail(ch.name() + " exited with code 0 before signalling ready", &ch);
      } else if (ch.entry->role == Role::SimWorld) {
        run_ended_at_ = now();
        log_->info("sim_world ended the run; the others have {} to exit", seconds(o_.timeout_exit));
      }
    }
    if (!failures_.empty()) break;

    for (auto& ch : children_) {
      if (ch.ready || ch.exit) continue;
      if (ch.ready_closed_at >= 0 && now() - ch.ready_closed_at > 1.0) {
        fail(ch.name() + " closed its ready fd without writing \"ready\" (it wrote \"" + ch.ready_text +
                 "\"; pid " + std::to_string(ch.pid) + " still running)",
             &ch);
        break;
      }
      if (now() - ch.started_at > o_.timeout_ready) {
        std::string tail = ch.outputTail(10);
        fail(ch.name() + " did not signal ready within " + seconds(o_.timeout_ready) + " (pid " +
                 std::to_string(ch.pid) + ", still running); last lines of its output (" + ch.console.string() +
                 "):\n" + (tail.empty() ? std::string("    (nothing)\n") : indent(tail, "    ")),
             &ch);
        break;
      }
    }
    if (!failures_.empty()) break;

    if (!all_ready_ && std::all_of(children_.begin(), children_.end(), [](const Child& c) { return c.ready; })) {
      all_ready_ = true;
      all_ready_at_ = now();
      log_->info("all {} processes are ready after {}", children_.size(), seconds(all_ready_at_));
    }
    if (std::all_of(children_.begin(), children_.end(), [](const Child& c) { return c.exit.has_value(); })) break;
    if (run_ended_at_ >= 0 && now() - run_ended_at_ > o_.timeout_exit) {
      std::string names;
      for (const auto& ch : children_)
        if (!ch.exit) names += (names.empty() ? "" : ", ") + ch.name();
      fail(names + " did not exit within " + seconds(o_.timeout_exit) + " after sim_world ended the run", nullptr);
      break;
    }
    if (o_.timeout > 0 && now() > o_.timeout) {
      fail("the run did not end within --timeout " + seconds(o_.timeout), nullptr);
      break;
    }
    if (now() >= next_progress_) {
      printProgress();
      next_progress_ += o_.progress_period;
      if (next_progress_ < now()) next_progress_ = now() + o_.progress_period;
    }
  }
  // One last look at what the run published, then stop everything.
  if (monitor_ && all_ready_) printProgress();
  for (const std::string& f : deferred_failures_) {
    if (failures_.empty()) failed_process_ = deferred_failed_process_;
    failures_.push_back(f);
  }
  teardown();
  monitor_.reset();
  return finish();
}

int Launch::finish() {
  // Results and acceptance.
  std::vector<std::string> problems;
  std::vector<RobotReport> robots;
  nlohmann::json procs = nlohmann::json::array();
  for (const auto& ch : children_) {
    const ResultFile r = readResultFile(ch.result);
    const bool clean_exit = ch.exit && ch.exit->success();
    if (ch.terminated) {
      // Stopped by the launcher: its result (if any) says so; nothing more to judge.
    } else if (!r.present) {
      if (clean_exit) problems.push_back(ch.name() + " exited with code 0 but wrote no result file " + ch.result.string());
    } else if (!r.problem.empty()) {
      problems.push_back(ch.name() + ": result file " + ch.result.string() + " " + r.problem);
    } else {
      if (r.passed && !*r.passed) {
        problems.push_back(ch.name() + " did not pass (\"passed\": false in " + ch.result.string() + ")" +
                           (r.error ? ": " + *r.error : std::string()));
      } else if (r.error) {
        problems.push_back(ch.name() + " reported an error: " + *r.error);
      }
      if (ch.entry->role == Role::RobotAgent && !r.passed && clean_exit) {
        problems.push_back(ch.name() + ": result file " + ch.result.string() + " has no boolean \"passed\"");
      }
    }
    if (ch.entry->role == Role::RobotAgent) {
      RobotReport rr;
      rr.robot = ch.entry->robot;
      rr.process = ch.name();
      rr.passed = r.passed;
      if (r.present && r.problem.empty()) rr.states = statesOf(r.value);
      robots.push_back(std::move(rr));
    }
    nlohmann::json j = {{"name", ch.name()},
                        {"role", roleName(ch.entry->role)},
                        {"vendor", dds::vendorName(ch.entry->vendor)},
                        {"pid", ch.pid},
                        {"command", ch.argv},
                        {"ready", ch.ready},
                        {"ready_after_s", ch.ready ? nlohmann::json(ch.ready_at - ch.started_at) : nlohmann::json()},
                        {"exit", ch.exit ? ch.exit->toJson() : nlohmann::json()},
                        {"exit_description", exitText(ch)},
                        {"exited_at_s", ch.exit ? nlohmann::json(ch.exited_at) : nlohmann::json()},
                        {"peak_rss_mb", ch.peak_rss_mb ? nlohmann::json(*ch.peak_rss_mb) : nlohmann::json()},
                        {"cpu_user_s", ch.cpu_user_s ? nlohmann::json(*ch.cpu_user_s) : nlohmann::json()},
                        {"cpu_system_s", ch.cpu_system_s ? nlohmann::json(*ch.cpu_system_s) : nlohmann::json()},
                        {"terminated_by_launcher", ch.terminated},
                        {"killed_after_grace", ch.killed},
                        {"log", ch.log.filename().string()},
                        {"console", ch.console.filename().string()},
                        {"result_file", ch.result.filename().string()},
                        {"result", r.present && r.problem.empty() ? r.value : nlohmann::json()}};
    if (ch.entry->role == Role::RobotAgent) j["robot"] = ch.entry->robot;
    procs.push_back(std::move(j));
  }

  const bool interrupted = interrupt_ != 0;
  const bool passed = !interrupted && failures_.empty() && problems.empty() && not_stopped_.empty();
  const std::string outcome = interrupted ? "interrupted" : (passed ? "passed" : "failed");
  nlohmann::json robots_json = nlohmann::json::array();
  for (const auto& r : robots) {
    nlohmann::json states = nlohmann::json::array();
    for (const auto& s : r.states) states.push_back(toJson(s));
    robots_json.push_back({{"robot", r.robot},
                           {"process", r.process},
                           {"passed", r.passed ? nlohmann::json(*r.passed) : nlohmann::json()},
                           {"states", states}});
  }
  nlohmann::json summary = {{"run", c_.name},
                            {"config", c_.file.string()},
                            {"outcome", outcome},
                            {"passed", passed},
                            {"failed_process", failed_process_.empty() ? nlohmann::json() : nlohmann::json(failed_process_)},
                            {"failures", failures_},
                            {"problems", problems},
                            {"interrupted_by", interrupted ? nlohmann::json(signalName(interrupt_)) : nlohmann::json()},
                            {"domain", domain_},
                            {"domain_auto", claim_.held()},
                            {"clock", clockName(c_.clock)},
                            {"duration", c_.duration},
                            {"monitor_vendor", dds::vendorName(monitor_vendor_)},
                            {"wall_time_s", now()},
                            {"all_ready_after_s", all_ready_ ? nlohmann::json(all_ready_at_) : nlohmann::json()},
                            {"left_behind", left_behind_},
                            {"not_stopped", not_stopped_},
                            {"processes", procs},
                            {"robots", robots_json}};
  {
    std::ofstream f(out_ / "summary.json");
    f << summary.dump(2) << '\n';
  }

  std::ostringstream os;
  os << "\n=== run " << c_.name << ": " << (interrupted ? "INTERRUPTED by " + signalName(interrupt_) : passed ? "PASSED" : "FAILED")
     << " (" << seconds(now()) << ", domain " << domain_ << ") ===\n";
  for (const auto& f : failures_) os << "failure: " << f << (f.empty() || f.back() != '\n' ? "\n" : "");
  for (const auto& p : problems) os << "problem: " << p << '\n';
  for (const auto& l : left_behind_) os << "left behind and stopped: " << l << '\n';
  for (const auto& l : not_stopped_) os << "COULD NOT STOP: " << l << '\n';
  std::size_t w = 0;
  for (const auto& ch : children_) w = std::max(w, ch.name().size());
  for (const auto& ch : children_) {
    std::string name = ch.name();
    name.resize(w, ' ');
    std::string vendor(dds::vendorName(ch.entry->vendor));
    vendor.resize(7, ' ');
    os << "  " << name << "  " << vendor << "  pid " << ch.pid << "  "
       << (ch.ready ? "ready after " + seconds(ch.ready_at - ch.started_at) : std::string("never ready")) << "  "
       << exitText(ch)
       << (ch.killed ? " (SIGKILL after the grace period)" : ch.terminated ? " (stopped by the launcher)" : "");
    if (ch.peak_rss_mb) {
      char usage[96];
      std::snprintf(usage, sizeof usage, "  peak RSS %.1f MB, CPU %.1f s user + %.1f s system", *ch.peak_rss_mb,
                    *ch.cpu_user_s, *ch.cpu_system_s);
      os << usage;
    }
    os << '\n';
  }
  os << '\n' << robotTable(robots);
  os << "run folder: " << out_.string() << " (summary.json, <process>.log, <process>.result.json)\n";
  std::cout << os.str() << std::flush;
  progress_log_->info("{}", os.str());

  if (interrupted) return 128 + interrupt_;
  return passed ? kExitPassed : kExitFailed;
}

}  // namespace

void prepareLauncherProcess() {
  ensureStandardFds();
  sigset_t mask = handledSignals();
  pthread_sigmask(SIG_BLOCK, &mask, nullptr);
  signal(SIGPIPE, SIG_IGN);
  prctl(PR_SET_CHILD_SUBREAPER, 1);
}

int runLauncher(const LaunchOptions& options) {
  LaunchConfig config;
  try {
    config = loadLaunchConfig(options.config);
  } catch (const Error& e) {
    std::cerr << "rhid_launch: " << e.what() << std::endl;
    return kExitUsage;
  }
  try {
    Launch launch(options, std::move(config));
    return launch.run();
  } catch (const Error& e) {
    std::cerr << "rhid_launch: " << e.what() << std::endl;
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "rhid_launch: " << e.what() << std::endl;
    return kExitFailed;
  }
}

}  // namespace rhid::launch
