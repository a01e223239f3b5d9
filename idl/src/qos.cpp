// The project's QoS profiles (docs/dds-topics.md) and their one-line description.
#include "rhid/dds/qos.hpp"

#include <algorithm>

namespace rhid::dds {

namespace {
using std::chrono::milliseconds;

std::string duration(Duration d) {
  if (d == kInfinite) return "infinite";
  const auto ns = d.count();
  if (ns % 1'000'000'000 == 0) return std::to_string(ns / 1'000'000'000) + "s";
  if (ns % 1'000'000 == 0) return std::to_string(ns / 1'000'000) + "ms";
  if (ns % 1'000 == 0) return std::to_string(ns / 1'000) + "us";
  return std::to_string(ns) + "ns";
}
}  // namespace

std::string describe(const Qos& q) {
  std::string s = q.reliability == Reliability::Reliable ? "reliable" : "best-effort";
  s += q.durability == Durability::TransientLocal ? " transient-local" : " volatile";
  // (appended piecewise: GCC 12 warns falsely on `" literal " + std::string` here)
  if (q.history == History::KeepLast) {
    s += " keep-last ";
    s += std::to_string(q.depth);
  } else {
    s += " keep-all";
  }
  if (q.deadline != kInfinite) {
    s += " deadline ";
    s += duration(q.deadline);
  }
  if (q.liveliness != Liveliness::Automatic || q.lease != kInfinite) {
    s += q.liveliness == Liveliness::Automatic             ? " liveliness automatic"
         : q.liveliness == Liveliness::ManualByParticipant ? " liveliness manual-by-participant"
                                                           : " liveliness manual-by-topic";
    s += " ";
    s += duration(q.lease);
  }
  if (q.reliability == Reliability::Reliable && q.heartbeat_period != kInfinite) {
    s += " heartbeat ";
    s += duration(q.heartbeat_period);
  }
  if (!q.partition.empty()) {
    s += " partition ";
    s += q.partition;
  }
  return s;
}

namespace qos {

Qos controlStream() {
  Qos q;
  q.reliability = Reliability::BestEffort;
  q.durability = Durability::Volatile;
  q.depth = 1;
  q.deadline = milliseconds(5);
  q.liveliness = Liveliness::ManualByTopic;
  q.lease = milliseconds(50);
  return q;
}

Qos mocapStream() {
  Qos q;
  q.reliability = Reliability::BestEffort;
  q.durability = Durability::Volatile;
  q.depth = 1;
  q.deadline = milliseconds(25);
  return q;
}

Qos latchedState() {
  Qos q;
  q.reliability = Reliability::Reliable;
  q.durability = Durability::TransientLocal;
  q.depth = 1;
  q.liveliness = Liveliness::Automatic;
  q.lease = milliseconds(1000);
  q.heartbeat_period = milliseconds(100);
  return q;
}

Qos telemetry() {
  Qos q;
  q.reliability = Reliability::Reliable;
  q.durability = Durability::Volatile;
  q.depth = 64;
  q.heartbeat_period = milliseconds(100);
  return q;
}

Qos forLockstep(Qos q) {
  q.deadline = kInfinite;
  if (q.lease != kInfinite) q.lease = std::max<Duration>(q.lease, milliseconds(2000));
  return q;
}

}  // namespace qos
}  // namespace rhid::dds
