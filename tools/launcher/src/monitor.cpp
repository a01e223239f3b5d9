#include "rhid/launch/monitor.hpp"

#include <cstdio>

namespace rhid::launch {

namespace {

// The least a reader can ask for: it matches writers of any reliability, durability,
// deadline and liveliness.
template <dds::TopicType T>
dds::TopicSpec permissiveTopic() {
  dds::TopicSpec spec = dds::defaultTopic<T>();
  spec.qos.reliability = dds::Reliability::BestEffort;
  spec.qos.durability = dds::Durability::Volatile;
  spec.qos.history = dds::History::KeepLast;
  spec.qos.deadline = dds::kInfinite;
  spec.qos.liveliness = dds::Liveliness::Automatic;
  spec.qos.lease = dds::kInfinite;
  return spec;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

// SimClock.finished (the run's last step) is newer than some IDL versions: read it only where
// it exists.
template <class C>
bool finishedFlag(const C& c) {
  if constexpr (requires { c.finished; }) {
    return c.finished;
  } else {
    return false;
  }
}

std::string_view missionStateName(msg::MissionState s) {
  switch (s) {
    case msg::MissionState::Waiting: return "waiting";
    case msg::MissionState::Running: return "running";
    case msg::MissionState::Paused: return "paused";
    case msg::MissionState::Finished: return "finished";
    case msg::MissionState::Aborted: return "aborted";
  }
  return "?";
}

}  // namespace

std::string_view phaseName(msg::AgentPhase p) {
  switch (p) {
    case msg::AgentPhase::Starting: return "starting";
    case msg::AgentPhase::Waiting: return "waiting";
    case msg::AgentPhase::Moving: return "moving";
    case msg::AgentPhase::Gripping: return "gripping";
    case msg::AgentPhase::Done: return "done";
    case msg::AgentPhase::Failed: return "FAILED";
    case msg::AgentPhase::Idle: return "idle";
    case msg::AgentPhase::Holding: return "HOLDING";
    case msg::AgentPhase::Aborted: return "ABORTED";
  }
  return "?";
}

std::string_view healthName(msg::Health h) {
  switch (h) {
    case msg::Health::Ok: return "ok";
    case msg::Health::Degraded: return "degraded";
    case msg::Health::Fault: return "FAULT";
  }
  return "?";
}

RunMonitor::RunMonitor(dds::Vendor vendor, int domain, const std::string& config_file)
    : participant_(std::make_unique<dds::Participant>(vendor, domain, dds::ParticipantConfig{config_file, "rhid_launch"})),
      sim_clock_(participant_->createReader<msg::SimClock>(permissiveTopic<msg::SimClock>())),
      mission_clock_(participant_->createReader<msg::MissionClock>(permissiveTopic<msg::MissionClock>())),
      agent_status_(participant_->createReader<msg::AgentStatus>(permissiveTopic<msg::AgentStatus>())) {
  batch_.reserve(16);
}

const ProgressSnapshot& RunMonitor::update() {
  msg::SimClock clock;
  if (sim_clock_.takeLatest(clock)) snap_.sim_clock = clock;
  msg::MissionClock mission;
  if (mission_clock_.takeLatest(mission)) snap_.mission_clock = mission;
  batch_.clear();
  agent_status_.take(batch_);
  for (const auto& s : batch_) snap_.agents[s.robot_id] = s;
  return snap_;
}

bool RunMonitor::finalStepSeen() const { return snap_.sim_clock && finishedFlag(*snap_.sim_clock); }

std::vector<std::string> RunMonitor::incompatibleTopics() const {
  std::vector<std::string> out;
  if (sim_clock_.status().incompatible_qos > 0) out.push_back(sim_clock_.topic().name);
  if (mission_clock_.status().incompatible_qos > 0) out.push_back(mission_clock_.topic().name);
  if (agent_status_.status().incompatible_qos > 0) out.push_back(agent_status_.topic().name);
  return out;
}

std::string progressLine(const ProgressSnapshot& s, const std::vector<int>& robots) {
  std::string line;
  if (s.sim_clock) {
    const auto& c = *s.sim_clock;
    line = "sim " + fmt("%.3f", static_cast<double>(c.sim_time_ns) * 1e-9) + " s (step " + std::to_string(c.step) +
           ", " + (c.mode == msg::ClockMode::Lockstep ? "lockstep" : "real time") + ", x" +
           fmt("%.2f", c.real_time_factor);
    if (finishedFlag(c)) line += ", final step";
    line += ")";
  } else {
    line = "sim: no clock yet";
  }
  if (s.mission_clock) {
    line += " | mission " + std::string(missionStateName(s.mission_clock->state)) + " " +
            fmt("%.2f", static_cast<double>(s.mission_clock->mission_time_ns) * 1e-9) + " s";
  }
  for (int robot : robots) {
    line += " | robot " + std::to_string(robot) + ": ";
    const auto it = s.agents.find(robot);
    if (it == s.agents.end()) {
      line += "no status yet";
      continue;
    }
    const auto& a = it->second;
    line += (a.state_name.empty() ? std::string("-") : a.state_name.str()) + " (" + std::string(phaseName(a.phase)) +
            (a.settled ? ", settled" : "") + ") e_p " + fmt("%.4f", a.position_error) + " m e_xi " +
            fmt("%.4f", a.orientation_error);
    if (a.health != msg::Health::Ok) line += " health " + std::string(healthName(a.health));
    if (a.error_flags != 0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, " flags 0x%x", a.error_flags);
      line += buf;
    }
    if (a.deadline_misses != 0) line += " deadline misses " + std::to_string(a.deadline_misses);
    if (!a.message.empty()) line += " \"" + a.message.str() + "\"";
  }
  return line;
}

}  // namespace rhid::launch
