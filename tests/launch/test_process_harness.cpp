// The multi-process harness itself: domains, output capture, the ready protocol, exit
// statuses, and teardown that leaves nothing behind even when a test stops half way.

#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <atomic>
#include <fstream>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "process_harness.hpp"

namespace rhid::test {
namespace {

using namespace std::chrono_literals;

bool gone(pid_t pid) {
  const auto info = launch::processInfo(pid);
  return !info || info->zombie();
}

TEST(ProcessHarness, EachHarnessOwnsADomainNoOneElseCanClaim) {
  ProcessHarness a("ProcessHarness.DomainA");
  ProcessHarness b("ProcessHarness.DomainB");
  EXPECT_NE(a.domain(), b.domain());
  for (int d : {a.domain(), b.domain()}) {
    EXPECT_GE(d, launch::kTestDomainFirst);
    EXPECT_LE(d, launch::kTestDomainLast);
    // The lock is held: another claimant (another test process) cannot take it.
    const int fd = open(launch::domainLockPath(d).c_str(), O_RDWR | O_CLOEXEC);
    ASSERT_GE(fd, 0);
    EXPECT_NE(flock(fd, LOCK_EX | LOCK_NB), 0) << "domain " << d << " is not locked";
    close(fd);
  }
}

TEST(ProcessHarness, CapturesOutputToMemoryAndFilesAndReportsTheExitCode) {
  ProcessHarness h;
  auto& p = h.start({"talker", {"/bin/sh", "-c", "echo hello out; echo hello err >&2; exit 3"}});
  const auto e = p.waitExit(30s);
  ASSERT_TRUE(e.has_value()) << p.diagnostics();
  EXPECT_TRUE(e->exited);
  EXPECT_EQ(e->code, 3);
  EXPECT_EQ(e->describe(), "exited with code 3");
  // Once the exit is seen, everything written before it has been read, and is in the files.
  EXPECT_EQ(p.stdoutText(), "hello out\n");
  EXPECT_EQ(p.stderrText(), "hello err\n");
  std::ifstream out(p.stdoutPath());
  std::string line;
  std::getline(out, line);
  EXPECT_EQ(line, "hello out");
}

TEST(ProcessHarness, ReadySignalOverFd3) {
  ProcessHarness h;
  auto& ready = h.start({"ready", {"/bin/sh", "-c", "echo ready >&3; exec 3>&-; exec sleep 1000"}, {}, {}, true});
  auto& closes = h.start({"closes", {"/bin/sh", "-c", "exec 3>&-; exec sleep 1000"}, {}, {}, true});
  EXPECT_TRUE(ready.waitReady(30s)) << ready.diagnostics();
  EXPECT_FALSE(closes.waitReady(30s)) << closes.diagnostics();
  EXPECT_TRUE(closes.running());
  EXPECT_TRUE(h.stopAll(10s));
  ASSERT_TRUE(ready.exitStatus().has_value());
  EXPECT_EQ(ready.exitStatus()->signal, SIGTERM);
}

TEST(ProcessHarness, TheEnvironmentCarriesTheTokenAndTheGivenVariables) {
  ProcessHarness h;
  auto& p = h.start({"env", {"/bin/sh", "-c", "echo \"[$RHID_TEST_TOKEN] [$EXTRA]\""}, {{"EXTRA", "42"}}});
  ASSERT_TRUE(p.waitExit(30s).has_value());
  EXPECT_TRUE(p.waitForOutput("[" + h.token() + "] [42]", 5s)) << p.diagnostics();
}

TEST(ProcessHarness, DestructionKillsGroupsAndEscapedDescendants) {
  std::vector<pid_t> pids;
  {
    ProcessHarness h;
    // A shell with a child in its group and one in a new session, both ignoring SIGTERM.
    auto& p = h.start({"family",
                       {"/bin/sh", "-c",
                        "trap '' TERM; sleep 1000 & echo child $!; setsid sleep 1000 & echo escaped $!; "
                        "echo started; wait"}});
    ASSERT_TRUE(p.waitForOutput("started", 30s)) << p.diagnostics();
    pids.push_back(p.pid());
    std::istringstream out(p.stdoutText());
    std::string word;
    pid_t pid = 0;
    while (out >> word) {
      if ((word == "child" || word == "escaped") && out >> pid) pids.push_back(pid);
    }
    ASSERT_EQ(pids.size(), 3U) << p.diagnostics();
    for (pid_t q : pids) ASSERT_FALSE(gone(q)) << q;
    // A failing ASSERT here would return from this scope: the destructor must still clean up.
  }
  for (pid_t q : pids) EXPECT_TRUE(gone(q)) << ProcessHarness::describe({q});
}

TEST(ProcessHarness, StopAllEscalatesToSigkill) {
  ProcessHarness h;
  auto& p = h.start({"stubborn", {"/bin/sh", "-c", "trap '' TERM; echo armed; while :; do sleep 1; done"}});
  ASSERT_TRUE(p.waitForOutput("armed", 30s)) << p.diagnostics();
  EXPECT_FALSE(h.stopAll(1s)) << "SIGTERM was ignored, SIGKILL must have been needed";
  ASSERT_TRUE(p.exitStatus().has_value());
  EXPECT_FALSE(p.exitStatus()->exited);
  EXPECT_EQ(p.exitStatus()->signal, SIGKILL);
  EXPECT_TRUE(h.leftovers().empty()) << ProcessHarness::describe(h.leftovers());
}

TEST(ProcessHarness, ExecFailureIsAnErrorNamingTheFile) {
  ProcessHarness h;
  try {
    h.start({"missing", {"/nonexistent/rhid_no_such_program"}});
    FAIL() << "start() should have thrown";
  } catch (const launch::SpawnError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rhid_no_such_program"), std::string::npos) << e.what();
  }
}

// A /proc file whose read fails (here a directory: EISDIR) is nothing, not an exception. The
// same read error (ESRCH) comes from a process that exits between open and read; a stream
// would throw std::ios_base::failure for it whatever its exception mask.
TEST(ProcessTable, AFileThatCannotBeReadIsNothingNotAnException) {
  EXPECT_FALSE(launch::readProcFile("/proc/self").has_value());
  EXPECT_FALSE(launch::readProcFile("/proc/0/cmdline").has_value());
  const auto own = launch::readProcFile("/proc/self/cmdline");
  ASSERT_TRUE(own.has_value());
  EXPECT_FALSE(own->empty());
}

// Reads of processes that come and go: every read may meet a process that just exited
// (the harness's and the launcher's teardown scan the whole table while children exit).
TEST(ProcessTable, ReadsSurviveProcessesExitingDuringThem) {
  std::atomic<bool> stop{false};
  std::atomic<pid_t> latest{0};
  std::atomic<int> forked{0};
  std::atomic<bool> churn_done{false};
  std::thread churn([&] {
    while (!stop) {
      const pid_t pid = fork();
      if (pid == 0) _exit(0);
      if (pid < 0) break;
      latest = pid;
      int status = 0;
      waitpid(pid, &status, 0);
      ++forked;
    }
    churn_done = true;
  });
  struct Joiner {  // so that an exception from a read is a test failure, not std::terminate
    std::atomic<bool>& stop;
    std::thread& thread;
    ~Joiner() {
      stop = true;
      thread.join();
    }
  } joiner{stop, churn};
  EXPECT_NO_THROW({
    // Until 500 children have come and gone (a bound on the reads too, should fork stall).
    for (long i = 0; forked < 500 && !churn_done && i < 50'000'000; ++i) {
      const pid_t pid = latest;
      if (pid == 0) continue;
      (void)launch::processInfo(pid);
      (void)launch::commandLine(pid);
      (void)launch::readProcFile("/proc/" + std::to_string(pid) + "/environ");
    }
    for (int scan = 0; scan < 20; ++scan) (void)launch::processesWithEnvironmentEntry("RHID_NO_SUCH_ENTRY=1");
  });
  stop = true;
  EXPECT_GE(forked.load(), 500) << "the churn thread could not fork";
}

}  // namespace
}  // namespace rhid::test
