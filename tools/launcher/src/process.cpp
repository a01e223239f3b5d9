#include "rhid/launch/process.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

extern char** environ;

namespace rhid::launch {

namespace {

std::string errnoText(int err) { return std::string(strerror(err)); }

std::string pathOf(pid_t pid, const char* entry) { return "/proc/" + std::to_string(pid) + "/" + entry; }

// The child's side of spawn(): only async-signal-safe calls from here to exec (the parent
// may have other threads, whose locks are held forever in the child).
[[noreturn]] void childAfterFork(const SpawnOptions& o, pid_t parent, int null_fd, int error_fd, char* const* argv,
                                 char* const* envp, const char* cwd) {
  auto fail = [&](int err) {
    // The parent reads errno from the error pipe; exec never happened.
    ssize_t ignored = write(error_fd, &err, sizeof err);
    (void)ignored;
    _exit(127);
  };
  if (setpgid(0, 0) != 0) fail(errno);
  if (!o.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : o.cpus) CPU_SET(c, &set);
    if (sched_setaffinity(0, sizeof set, &set) != 0) fail(errno);
  }
  if (o.parent_death_signal > 0) {
    if (prctl(PR_SET_PDEATHSIG, o.parent_death_signal) != 0) fail(errno);
    // The parent may have died between fork and prctl: then nobody would signal us.
    if (getppid() != parent) _exit(127);
  }
  // Dispositions set to "ignore" and the signal mask survive exec: reset both.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  for (int s = 1; s < NSIG; ++s) {
    if (s == SIGKILL || s == SIGSTOP) continue;
    sigaction(s, &dfl, nullptr);
  }
  sigset_t none;
  sigemptyset(&none);
  sigprocmask(SIG_SETMASK, &none, nullptr);

  // fds 0-2 of the parent are always open (ensureStandardFds), so every source fd is >= 3 and
  // is not overwritten before it is duplicated.
  if (dup2(null_fd, 0) < 0) fail(errno);
  if (dup2(o.stdout_fd >= 0 ? o.stdout_fd : null_fd, 1) < 0) fail(errno);
  if (dup2(o.stderr_fd >= 0 ? o.stderr_fd : null_fd, 2) < 0) fail(errno);
  int first_other = 3;
  if (o.ready_fd >= 0) {
    if (o.ready_fd == kChildReadyFd) {
      if (fcntl(kChildReadyFd, F_SETFD, 0) != 0) fail(errno);  // keep it across exec
    } else if (dup2(o.ready_fd, kChildReadyFd) < 0) {
      fail(errno);
    }
    first_other = kChildReadyFd + 1;
  }
  // Every other descriptor closes at exec (the error pipe, which is >= 10, stays usable until
  // then). Sockets and pipes of the parent must not leak into the child.
  if (close_range(static_cast<unsigned>(first_other), ~0U, CLOSE_RANGE_CLOEXEC) != 0) {
    rlimit lim{};
    const long max_fd = getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY
                            ? static_cast<long>(lim.rlim_cur)
                            : 65536;
    for (long fd = first_other; fd < max_fd; ++fd) fcntl(static_cast<int>(fd), F_SETFD, FD_CLOEXEC);
  }
  if (cwd != nullptr && chdir(cwd) != 0) fail(errno);
  execve(argv[0], argv, envp);
  fail(errno);
  _exit(127);
}

}  // namespace

std::string signalName(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  if (abbrev != nullptr) return std::string("SIG") + abbrev;
  return "signal " + std::to_string(sig);
}

std::optional<int> parseSignal(const std::string& name) {
  if (name.empty()) return std::nullopt;
  char* end = nullptr;
  const long n = std::strtol(name.c_str(), &end, 10);
  if (end != nullptr && *end == '\0') {
    if (n > 0 && n < NSIG) return static_cast<int>(n);
    return std::nullopt;
  }
  std::string bare = name;
  if (bare.rfind("SIG", 0) == 0) bare = bare.substr(3);
  for (int s = 1; s < NSIG; ++s) {
    const char* abbrev = sigabbrev_np(s);
    if (abbrev != nullptr && bare == abbrev) return s;
  }
  return std::nullopt;
}

ExitStatus ExitStatus::fromWaitStatus(int status) {
  ExitStatus e;
  if (WIFEXITED(status)) {
    e.exited = true;
    e.code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    e.signal = WTERMSIG(status);
    e.core_dumped = WCOREDUMP(status);
  }
  return e;
}

std::string ExitStatus::describe() const {
  if (exited) return "exited with code " + std::to_string(code);
  std::string s = "killed by signal " + signalName(signal) + " (" + std::to_string(signal) + ")";
  if (core_dumped) s += ", core dumped";
  return s;
}

nlohmann::json ExitStatus::toJson() const {
  if (exited) return {{"code", code}};
  return {{"signal", signalName(signal)}, {"signal_number", signal}, {"core_dumped", core_dumped}};
}

Pipe makePipe() {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw SpawnError("pipe2 failed: " + errnoText(errno));
  return {fds[0], fds[1]};
}

void ensureStandardFds() {
  for (int fd = 0; fd <= 2; ++fd) {
    if (fcntl(fd, F_GETFD) == -1 && errno == EBADF) {
      const int n = open("/dev/null", O_RDWR);
      if (n >= 0 && n != fd) {
        dup2(n, fd);
        close(n);
      }
    }
  }
}

std::vector<std::string> environmentWith(const std::vector<std::pair<std::string, std::string>>& overrides) {
  std::vector<std::string> env;
  std::set<std::string> replaced;
  for (const auto& [k, v] : overrides) replaced.insert(k);
  for (char** e = environ; e != nullptr && *e != nullptr; ++e) {
    const std::string entry(*e);
    const auto eq = entry.find('=');
    if (eq != std::string::npos && replaced.count(entry.substr(0, eq)) > 0) continue;
    env.push_back(entry);
  }
  for (const auto& [k, v] : overrides) env.push_back(k + "=" + v);
  return env;
}

pid_t spawn(const SpawnOptions& o) {
  if (o.argv.empty()) throw SpawnError("spawn: empty command line");
  // Everything the child needs is prepared here, before fork: the child must not allocate.
  std::vector<char*> argv;
  for (const auto& a : o.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  if (o.env) {
    for (const auto& e : *o.env) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
  }
  const std::string cwd = o.cwd.string();

  const int null_fd = open("/dev/null", O_RDWR | O_CLOEXEC);
  if (null_fd < 0) throw SpawnError("cannot open /dev/null: " + errnoText(errno));
  Pipe err = makePipe();
  // Keep the error pipe's write end clear of the fds the child sets up (0-3).
  const int err_w = fcntl(err.write_fd, F_DUPFD_CLOEXEC, 10);
  close(err.write_fd);
  if (err_w < 0) {
    close(err.read_fd);
    close(null_fd);
    throw SpawnError("fcntl failed: " + errnoText(errno));
  }

  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int e = errno;
    close(err.read_fd);
    close(err_w);
    close(null_fd);
    throw SpawnError("fork failed for " + o.argv[0] + ": " + errnoText(e));
  }
  if (pid == 0) {
    childAfterFork(o, parent, null_fd, err_w, argv.data(), o.env ? envp.data() : environ,
                   cwd.empty() ? nullptr : cwd.c_str());
  }
  // Also set the group from the parent: whichever runs first, the group exists before anyone
  // signals it (EACCES after exec and ESRCH after exit are harmless here).
  setpgid(pid, pid);
  close(err_w);
  close(null_fd);
  int child_errno = 0;
  ssize_t n;
  do {
    n = read(err.read_fd, &child_errno, sizeof child_errno);
  } while (n < 0 && errno == EINTR);
  close(err.read_fd);
  if (n == static_cast<ssize_t>(sizeof child_errno)) {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    throw SpawnError("cannot execute " + o.argv[0] + ": " + errnoText(child_errno));
  }
  return pid;
}

std::optional<std::string> readProcFile(const std::string& path) {
  // Plain read(2), not a stream: a process that exits between open and read makes read fail
  // with ESRCH, which libstdc++'s filebuf turns into an exception whatever the stream's mask.
  int fd = -1;
  do {
    fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  } while (fd < 0 && errno == EINTR);
  if (fd < 0) return std::nullopt;
  std::string out;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n > 0) {
      out.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0) {
      break;
    } else if (errno != EINTR) {
      close(fd);
      return std::nullopt;
    }
  }
  close(fd);
  return out;
}

std::optional<ProcessInfo> processInfo(pid_t pid) {
  const auto read = readProcFile(pathOf(pid, "stat"));
  if (!read) return std::nullopt;
  const std::string& text = *read;
  // "pid (comm) state ppid pgrp session ...": comm may hold spaces and parentheses.
  const auto open = text.find('(');
  const auto close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return std::nullopt;
  ProcessInfo p;
  p.pid = pid;
  p.comm = text.substr(open + 1, close - open - 1);
  std::istringstream rest(text.substr(close + 1));
  rest >> p.state >> p.ppid >> p.pgrp >> p.session;
  if (!rest) return std::nullopt;
  return p;
}

std::vector<ProcessInfo> listProcesses() {
  std::vector<ProcessInfo> out;
  DIR* d = opendir("/proc");
  if (d == nullptr) return out;
  while (dirent* e = readdir(d)) {
    char* end = nullptr;
    const long pid = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0' || pid <= 0) continue;
    if (auto p = processInfo(static_cast<pid_t>(pid))) out.push_back(*p);
  }
  closedir(d);
  return out;
}

std::vector<ProcessInfo> descendantsOf(pid_t root, const std::vector<ProcessInfo>& table) {
  std::multimap<pid_t, const ProcessInfo*> children;
  for (const auto& p : table) children.emplace(p.ppid, &p);
  std::vector<ProcessInfo> out;
  std::deque<pid_t> todo{root};
  std::set<pid_t> seen{root};
  while (!todo.empty()) {
    const pid_t parent = todo.front();
    todo.pop_front();
    const auto [b, e] = children.equal_range(parent);
    for (auto it = b; it != e; ++it) {
      if (!seen.insert(it->second->pid).second) continue;
      out.push_back(*it->second);
      todo.push_back(it->second->pid);
    }
  }
  return out;
}

std::vector<pid_t> processesWithEnvironmentEntry(const std::string& entry) {
  std::vector<pid_t> out;
  const std::string needle = entry + '\0';
  for (const auto& p : listProcesses()) {
    if (p.zombie()) continue;
    auto read = readProcFile(pathOf(p.pid, "environ"));
    if (!read) continue;
    std::string env = std::move(*read);
    env.push_back('\0');
    // Match whole entries only: at the start or after a NUL.
    for (std::size_t pos = env.find(needle); pos != std::string::npos; pos = env.find(needle, pos + 1)) {
      if (pos == 0 || env[pos - 1] == '\0') {
        out.push_back(p.pid);
        break;
      }
    }
  }
  return out;
}

std::string commandLine(pid_t pid) {
  auto read = readProcFile(pathOf(pid, "cmdline"));
  if (!read) return {};
  std::string s = std::move(*read);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  for (char& c : s)
    if (c == '\0') c = ' ';
  return s;
}

std::string tailOfFile(const std::filesystem::path& file, std::size_t lines) {
  std::ifstream in(file);
  if (!in) return {};
  std::deque<std::string> last;
  std::string line;
  while (std::getline(in, line)) {
    last.push_back(line);
    if (last.size() > lines) last.pop_front();
  }
  std::string out;
  for (const auto& l : last) out += l + '\n';
  return out;
}

std::vector<int> allowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

}  // namespace rhid::launch
