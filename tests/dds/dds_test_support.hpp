// Support for the multi-process DDS tests: child processes with a JSON-lines protocol (the
// probe's stdout), vendor pairings, and the domain ids each test owns.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rhid/dds/participant.hpp"

namespace rhid::test {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// Domain ids owned by the DDS tests (ctest runs tests in parallel; no two share a domain).
// Other test folders keep clear of 100..179.
namespace domains {
inline constexpr int kRoundTrip = 100;     // +0..3 per pairing
inline constexpr int kKeys = 110;          // +0..3 distinct keys, +4..7 dispose
inline constexpr int kLateJoiner = 120;    // +0..3
inline constexpr int kLiveliness = 130;    // +0..3
inline constexpr int kDeadline = 140;      // +0..3
inline constexpr int kSockets = 150;       // +0..1 per vendor
inline constexpr int kInProcess = 160;     // +0..9
inline constexpr int kProbeCli = 170;
inline constexpr int kRenewedReader = 171;  // +0..3
inline constexpr int kPartitions = 175;    // +0..3
}  // namespace domains

struct Pairing {
  dds::Vendor writer;
  dds::Vendor reader;
  int index;  // 0..3, added to a test's base domain id
};

inline const std::vector<Pairing>& allPairings() {
  static const std::vector<Pairing> p = {{dds::Vendor::Cyclone, dds::Vendor::Cyclone, 0},
                                         {dds::Vendor::Fast, dds::Vendor::Fast, 1},
                                         {dds::Vendor::Cyclone, dds::Vendor::Fast, 2},
                                         {dds::Vendor::Fast, dds::Vendor::Cyclone, 3}};
  return p;
}

inline std::string pairingName(const Pairing& p) {
  auto cap = [](dds::Vendor v) { return v == dds::Vendor::Cyclone ? std::string("Cyclone") : std::string("Fast"); };
  return cap(p.writer) + "To" + cap(p.reader);
}

// Readable test names in ctest ("... # GetParam() = CycloneToFast").
inline void PrintTo(const Pairing& p, std::ostream* os) { *os << pairingName(p); }

// A child process; its stdout is read line by line as JSON, stderr goes to a temporary file.
// The destructor kills the whole process group (also when a test fails half way), and the
// child gets SIGKILL if the test process dies.
class ChildProcess {
 public:
  explicit ChildProcess(const std::vector<std::string>& argv) {
    char tmpl[] = "/tmp/rhid_dds_child_XXXXXX";
    const int err_fd = mkstemp(tmpl);
    if (err_fd < 0) throw std::runtime_error("mkstemp failed");
    stderr_path_ = tmpl;
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      setpgid(0, 0);
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (getppid() != parent) _exit(127);
      dup2(out[1], STDOUT_FILENO);
      dup2(err_fd, STDERR_FILENO);
      close(out[0]);
      close(out[1]);
      close(err_fd);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    setpgid(pid_, pid_);
    close(out[1]);
    close(err_fd);
    out_fd_ = out[0];
    fcntl(out_fd_, F_SETFL, fcntl(out_fd_, F_GETFL) | O_NONBLOCK);
    for (const auto& a : argv) command_ += a + " ";
  }

  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  ~ChildProcess() {
    if (running()) {
      ::kill(-pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) close(out_fd_);
    std::remove(stderr_path_.c_str());
  }

  pid_t pid() const { return pid_; }
  const std::string& command() const { return command_; }

  // The next JSON line on stdout, or nullopt when the timeout passes or the child closed it.
  std::optional<nlohmann::json> nextEvent(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        const std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        lines_.push_back(line);
        try {
          return nlohmann::json::parse(line);
        } catch (const nlohmann::json::parse_error&) {
          continue;  // not a JSON line (a vendor's own print): skip it
        }
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0 || eof_) return std::nullopt;
      pollfd p{out_fd_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buf[4096];
      const ssize_t n = read(out_fd_, buf, sizeof buf);
      if (n > 0) buffer_.append(buf, static_cast<std::size_t>(n));
      if (n == 0) eof_ = true;
    }
  }

  // Skips events until one with "event" == name arrives; nullopt on timeout or exit.
  std::optional<nlohmann::json> waitForEvent(const std::string& name, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return std::nullopt;
      auto e = nextEvent(left);
      if (!e) return std::nullopt;
      if (e->value("event", "") == name) return e;
    }
  }

  bool running() {
    if (exited_) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = status;
      return false;
    }
    return true;
  }

  void signal(int sig) { ::kill(pid_, sig); }

  // Exit code after waiting up to `timeout` (-1: still running, -2: killed by a signal).
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (running()) {
      if (Clock::now() >= deadline) return -1;
      // Drain stdout so the child never blocks on a full pipe while we wait.
      nextEvent(10ms);
    }
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -2;
  }

  // What the child wrote on stderr, plus the last stdout lines: for failure messages.
  std::string diagnostics() const {
    std::ifstream f(stderr_path_);
    std::stringstream ss;
    ss << "command: " << command_ << "\nstderr:\n" << f.rdbuf() << "\nlast stdout lines:\n";
    const std::size_t from = lines_.size() > 8 ? lines_.size() - 8 : 0;
    for (std::size_t i = from; i < lines_.size(); ++i) ss << "  " << lines_[i] << '\n';
    return ss.str();
  }

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1;
  bool eof_ = false;
  bool exited_ = false;
  int status_ = 0;
  std::string buffer_;
  std::vector<std::string> lines_;
  std::string stderr_path_;
  std::string command_;
};

// Probe command line: {probe, args...}.
inline std::vector<std::string> probe(std::vector<std::string> args) {
  args.insert(args.begin(), RHID_DDS_PROBE_EXE);
  return args;
}

// A flag the middleware threads raise and the test thread waits for (no sleeps).
class Signal {
 public:
  void notify() {
    {
      std::lock_guard lock(m_);
      ++count_;
    }
    cv_.notify_all();
  }
  // Waits until pred() holds, re-checking whenever notify() is called; false on timeout.
  // pred() runs without the lock held: it may call into the middleware, whose threads call
  // notify() while holding their own locks.
  template <class Pred>
  bool waitFor(Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    for (;;) {
      std::uint64_t seen = 0;
      {
        std::lock_guard lock(m_);
        seen = count_;
      }
      if (pred()) return true;
      std::unique_lock lock(m_);
      if (!cv_.wait_until(lock, deadline, [&] { return count_ != seen; })) {
        lock.unlock();
        return pred();
      }
    }
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::uint64_t count_ = 0;
};

}  // namespace rhid::test

namespace rhid::dds {
inline void PrintTo(Vendor v, std::ostream* os) { *os << vendorName(v); }
}  // namespace rhid::dds
