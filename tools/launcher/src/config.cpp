#include "rhid/launch/config.hpp"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/limits.hpp"

namespace fs = std::filesystem;

namespace rhid::launch {

std::string_view roleName(Role r) {
  switch (r) {
    case Role::SimWorld: return "sim_world";
    case Role::Hub: return "hub";
    case Role::RobotAgent: return "robot_agent";
  }
  return "?";
}

std::string_view clockName(ClockMode c) { return c == ClockMode::Lockstep ? "lockstep" : "real_time"; }

std::vector<const ProcessEntry*> LaunchConfig::processes() const {
  std::vector<const ProcessEntry*> out{&sim_world, &hub};
  for (const auto& a : agents) out.push_back(&a);
  return out;
}

namespace {

bool isExecutableFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0;
}

// Paths compiled in by CMake for the targets that exist in this build.
const char* builtPath(Role role) {
  switch (role) {
    case Role::SimWorld:
#ifdef RHID_SIM_WORLD_EXE
      return RHID_SIM_WORLD_EXE;
#else
      return nullptr;
#endif
    case Role::Hub:
#ifdef RHID_HUB_EXE
      return RHID_HUB_EXE;
#else
      return nullptr;
#endif
    case Role::RobotAgent:
#ifdef RHID_ROBOT_AGENT_EXE
      return RHID_ROBOT_AGENT_EXE;
#else
      return nullptr;
#endif
  }
  return nullptr;
}

dds::Vendor vendorOf(JsonObject& o, const std::string& key) {
  return o.choice(key, {"cyclone", "fast"}) == "cyclone" ? dds::Vendor::Cyclone : dds::Vendor::Fast;
}

// A path field, relative to the config file's directory; `what` says what it must be.
fs::path pathField(JsonObject& o, const std::string& key, const fs::path& base, bool executable) {
  const std::string s = o.string(key);
  if (s.empty()) o.fail(key, "a non-empty path", nullptr);
  fs::path p = fs::path(s).is_absolute() ? fs::path(s) : base / s;
  p = p.lexically_normal();
  std::error_code ec;
  if (executable) {
    if (!isExecutableFile(p)) o.fail(key, "an executable file (" + shortened(p.string()) + " is missing or not executable)");
  } else if (!fs::is_regular_file(p, ec)) {
    o.fail(key, "an existing file (" + shortened(p.string()) + " does not exist or is not a regular file)");
  }
  return p;
}

ProcessEntry readProcess(JsonObject o, Role role, const fs::path& base) {
  ProcessEntry e;
  e.role = role;
  e.pointer = o.pointer();
  if (role == Role::RobotAgent) {
    const int robot = o.integer("robot", kMinRobotId, kMaxRobotId);  // robot_agent --robot takes the same
    e.robot = robot;
    e.name = "robot_agent_" + std::to_string(robot);
  } else {
    e.name = std::string(roleName(role));
  }
  e.config = pathField(o, "config", base, false);
  e.vendor = vendorOf(o, "dds");
  if (o.has("executable")) {
    e.executable = pathField(o, "executable", base, true);
  } else {
    e.executable = defaultExecutable(role);
    if (e.executable.empty()) {
      throw Error(o.file() + ": " + o.pointer() + ": no \"executable\" given and no " + std::string(roleName(role)) +
                  " executable found (not built in this tree, not next to rhid_launch, not on PATH)");
    }
  }
  o.finish();
  return e;
}

// A process config with a "clock" that is not the run's is an error naming both files. A file
// that cannot be read, or has no string "clock", is left to the process to report.
void checkClockAgrees(const ProcessEntry& e, ClockMode run_clock, const std::string& run_file) {
  std::ifstream in(e.config);
  if (!in) return;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object() || !j.contains("clock") || !j["clock"].is_string()) return;
  const std::string theirs = j["clock"].get<std::string>();
  if (theirs != clockName(run_clock))
    throw Error(run_file + ": " + e.pointer + ": the run's clock is \"" + std::string(clockName(run_clock)) + "\" but " +
                e.config.string() + " has \"clock\": \"" + theirs + "\" (every process of a run uses the same clock)");
}

// The agents' robots and the world's must be the same set: an agent of a robot the world lacks
// would wait for joint states that never come, and sim_world waits for an agent per robot. A
// world file that cannot be read, or has no "robots" array of integer ids, is left to sim_world.
void checkAgentsMatchTheWorld(const LaunchConfig& c, const std::string& run_file) {
  std::ifstream in(c.sim_world.config);
  if (!in) return;
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (!j.is_object() || !j.contains("robots") || !j["robots"].is_array()) return;
  std::set<long long> world;
  for (const auto& r : j["robots"]) {
    if (!r.is_object() || !r.contains("id") || !r["id"].is_number_integer()) return;
    world.insert(r["id"].get<long long>());
  }
  std::string ids;
  for (long long id : world) ids += (ids.empty() ? "" : ", ") + std::to_string(id);
  std::set<long long> agents;
  for (const ProcessEntry& e : c.agents) {
    agents.insert(e.robot);
    if (!world.count(e.robot))
      throw Error(run_file + ": " + e.pointer + "/robot: expected a robot of " + c.sim_world.config.string() + " (" +
                  ids + "), got the number " + std::to_string(e.robot));
  }
  for (long long id : world)
    if (!agents.count(id))
      throw Error(run_file + ": /agents: expected an agent for every robot of " + c.sim_world.config.string() + " (" +
                  ids + "); robot " + std::to_string(id) + " has none");
}

}  // namespace

fs::path defaultExecutable(Role role) {
  if (const char* built = builtPath(role); built != nullptr && isExecutableFile(built)) return built;
  const std::string name(roleName(role));
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && isExecutableFile(self.parent_path() / name)) return self.parent_path() / name;
  if (const char* path = std::getenv("PATH")) {
    std::stringstream ss(path);
    std::string dir;
    while (std::getline(ss, dir, ':')) {
      if (!dir.empty() && isExecutableFile(fs::path(dir) / name)) return fs::path(dir) / name;
    }
  }
  return {};
}

LaunchConfig loadLaunchConfig(const fs::path& file_in) {
  std::error_code ec;
  const fs::path file = fs::absolute(file_in, ec).lexically_normal();
  const nlohmann::json doc = readJsonFile(file);
  const std::string fname = file.string();
  JsonObject root(doc, fname, "");
  const fs::path base = file.parent_path();

  LaunchConfig c;
  c.file = file;
  c.name = root.string("name");
  if (c.name.empty() || c.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") !=
                            std::string::npos) {
    root.fail("name", "a non-empty run name of letters, digits, '_', '.', '-'", &root.raw("name"));
  }
  c.clock = root.choice("clock", {"lockstep", "real_time"}) == "lockstep" ? ClockMode::Lockstep : ClockMode::RealTime;
  c.duration = root.seconds("duration");

  const nlohmann::json& domain = root.raw("domain");
  if (domain.is_string() && domain.get<std::string>() == "auto") {
    c.domain = std::nullopt;
  } else if (domain.is_number_integer() && domain.get<long long>() >= 0 &&
             domain.get<long long>() <= dds::kMaxDomainId) {
    c.domain = domain.get<int>();
  } else {
    root.fail("domain", "an integer 0.." + std::to_string(dds::kMaxDomainId) + " or \"auto\"", &domain);
  }

  if (root.has("seed")) c.seed = root.integer("seed", 0, std::numeric_limits<int>::max());
  if (root.has("dds_config")) {
    JsonObject dc = root.object("dds_config");
    if (dc.has("cyclone")) c.dds_config[dds::Vendor::Cyclone] = pathField(dc, "cyclone", base, false);
    if (dc.has("fast")) c.dds_config[dds::Vendor::Fast] = pathField(dc, "fast", base, false);
    dc.finish();
  }
  if (root.has("monitor_dds")) c.monitor_vendor = vendorOf(root, "monitor_dds");
  if (root.has("sim_world_own_cpu")) c.sim_world_own_cpu = root.boolean("sim_world_own_cpu");
  if (root.has("agent_failure")) c.continue_on_agent_failure = root.choice("agent_failure", {"teardown", "continue"}) == "continue";

  c.sim_world = readProcess(root.object("sim_world"), Role::SimWorld, base);
  c.hub = readProcess(root.object("hub"), Role::Hub, base);
  std::vector<JsonObject> agents = root.objects("agents");
  if (agents.empty()) root.fail("agents", "an array of at least one agent", &root.raw("agents"));
  std::set<int> robots;
  for (auto& a : agents) {
    const std::string where = a.pointer();
    ProcessEntry e = readProcess(std::move(a), Role::RobotAgent, base);
    if (!robots.insert(e.robot).second) {
      throw Error(fname + ": " + where + "/robot: expected a robot id not used by another agent, got the number " +
                  std::to_string(e.robot) + " a second time");
    }
    c.agents.push_back(std::move(e));
  }
  root.finish();
  // The hub and the agents read their clock mode from their own files (sim_world gets it as
  // --clock): all must agree, or the run would mix lockstep and real-time QoS and waits.
  checkClockAgrees(c.hub, c.clock, fname);
  for (const ProcessEntry& e : c.agents) checkClockAgrees(e, c.clock, fname);
  checkAgentsMatchTheWorld(c, fname);
  return c;
}

}  // namespace rhid::launch
