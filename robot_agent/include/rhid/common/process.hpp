#pragma once
// What every RHID process shares (docs/processes.md): the common command-line options, the
// ready signal to the launcher, stopping on SIGINT/SIGTERM, logs to stderr and the run folder,
// and the result file written at exit.

#include <CLI/CLI.hpp>
#include <atomic>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <string>

#include "rhid/common/limits.hpp"

namespace rhid::process {

struct CommonOptions {
  std::string config;              // --config FILE
  int domain = 0;                  // --domain N
  std::string dds = "cyclone";     // --dds cyclone|fast
  std::string dds_config;          // --dds-config XML (empty: the shipped loopback config)
  std::string out = ".";           // --out DIR (logs, telemetry, results)
  int ready_fd = -1;               // --ready-fd FD
  std::string log_level = "info";  // --log-level
};

// The options every process takes; --config is required unless config_required is false.
CLI::Option* addCommonOptions(CLI::App& app, CommonOptions& options, bool config_required = true);
// Number checks for options that also refuse NaN and the infinities: CLI11's own Range,
// PositiveNumber and NonNegativeNumber let NaN through (every comparison with it is false).
// The value must lie in [min, max], or in (min, max] when min_exclusive.
CLI::Validator finiteRange(double min, double max, bool min_exclusive = false);
// A positive time: at least one control step (kMinSeconds).
inline CLI::Validator positiveSeconds() { return finiteRange(rhid::kMinSeconds, rhid::kMaxSeconds); }
inline CLI::Validator nonNegativeSeconds() { return finiteRange(0.0, rhid::kMaxSeconds, false); }
// 0 (an option's "none" or "at once"), or a positive time of at least one control step.
CLI::Validator zeroOrPositiveSeconds();
// A DDS domain id written in decimal digits, 0..230 (CLI11 alone took "0x10" as 16 and said
// "not in range" of "160.0").
CLI::Validator domainId();

// Parses; on --help prints and returns 0 via exit code; on a bad option prints one line.
// Returns -1 when the program should continue.
int parse(CLI::App& app, int argc, char** argv, const std::string& program);

// Logger writing to stderr and <out>/<name>.log; becomes the default logger.
std::shared_ptr<spdlog::logger> setupLogging(const std::string& name, const CommonOptions& options);

// Writes "ready\n" to the launcher's pipe (if any) and closes it. Idempotent.
void signalReady(CommonOptions& options);

// Set by SIGINT/SIGTERM once installStopHandlers() ran.
const std::atomic<bool>& stopRequested();
void installStopHandlers();
// 128 + the signal that asked to stop (the shell's convention).
int stopExitCode();

// Writes <out>/<name>.result.json (pretty-printed).
void writeResult(const CommonOptions& options, const std::string& name, const nlohmann::json& result);

// The heap allocations of a process's loop thread, counted by the allocation probe when it is
// preloaded (rhid/common/alloc_probe.hpp; the tests do): construct before the loop, begin()
// once the loop is warm (called every iteration, it arms once), end() after the loop, on the
// same thread; json() is for the result file.
class LoopAllocations {
 public:
  LoopAllocations();
  void begin(long iteration);
  bool begun() const { return from_ >= 0; }
  void end(long iterations);
  // Without the probe, or when the loop never got past its warm-up: {"measured": false, "why":
  // ...}. Else "measured": true, "from" (the iteration counting began at), "iterations"
  // (counted), "own" (the project's allocations), "in_dds" (the DDS vendor's) and, when asked
  // for, "in_physics" (Bullet's).
  nlohmann::json json(bool with_physics = false) const;

 private:
  bool available_ = false, armed_ = false;
  long from_ = -1, iterations_ = 0;
  unsigned long own_ = 0, dds_ = 0, physics_ = 0;
};

}  // namespace rhid::process
