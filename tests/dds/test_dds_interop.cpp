// Both vendors interoperate on the wire, in all four pairings (writer -> reader:
// Cyclone -> Cyclone, Fast -> Fast, Cyclone -> Fast, Fast -> Cyclone), across processes:
// the writer is rhid_dds_probe in a child process, the reader is this test process.
//   - every field of every type arrives bit-exact (empty and full strings and sequences too);
//   - keyed instances stay distinct; a dispose ends the instance (not Cyclone -> Fast, see
//     the skipped case);
//   - a transient-local late joiner gets the last sample of every key;
//   - a killed writer loses liveliness at the reader, a paused one misses its deadline;
//   - a reader created anew in place of another (the agent's remedy for a silent hub reader)
//     matches the writer again and receives its samples.
// Nothing waits by sleeping: the test waits for the probe's JSON events and for reader
// callbacks, each with a timeout.

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "dds_test_support.hpp"
#include "rhid/dds/introspection.hpp"
#include "rhid/dds/participant.hpp"

using namespace rhid;
using namespace rhid::dds;
using namespace rhid::test;

namespace {

// Verifies every sample of one type against the probe's pattern.
class Collector {
 public:
  virtual ~Collector() = default;
  virtual void poll(bool read_alive) = 0;
  virtual std::string_view type() const = 0;
  virtual bool keyed() const = 0;
  std::map<std::int64_t, int> verified;          // per key
  std::map<std::int64_t, std::uint64_t> latest;  // per key: pattern index (readAlive)
  std::set<std::uint64_t> residues;              // index % 5 seen (3: empty, 4: full)
  int mismatches = 0;
  std::string first_mismatch;
};

template <TopicType T>
class TypedCollector final : public Collector {
 public:
  TypedCollector(Participant& p, Signal& signal) : reader_(p.createReader<T>()) {
    reader_.onDataAvailable([&signal] { signal.notify(); });
  }

  void poll(bool read_alive) override {
    if (read_alive) {
      buf_.clear();
      reader_.readAlive(buf_);
      latest.clear();
      verified.clear();
      for (const T& m : buf_) check(m);
    } else {
      reader_.takeEach([this](const T& m) { check(m); });
    }
  }
  std::string_view type() const override { return TypeTraits<T>::name; }
  bool keyed() const override { return TypeTraits<T>::keyed; }

 private:
  void check(const T& m) {
    T expected{};
    copyKeys(m, expected);
    const std::uint64_t n = patternIndex(m);
    fillPattern(expected, n);
    const auto bad = diff(expected, m);
    if (!bad.empty()) {
      if (mismatches++ == 0) {
        std::ostringstream s;
        s << type() << " key " << keyOf(m) << " index " << n << ": fields";
        for (const auto& f : bad) s << ' ' << f;
        first_mismatch = s.str();
      }
      return;
    }
    ++verified[keyOf(m)];
    latest[keyOf(m)] = n;
    residues.insert(n % 5);
  }

  Reader<T> reader_;
  std::vector<T> buf_;
};

template <TopicType... Ts>
std::vector<std::unique_ptr<Collector>> collectors(Participant& p, Signal& s) {
  std::vector<std::unique_ptr<Collector>> out;
  (out.push_back(std::make_unique<TypedCollector<Ts>>(p, s)), ...);
  return out;
}

std::vector<std::unique_ptr<Collector>> allCollectors(Participant& p, Signal& s) {
  std::vector<std::unique_ptr<Collector>> out;
  forEachTopicType([&]<class T>() { out.push_back(std::make_unique<TypedCollector<T>>(p, s)); });
  return out;
}

std::string report(const std::vector<std::unique_ptr<Collector>>& cs) {
  std::ostringstream s;
  for (const auto& c : cs) {
    s << "  " << c->type() << ": verified";
    for (auto& [k, n] : c->verified) s << " key" << k << "=" << n;
    s << ", latest";
    for (auto& [k, n] : c->latest) s << " key" << k << "=" << n;
    s << ", mismatches " << c->mismatches << (c->first_mismatch.empty() ? "" : " (" + c->first_mismatch + ")")
      << '\n';
  }
  return s.str();
}

std::string v(Vendor x) { return std::string(vendorName(x)); }

class Interop : public ::testing::TestWithParam<Pairing> {};

TEST_P(Interop, EveryFieldOfEveryTypeArrivesBitExact) {
  const Pairing pr = GetParam();
  const int domain = domains::kRoundTrip + pr.index;
  Signal data;
  Participant p(pr.reader, domain);
  auto cs = allCollectors(p, data);
  ChildProcess pub(probe({"pub", "all", "--dds", v(pr.writer), "--domain", std::to_string(domain), "--keys", "1,2",
                          "--count", "0", "--rate", "100", "--quiet"}));
  // At least 10 verified samples per key, and both the empty (n % 5 == 3) and the full
  // (n % 5 == 4) strings and sequences among them.
  auto done = [&] {
    for (auto& c : cs) {
      c->poll(false);
      const std::vector<std::int64_t> keys = c->keyed() ? std::vector<std::int64_t>{1, 2} : std::vector<std::int64_t>{0};
      for (auto k : keys)
        if (c->verified[k] < 10) return false;
      if (!c->residues.count(3) || !c->residues.count(4)) return false;
    }
    return true;
  };
  const bool ok = data.waitFor(done, 20s);
  EXPECT_TRUE(ok) << "not every type arrived in time:\n" << report(cs) << pub.diagnostics();
  for (const auto& c : cs) EXPECT_EQ(c->mismatches, 0) << c->first_mismatch;
}

// Writes keys 1..4 (five samples each), optionally disposes some, and waits until the reader
// holds exactly `want` (key -> last index) in its alive instances.
void expectAliveInstances(const Pairing& pr, int domain, const std::vector<std::string>& dispose,
                          const std::map<std::int64_t, std::uint64_t>& want) {
  Signal data;
  Participant p(pr.reader, domain);
  auto cs = collectors<msg::AgentStatus, msg::TargetFrame>(p, data);
  std::vector<std::string> args = {"pub",     "AgentStatus,TargetFrame", "--dds",  v(pr.writer), "--domain",
                                   std::to_string(domain), "--keys", "1,2,3,4", "--count", "5",
                                   "--rate",  "200",       "--wait-matched", "1", "--hold", "--quiet"};
  for (const auto& k : dispose) {
    args.push_back("--dispose");
    args.push_back(k);
  }
  ChildProcess pub(probe(args));
  auto done = [&] {
    for (auto& c : cs) {
      c->poll(true);
      if (c->latest != want) return false;
    }
    return true;
  };
  const bool ok = data.waitFor(done, 15s);
  EXPECT_TRUE(ok) << report(cs) << pub.diagnostics();
  for (const auto& c : cs) EXPECT_EQ(c->mismatches, 0) << c->first_mismatch;
}

TEST_P(Interop, KeyedInstancesStayDistinct) {
  // With KEEP_LAST 1 per key the reader holds one sample per instance: four keys stay four
  // instances, each with its own last sample (the content is salted by the key, so a sample
  // filed under the wrong key fails verification).
  expectAliveInstances(GetParam(), domains::kKeys + GetParam().index, {}, {{1, 4}, {2, 4}, {3, 4}, {4, 4}});
}

TEST_P(Interop, DisposeEndsTheInstance) {
  const Pairing pr = GetParam();
  if (pr.writer == Vendor::Cyclone && pr.reader == Vendor::Fast)
    GTEST_SKIP() << "known limitation: a Fast DDS 2.9 reader files a Cyclone dispose under a wrong instance "
                    "(it takes the key-only payload, encapsulation header included, as the key hash; "
                    "Fast-DDS MessageReceiver::proc_Submsg_Data), so the instance stays alive. "
                    "RHID does not rely on disposes: see docs/dds-topics.md";
  expectAliveInstances(pr, domains::kKeys + 4 + pr.index, {"3"}, {{1, 4}, {2, 4}, {4, 4}});
}

TEST_P(Interop, LateJoinerGetsTheLastSampleOfEveryKey) {
  const Pairing pr = GetParam();
  const int domain = domains::kLateJoiner + pr.index;
  ChildProcess pub(probe({"pub", "GripperCommand,ObstacleSet,TargetFrame,MissionClock,AgentStatus,SimClock", "--dds",
                          v(pr.writer), "--domain", std::to_string(domain), "--keys", "1,2,3", "--count", "5",
                          "--rate", "0", "--hold", "--quiet"}));
  ASSERT_TRUE(pub.waitForEvent("published", 10s)) << pub.diagnostics();
  // Only now does the reader exist: what it gets is the writer's transient-local history.
  Signal data;
  Participant p(pr.reader, domain);
  auto cs = collectors<msg::GripperCommand, msg::ObstacleSet, msg::TargetFrame, msg::MissionClock, msg::AgentStatus,
                       msg::SimClock>(p, data);
  const auto t0 = Clock::now();
  auto done = [&] {
    for (auto& c : cs) {
      c->poll(true);
      const std::map<std::int64_t, std::uint64_t> want =
          c->keyed() ? std::map<std::int64_t, std::uint64_t>{{1, 4}, {2, 4}, {3, 4}}
                     : std::map<std::int64_t, std::uint64_t>{{0, 4}};
      if (c->latest != want) return false;
    }
    return true;
  };
  const bool ok = data.waitFor(done, 15s);
  EXPECT_TRUE(ok) << report(cs) << pub.diagnostics();
  for (const auto& c : cs) EXPECT_EQ(c->mismatches, 0) << c->first_mismatch;
  std::printf("[ %s ] history after %.2f s\n", pairingName(pr).c_str(),
              std::chrono::duration<double>(Clock::now() - t0).count());
}

TEST_P(Interop, KilledWriterLosesLiveliness) {
  const Pairing pr = GetParam();
  const int domain = domains::kLiveliness + pr.index;
  Signal events;
  Participant p(pr.reader, domain);
  // JointState: manual-by-topic, 50 ms lease. AgentStatus: automatic, 1 s lease.
  Reader<msg::JointState> joints = p.createReader<msg::JointState>();
  Reader<msg::AgentStatus> status = p.createReader<msg::AgentStatus>();
  joints.onLivelinessChanged([&](int, int) { events.notify(); });
  status.onLivelinessChanged([&](int, int) { events.notify(); });
  joints.onDataAvailable([&] { events.notify(); });
  status.onDataAvailable([&] { events.notify(); });
  ChildProcess pub(probe({"pub", "JointState,AgentStatus", "--dds", v(pr.writer), "--domain", std::to_string(domain),
                          "--keys", "1", "--count", "0", "--rate", "200", "--quiet"}));
  std::vector<msg::JointState> j;
  std::vector<msg::AgentStatus> a;
  // Alive and data flowing (Cyclone reports a writer alive as soon as it matches).
  const bool alive = events.waitFor(
      [&] {
        j.clear();
        a.clear();
        joints.take(j);
        status.take(a);
        return joints.status().alive_writers == 1 && status.status().alive_writers == 1 &&
               joints.status().taken > 0 && status.status().taken > 0;
      },
      15s);
  ASSERT_TRUE(alive) << "writers never became alive at the reader\n" << pub.diagnostics();

  const auto t0 = Clock::now();
  pub.signal(SIGKILL);
  const bool joints_lost = events.waitFor([&] { return joints.status().alive_writers == 0; }, 3s);
  const double dt_joints = std::chrono::duration<double>(Clock::now() - t0).count();
  const bool status_lost = events.waitFor([&] { return status.status().alive_writers == 0; }, 5s);
  const double dt_status = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(joints_lost) << "JointState writer still alive " << dt_joints << " s after SIGKILL";
  EXPECT_TRUE(status_lost) << "AgentStatus writer still alive " << dt_status << " s after SIGKILL";
  EXPECT_GE(joints.status().not_alive_writers + (joints.status().matched == 0 ? 1 : 0), 1);
  std::printf("[ %s ] liveliness lost after %.3f s (JointState, 50 ms lease), %.3f s (AgentStatus, 1 s lease)\n",
              pairingName(pr).c_str(), dt_joints, dt_status);
}

TEST_P(Interop, PausedWriterMissesDeadlinesAndComesBack) {
  const Pairing pr = GetParam();
  const int domain = domains::kDeadline + pr.index;
  Signal events;
  Participant p(pr.reader, domain);
  Reader<msg::ActuatorCommand> commands = p.createReader<msg::ActuatorCommand>();  // deadline 5 ms, lease 50 ms
  commands.onLivelinessChanged([&](int, int) { events.notify(); });
  commands.onDeadlineMissed([&](std::uint64_t) { events.notify(); });
  commands.onDataAvailable([&] { events.notify(); });
  ChildProcess pub(probe({"pub", "ActuatorCommand", "--dds", v(pr.writer), "--domain", std::to_string(domain),
                          "--keys", "1", "--count", "0", "--rate", "1000", "--quiet"}));
  // The reader consumes like the sim would (take every command as it arrives).
  std::vector<msg::ActuatorCommand> got;
  auto consume = [&] {
    got.clear();
    commands.take(got);
  };
  // Alive and data flowing (Cyclone reports a writer alive as soon as it matches).
  ASSERT_TRUE(events.waitFor(
      [&] {
        consume();
        return commands.status().alive_writers == 1 && commands.status().taken > 10;
      },
      15s))
      << pub.diagnostics();

  // A stopped process: deadlines are missed and the lease expires, but the writer is still
  // matched (its participant has not timed out), and it comes back alive when continued.
  const std::uint64_t missed_before = commands.status().deadline_missed;
  pub.signal(SIGSTOP);
  const bool silent = events.waitFor(
      [&] {
        consume();
        const ReaderStatus s = commands.status();
        return s.not_alive_writers == 1 && s.deadline_missed >= missed_before + 5;
      },
      3s);
  pub.signal(SIGCONT);
  EXPECT_TRUE(silent) << "deadline missed " << commands.status().deadline_missed - missed_before
                      << ", not alive writers " << commands.status().not_alive_writers;
  EXPECT_EQ(commands.status().matched, 1);
  EXPECT_TRUE(events.waitFor([&] { return commands.status().alive_writers == 1; }, 3s))
      << "writer did not come back alive after SIGCONT";
}

// What robot_agent does with a hub reader that delivered nothing: the Reader is assigned a new
// one on the same topic. The old endpoint goes, the new one is matched and receives.
TEST_P(Interop, AReaderCreatedAnewMatchesAgainAndReceives) {
  const Pairing pr = GetParam();
  const int domain = domains::kRenewedReader + pr.index;
  Signal data;
  Participant p(pr.reader, domain);
  Reader<msg::RobotPose> poses = p.createReader<msg::RobotPose>();
  poses.onDataAvailable([&] { data.notify(); });
  ChildProcess pub(probe({"pub", "RobotPose", "--dds", v(pr.writer), "--domain", std::to_string(domain), "--keys", "1",
                          "--count", "0", "--rate", "200", "--quiet"}));
  std::vector<msg::RobotPose> got;
  const auto received = [&](Reader<msg::RobotPose>& r) {
    return data.waitFor(
        [&] {
          got.clear();
          r.take(got);
          return r.status().taken > 5;
        },
        15s);
  };
  ASSERT_TRUE(received(poses)) << pub.diagnostics();
  EXPECT_EQ(poses.status().matched, 1);

  const TopicSpec spec = poses.topic();
  poses = p.createReader<msg::RobotPose>(spec);
  EXPECT_EQ(poses.status().taken, 0u);  // a new endpoint, with its own counts
  poses.onDataAvailable([&] { data.notify(); });
  ASSERT_TRUE(received(poses)) << pub.diagnostics();
  EXPECT_EQ(poses.status().matched, 1);
  EXPECT_EQ(poses.topic().name, spec.name);
}

INSTANTIATE_TEST_SUITE_P(AllPairings, Interop, ::testing::ValuesIn(allPairings()),
                         [](const ::testing::TestParamInfo<Pairing>& i) { return pairingName(i.param); });

}  // namespace
