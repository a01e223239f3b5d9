// The launcher's window on a run: a DDS participant on the run's domain that reads SimClock,
// MissionClock and AgentStatus and turns them into one progress line.
//
// Its readers ask for the least a writer can offer (best effort, volatile, no deadline,
// infinite liveliness lease), so they match whatever QoS the run's processes use, in either
// clock mode and from either vendor.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rhid/dds/participant.hpp"

namespace rhid::launch {

struct ProgressSnapshot {
  std::optional<msg::SimClock> sim_clock;
  std::optional<msg::MissionClock> mission_clock;
  std::map<int, msg::AgentStatus> agents;  // latest status per robot id
};

class RunMonitor {
 public:
  // Throws dds::Error when the participant cannot be created.
  RunMonitor(dds::Vendor vendor, int domain, const std::string& config_file);

  // Takes what arrived since the last call and returns the latest of everything.
  const ProgressSnapshot& update();
  const ProgressSnapshot& snapshot() const { return snap_; }
  // Whether sim_world's final SimClock (the run's last step) has been seen (after update()).
  bool finalStepSeen() const;

  // Readers that found a writer with incompatible QoS (should never happen; reported once).
  std::vector<std::string> incompatibleTopics() const;

 private:
  std::unique_ptr<dds::Participant> participant_;
  dds::Reader<msg::SimClock> sim_clock_;
  dds::Reader<msg::MissionClock> mission_clock_;
  dds::Reader<msg::AgentStatus> agent_status_;
  std::vector<msg::AgentStatus> batch_;
  ProgressSnapshot snap_;
};

// "sim 12.345 s (step 12345, lockstep, x3.2) | mission running 10.0 s | robot 1: approach (moving)
// e_p 0.0123 m e_xi 0.0040 | robot 2: ..."; robots listed in `robots` always appear (with
// "no status yet" when nothing arrived).
std::string progressLine(const ProgressSnapshot& s, const std::vector<int>& robots);

std::string_view phaseName(msg::AgentPhase p);
std::string_view healthName(msg::Health h);

}  // namespace rhid::launch
