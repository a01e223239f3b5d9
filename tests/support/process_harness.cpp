#include "process_harness.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace rhid::test {

namespace {

std::atomic<int> g_harness_count{0};

std::string currentTestName() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info == nullptr) return "no_test";
  return std::string(info->test_suite_name()) + "." + info->name();
}

std::string safeName(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out;
}

std::string tail(const std::string& text, std::size_t lines) {
  std::vector<std::string> all;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) all.push_back(line);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "    " + all[i] + "\n";
  return out;
}

std::chrono::steady_clock::time_point deadlineAfter(Seconds s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(s);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Process

bool Process::waitReady(Seconds timeout) {
  std::unique_lock lock(harness_->m_);
  harness_->cv_.wait_until(lock, deadlineAfter(timeout), [&] { return ready_ || ready_closed_ || exit_.has_value(); });
  return ready_;
}

bool Process::waitForOutput(const std::string& text, Seconds timeout) {
  std::unique_lock lock(harness_->m_);
  return harness_->cv_.wait_until(lock, deadlineAfter(timeout), [&] {
    return out_.find(text) != std::string::npos || err_.find(text) != std::string::npos;
  });
}

std::optional<launch::ExitStatus> Process::exitStatus() {
  {
    std::lock_guard lock(harness_->m_);
    if (exit_) return exit_;
  }
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    std::unique_lock lock(harness_->m_);
    exit_ = launch::ExitStatus::fromWaitStatus(status);
    harness_->cv_.notify_all();
    // Let the pump read what the process wrote before it exited (EOF on both pipes), so that
    // output checks after an exit see all of it. A descendant still holding the pipes open
    // must not block this forever.
    harness_->cv_.wait_for(lock, std::chrono::seconds(10), [&] { return out_fd_ < 0 && err_fd_ < 0; });
    return exit_;
  }
  return std::nullopt;
}

std::optional<launch::ExitStatus> Process::waitExit(Seconds timeout) {
  const auto deadline = deadlineAfter(timeout);
  for (;;) {
    if (auto e = exitStatus()) return e;
    if (Clock::now() >= deadline) return std::nullopt;
    usleep(10'000);
  }
}

void Process::signal(int sig) {
  if (!exitStatus()) ::kill(pid_, sig);
}

void Process::signalGroup(int sig) { ::killpg(pid_, sig); }

std::string Process::stdoutText() const {
  std::lock_guard lock(harness_->m_);
  return out_;
}

std::string Process::stderrText() const {
  std::lock_guard lock(harness_->m_);
  return err_;
}

std::string Process::diagnostics() const {
  std::lock_guard lock(harness_->m_);
  std::ostringstream os;
  os << "process " << name_ << " (pid " << pid_ << "): ";
  for (const auto& a : argv_) os << a << ' ';
  os << "\n  status: " << (exit_ ? exit_->describe() : std::string("running (or not yet reaped)"))
     << (ready_ ? ", signalled ready" : ready_closed_ ? ", closed its ready fd without \"ready\"" : "")
     << "\n  stdout (" << stdout_path_.string() << "), last lines:\n"
     << tail(out_, 25) << "\n  stderr (" << stderr_path_.string() << "), last lines:\n"
     << tail(err_, 25) << '\n';
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// ProcessHarness

ProcessHarness::ProcessHarness(std::string test_name) : test_name_(std::move(test_name)) {
  if (test_name_.empty()) test_name_ = currentTestName();
  const int n = g_harness_count.fetch_add(1);
  token_ = safeName(test_name_) + "-" + std::to_string(getpid()) + "-" + std::to_string(n);
  dir_ = fs::temp_directory_path() / ("rhid_test_" + token_);
  fs::remove_all(dir_);
  fs::create_directories(dir_);
  claim_ = launch::claimDomain(launch::hashName(test_name_) ^ static_cast<std::uint64_t>(getpid()),
                               launch::kTestDomainFirst, launch::kTestDomainLast);
  // What started processes leave behind comes back to us (and not to PID 1), so it can be reaped.
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  signal(SIGPIPE, SIG_IGN);
  launch::ensureStandardFds();
  int w[2];
  if (pipe2(w, O_CLOEXEC | O_NONBLOCK) != 0) throw launch::SpawnError("pipe2 failed");
  wake_r_ = w[0];
  wake_w_ = w[1];
  pump_ = std::thread([this] { pump(); });
}

ProcessHarness::~ProcessHarness() {
  killEverything();
  {
    std::lock_guard lock(m_);
    stop_pump_ = true;
  }
  wake();
  if (pump_.joinable()) pump_.join();
  for (auto& p : processes_) {
    for (int fd : {p->out_fd_, p->err_fd_, p->ready_fd_})
      if (fd >= 0) close(fd);
  }
  close(wake_r_);
  close(wake_w_);
  const bool failed = ::testing::UnitTest::GetInstance()->current_test_info() != nullptr &&
                      ::testing::Test::HasFailure();
  std::error_code ec;
  if (!keep_dir_ && !failed) fs::remove_all(dir_, ec);
}

void ProcessHarness::wake() {
  const char c = 'x';
  [[maybe_unused]] ssize_t n = write(wake_w_, &c, 1);
}

Process& ProcessHarness::start(ProcessSpec spec) {
  auto p = std::make_unique<Process>();
  p->harness_ = this;
  p->name_ = spec.name;
  p->stdout_path_ = dir_ / (spec.name + ".stdout");
  p->stderr_path_ = dir_ / (spec.name + ".stderr");
  for (auto& a : spec.argv)
    if (a == "{ready_fd}") a = std::to_string(launch::kChildReadyFd);
  p->argv_ = spec.argv;

  const launch::Pipe out = launch::makePipe();
  const launch::Pipe err = launch::makePipe();
  launch::Pipe ready;
  if (spec.ready_fd) ready = launch::makePipe();
  std::vector<std::pair<std::string, std::string>> env(spec.env.begin(), spec.env.end());
  env.emplace_back("RHID_TEST_TOKEN", token_);
  launch::SpawnOptions so;
  so.argv = spec.argv;
  so.env = launch::environmentWith(env);
  so.cwd = spec.cwd.empty() ? dir_ : spec.cwd;
  so.stdout_fd = out.write_fd;
  so.stderr_fd = err.write_fd;
  so.ready_fd = ready.write_fd;
  so.parent_death_signal = SIGKILL;
  try {
    p->pid_ = launch::spawn(so);
  } catch (...) {
    for (int fd : {out.read_fd, out.write_fd, err.read_fd, err.write_fd, ready.read_fd, ready.write_fd})
      if (fd >= 0) close(fd);
    throw;
  }
  close(out.write_fd);
  close(err.write_fd);
  if (ready.write_fd >= 0) close(ready.write_fd);
  for (int fd : {out.read_fd, err.read_fd, ready.read_fd})
    if (fd >= 0) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
  Process& ref = *p;
  {
    std::lock_guard lock(m_);
    p->out_fd_ = out.read_fd;
    p->err_fd_ = err.read_fd;
    p->ready_fd_ = ready.read_fd;
    processes_.push_back(std::move(p));
  }
  wake();
  return ref;
}

// One thread reads every process's stdout, stderr and ready pipe, so that no child ever
// blocks on a full pipe and waits can be answered from memory.
void ProcessHarness::pump() {
  std::map<int, std::ofstream> files;
  for (;;) {
    std::vector<pollfd> fds{{wake_r_, POLLIN, 0}};
    std::vector<std::pair<Process*, int>> who{{nullptr, 0}};
    {
      std::lock_guard lock(m_);
      if (stop_pump_) break;
      for (auto& p : processes_) {
        const int kinds[3] = {p->out_fd_, p->err_fd_, p->ready_fd_};
        for (int k = 0; k < 3; ++k) {
          if (kinds[k] < 0) continue;
          fds.push_back({kinds[k], POLLIN, 0});
          who.emplace_back(p.get(), k);
        }
      }
    }
    if (poll(fds.data(), fds.size(), 1000) <= 0) continue;
    if (fds[0].revents != 0) {
      char buf[64];
      while (read(wake_r_, buf, sizeof buf) > 0) {
      }
    }
    for (std::size_t i = 1; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      auto [p, kind] = who[i];
      char buf[8192];
      const ssize_t n = read(fds[i].fd, buf, sizeof buf);
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      std::lock_guard lock(m_);
      if (n > 0) {
        const std::string chunk(buf, static_cast<std::size_t>(n));
        if (kind == 2) {
          p->ready_text_ += chunk;
          if (p->ready_text_.rfind("ready\n", 0) == 0) p->ready_ = true;
        } else {
          (kind == 0 ? p->out_ : p->err_) += chunk;
          auto& f = files[fds[i].fd];
          if (!f.is_open()) f.open(kind == 0 ? p->stdout_path_ : p->stderr_path_, std::ios::app);
          f << chunk << std::flush;
        }
      } else {
        // EOF: the process closed its end (or exited).
        if (kind == 2) {
          if (!p->ready_) p->ready_closed_ = true;
          close(p->ready_fd_);
          p->ready_fd_ = -1;
        } else {
          files.erase(fds[i].fd);
          close(fds[i].fd);
          (kind == 0 ? p->out_fd_ : p->err_fd_) = -1;
        }
      }
      cv_.notify_all();
    }
  }
}

void ProcessHarness::reapOrphans() {
  // Children of the test process that are no Process of ours: re-parented leftovers.
  std::set<pid_t> ours;
  for (auto& p : processes_) ours.insert(p->pid_);
  for (const auto& info : launch::listProcesses()) {
    if (info.ppid != getpid() || ours.count(info.pid) > 0 || !info.zombie()) continue;
    waitpid(info.pid, nullptr, WNOHANG);
  }
}

std::vector<pid_t> ProcessHarness::leftovers() {
  for (auto& p : processes_) p->exitStatus();
  reapOrphans();
  return launch::processesWithEnvironmentEntry(tokenEntry());
}

std::vector<pid_t> ProcessHarness::waitNoLeftovers(Seconds timeout) {
  const auto deadline = deadlineAfter(timeout);
  for (;;) {
    auto left = leftovers();
    if (left.empty() || Clock::now() >= deadline) return left;
    usleep(20'000);
  }
}

std::vector<pid_t> ProcessHarness::groupMembers(pid_t pgid) {
  std::vector<pid_t> out;
  for (const auto& p : launch::listProcesses())
    if (p.pgrp == pgid && !p.zombie()) out.push_back(p.pid);
  return out;
}

std::string ProcessHarness::describe(const std::vector<pid_t>& pids) {
  std::string out;
  for (pid_t pid : pids) {
    const auto info = launch::processInfo(pid);
    out += "pid " + std::to_string(pid);
    if (info) {
      out += " (" + info->comm + ", state " + info->state + ") ppid " + std::to_string(info->ppid) + " pgrp " +
             std::to_string(info->pgrp);
    }
    out += ": " + launch::commandLine(pid) + "\n";
  }
  return out;
}

bool ProcessHarness::stopAll(Seconds grace) {
  for (auto& p : processes_)
    if (p->running()) ::killpg(p->pid_, SIGTERM);
  const auto deadline = deadlineAfter(grace);
  auto allDone = [&] {
    for (auto& p : processes_)
      if (p->running()) return false;
    return leftovers().empty();
  };
  while (!allDone() && Clock::now() < deadline) usleep(10'000);
  const bool clean = allDone();
  if (!clean) killEverything();
  return clean;
}

void ProcessHarness::killEverything() {
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  for (;;) {
    bool any = false;
    for (auto& p : processes_) {
      if (!p->running()) continue;
      any = true;
      ::killpg(p->pid_, SIGKILL);
      ::kill(p->pid_, SIGKILL);
    }
    for (pid_t pid : launch::processesWithEnvironmentEntry(tokenEntry())) {
      any = true;
      ::kill(pid, SIGKILL);
    }
    reapOrphans();
    if (!any || Clock::now() >= deadline) break;
    usleep(10'000);
  }
  for (auto& p : processes_) p->waitExit(Seconds(1));
  reapOrphans();
}

}  // namespace rhid::test
