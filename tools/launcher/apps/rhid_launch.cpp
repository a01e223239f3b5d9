// rhid_launch: runs sim_world, the hub and the agents of one run from one config file
// (docs/processes.md).
//
//   rhid_launch CONFIG --out DIR [--dds cyclone|fast] [--domain N] [--timeout-ready S]
//               [--grace S] [--timeout-exit S] [--timeout S]
//
// Exit status: 0 the run passed; 1 a process failed, did not get ready, or the run's
// acceptance failed; 2 bad command line or config; 128 + N interrupted by signal N.

#include <iostream>

#include <CLI/CLI.hpp>

#include "rhid/common/process.hpp"
#include "rhid/launch/launcher.hpp"

int main(int argc, char** argv) {
  // Before anything else starts a thread (docs/processes.md, "Signals").
  rhid::launch::prepareLauncherProcess();

  rhid::launch::LaunchOptions o;
  std::string config, out, vendor;
  int domain = -1;
  CLI::App app{"rhid_launch: starts sim_world, the hub and the robot agents of one run, waits for their ready\n"
               "signals, prints progress, stops everything at the end, on a failure or on Ctrl-C, and writes\n"
               "the run folder (summary.json, logs, results). See docs/processes.md."};
  app.add_option("config", config, "run config (JSON)")->required();
  app.add_option("--out", out, "run folder (created if missing)")->required();
  app.add_option("--dds", vendor, "DDS vendor of every process and of the launcher, overriding the config")
      ->check(CLI::IsMember({"cyclone", "fast"}));
  app.add_option("--domain", domain, "DDS domain id, overriding the config's \"domain\"")->check(rhid::process::domainId());
  app.add_option("--timeout-ready", o.timeout_ready, "seconds each process has to signal ready")
      ->check(rhid::process::positiveSeconds())
      ->capture_default_str();
  app.add_option("--grace", o.grace, "seconds between SIGTERM and SIGKILL when stopping processes")
      ->check(rhid::process::zeroOrPositiveSeconds())
      ->capture_default_str();
  app.add_option("--timeout-exit", o.timeout_exit, "seconds the other processes have to exit once sim_world ended the run")
      ->check(rhid::process::positiveSeconds())
      ->capture_default_str();
  app.add_option("--timeout", o.timeout, "seconds of wall time for the whole run (0: no limit)")
      ->check(rhid::process::zeroOrPositiveSeconds())
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "rhid_launch: " << e.what() << " (see --help)" << std::endl;
    return rhid::launch::kExitUsage;
  }
  o.config = config;
  o.out = out;
  if (!vendor.empty()) o.vendor = rhid::dds::parseVendor(vendor);
  if (domain >= 0) o.domain = domain;
  return rhid::launch::runLauncher(o);
}
