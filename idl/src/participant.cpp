// The vendor-neutral part: vendor choice, config selection, endpoint status bookkeeping.
#include "rhid/dds/participant.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include <spdlog/sinks/stdout_sinks.h>

#include "backend.hpp"
#include "log.hpp"

namespace rhid::dds {

namespace detail {
extern const std::string_view kCycloneLoopbackXml;
extern const std::string_view kFastLoopbackXml;
extern const std::string_view kCycloneLoopbackPath;
extern const std::string_view kFastLoopbackPath;

std::shared_ptr<spdlog::logger> log() {
  static const std::shared_ptr<spdlog::logger> logger = [] {
    if (auto existing = spdlog::get("rhid_dds")) return existing;
    auto l = spdlog::stderr_logger_mt("rhid_dds");
    l->set_pattern("[%H:%M:%S.%e] [rhid_dds] [%l] %v");
    l->set_level(spdlog::level::warn);
    return l;
  }();
  return logger;
}
}  // namespace detail

namespace {
std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return std::tolower(c); });
  return out;
}
}  // namespace

Vendor parseVendor(std::string_view name) {
  const std::string n = lower(name);
  if (n == "cyclone" || n == "cyclonedds") return Vendor::Cyclone;
  if (n == "fast" || n == "fastdds" || n == "fastrtps") return Vendor::Fast;
  throw Error("unknown DDS vendor '" + std::string(name) + "': expected 'cyclone' or 'fast'");
}

std::string_view vendorName(Vendor v) { return v == Vendor::Cyclone ? "cyclone" : "fast"; }

std::string_view shippedConfig(Vendor v) {
  return v == Vendor::Cyclone ? detail::kCycloneLoopbackXml : detail::kFastLoopbackXml;
}

std::string_view shippedConfigPath(Vendor v) {
  return v == Vendor::Cyclone ? detail::kCycloneLoopbackPath : detail::kFastLoopbackPath;
}

Participant::Participant(Vendor vendor, int domain, const ParticipantConfig& config)
    : vendor_(vendor), domain_(domain) {
  if (domain < 0 || domain > kMaxDomainId)
    throw Error("DDS domain id " + std::to_string(domain) + " is out of range: expected 0.." +
                std::to_string(kMaxDomainId));
  std::string file;
  if (!config.config_file.empty()) {
    std::error_code ec;
    const auto path = std::filesystem::absolute(config.config_file, ec);
    if (ec || !std::filesystem::is_regular_file(path, ec))
      throw Error("DDS config file '" + config.config_file + "' does not exist or is not a file");
    file = path.string();
    config_source_ = file;
  } else {
    config_source_ = "shipped loopback config (" + std::string(shippedConfigPath(vendor)) + ")";
  }
  const std::string name = config.name.empty() ? "rhid" : config.name;
  if (vendor == Vendor::Cyclone) {
    impl_ = cyclone::makeParticipant(domain, file.empty() ? std::string(shippedConfig(vendor)) : "file://" + file,
                                     name);
  } else {
    impl_ = fast::makeParticipant(domain, file, std::string(shippedConfig(vendor)), name);
  }
  detail::log()->info("{} participant '{}' on domain {}, {}", vendorName(vendor), name, domain, config_source_);
}

Participant::~Participant() = default;
Participant::Participant(Participant&&) noexcept = default;
Participant& Participant::operator=(Participant&&) noexcept = default;

std::unique_ptr<Participant> makeParticipant(std::string_view vendor, int domain, const ParticipantConfig& config) {
  return std::make_unique<Participant>(parseVendor(vendor), domain, config);
}

// ---------------------------------------------------------------------------------------------
// EndpointEvents

namespace detail {

void EndpointEvents::matched(int current) {
  std::shared_ptr<const std::function<void(int)>> fn;
  {
    std::lock_guard lock(m_);
    matched_ = current;
    fn = on_matched_;
  }
  cv_.notify_all();
  if (fn && *fn) (*fn)(current);
}

void EndpointEvents::deadlineMissed(std::uint64_t total) {
  std::shared_ptr<const std::function<void(std::uint64_t)>> fn;
  {
    std::lock_guard lock(m_);
    deadline_missed_ = total;
    fn = on_deadline_;
  }
  if (fn && *fn) (*fn)(total);
}

void EndpointEvents::livelinessLost(std::uint64_t total) {
  std::shared_ptr<const std::function<void(std::uint64_t)>> fn;
  {
    std::lock_guard lock(m_);
    liveliness_lost_ = total;
    fn = on_liveliness_lost_;
  }
  if (fn && *fn) (*fn)(total);
}

void EndpointEvents::livelinessChanged(int alive, int not_alive) {
  std::shared_ptr<const std::function<void(int, int)>> fn;
  {
    std::lock_guard lock(m_);
    alive_ = alive;
    not_alive_ = not_alive;
    ++liveliness_changes_;
    fn = on_liveliness_changed_;
  }
  cv_.notify_all();
  if (fn && *fn) (*fn)(alive, not_alive);
}

void EndpointEvents::sampleLost(std::uint64_t total) {
  std::lock_guard lock(m_);
  samples_lost_ = total;
}

void EndpointEvents::incompatibleQos(std::uint64_t total, int policy) {
  // Cyclone DDS 0.10 reports a peer endpoint in another partition as an incompatible PARTITION
  // (policy id 10; Fast DDS 2.9 reports nothing): that is partitions doing their job, not a
  // mismatch to report.
  // The vendor's total counts those too: they are subtracted.
  constexpr int kPartitionPolicyId = 10;
  std::uint64_t real = 0;
  {
    std::lock_guard lock(m_);
    if (policy == kPartitionPolicyId) {
      ++partition_reports_;
      return;
    }
    real = total > partition_reports_ ? total - partition_reports_ : 0;
    incompatible_qos_ = real;
    last_incompatible_policy_ = policy;
  }
  log()->warn("incompatible QoS with a peer endpoint (DDS policy id {}, {} so far)", policy, real);
}

void EndpointEvents::dataAvailable() {
  std::shared_ptr<const std::function<void()>> fn;
  {
    std::lock_guard lock(m_);
    fn = on_data_;
  }
  if (fn && *fn) (*fn)();
}

bool EndpointEvents::waitForMatched(int count, Duration timeout) {
  std::unique_lock lock(m_);
  auto ready = [&] { return matched_ >= count; };
  if (timeout == kInfinite) {
    cv_.wait(lock, ready);
    return true;
  }
  return cv_.wait_for(lock, timeout, ready);
}

WriterStatus EndpointEvents::writerStatus() const {
  std::lock_guard lock(m_);
  WriterStatus s;
  s.matched = matched_;
  s.deadline_missed = deadline_missed_;
  s.liveliness_lost = liveliness_lost_;
  s.incompatible_qos = incompatible_qos_;
  s.last_incompatible_policy = last_incompatible_policy_;
  s.written = written_.load(std::memory_order_relaxed);
  s.write_errors = write_errors_.load(std::memory_order_relaxed);
  return s;
}

ReaderStatus EndpointEvents::readerStatus() const {
  std::lock_guard lock(m_);
  ReaderStatus s;
  s.matched = matched_;
  s.deadline_missed = deadline_missed_;
  s.alive_writers = alive_;
  s.not_alive_writers = not_alive_;
  s.liveliness_changes = liveliness_changes_;
  s.samples_lost = samples_lost_;
  s.incompatible_qos = incompatible_qos_;
  s.last_incompatible_policy = last_incompatible_policy_;
  s.taken = taken_.load(std::memory_order_relaxed);
  return s;
}

template <class F>
static void store(std::mutex& m, std::shared_ptr<const F>& slot, F fn) {
  auto p = fn ? std::make_shared<const F>(std::move(fn)) : nullptr;
  std::lock_guard lock(m);
  slot = std::move(p);
}

void EndpointEvents::setOnData(std::function<void()> fn) { store(m_, on_data_, std::move(fn)); }
void EndpointEvents::setOnMatched(std::function<void(int)> fn) { store(m_, on_matched_, std::move(fn)); }
void EndpointEvents::setOnDeadlineMissed(std::function<void(std::uint64_t)> fn) {
  store(m_, on_deadline_, std::move(fn));
}
void EndpointEvents::setOnLivelinessLost(std::function<void(std::uint64_t)> fn) {
  store(m_, on_liveliness_lost_, std::move(fn));
}
void EndpointEvents::setOnLivelinessChanged(std::function<void(int, int)> fn) {
  store(m_, on_liveliness_changed_, std::move(fn));
}

}  // namespace detail
}  // namespace rhid::dds
