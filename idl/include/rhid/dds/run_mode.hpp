#pragma once
// Topic QoS for a run's clock mode. Real time: the project's profiles as they are. Lockstep:
// no deadlines, leases of at least 2 s (qos::forLockstep), and the 1 kHz and 120 Hz streams
// made reliable and 4 deep per key: a lost best-effort sample would stall the run, and with
// sim_world's one-step command delay (WorldFile::lockstep_command_delay_steps) the joint
// states of two steps can wait for an agent, and the commands of two steps for sim_world.
// Every process of a run must use the same mode (the launcher passes it to sim_world and
// checks that the hub's and the agents' config files say the same).

#include <algorithm>
#include <chrono>
#include <string>

#include "rhid/dds/participant.hpp"

namespace rhid::dds {

enum class RunMode { RealTime, Lockstep };

template <TopicType T>
TopicSpec runTopic(RunMode mode) {
  TopicSpec spec = defaultTopic<T>();
  if (mode == RunMode::Lockstep) {
    spec.qos = qos::forLockstep(spec.qos);
    if (spec.qos.reliability == Reliability::BestEffort) {
      spec.qos.reliability = Reliability::Reliable;
      spec.qos.heartbeat_period = std::chrono::milliseconds(100);
      spec.qos.depth = std::max(spec.qos.depth, 4);
    }
  }
  return spec;
}

// The partition of one robot's joint states ("robot<id>"): sim_world writes each robot's
// JointState in its own partition and an agent reads only its robot's, so no joint state goes
// to an agent that would drop it (docs/dds-topics.md).
inline std::string robotPartition(int robot_id) { return "robot" + std::to_string(robot_id); }

// A peer is taken as gone when its writer has had no liveliness for this long on end, on top of
// the lease: a process stalled by a loaded machine for a lease period comes back, a dead one
// does not (the hub and the agents watching sim_world's clock).
inline constexpr std::chrono::seconds kGoneAfterLapse{5};

}  // namespace rhid::dds
