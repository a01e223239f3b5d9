// Vendor-neutral QoS: one struct, mapped field by field onto Cyclone DDS and Fast DDS, so a
// topic has the same QoS whichever vendor a process runs. The named profiles are the
// project's per-topic choices (docs/dds-topics.md, reference/dds-notes.md section 4).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace rhid::dds {

using Duration = std::chrono::nanoseconds;
inline constexpr Duration kInfinite = Duration::max();

enum class Reliability { BestEffort, Reliable };
enum class Durability { Volatile, TransientLocal };
enum class History { KeepLast, KeepAll };
enum class Liveliness { Automatic, ManualByParticipant, ManualByTopic };

struct Qos {
  Reliability reliability = Reliability::Reliable;
  Durability durability = Durability::Volatile;
  History history = History::KeepLast;
  int depth = 1;                   // samples kept per instance (KeepLast)
  Duration deadline = kInfinite;   // a writer promises, a reader expects, one sample per instance per period
  Liveliness liveliness = Liveliness::Automatic;
  Duration lease = kInfinite;      // liveliness lease; ManualByTopic: every write asserts it
  Duration max_blocking_time = std::chrono::milliseconds(100);  // reliable write when history is full
  // Fast DDS reliable writers only (Cyclone adapts its heartbeats by itself): period of the
  // heartbeats that let a late reader fetch history. kInfinite = the vendor default (3 s,
  // which delays transient-local history to a Cyclone late joiner by up to 3 s).
  Duration heartbeat_period = kInfinite;
  int max_instances = 64;          // resource limit per endpoint (Fast DDS defaults to 10)
  // Publisher / subscriber partition ("" = the default partition): a reader gets the samples
  // of the writers in its partition only, and nothing of the others is sent to it.
  std::string partition;

  bool operator==(const Qos&) const = default;
};

// One line, e.g. "best-effort volatile keep-last 1 deadline 5ms liveliness manual-by-topic 50ms".
std::string describe(const Qos& q);

namespace qos {

// JointState (sim_world -> agents) and ActuatorCommand (agents -> sim_world), 1 kHz: latest
// value only, no retransmission; deadline 5 ms (2 ms fires spuriously on a loaded 2-core VM);
// liveliness manual-by-topic, every write asserts it: a silent or dead peer is noticed in 50 ms.
Qos controlStream();

// MocapFrame and RobotPose, 120 Hz: best effort, latest value, deadline 25 ms (3 frames).
Qos mocapStream();

// ObstacleSet, TargetFrame, MissionClock, AgentStatus, GripperCommand, SimClock: reliable,
// transient-local, keep-last 1 per key, so a late joiner gets the current value of every key;
// Fast DDS heartbeat 100 ms (late joiners get history in ~0.1 s instead of 3 s); automatic
// liveliness with a 1 s lease, so a dead publisher process is noticed.
Qos latchedState();

// Telemetry, up to 1 kHz to the recorder: reliable, keep-last 64 per robot (a slow recorder
// loses the oldest samples but never blocks the controller), volatile.
Qos telemetry();

// The same profile for lockstep runs, where a step may take longer than real time: no
// deadline and leases of at least 2 s. Every process of a run must use the same choice,
// since a reader's deadline/lease must not be shorter than its writer's.
Qos forLockstep(Qos q);

}  // namespace qos
}  // namespace rhid::dds
