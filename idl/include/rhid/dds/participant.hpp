// The vendor-neutral publish/subscribe interface of RHID.
//
//   auto p = rhid::dds::makeParticipant("cyclone", 7);          // or "fast"
//   auto w = p->createWriter<rhid::msg::JointState>();          // topic + QoS from topics.hpp
//   auto r = p->createReader<rhid::msg::ActuatorCommand>();
//   w.waitForMatched(1, 5s);                                    // never a bare sleep
//   w.write(state);
//   if (r.waitForData(2ms)) r.take(commands);
//
// A participant runs on one vendor, chosen at run time; both vendors interoperate on the wire.
// By default every participant uses the shipped loopback-only configuration
// (configs/dds/cyclone-loopback.xml, configs/dds/fastdds-loopback.xml, compiled in): UDP on
// 127.0.0.1, no multicast, no shared memory. Another host setup is an opt-in config file.
//
// Threading: writers and readers may be used from any thread. Callbacks run on the
// middleware's threads: keep them short; they may call take()/write() but must not destroy
// the endpoint they belong to.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "rhid/dds/detail/endpoint.hpp"
#include "rhid/dds/messages.hpp"
#include "rhid/dds/qos.hpp"
#include "rhid/dds/status.hpp"
#include "rhid/dds/topics.hpp"

namespace rhid::dds {

// Every DDS failure (bad config, entity creation, unknown vendor) is thrown as this.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Vendor { Cyclone, Fast };

// "cyclone" or "fast" (also "cyclonedds", "fastdds"); throws Error naming the choices.
Vendor parseVendor(std::string_view name);
std::string_view vendorName(Vendor v);

// The shipped loopback-only XML for a vendor (the content of configs/dds/*-loopback.xml).
std::string_view shippedConfig(Vendor v);
// Where that file lives in the source tree, for messages.
std::string_view shippedConfigPath(Vendor v);

struct ParticipantConfig {
  // Vendor XML file (Cyclone: a CycloneDDS config; Fast DDS: a profiles file whose participant
  // profile is named "rhid_participant" or is the default profile). Empty: the shipped
  // loopback-only config. Environment variables (CYCLONEDDS_URI,
  // FASTRTPS_DEFAULT_PROFILES_FILE) do not change the participant's transport setup.
  std::string config_file;
  std::string name;  // participant name shown by DDS tools; empty: "rhid"
};

inline constexpr std::size_t kUnlimited = std::numeric_limits<std::size_t>::max();

template <TopicType T>
class Writer {
 public:
  Writer() = default;
  explicit Writer(std::unique_ptr<detail::WriterImpl> impl) : impl_(std::move(impl)) {}

  // Publishes one sample (for ManualByTopic liveliness this also asserts liveliness).
  // Returns false when the middleware refused it (counted in status().write_errors).
  bool write(const T& m) { return impl_->write(&m); }
  // Ends the instance with m's key: readers see it disposed (no longer in readAlive()).
  bool dispose(const T& key) { return impl_->dispose(&key); }
  // This writer stops updating the instance with m's key.
  bool unregister(const T& key) { return impl_->unregister(&key); }
  bool assertLiveliness() { return impl_->assertLiveliness(); }

  // True once at least `count` readers are matched; false after the timeout.
  bool waitForMatched(int count, Duration timeout) { return impl_->events().waitForMatched(count, timeout); }
  // Reliable writers: true once every matched reader acknowledged everything written.
  bool waitForAcknowledgments(Duration timeout) { return impl_->waitForAcknowledgments(timeout); }

  WriterStatus status() const { return impl_->events().writerStatus(); }
  void onMatched(std::function<void(int current)> fn) { impl_->events().setOnMatched(std::move(fn)); }
  void onDeadlineMissed(std::function<void(std::uint64_t total)> fn) {
    impl_->events().setOnDeadlineMissed(std::move(fn));
  }
  void onLivelinessLost(std::function<void(std::uint64_t total)> fn) {
    impl_->events().setOnLivelinessLost(std::move(fn));
  }

  const TopicSpec& topic() const { return impl_->topic(); }
  explicit operator bool() const { return impl_ != nullptr; }

 private:
  std::unique_ptr<detail::WriterImpl> impl_;
};

template <TopicType T>
class Reader {
 public:
  using Message = T;
  Reader() = default;
  explicit Reader(std::unique_ptr<detail::ReaderImpl> impl) : impl_(std::move(impl)) {}

  // Appends up to `max` new samples to `out` and removes them from the reader; returns how
  // many. With a reserved vector and clear() between calls this does not allocate.
  std::size_t take(std::vector<T>& out, std::size_t max = kUnlimited) {
    detail::SampleSink sink{&out, [](void* c) -> void* { return &static_cast<std::vector<T>*>(c)->emplace_back(); },
                            [](void*) {}};
    return impl_->take(sink, max);
  }

  // Takes every new sample and calls f(const T&) for each, in order, without allocating.
  template <class F>
  std::size_t takeEach(F&& f, std::size_t max = kUnlimited) {
    struct Ctx {
      T scratch;
      std::remove_reference_t<F>* f;
    } ctx{T{}, &f};
    detail::SampleSink sink{&ctx, [](void* c) -> void* { return &static_cast<Ctx*>(c)->scratch; },
                            [](void* c) {
                              auto* x = static_cast<Ctx*>(c);
                              (*x->f)(static_cast<const T&>(x->scratch));
                            }};
    return impl_->take(sink, max);
  }

  // Takes every new sample and keeps the last one in `out`; false if there was none. Meant for
  // single-instance topics (with several keys the order across instances is unspecified).
  bool takeLatest(T& out) {
    detail::SampleSink sink{&out, [](void* c) -> void* { return c; }, [](void*) {}};
    return impl_->take(sink, kUnlimited) > 0;
  }
  std::optional<T> takeLatest() {
    T m{};
    if (!takeLatest(m)) return std::nullopt;
    return m;
  }

  // Copies, without removing anything, the samples held for every alive instance: with
  // KEEP_LAST 1 this is the current value per key (e.g. all target frames).
  std::size_t readAlive(std::vector<T>& out, std::size_t max = kUnlimited) {
    detail::SampleSink sink{&out, [](void* c) -> void* { return &static_cast<std::vector<T>*>(c)->emplace_back(); },
                            [](void*) {}};
    return impl_->readAlive(sink, max);
  }

  // Blocks until there is unread data (true) or the timeout passes (false).
  bool waitForData(Duration timeout) { return impl_->waitForData(timeout); }
  // True once at least `count` writers are matched; false after the timeout.
  bool waitForMatched(int count, Duration timeout) { return impl_->events().waitForMatched(count, timeout); }

  ReaderStatus status() const { return impl_->events().readerStatus(); }
  // Called on the middleware's thread whenever data arrives.
  void onDataAvailable(std::function<void()> fn) { impl_->events().setOnData(std::move(fn)); }
  void onMatched(std::function<void(int current)> fn) { impl_->events().setOnMatched(std::move(fn)); }
  void onDeadlineMissed(std::function<void(std::uint64_t total)> fn) {
    impl_->events().setOnDeadlineMissed(std::move(fn));
  }
  // alive / not alive counts of matched writers; not_alive rising means a peer died or went silent.
  void onLivelinessChanged(std::function<void(int alive, int not_alive)> fn) {
    impl_->events().setOnLivelinessChanged(std::move(fn));
  }

  const TopicSpec& topic() const { return impl_->topic(); }
  explicit operator bool() const { return impl_ != nullptr; }

 private:
  std::unique_ptr<detail::ReaderImpl> impl_;
};

class Participant {
 public:
  // Throws Error (unknown config file, domain out of range, middleware failure).
  Participant(Vendor vendor, int domain, const ParticipantConfig& config = {});
  ~Participant();
  Participant(Participant&&) noexcept;
  Participant& operator=(Participant&&) noexcept;

  Vendor vendor() const { return vendor_; }
  int domain() const { return domain_; }
  // "shipped loopback config (configs/dds/...)" or the config file given.
  const std::string& configSource() const { return config_source_; }

  template <TopicType T>
  Writer<T> createWriter(const TopicSpec& topic = defaultTopic<T>()) {
    return Writer<T>(impl_->createWriter(TypeTraits<T>::id, topic));
  }
  template <TopicType T>
  Reader<T> createReader(const TopicSpec& topic = defaultTopic<T>()) {
    return Reader<T>(impl_->createReader(TypeTraits<T>::id, topic));
  }

 private:
  Vendor vendor_;
  int domain_;
  std::string config_source_;
  std::shared_ptr<detail::ParticipantImpl> impl_;
};

// The run-time choice: vendor "cyclone" or "fast".
std::unique_ptr<Participant> makeParticipant(std::string_view vendor, int domain,
                                             const ParticipantConfig& config = {});

// Highest domain id whose RTPS ports (7400 + 250 domain + ...) fit in 16 bits for 20
// participants per host.
inline constexpr int kMaxDomainId = 230;

}  // namespace rhid::dds
