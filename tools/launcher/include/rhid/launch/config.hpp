// The launcher's run configuration (a strict JSON file; docs/processes.md, "Launch config").
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rhid/dds/participant.hpp"

namespace rhid::launch {

enum class Role { SimWorld, Hub, RobotAgent };
std::string_view roleName(Role r);  // "sim_world", "hub", "robot_agent"

enum class ClockMode { Lockstep, RealTime };
std::string_view clockName(ClockMode c);  // "lockstep", "real_time"

// One process of the run.
struct ProcessEntry {
  Role role = Role::SimWorld;
  std::string name;                   // "sim_world", "hub", "robot_agent_<id>": log and result file stem
  int robot = -1;                     // robot id (agents only)
  std::filesystem::path config;       // absolute
  dds::Vendor vendor = dds::Vendor::Cyclone;
  std::filesystem::path executable;   // absolute; resolved when the config is loaded
  std::string pointer;                // JSON pointer of the entry in the config, for messages
};

struct LaunchConfig {
  std::filesystem::path file;         // the config file, absolute
  std::string name;                   // run name
  ClockMode clock = ClockMode::Lockstep;
  double duration = 0;                // simulated seconds, > 0
  std::optional<int> domain;          // nullopt: "auto"
  std::optional<long long> seed;      // passed to sim_world as --seed
  std::map<dds::Vendor, std::filesystem::path> dds_config;  // vendor XML per vendor (absolute)
  std::optional<dds::Vendor> monitor_vendor;  // the launcher's own participant; nullopt: sim_world's vendor
  // What an agent dying during the run does: "teardown" (default) stops the run at once;
  // "continue" reports it, lets sim_world hold that robot and the others go on to the end, and
  // fails the run then.
  bool continue_on_agent_failure = false;
  // sim_world on a CPU of its own (the last one the launcher may use), every other process on
  // the rest; needs at least 2 CPUs, else nothing is pinned (logged). Default false.
  bool sim_world_own_cpu = false;
  ProcessEntry sim_world;
  ProcessEntry hub;
  std::vector<ProcessEntry> agents;

  // sim_world, hub, agents in start order.
  std::vector<const ProcessEntry*> processes() const;
};

// Where an executable is looked for when the config does not name one (docs/processes.md):
// the path compiled into the launcher for that target, then the launcher's own directory,
// then PATH.
std::filesystem::path defaultExecutable(Role role);

// Reads and validates the file; throws rhid::Error naming the file and the JSON pointer of the
// field, and what was expected. Paths in the file are relative to the file's directory.
LaunchConfig loadLaunchConfig(const std::filesystem::path& file);

}  // namespace rhid::launch
