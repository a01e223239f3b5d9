// rhid_mission: mission files (docs/missions.md).
//   rhid_mission validate FILE   reads and validates the file (format and semantic checks)
//   rhid_mission check FILE      also checks each state against the robots' limits and prints
//                                one row per state; exits 1 when anything is infeasible
//   rhid_mission schedule FILE   prints every state's window on the mission clock
// Exit codes: 0 feasible / valid, 1 infeasible, 2 the file is invalid (one message naming the
// file, the line, the JSON pointer and what was expected), 3 usage errors.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>

#include "rhid/common/error.hpp"
#include "rhid/common/process.hpp"
#include "rhid/control/time_base_generator.hpp"
#include "rhid/mission/feasibility.hpp"
#include "rhid/mission/mission.hpp"

namespace {

using namespace rhid::mission;

void printSchedule(const Mission& m) {
  std::printf("mission %s: %zu robot(s), %.3f s\n", m.name.c_str(), m.robots.size(), toSeconds(m.duration()));
  for (const RobotSpec& r : m.robots) {
    std::printf("%s (robot_id %d):\n", r.id.c_str(), r.robot_id);
    for (const StateSpec& s : r.states) {
      std::string target = "-";
      if (s.has_target) target = m.frames[s.target.frame].name;
      std::string gripper;
      for (const GripperAction& a : s.gripper) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%s%s@%.3f", gripper.empty() ? "" : ",", gripperCommandName(a.command), toSeconds(a.at));
        gripper += buf;
      }
      std::printf("  %-6s t_0 %8.3f  t_d %7.3f  t_w %7.3f  end %8.3f  target %-16s guards %zu  gripper %s\n", s.id.c_str(),
                  toSeconds(s.t0), toSeconds(s.t_d), toSeconds(s.t_w), toSeconds(s.window_end), target.c_str(),
                  s.guards.size(), gripper.empty() ? "-" : gripper.c_str());
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rhid_mission: validates a mission file and checks its feasibility against the robots' limits "
               "(format: docs/missions.md)"};
  app.require_subcommand(1);
  std::string file;
  CheckOptions options;
  CLI::App* validate = app.add_subcommand("validate", "read and validate FILE (format and semantic checks)");
  validate->add_option("FILE", file, "mission file (JSON)")->required();
  CLI::App* schedule = app.add_subcommand("schedule", "validate FILE and print every state's window");
  schedule->add_option("FILE", file, "mission file (JSON)")->required();
  CLI::App* check = app.add_subcommand(
      "check",
      "validate FILE, then check every state against the robots' limits: TBG peak speed and acceleration, arm joint "
      "and wheel speeds, a torque estimate (inverse dynamics along the planned path) and the workspace; prints a "
      "table and exits 1 when anything is infeasible");
  check->add_option("FILE", file, "mission file (JSON)")->required();
  check->add_option("--tbg-order", options.tbg_order, "TBG order r of the controller")
      ->check(CLI::Range(5, rhid::TimeBaseGenerator::kMaxOrder))
      ->capture_default_str();
  check->add_option("--limit-fraction", options.limit_fraction,
                    "a peak above this fraction of a speed or effort limit is infeasible")
      ->check(rhid::process::finiteRange(0.0, 1.0, true))
      ->capture_default_str();
  check->add_option("--floor", options.floor_height, "floor height [m]: targets below are infeasible")
      ->check(rhid::process::finiteRange(-100.0, 100.0))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    // One line, named: CLI11's own message takes two, and reads "A subcommand is required"
    // for a misspelt one.
    const std::string first = argc > 1 ? argv[1] : "";
    if (!first.empty() && first[0] != '-' && first != "validate" && first != "schedule" && first != "check")
      std::fprintf(stderr, "rhid_mission: unknown subcommand \"%s\" (expected validate, schedule or check; see --help)\n",
                   first.substr(0, 64).c_str());
    else
      std::fprintf(stderr, "rhid_mission: %s (see --help)\n", e.what());
    return 3;
  }
  try {
    const Mission m = loadMission(file);
    if (*validate) {
      std::printf("%s: valid mission \"%s\" (%zu robots, %.3f s)\n", file.c_str(), m.name.c_str(), m.robots.size(),
                  toSeconds(m.duration()));
      return 0;
    }
    if (*schedule) {
      printSchedule(m);
      return 0;
    }
    const FeasibilityReport report = checkFeasibility(m, options);
    std::printf("mission %s (%s)\n", m.name.c_str(), file.c_str());
    printReport(std::cout, report);
    return report.feasible() ? 0 : 1;
  } catch (const rhid::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
