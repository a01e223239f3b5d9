// The vendor-neutral layer on its own: generated messages and their traits, the test-pattern
// machinery the interop tests rely on, the QoS profiles, user errors, and in-process
// publish/subscribe semantics on each vendor (take, takeLatest, readAlive, dispose,
// waitForData, waitForMatched).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <tuple>

#include "dds_test_support.hpp"
#include "rhid/dds/introspection.hpp"
#include "rhid/dds/participant.hpp"

using namespace rhid;
using namespace rhid::dds;
using namespace rhid::test;

namespace {

TEST(DdsMessages, BoundedStringsAndSequencesRefuseToOverflow) {
  BoundedString<4> s("abcd");
  EXPECT_EQ(s.view(), "abcd");
  EXPECT_THROW(s.assign("abcde"), std::length_error);
  s.assignTruncated("abcdefg");
  EXPECT_EQ(s.view(), "abcd");
  EXPECT_STREQ(s.c_str(), "abcd");
  BoundedSequence<int, 2> q;
  q.push_back(1);
  q.push_back(2);
  EXPECT_THROW(q.push_back(3), std::length_error);
  EXPECT_THROW(q.resize(3), std::length_error);
  EXPECT_EQ(q.size(), 2u);
}

TEST(DdsMessages, TraitsMatchTheIdl) {
  EXPECT_EQ(TypeTraits<msg::JointState>::idl_name, "rhid::JointState");
  EXPECT_TRUE(TypeTraits<msg::JointState>::keyed);
  EXPECT_FALSE(TypeTraits<msg::MocapFrame>::keyed);
  EXPECT_FALSE(TypeTraits<msg::Pose>::is_topic_type);
  // JointState stays small: 4 + 4 pad + 8 + 8 + 2 x 8 x 8 + 8 + 8 (mocap frame) + 9 x 8 (tau_applied)
  // bytes of XCDR1.
  EXPECT_EQ(TypeTraits<msg::JointState>::max_serialized_size, 240u);
  EXPECT_EQ(msg::JointState{}.q.size(), static_cast<std::size_t>(msg::kNumCoordinates));
  EXPECT_EQ(msg::ActuatorCommand{}.tau.size(), static_cast<std::size_t>(msg::kNumActuators));
  EXPECT_EQ(decltype(msg::RigidBody::name)::capacity, static_cast<std::size_t>(msg::kNameLength));
  EXPECT_EQ(kNumTypes, 11u);
}

TEST(DdsMessages, PatternsRebuildFromTheirIndexAndDiffNamesTheChangedField) {
  msg::MocapFrame a{};
  fillPattern(a, 4);  // n % 5 == 4: sequences and strings full
  EXPECT_EQ(patternIndex(a), 4u);
  EXPECT_EQ(a.bodies.size(), static_cast<std::size_t>(msg::kMaxBodies));
  EXPECT_EQ(a.bodies[0].name.size(), static_cast<std::size_t>(msg::kNameLength));
  msg::MocapFrame b{};
  fillPattern(b, patternIndex(a));
  EXPECT_TRUE(diff(a, b).empty());
  b.bodies[7].pose.orientation_wxyz[2] = std::nextafter(b.bodies[7].pose.orientation_wxyz[2], 1e9);
  EXPECT_EQ(diff(a, b), std::vector<std::string>{"bodies[7].pose.orientation_wxyz[2]"});
  msg::MocapFrame e{};
  fillPattern(e, 3);  // n % 5 == 3: empty
  EXPECT_TRUE(e.bodies.empty());

  // Different keys give different content: a sample delivered to the wrong instance fails.
  msg::JointState k1{}, k2{};
  setKey(k1, 1);
  setKey(k2, 2);
  fillPattern(k1, 9);
  fillPattern(k2, 9);
  EXPECT_NE(k1.q, k2.q);
  msg::JointState moved = k2;
  setKey(moved, 1);
  msg::JointState expect{};
  copyKeys(moved, expect);
  fillPattern(expect, patternIndex(moved));
  EXPECT_FALSE(diff(expect, moved).empty());
}

TEST(DdsTopics, QosIsTheDesignedOnePerTopic) {
  const TopicSpec js = defaultTopic<msg::JointState>();
  EXPECT_EQ(js.name, "rhid/joint_state");
  EXPECT_EQ(js.qos.reliability, Reliability::BestEffort);
  EXPECT_EQ(js.qos.depth, 1);
  EXPECT_GE(js.qos.deadline, std::chrono::milliseconds(5));
  EXPECT_EQ(js.qos.liveliness, Liveliness::ManualByTopic);
  EXPECT_EQ(defaultTopic<msg::ActuatorCommand>().qos, js.qos);
  for (TypeId id : {TypeId::ObstacleSet, TypeId::TargetFrame, TypeId::MissionClock, TypeId::AgentStatus}) {
    const Qos q = defaultTopic(id).qos;
    EXPECT_EQ(q.reliability, Reliability::Reliable) << typeName(id);
    EXPECT_EQ(q.durability, Durability::TransientLocal) << typeName(id);
    EXPECT_EQ(q.depth, 1) << typeName(id);
    EXPECT_LE(q.heartbeat_period, std::chrono::milliseconds(100)) << typeName(id);
  }
  EXPECT_EQ(defaultTopic<msg::MocapFrame>().qos.reliability, Reliability::BestEffort);
  std::set<std::string> names;
  for (TypeId id : kAllTypes) names.insert(defaultTopic(id).name);
  EXPECT_EQ(names.size(), kNumTypes);
  const Qos lock = qos::forLockstep(js.qos);
  EXPECT_EQ(lock.deadline, kInfinite);
  EXPECT_GE(lock.lease, std::chrono::seconds(2));
  EXPECT_EQ(describe(js.qos), "best-effort volatile keep-last 1 deadline 5ms liveliness manual-by-topic 50ms");
}

TEST(DdsErrors, UserMistakesGetOneClearMessage) {
  try {
    parseVendor("opendds");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown DDS vendor 'opendds': expected 'cyclone' or 'fast'");
  }
  EXPECT_THROW(parseTypeName("JointStates"), std::invalid_argument);
  EXPECT_EQ(parseTypeName("jointstate"), TypeId::JointState);
  EXPECT_EQ(parseTypeName("rhid/obstacle_set"), TypeId::ObstacleSet);
  for (Vendor v : {Vendor::Cyclone, Vendor::Fast}) {
    try {
      Participant p(v, 231);
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("domain id 231 is out of range"), std::string::npos) << e.what();
    }
    try {
      Participant p(v, 0, {"/nonexistent/dds.xml", ""});
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("'/nonexistent/dds.xml' does not exist"), std::string::npos) << e.what();
    }
  }
}

TEST(DdsConfig, TheShippedConfigsAreTheFilesInConfigsDds) {
  for (Vendor v : {Vendor::Cyclone, Vendor::Fast}) {
    std::ifstream f(std::string(RHID_SOURCE_DIR) + "/" + std::string(shippedConfigPath(v)));
    std::stringstream s;
    s << f.rdbuf();
    EXPECT_EQ(s.str(), shippedConfig(v)) << shippedConfigPath(v);
    EXPECT_NE(s.str().find("127.0.0.1"), std::string::npos);
  }
}

// In one process, on one vendor.
class InProcess : public ::testing::TestWithParam<Vendor> {
 protected:
  int domain(int offset) const { return domains::kInProcess + offset + (GetParam() == Vendor::Cyclone ? 0 : 5); }
};

TEST_P(InProcess, WriteWaitTakeLatest) {
  Participant p(GetParam(), domain(0));
  auto w = p.createWriter<msg::JointState>();
  auto r = p.createReader<msg::JointState>();
  ASSERT_TRUE(w.waitForMatched(1, 5s));
  ASSERT_TRUE(r.waitForMatched(1, 5s));
  EXPECT_FALSE(r.takeLatest().has_value());
  EXPECT_FALSE(r.waitForData(1ms));
  msg::JointState s{};
  s.robot_id = 1;
  fillPattern(s, 42);
  ASSERT_TRUE(w.write(s));
  ASSERT_TRUE(r.waitForData(2s));
  const auto got = r.takeLatest();
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(*got, s);
  EXPECT_EQ(w.status().written, 1u);
  EXPECT_EQ(r.status().taken, 1u);
}

TEST_P(InProcess, ReadAliveHoldsTheCurrentValuePerKeyAndDisposeRemovesIt) {
  Participant p(GetParam(), domain(1));
  auto w = p.createWriter<msg::TargetFrame>();
  auto r = p.createReader<msg::TargetFrame>();
  ASSERT_TRUE(w.waitForMatched(1, 5s));
  Signal data;
  r.onDataAvailable([&] { data.notify(); });
  for (int round = 0; round < 3; ++round) {
    for (int id = 1; id <= 3; ++id) {
      msg::TargetFrame f{};
      f.frame_id = id;
      fillPattern(f, static_cast<std::uint64_t>(round));
      ASSERT_TRUE(w.write(f));
    }
  }
  std::vector<msg::TargetFrame> cur;
  auto latestIs = [&](std::size_t n, std::int64_t stamp) {
    cur.clear();
    r.readAlive(cur);
    if (cur.size() != n) return false;
    for (const auto& f : cur)
      if (f.stamp_ns != stamp) return false;
    return true;
  };
  // stamp_ns is the pattern's index field here (the first non-key integer)
  EXPECT_TRUE(data.waitFor([&] { return latestIs(3, 2); }, 5s)) << cur.size();
  EXPECT_TRUE(latestIs(3, 2)) << "readAlive must not consume";
  msg::TargetFrame gone{};
  gone.frame_id = 2;
  ASSERT_TRUE(w.dispose(gone));
  EXPECT_TRUE(data.waitFor([&] { return latestIs(2, 2); }, 5s));
  for (const auto& f : cur) EXPECT_NE(f.frame_id, 2);
}

TEST_P(InProcess, TakeEachSeesEverySampleInOrder) {
  Participant p(GetParam(), domain(2));
  auto w = p.createWriter<msg::Telemetry>();  // reliable, keep-last 64
  auto r = p.createReader<msg::Telemetry>();
  ASSERT_TRUE(w.waitForMatched(1, 5s));
  ASSERT_TRUE(r.waitForMatched(1, 5s));
  for (std::uint64_t n = 0; n < 50; ++n) {
    msg::Telemetry t{};
    t.robot_id = 2;
    fillPattern(t, n);
    ASSERT_TRUE(w.write(t));
  }
  ASSERT_TRUE(w.waitForAcknowledgments(5s));
  std::vector<std::uint64_t> seen;
  r.takeEach([&](const msg::Telemetry& t) { seen.push_back(t.step); });
  ASSERT_EQ(seen.size(), 50u);
  for (std::uint64_t n = 0; n < 50; ++n) EXPECT_EQ(seen[n], n);
}

TEST_P(InProcess, ATopicNameKeepsOneType) {
  Participant p(GetParam(), domain(3));
  auto w = p.createWriter<msg::JointState>();
  TopicSpec wrong = defaultTopic<msg::ActuatorCommand>();
  wrong.name = "rhid/joint_state";
  EXPECT_THROW(p.createReader<msg::ActuatorCommand>(wrong), Error);
}

// Partitions, in the four vendor pairings (two participants in this process): a reader gets the
// writers of its own partition only; a writer of another partition, and a reader of the
// default partition, never match.
class Partitions : public ::testing::TestWithParam<Pairing> {};

TEST_P(Partitions, AReaderGetsOnlyTheWritersOfItsPartition) {
  const Pairing pr = GetParam();
  const int domain = domains::kPartitions + pr.index;
  Participant writing(pr.writer, domain), reading(pr.reader, domain);
  TopicSpec one = defaultTopic<msg::JointState>(), two = one;
  one.qos.partition = "robot1";
  two.qos.partition = "robot2";
  auto w1 = writing.createWriter<msg::JointState>(one);
  auto w2 = writing.createWriter<msg::JointState>(two);
  auto r1 = reading.createReader<msg::JointState>(one);
  auto r_default = reading.createReader<msg::JointState>();
  ASSERT_TRUE(w1.waitForMatched(1, 5s));
  ASSERT_TRUE(r1.waitForMatched(1, 5s));
  std::vector<int> ids;
  for (int n = 0; n < 500 && ids.size() < 5; ++n) {  // best effort: write until five arrived
    msg::JointState s{};
    fillPattern(s, static_cast<std::uint64_t>(n));
    s.robot_id = 1;
    ASSERT_TRUE(w1.write(s));
    s.robot_id = 2;
    ASSERT_TRUE(w2.write(s));
    if (r1.waitForData(10ms)) r1.takeEach([&](const msg::JointState& m) { ids.push_back(m.robot_id); });
  }
  ASSERT_GE(ids.size(), 5u);
  for (int id : ids) EXPECT_EQ(id, 1);
  EXPECT_EQ(w1.status().matched, 1);
  EXPECT_EQ(w2.status().matched, 0);
  EXPECT_EQ(r_default.status().matched, 0);
  EXPECT_FALSE(r_default.takeLatest().has_value());
  // Another partition is no QoS incompatibility (Cyclone reports it as one, PARTITION).
  EXPECT_EQ(r1.status().incompatible_qos, 0u);
  EXPECT_EQ(r_default.status().incompatible_qos, 0u);
  EXPECT_EQ(w2.status().incompatible_qos, 0u);
}

TEST(DdsEvents, PartitionReportsAreLeftOutOfTheIncompatibleQosCount) {
  // The vendor's total counts every report; the PARTITION ones (policy 10) are subtracted.
  detail::EndpointEvents events;
  events.incompatibleQos(1, 10);
  events.incompatibleQos(2, 10);
  EXPECT_EQ(events.readerStatus().incompatible_qos, 0u);
  events.incompatibleQos(3, 11);  // RELIABILITY
  EXPECT_EQ(events.readerStatus().incompatible_qos, 1u);
  EXPECT_EQ(events.readerStatus().last_incompatible_policy, 11);
  EXPECT_EQ(events.writerStatus().incompatible_qos, 1u);
}

INSTANTIATE_TEST_SUITE_P(AllPairings, Partitions, ::testing::ValuesIn(allPairings()),
                         [](const ::testing::TestParamInfo<Pairing>& i) { return pairingName(i.param); });

INSTANTIATE_TEST_SUITE_P(BothVendors, InProcess, ::testing::Values(Vendor::Cyclone, Vendor::Fast),
                         [](const ::testing::TestParamInfo<Vendor>& i) {
                           return i.param == Vendor::Cyclone ? std::string("Cyclone") : std::string("Fast");
                         });

// rhid_dds_probe's command line: help, and one clear line with status 2 for mistakes.
struct ProbeRun {
  int status;
  std::string out;
};

ProbeRun runProbe(const std::string& args) {
  const std::string cmd = std::string(RHID_DDS_PROBE_EXE) + " " + args + " 2>&1";
  FILE* f = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), f)) out += buf.data();
  const int st = pclose(f);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

TEST(DdsProbeCli, HelpListAndClearErrors) {
  ProbeRun r = runProbe("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("pub"), std::string::npos);
  EXPECT_NE(r.out.find("sub"), std::string::npos);
  r = runProbe("list");
  EXPECT_EQ(r.status, 0);
  for (TypeId id : kAllTypes) EXPECT_NE(r.out.find(std::string(typeName(id))), std::string::npos) << typeName(id);
  r = runProbe("pub JointState --dds opendds --count 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("unknown DDS vendor 'opendds'"), std::string::npos) << r.out;
  r = runProbe("sub JointStat --count 1 --domain " + std::to_string(domains::kProbeCli));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("unknown message type 'JointStat'"), std::string::npos) << r.out;
  r = runProbe("sub JointState --domain 999");
  EXPECT_EQ(r.status, 2) << r.out;
  r = runProbe("sub JointState --dds-config /nonexistent.xml");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("/nonexistent.xml"), std::string::npos) << r.out;
}

// A configuration file the vendor refuses: one line, with the vendor's reason in it (before,
// the vendors' own log lines came first, 1 on Cyclone, 3-5 on Fast DDS, and ours said "Error"
// or "see the log above").
TEST(DdsProbeCli, ABadDdsConfigIsOneLineWithTheVendorsReason) {
  const std::string dir = ::testing::TempDir();
  const std::string cyclone = dir + "rhid_bad_cyclone.xml", fast = dir + "rhid_bad_fast.xml";
  std::ofstream(cyclone) << "<CycloneDDS><Domain><General><AllowMulticast>false</AllowMulticast></General>"
                            "<Bogus/></Domain></CycloneDDS>\n";
  std::ofstream(fast) << "<?xml version=\"1.0\"?><dds><profiles xmlns=\"http://www.eprosima.com/XMLSchemas/"
                         "fastRTPS_Profiles\"><participant profile_name=\"p\" is_default_profile=\"true\"><rtps>"
                         "<bogus/></rtps></participant></profiles></dds>\n";
  const std::string domain = " --count 1 --timeout 0.2 --domain " + std::to_string(domains::kProbeCli);
  for (const auto& [vendor, file, reason] :
       {std::tuple{"cyclone", cyclone, "Bogus: unknown element"}, std::tuple{"fast", fast, "Name: bogus"}}) {
    const ProbeRun r = runProbe(std::string("sub JointState --dds ") + vendor + " --dds-config " + file + domain);
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_NE(r.out.find(file), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(reason), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  std::remove(cyclone.c_str());
  std::remove(fast.c_str());
}

TEST(DdsProbeCli, ASubscriberTimesOutWithStatusOne) {
  const ProbeRun r = runProbe("sub SimClock --count 1 --timeout 0.3 --domain " + std::to_string(domains::kProbeCli));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("\"event\":\"done\""), std::string::npos) << r.out;
}

}  // namespace
