// rhid_dds_probe: publish or subscribe RHID topics on either DDS vendor, print and verify
// samples. For tests (deterministic patterns, JSON lines on stdout, exit codes) and for users
// (is anything published on this domain? does the other vendor see it?).
//
// Output: one JSON object per line on stdout: {"event": "ready" | "matched" | "sample" |
// "mismatch" | "liveliness" | "deadline_missed" | "published" | "disposed" | "done", ...}.
// Exit status: 0 success, 1 timeout or verification failure, 2 usage or DDS error.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "rhid/common/process.hpp"
#include "rhid/dds/introspection.hpp"
#include "rhid/dds/participant.hpp"

namespace {

using namespace rhid::dds;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

std::mutex g_out_mutex;

void emit(const json& j) {
  std::lock_guard lock(g_out_mutex);
  std::cout << j.dump() << '\n' << std::flush;
}

// SIGINT/SIGTERM are blocked in every thread (set before the middleware starts its threads)
// and collected here, so a pause can end early on a signal without a handler.
sigset_t g_stop_signals;
bool g_stopped = false;

void blockStopSignals() {
  sigemptyset(&g_stop_signals);
  sigaddset(&g_stop_signals, SIGINT);
  sigaddset(&g_stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &g_stop_signals, nullptr);
}

// Waits up to `d` for a stop signal; true once one has arrived.
bool stopRequested(Clock::duration d = Clock::duration::zero()) {
  if (g_stopped) return true;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::max(d, Clock::duration::zero())).count();
  timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  if (sigtimedwait(&g_stop_signals, nullptr, &ts) > 0) g_stopped = true;
  return g_stopped;
}

struct Options {
  std::string vendor = "cyclone";
  int domain = 0;
  std::string config;
  std::string topic;
  std::string partition;
  bool lockstep = false;
  double timeout_s = 10.0;
  bool quiet = false;
  // pub
  std::vector<std::int64_t> keys{0};
  std::uint64_t count = 10;
  double rate_hz = 100.0;
  int wait_matched = 0;
  std::vector<std::int64_t> dispose;
  bool hold = false;
  std::uint64_t start = 0;
  // sub
  bool verify = false;
  bool read_alive = false;
  bool expect_last = false;
};

Clock::time_point deadlineAfter(double s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// One topic type's endpoint in the probe.
class Endpoint {
 public:
  virtual ~Endpoint() = default;
  virtual std::string_view type() const = 0;
  virtual int matched() const = 0;
  // pub: write sample n for every key; sub: take and check what arrived.
  virtual void publish(std::uint64_t n) = 0;
  virtual void dispose(std::int64_t key) = 0;
  virtual void waitAcks(Duration d) = 0;
  virtual bool waitForData(Duration d) = 0;
  virtual void poll() = 0;
  virtual bool satisfied() const = 0;
  virtual json summary() const = 0;
  virtual bool ok() const = 0;
};

template <TopicType T>
class TypedEndpoint final : public Endpoint {
 public:
  TypedEndpoint(Participant& p, const Options& o, bool publisher) : o_(o) {
    TopicSpec spec = defaultTopic<T>();
    if (!o.topic.empty()) spec.name = o.topic;
    if (o.lockstep) spec.qos = qos::forLockstep(spec.qos);
    spec.qos.partition = o.partition;
    const std::string type(TypeTraits<T>::name);
    if (publisher) {
      writer_ = p.createWriter<T>(spec);
      writer_.onMatched([type](int n) { emit({{"event", "matched"}, {"type", type}, {"count", n}}); });
      writer_.onLivelinessLost([type](std::uint64_t t) { emit({{"event", "liveliness_lost"}, {"type", type}, {"total", t}}); });
    } else {
      reader_ = p.createReader<T>(spec);
      reader_.onMatched([type](int n) { emit({{"event", "matched"}, {"type", type}, {"count", n}}); });
      reader_.onLivelinessChanged([type](int alive, int not_alive) {
        emit({{"event", "liveliness"}, {"type", type}, {"alive", alive}, {"not_alive", not_alive}});
      });
      reader_.onDeadlineMissed([type](std::uint64_t t) {
        emit({{"event", "deadline_missed"}, {"type", type}, {"total", t}});
      });
      received_.reserve(64);
    }
    emit({{"event", "ready"}, {"pid", static_cast<int>(getpid())}, {"vendor", o.vendor}, {"domain", o.domain},
          {"type", type}, {"topic", spec.name}, {"qos", describe(spec.qos)}, {"role", publisher ? "pub" : "sub"},
          {"config", p.configSource()}});
  }

  std::string_view type() const override { return TypeTraits<T>::name; }
  int matched() const override { return writer_ ? writer_.status().matched : reader_.status().matched; }

  void publish(std::uint64_t n) override {
    for (std::int64_t k : o_.keys) {
      T m{};
      setKey(m, k);
      fillPattern(m, n);
      if (!writer_.write(m)) emit({{"event", "write_failed"}, {"type", std::string(type())}, {"index", n}});
    }
  }

  void dispose(std::int64_t key) override {
    T m{};
    setKey(m, key);
    const bool ok = writer_.dispose(m);
    emit({{"event", "disposed"}, {"type", std::string(type())}, {"key", key}, {"ok", ok}});
  }

  void waitAcks(Duration d) override {
    if (writer_.topic().qos.reliability == Reliability::Reliable) writer_.waitForAcknowledgments(d);
  }

  bool waitForData(Duration d) override { return reader_.waitForData(d); }

  void poll() override {
    received_.clear();
    if (o_.read_alive) {
      reader_.readAlive(received_);
      alive_.clear();
    } else {
      reader_.take(received_);
    }
    for (const T& m : received_) check(m);
  }

  bool satisfied() const override {
    if (o_.read_alive) {
      // the current value per key: exactly the listed keys, each with the last index
      if (alive_.size() != o_.keys.size()) return false;
      for (std::int64_t k : o_.keys) {
        auto it = alive_.find(k);
        if (it == alive_.end()) return false;
        if (o_.expect_last && it->second != o_.start + o_.count - 1) return false;
      }
      return true;
    }
    if (o_.count == 0) return false;
    for (std::int64_t k : o_.keys) {
      auto it = per_key_.find(k);
      if (it == per_key_.end() || it->second < o_.count) return false;
    }
    return true;
  }

  json summary() const override {
    json keys = json::object();
    for (auto& [k, c] : per_key_) keys[std::to_string(k)] = c;
    json alive = json::object();
    for (auto& [k, n] : alive_) alive[std::to_string(k)] = n;
    json j = {{"type", std::string(type())}, {"received", received_total_}, {"verified", verified_},
              {"mismatches", mismatches_}, {"per_key", keys}};
    if (o_.read_alive) j["alive"] = alive;
    if (reader_) {
      const ReaderStatus s = reader_.status();
      j["deadline_missed"] = s.deadline_missed;
      j["not_alive_writers"] = s.not_alive_writers;
    }
    return j;
  }

  bool ok() const override { return mismatches_ == 0 && satisfied(); }

 private:
  void check(const T& m) {
    ++received_total_;
    const std::int64_t key = keyOf(m);
    const std::uint64_t n = patternIndex(m);
    ++per_key_[key];
    if (o_.read_alive) alive_[key] = n;
    json line = {{"event", "sample"}, {"type", std::string(type())}, {"key", key}, {"index", n}};
    if (o_.verify) {
      T expected{};
      copyKeys(m, expected);
      fillPattern(expected, n);
      const auto bad = diff(expected, m);
      if (bad.empty()) {
        ++verified_;
      } else {
        ++mismatches_;
        emit({{"event", "mismatch"}, {"type", std::string(type())}, {"key", key}, {"index", n}, {"fields", bad}});
      }
      line["ok"] = bad.empty();
    }
    if (!o_.quiet) {
      line["data"] = toJson(m);
      emit(line);
    }
  }

  const Options& o_;
  Writer<T> writer_;
  Reader<T> reader_;
  std::vector<T> received_;
  std::map<std::int64_t, std::uint64_t> per_key_;
  std::map<std::int64_t, std::uint64_t> alive_;
  std::uint64_t received_total_ = 0, verified_ = 0, mismatches_ = 0;
};

std::vector<std::unique_ptr<Endpoint>> makeEndpoints(Participant& p, const Options& o, const std::string& type,
                                                     bool publisher) {
  std::vector<std::unique_ptr<Endpoint>> out;
  auto add = [&]<class T>() { out.push_back(std::make_unique<TypedEndpoint<T>>(p, o, publisher)); };
  if (type == "all") {
    forEachTopicType(add);
    return out;
  }
  std::size_t from = 0;
  while (from <= type.size()) {
    const std::size_t comma = std::min(type.find(',', from), type.size());
    withTopicType(parseTypeName(type.substr(from, comma - from)), add);
    from = comma + 1;
  }
  return out;
}

bool waitMatched(std::vector<std::unique_ptr<Endpoint>>& eps, int n, Clock::time_point deadline) {
  for (;;) {
    bool all = true;
    for (auto& e : eps) all = all && e->matched() >= n;
    if (all) return true;
    if (Clock::now() >= deadline || stopRequested(std::chrono::milliseconds(5))) return false;
  }
}

int runPub(const Options& o, const std::string& type) {
  Participant p(parseVendor(o.vendor), o.domain, {o.config, "rhid_dds_probe"});
  auto eps = makeEndpoints(p, o, type, true);
  if (o.wait_matched > 0 && !waitMatched(eps, o.wait_matched, deadlineAfter(o.timeout_s))) {
    emit({{"event", "done"}, {"ok", false}, {"error", "no matching reader within the timeout"}});
    return 1;
  }
  const auto period = o.rate_hz > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / o.rate_hz))
                                    : Clock::duration::zero();
  auto next = Clock::now();
  std::uint64_t written = 0;
  for (std::uint64_t n = o.start; o.count == 0 || n < o.start + o.count; ++n) {
    for (auto& e : eps) e->publish(n);
    ++written;
    next += period;
    if (stopRequested(next - Clock::now())) break;
  }
  emit({{"event", "published"}, {"count", written}, {"keys", o.keys}});
  for (std::int64_t k : o.dispose)
    for (auto& e : eps) e->dispose(k);
  for (auto& e : eps) e->waitAcks(std::chrono::seconds(2));
  if (o.hold) {
    while (!stopRequested(std::chrono::seconds(1))) {
    }
  }
  emit({{"event", "done"}, {"ok", true}});
  return 0;
}

int runSub(const Options& o, const std::string& type) {
  Participant p(parseVendor(o.vendor), o.domain, {o.config, "rhid_dds_probe"});
  auto eps = makeEndpoints(p, o, type, false);
  const auto deadline = deadlineAfter(o.timeout_s);
  auto allSatisfied = [&] {
    bool all = true;
    for (auto& e : eps) all = all && e->satisfied();
    return all;
  };
  bool done = false;
  while (!done && Clock::now() < deadline && !stopRequested()) {
    if (eps.size() == 1) {
      eps[0]->waitForData(std::chrono::milliseconds(50));
    } else {
      stopRequested(std::chrono::milliseconds(5));
    }
    for (auto& e : eps) e->poll();
    done = allSatisfied();
  }
  bool ok = true;
  json per_type = json::array();
  for (auto& e : eps) {
    per_type.push_back(e->summary());
    ok = ok && (o.count == 0 && !o.read_alive ? e->summary()["mismatches"] == 0 : e->ok());
  }
  emit({{"event", "done"}, {"ok", ok}, {"types", per_type}});
  return ok ? 0 : 1;
}

int runList() {
  std::printf("%-16s %-24s %6s %5s  %s\n", "type", "topic", "bytes", "key", "QoS");
  for (TypeId id : kAllTypes) {
    const TopicSpec t = defaultTopic(id);
    withTopicType(id, [&]<class T>() {
      std::printf("%-16s %-24s %6zu %5s  %s\n", std::string(TypeTraits<T>::name).c_str(), t.name.c_str(),
                  TypeTraits<T>::max_serialized_size, TypeTraits<T>::keyed ? "yes" : "no", describe(t.qos).c_str());
    });
  }
  std::printf("\nbytes: largest XCDR1 payload. Default configs: %s, %s (compiled in).\n",
              std::string(shippedConfigPath(Vendor::Cyclone)).c_str(), std::string(shippedConfigPath(Vendor::Fast)).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  blockStopSignals();
  Options o;
  std::string type;
  CLI::App app{
      "rhid_dds_probe: publish or subscribe RHID topics on Cyclone DDS or Fast DDS, print and verify samples.\n"
      "Samples are deterministic patterns of their index, so a subscriber (--verify) checks every field.\n"
      "Output is one JSON object per line. Exit status: 0 ok, 1 timeout or mismatch, 2 usage or DDS error."};
  app.require_subcommand(1);
  auto common = [&](CLI::App* c) {
    c->add_option("type", type, "message type (JointState, ActuatorCommand, ...), a comma-separated list, or 'all'")->required();
    c->add_option("--dds", o.vendor, "DDS vendor: cyclone or fast")->capture_default_str();
    c->add_option("--domain", o.domain, "DDS domain id")->capture_default_str()->check(CLI::Range(0, kMaxDomainId));
    c->add_option("--dds-config", o.config, "vendor XML config instead of the shipped loopback-only one")
        ->check(CLI::ExistingFile);
    c->add_option("--topic", o.topic, "topic name (default: the type's project topic)");
    c->add_flag("--lockstep", o.lockstep, "use the lockstep variant of the topic's QoS (no deadline, long leases)");
    c->add_option("--partition", o.partition,
                  "DDS partition (default: the default partition; a run's joint states are in robot<id>)");
    c->add_option("--timeout", o.timeout_s, "seconds to wait for readers (pub) or for the samples (sub)")
        ->check(rhid::process::positiveSeconds())
        ->capture_default_str();
    c->add_flag("--quiet", o.quiet, "no line per sample");
    c->add_option("--keys", o.keys, "key values (robot ids, frame ids ...); pub: one sample per key per index")
        ->delimiter(',')
        ->capture_default_str();
    c->add_option("--count", o.count,
                  "pub: indices to publish (0 = until stopped); sub: samples to wait for per key (0 = until timeout)")
        ->capture_default_str();
    c->add_option("--start", o.start, "first pattern index")->capture_default_str();
  };
  CLI::App* pub = app.add_subcommand("pub", "publish pattern samples");
  common(pub);
  pub->add_option("--rate", o.rate_hz, "indices per second (0 = as fast as possible)")
      ->check(rhid::process::finiteRange(0.0, 1e6))
      ->capture_default_str();
  pub->add_option("--wait-matched", o.wait_matched, "wait for this many matched readers per type before publishing")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  pub->add_option("--dispose", o.dispose, "after publishing, dispose these keys")->delimiter(',');
  pub->add_flag("--hold", o.hold, "after publishing, stay alive until SIGINT/SIGTERM (transient-local history)");
  CLI::App* sub = app.add_subcommand("sub", "subscribe, print and optionally verify samples");
  common(sub);
  sub->add_flag("--verify", o.verify, "check every field of every sample against its pattern");
  sub->add_flag("--read-alive", o.read_alive,
                "read (not take) the current sample of every alive instance; done when exactly --keys are alive");
  sub->add_flag("--expect-last", o.expect_last,
                "with --read-alive: each key must hold index start+count-1 (transient-local late joiner)");
  app.add_subcommand("list", "list the types, their topics, sizes and QoS");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (app.got_subcommand("list")) return runList();
    if (app.got_subcommand("pub")) return runPub(o, type);
    return runSub(o, type);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rhid_dds_probe: error: %s\n", e.what());
    return 2;
  }
}
