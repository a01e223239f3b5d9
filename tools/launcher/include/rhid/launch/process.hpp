// Starting, watching and stopping child processes on Linux: what the launcher and the
// multi-process test harness share.
//
//   - spawn(): fork + exec with the child in its own process group, a parent-death signal,
//     the default signal mask and dispositions, stdin from /dev/null, stdout/stderr on given
//     descriptors, optionally the write end of a ready pipe as fd 3, and no other descriptor.
//     An exec failure (missing file, not executable) is reported to the caller as an error.
//   - ExitStatus: a waitpid() status, described as people read it ("exited with code 3",
//     "killed by signal SIGSEGV (11)").
//   - listProcesses()/descendantsOf(): the process table from /proc, for teardown and for the
//     tests' "nothing is left" checks.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rhid::launch {

// A system call failed in a way the caller cannot fix (fork, pipe, ...), or exec failed.
class SpawnError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "SIGSEGV" for 11, "signal 64" when unnamed.
std::string signalName(int sig);
// "SIGTERM"/"TERM"/"15" -> 15; nullopt when unknown.
std::optional<int> parseSignal(const std::string& name);

struct ExitStatus {
  bool exited = false;   // normal exit: code is valid
  int code = 0;          // exit code when exited
  int signal = 0;        // terminating signal when !exited
  bool core_dumped = false;

  static ExitStatus fromWaitStatus(int status);
  bool success() const { return exited && code == 0; }
  // "exited with code 0", "killed by signal SIGKILL (9)", "... (core dumped)"
  std::string describe() const;
  // {"code": 3} or {"signal": "SIGSEGV", "signal_number": 11, "core_dumped": false}
  nlohmann::json toJson() const;
};

struct SpawnOptions {
  std::vector<std::string> argv;               // argv[0] is the executable's path (no PATH search)
  std::optional<std::vector<std::string>> env; // "KEY=VALUE" entries; nullopt: this process's environment
  std::filesystem::path cwd;                   // empty: this process's working directory
  int stdout_fd = -1;                          // becomes the child's fd 1; -1: /dev/null
  int stderr_fd = -1;                          // becomes the child's fd 2; -1: /dev/null
  int ready_fd = -1;                           // becomes the child's fd 3 (the ready pipe); -1: none
  int parent_death_signal = 9;                 // PR_SET_PDEATHSIG (SIGKILL); 0: none
  std::vector<int> cpus;                       // CPU affinity of the child; empty: the parent's
};

// The fd number the ready pipe has in the child.
inline constexpr int kChildReadyFd = 3;

// Starts a child: its own process group (pgid = pid), parent-death signal, default signal mask
// and dispositions, only fds 0-2 (and 3 with ready_fd) open. Returns the pid once exec has
// succeeded; throws SpawnError naming argv[0] when fork or exec failed. Call it from a thread
// that lives as long as the child should: the parent-death signal fires when the *thread*
// that forked exits.
pid_t spawn(const SpawnOptions& options);

// A pipe whose ends are close-on-exec (spawn() hands one end to the child explicitly).
struct Pipe {
  int read_fd = -1;
  int write_fd = -1;
};
Pipe makePipe();

// Makes sure fds 0, 1 and 2 are open (on /dev/null if they were closed), so that pipes and
// files opened later never land on them.
void ensureStandardFds();

// Environment entries "KEY=VALUE" of this process, with `overrides` replacing or adding keys.
std::vector<std::string> environmentWith(const std::vector<std::pair<std::string, std::string>>& overrides);

// One row of the process table (/proc/<pid>/stat).
struct ProcessInfo {
  pid_t pid = 0;
  pid_t ppid = 0;
  pid_t pgrp = 0;
  pid_t session = 0;
  char state = '?';  // R, S, D, Z, T, ...
  std::string comm;
  bool zombie() const { return state == 'Z' || state == 'X'; }
};

// The whole content of a /proc file, or nothing if it cannot be opened or read (the process
// may be gone by then: that is not an error for a table scan).
std::optional<std::string> readProcFile(const std::string& path);

std::vector<ProcessInfo> listProcesses();
std::optional<ProcessInfo> processInfo(pid_t pid);
// Every process whose chain of parents reaches `root` (root itself excluded).
std::vector<ProcessInfo> descendantsOf(pid_t root, const std::vector<ProcessInfo>& table);
// Processes whose environment holds exactly the entry "KEY=VALUE" (readable ones only).
std::vector<pid_t> processesWithEnvironmentEntry(const std::string& entry);
// Command line of a process, space separated; empty if unreadable.
std::string commandLine(pid_t pid);

// Last `lines` lines of a text file (empty if missing).
std::string tailOfFile(const std::filesystem::path& file, std::size_t lines);

// The CPUs this process may run on (sched_getaffinity), ascending; empty if it cannot be read.
std::vector<int> allowedCpus();

}  // namespace rhid::launch
