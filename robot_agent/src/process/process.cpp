#include "rhid/common/process.hpp"

#include "rhid/common/alloc_probe.hpp"
#include "rhid/common/output_dir.hpp"

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <fcntl.h>
#include <unistd.h>

namespace rhid::process {

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
void onSignal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}
}  // namespace

CLI::Validator finiteRange(double min, double max, bool min_exclusive) {
  std::ostringstream range;
  range << (min_exclusive ? "(" : "[") << min << ", " << max << "]";
  const std::string expected = "a finite number in " + range.str();
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end == text.c_str() || *end != '\0')
          return "expected " + expected + ", got \"" + text + "\"";
        if (errno == ERANGE && std::isfinite(v))  // underflow: strtod gives 0 or a subnormal
          return "expected " + expected + ", got " + text + ", which is too close to 0 for a double";
        if (errno == ERANGE || !std::isfinite(v))
          return "expected " + expected + ", got \"" + text + "\"";
        if (v > max || (min_exclusive ? !(v > min) : !(v >= min)))
          return "expected " + expected + ", got " + text;
        return {};
      },
      "NUMBER in " + range.str(), "finiteRange");
}

CLI::Validator zeroOrPositiveSeconds() {
  const CLI::Validator in_range = finiteRange(0.0, rhid::kMaxSeconds);
  std::ostringstream range;
  range << "[" << rhid::kMinSeconds << ", " << rhid::kMaxSeconds << "]";
  const std::string expected = "0 or a finite number in " + range.str();
  return CLI::Validator(
      [in_range, e = expected](std::string& text) -> std::string {
        std::string copy = text;
        if (std::string why = in_range(copy); !why.empty()) return why;
        const double v = std::strtod(text.c_str(), nullptr);
        if (v != 0.0 && v < rhid::kMinSeconds) return "expected " + e + ", got " + text;
        return {};
      },
      "0 or NUMBER in " + range.str(), "zeroOrPositiveSeconds");
}

CLI::Validator domainId() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 3 &&
                            text.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || std::stoi(text) > 230)
          return "expected a domain id, an integer from 0 to 230 in decimal digits, got \"" + text.substr(0, 64) + "\"";
        return {};
      },
      "INT in [0, 230]", "domainId");
}

CLI::Option* addCommonOptions(CLI::App& app, CommonOptions& o, bool config_required) {
  CLI::Option* config = app.add_option("--config", o.config, "configuration file (JSON)");
  if (config_required) config->required();
  app.add_option("--domain", o.domain, "DDS domain id")->check(domainId())->capture_default_str();
  app.add_option("--dds", o.dds, "DDS vendor: cyclone or fast")->check(CLI::IsMember({"cyclone", "fast"}))->capture_default_str();
  app.add_option("--dds-config", o.dds_config, "vendor XML config (default: the shipped loopback-only config)");
  app.add_option("--out", o.out, "run folder for logs, telemetry and the result")->capture_default_str();
  app.add_option("--ready-fd", o.ready_fd, "file descriptor to write 'ready' to once the DDS endpoints exist")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            char* end = nullptr;
            errno = 0;
            const long fd = std::strtol(text.c_str(), &end, 10);
            if (text.empty() || *end != '\0' || errno != 0 || fd < 0 || fd > 1 << 20)
              return "expected an open file descriptor (a number >= 0), got \"" + text + "\"";
            const int flags = ::fcntl(static_cast<int>(fd), F_GETFL);
            if (flags < 0 || (flags & O_ACCMODE) == O_RDONLY)
              return "expected a file descriptor open for writing, and " + text + " is " +
                     (flags < 0 ? "not open" : "open for reading only");
            return {};
          },
          "FD", "openForWriting"));
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
  return config;
}

int parse(CLI::App& app, int argc, char** argv, const std::string& program) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << program << ": " << e.what() << " (see --help)\n";
    return 2;
  }
  return -1;
}

std::shared_ptr<spdlog::logger> setupLogging(const std::string& name, const CommonOptions& o) {
  createOutputDirectory(o.out);
  auto console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>((std::filesystem::path(o.out) / (name + ".log")).string(), true);
  auto logger = std::make_shared<spdlog::logger>(name, spdlog::sinks_init_list{console, file});
  logger->set_level(spdlog::level::from_str(o.log_level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return logger;
}

void signalReady(CommonOptions& o) {
  if (o.ready_fd < 0) return;
  const char line[] = "ready\n";
  [[maybe_unused]] const auto n = ::write(o.ready_fd, line, sizeof line - 1);
  ::close(o.ready_fd);
  o.ready_fd = -1;
}

const std::atomic<bool>& stopRequested() { return g_stop; }
int stopExitCode() { return 128 + (g_signal.load() ? g_signal.load() : SIGTERM); }

void installStopHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void writeResult(const CommonOptions& o, const std::string& name, const nlohmann::json& result) {
  createOutputDirectory(o.out);
  std::ofstream(std::filesystem::path(o.out) / (name + ".result.json")) << result.dump(2) << "\n";
}

LoopAllocations::LoopAllocations() : available_(alloc_probe::resolve()) {}

void LoopAllocations::begin(long iteration) {
  if (armed_ || !available_ || from_ >= 0) return;
  from_ = iteration;
  armed_ = true;
  alloc_probe::arm(true);
}

void LoopAllocations::end(long iterations) {
  if (!armed_) return;
  const alloc_probe::Counts c = alloc_probe::counts();
  alloc_probe::arm(false);
  armed_ = false;
  own_ = c.own;
  dds_ = c.dds;
  physics_ = c.physics;
  iterations_ = iterations - from_;
}

nlohmann::json LoopAllocations::json(bool with_physics) const {
  if (!available_) return {{"measured", false}, {"why", "the allocation probe is not preloaded"}};
  if (from_ < 0) return {{"measured", false}, {"why", "the loop did not get past its warm-up"}};
  nlohmann::json j{{"measured", true}, {"from", from_}, {"iterations", iterations_}, {"own", own_}, {"in_dds", dds_}};
  if (with_physics) j["in_physics"] = physics_;
  return j;
}

}  // namespace rhid::process
