// Cyclone DDS backend (C API): participant, topics, writers and readers.
#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "backend.hpp"
#include "cyclone_types.hpp"
#include "log.hpp"
#include "rhid/common/alloc_probe.hpp"
#include "rhid/dds/participant.hpp"

namespace rhid::dds::cyclone {
namespace {

std::string retcode(dds_return_t rc) { return dds_strretcode(rc); }

dds_duration_t toDds(Duration d) { return d == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(d.count()); }

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

struct ListenerDeleter {
  void operator()(dds_listener_t* l) const { dds_delete_listener(l); }
};
using ListenerPtr = std::unique_ptr<dds_listener_t, ListenerDeleter>;

// The same QoS the Fast DDS backend sets (fast_participant.cpp: writerQos/readerQos).
QosPtr makeQos(const Qos& q, bool writer) {
  QosPtr x(dds_create_qos());
  dds_qset_reliability(x.get(),
                       q.reliability == Reliability::Reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       toDds(q.max_blocking_time));
  dds_qset_durability(x.get(), q.durability == Durability::TransientLocal ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                           : DDS_DURABILITY_VOLATILE);
  const bool keep_last = q.history == History::KeepLast;
  dds_qset_history(x.get(), keep_last ? DDS_HISTORY_KEEP_LAST : DDS_HISTORY_KEEP_ALL, q.depth);
  const int32_t per_instance = keep_last ? q.depth : DDS_LENGTH_UNLIMITED;
  const int32_t max_samples = keep_last ? q.depth * q.max_instances : DDS_LENGTH_UNLIMITED;
  dds_qset_resource_limits(x.get(), max_samples, q.max_instances, per_instance);
  if (q.durability == Durability::TransientLocal)
    dds_qset_durability_service(x.get(), 0, keep_last ? DDS_HISTORY_KEEP_LAST : DDS_HISTORY_KEEP_ALL, q.depth,
                                max_samples, q.max_instances, per_instance);
  dds_qset_deadline(x.get(), toDds(q.deadline));
  dds_liveliness_kind_t kind = DDS_LIVELINESS_AUTOMATIC;
  if (q.liveliness == Liveliness::ManualByParticipant) kind = DDS_LIVELINESS_MANUAL_BY_PARTICIPANT;
  if (q.liveliness == Liveliness::ManualByTopic) kind = DDS_LIVELINESS_MANUAL_BY_TOPIC;
  dds_qset_liveliness(x.get(), kind, toDds(q.lease));
  // Deleting a writer unregisters its instances (Fast DDS 2.9 does the same), it does not
  // dispose them: an explicit dispose() ends an instance.
  if (writer) dds_qset_writer_data_lifecycle(x.get(), false);
  return x;
}

// Cyclone's log messages while a sink is set: each one's text for the error message, and the
// whole line (the timestamp header the default sink writes comes before the text in the buffer)
// to print again. A fatal message is printed at once: Cyclone aborts after it. The sink is the
// process's: a line another domain's thread logs meanwhile is collected too.
class LogCapture {
 public:
  static void sink(void* self, const dds_log_data_t* d) noexcept {
    auto* c = static_cast<LogCapture*>(self);
    if (d->priority & DDS_LC_FATAL) {
      std::fwrite(d->message - d->hdrsize, 1, d->hdrsize + d->size, stderr);
      std::fflush(stderr);
    }
    try {
      std::string text(d->message, d->size);
      while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
      std::lock_guard lock(c->m_);
      c->lines_.emplace_back(d->message - d->hdrsize, d->hdrsize + d->size);
      if (c->lines_.back().empty() || c->lines_.back().back() != '\n') c->lines_.back() += '\n';
      if (text.rfind("config: ", 0) == 0) text.erase(0, 8);
      if (!text.empty()) c->messages_.push_back(text);
    } catch (...) {  // no memory: the line goes to stderr as it is
      std::fwrite(d->message - d->hdrsize, 1, d->hdrsize + d->size, stderr);
    }
  }
  // The messages, one after the other.
  std::string reasons() {
    std::lock_guard lock(m_);
    std::string out;
    for (const std::string& m : messages_) out += (out.empty() ? "" : "; ") + m;
    return out;
  }
  void replay() {
    std::lock_guard lock(m_);
    for (const std::string& l : lines_) std::fwrite(l.data(), 1, l.size(), stderr);
  }

 private:
  std::mutex m_;
  std::vector<std::string> lines_, messages_;
};

// Cyclone takes one configuration per domain id and process: participants of the same
// domain in one process share it.
class DomainRegistry {
 public:
  void acquire(int domain, const std::string& config) {
    std::lock_guard lock(m_);
    auto it = domains_.find(domain);
    if (it != domains_.end()) {
      if (it->second.config != config)
        throw Error("cyclone: domain " + std::to_string(domain) +
                    " already runs with another configuration in this process");
      ++it->second.refs;
      return;
    }
    // What Cyclone logs while it reads the configuration (an unknown element, a parse error)
    // goes into the error message instead of onto stderr ahead of it; on success it is written
    // to stderr as Cyclone's default sink would have.
    LogCapture capture;
    dds_set_log_sink(&LogCapture::sink, &capture);
    const dds_entity_t handle = dds_create_domain(static_cast<dds_domainid_t>(domain), config.c_str());
    dds_set_log_sink(nullptr, nullptr);  // the default sink again (synchronous: no call after this)
    if (handle < 0) {
      const std::string why = capture.reasons();
      throw Error("cyclone: cannot create domain " + std::to_string(domain) + " with " +
                  (config.rfind("file://", 0) == 0 ? "config file " + config.substr(7) : "the shipped config") +
                  ": " + (why.empty() ? retcode(handle) : why));
    }
    capture.replay();
    domains_[domain] = Entry{handle, 1, config};
  }

  void release(int domain) {
    std::lock_guard lock(m_);
    auto it = domains_.find(domain);
    if (it == domains_.end()) return;
    if (--it->second.refs == 0) {
      dds_delete(it->second.handle);
      domains_.erase(it);
    }
  }

 private:
  struct Entry {
    dds_entity_t handle;
    int refs;
    std::string config;
  };
  std::mutex m_;
  std::map<int, Entry> domains_;
};

DomainRegistry& domains() {
  static DomainRegistry registry;
  return registry;
}

class CycloneParticipant final : public detail::ParticipantImpl,
                                 public std::enable_shared_from_this<CycloneParticipant> {
 public:
  CycloneParticipant(int domain, const std::string& config, const std::string& name) : domain_(domain) {
    domains().acquire(domain, config);
    QosPtr q(dds_create_qos());
    dds_qset_entity_name(q.get(), name.c_str());
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(domain), q.get(), nullptr);
    if (participant_ < 0) {
      domains().release(domain);
      throw Error("cyclone: cannot create a participant on domain " + std::to_string(domain) + ": " +
                  retcode(participant_));
    }
  }

  ~CycloneParticipant() override {
    dds_delete(participant_);
    domains().release(domain_);
  }

  dds_entity_t handle() const { return participant_; }

  // The entity a writer (reader) is created on: the participant (its implicit publisher or
  // subscriber, the default partition) or the publisher (subscriber) of a named partition,
  // one per name.
  dds_entity_t endpointParent(const std::string& partition, bool writer) {
    if (partition.empty()) return participant_;
    std::lock_guard lock(m_);
    auto& parents = writer ? publishers_ : subscribers_;
    if (auto it = parents.find(partition); it != parents.end()) return it->second;
    QosPtr q(dds_create_qos());
    dds_qset_partition1(q.get(), partition.c_str());
    const dds_entity_t e = writer ? dds_create_publisher(participant_, q.get(), nullptr)
                                  : dds_create_subscriber(participant_, q.get(), nullptr);
    if (e < 0)
      throw Error("cyclone: cannot create the " + std::string(writer ? "publisher" : "subscriber") + " of partition '" +
                  partition + "': " + retcode(e));
    parents[partition] = e;
    return e;
  }

  dds_entity_t topic(TypeId type, const std::string& name) {
    std::lock_guard lock(m_);
    auto it = topics_.find(name);
    if (it != topics_.end()) {
      if (it->second.type != type)
        throw Error("cyclone: topic '" + name + "' is already used with type " + std::string(typeName(it->second.type)));
      return it->second.handle;
    }
    const dds_entity_t t = dds_create_topic(participant_, typeSupport(type).descriptor, name.c_str(), nullptr, nullptr);
    if (t < 0)
      throw Error("cyclone: cannot create topic '" + name + "' of type " + std::string(typeName(type)) + ": " +
                  retcode(t));
    topics_[name] = TopicEntry{t, type};
    return t;
  }

  std::unique_ptr<detail::WriterImpl> createWriter(TypeId type, const TopicSpec& topic) override;
  std::unique_ptr<detail::ReaderImpl> createReader(TypeId type, const TopicSpec& topic) override;

 private:
  struct TopicEntry {
    dds_entity_t handle;
    TypeId type;
  };
  int domain_;
  dds_entity_t participant_ = 0;
  std::mutex m_;
  std::map<std::string, TopicEntry> topics_;
  std::map<std::string, dds_entity_t> publishers_, subscribers_;  // by partition
};

detail::EndpointEvents& eventsOf(void* arg) { return *static_cast<detail::EndpointEvents*>(arg); }

class CycloneWriter final : public detail::WriterImpl {
 public:
  CycloneWriter(std::shared_ptr<CycloneParticipant> participant, TypeId type, const TopicSpec& spec)
      : WriterImpl(spec), participant_(std::move(participant)), buffer_(typeSupport(type).makeBuffer()) {
    const dds_entity_t topic = participant_->topic(type, spec.name);
    ListenerPtr l(dds_create_listener(&events_));
    dds_lset_publication_matched(l.get(), [](dds_entity_t, const dds_publication_matched_status_t s, void* arg) {
      eventsOf(arg).matched(static_cast<int>(s.current_count));
    });
    dds_lset_offered_deadline_missed(l.get(), [](dds_entity_t, const dds_offered_deadline_missed_status_t s,
                                                 void* arg) { eventsOf(arg).deadlineMissed(s.total_count); });
    dds_lset_liveliness_lost(l.get(), [](dds_entity_t, const dds_liveliness_lost_status_t s, void* arg) {
      eventsOf(arg).livelinessLost(s.total_count);
    });
    dds_lset_offered_incompatible_qos(l.get(), [](dds_entity_t, const dds_offered_incompatible_qos_status_t s,
                                                  void* arg) {
      eventsOf(arg).incompatibleQos(s.total_count, static_cast<int>(s.last_policy_id));
    });
    writer_ = dds_create_writer(participant_->endpointParent(spec.qos.partition, true), topic,
                                makeQos(spec.qos, true).get(), l.get());
    if (writer_ < 0)
      throw Error("cyclone: cannot create a writer on '" + spec.name + "': " + retcode(writer_));
  }

  ~CycloneWriter() override { dds_delete(writer_); }

  bool write(const void* message) override {
    std::lock_guard lock(m_);
    const void* sample = buffer_->fromNeutral(message);
    dds_return_t rc;
    {
      alloc_probe::InVendor vendor;
      rc = dds_write(writer_, sample);
    }
    events_.countWrite(rc == DDS_RETCODE_OK);
    return rc == DDS_RETCODE_OK;
  }
  bool dispose(const void* message) override {
    std::lock_guard lock(m_);
    const void* sample = buffer_->fromNeutral(message);
    alloc_probe::InVendor vendor;
    return dds_dispose(writer_, sample) == DDS_RETCODE_OK;
  }
  bool unregister(const void* message) override {
    std::lock_guard lock(m_);
    const void* sample = buffer_->fromNeutral(message);
    alloc_probe::InVendor vendor;
    return dds_unregister_instance(writer_, sample) == DDS_RETCODE_OK;
  }
  bool assertLiveliness() override {
    alloc_probe::InVendor vendor;
    return dds_assert_liveliness(writer_) == DDS_RETCODE_OK;
  }
  bool waitForAcknowledgments(Duration timeout) override {
    alloc_probe::InVendor vendor;
    return dds_wait_for_acks(writer_, toDds(timeout)) == DDS_RETCODE_OK;
  }

 private:
  std::shared_ptr<CycloneParticipant> participant_;
  std::unique_ptr<SampleBuffer> buffer_;
  std::mutex m_;
  dds_entity_t writer_ = 0;
};

class CycloneReader final : public detail::ReaderImpl {
 public:
  CycloneReader(std::shared_ptr<CycloneParticipant> participant, TypeId type, const TopicSpec& spec)
      : ReaderImpl(spec), participant_(std::move(participant)), support_(typeSupport(type)) {
    const dds_entity_t topic = participant_->topic(type, spec.name);
    ListenerPtr l(dds_create_listener(&events_));
    dds_lset_data_available(l.get(), [](dds_entity_t, void* arg) { eventsOf(arg).dataAvailable(); });
    dds_lset_subscription_matched(l.get(), [](dds_entity_t, const dds_subscription_matched_status_t s, void* arg) {
      eventsOf(arg).matched(static_cast<int>(s.current_count));
    });
    dds_lset_requested_deadline_missed(l.get(), [](dds_entity_t, const dds_requested_deadline_missed_status_t s,
                                                   void* arg) { eventsOf(arg).deadlineMissed(s.total_count); });
    dds_lset_liveliness_changed(l.get(), [](dds_entity_t, const dds_liveliness_changed_status_t s, void* arg) {
      eventsOf(arg).livelinessChanged(static_cast<int>(s.alive_count), static_cast<int>(s.not_alive_count));
    });
    dds_lset_sample_lost(l.get(), [](dds_entity_t, const dds_sample_lost_status_t s, void* arg) {
      eventsOf(arg).sampleLost(s.total_count);
    });
    dds_lset_requested_incompatible_qos(l.get(), [](dds_entity_t, const dds_requested_incompatible_qos_status_t s,
                                                    void* arg) {
      eventsOf(arg).incompatibleQos(s.total_count, static_cast<int>(s.last_policy_id));
    });
    reader_ = dds_create_reader(participant_->endpointParent(spec.qos.partition, false), topic,
                                makeQos(spec.qos, false).get(), l.get());
    if (reader_ < 0)
      throw Error("cyclone: cannot create a reader on '" + spec.name + "': " + retcode(reader_));
    waitset_ = dds_create_waitset(participant_->handle());
    const dds_entity_t cond =
        dds_create_readcondition(reader_, DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE);
    if (waitset_ < 0 || cond < 0 || dds_waitset_attach(waitset_, cond, 0) != DDS_RETCODE_OK) {
      dds_delete(reader_);
      if (waitset_ > 0) dds_delete(waitset_);
      throw Error("cyclone: cannot create the wait set of the reader on '" + spec.name + "'");
    }
    max_held_ = static_cast<std::size_t>(spec.qos.history == History::KeepLast ? spec.qos.depth * spec.qos.max_instances
                                                                                : 4096);
  }

  ~CycloneReader() override {
    dds_delete(waitset_);
    dds_delete(reader_);
  }

  std::size_t take(detail::SampleSink sink, std::size_t max) override {
    std::lock_guard lock(take_m_);
    std::size_t count = 0;
    while (count < max) {
      // Into the reader's own samples, not Cyclone's loans: nothing to return, and no allocation
      // for the sequences (their buffers are at the bound).
      std::array<void*, kTakeBatch> samples;
      for (std::size_t k = 0; k < kTakeBatch; ++k) samples[k] = taken_->sample(k);
      std::array<dds_sample_info_t, kTakeBatch> infos{};
      const std::size_t want = std::min(kTakeBatch, max - count);
      dds_return_t n;
      {
        alloc_probe::InVendor vendor;
        n = dds_take(reader_, samples.data(), infos.data(), want, static_cast<uint32_t>(want));
      }
      if (n < 0) {
        detail::log()->warn("cyclone: take on '{}' failed: {}", topic_.name, retcode(n));
        break;
      }
      for (dds_return_t i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        support_.toNeutral(samples[i], sink.slot(sink.ctx));
        sink.done(sink.ctx);
        ++count;
      }
      if (static_cast<std::size_t>(n) < want) break;
    }
    events_.countTaken(count);
    return count;
  }

  std::size_t readAlive(detail::SampleSink sink, std::size_t max) override {
    std::lock_guard lock(read_m_);
    const std::size_t want = std::min(max, max_held_);
    // Kept between calls (a monitor reads every few hundred ms): sized once, to the largest read.
    if (read_samples_.size() < want) {
      read_samples_.resize(want);
      read_infos_.resize(want);
    }
    std::fill_n(read_samples_.begin(), want, nullptr);  // null: Cyclone lends the samples
    void** samples = read_samples_.data();
    dds_return_t n;
    {
      alloc_probe::InVendor vendor;
      n = dds_read_mask(reader_, samples, read_infos_.data(), want, static_cast<uint32_t>(want),
                        DDS_ANY_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ALIVE_INSTANCE_STATE);
    }
    if (n < 0) {
      detail::log()->warn("cyclone: read on '{}' failed: {}", topic_.name, retcode(n));
      return 0;
    }
    std::size_t count = 0;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!read_infos_[i].valid_data) continue;
      support_.toNeutral(samples[i], sink.slot(sink.ctx));
      sink.done(sink.ctx);
      ++count;
    }
    if (n > 0) {
      alloc_probe::InVendor vendor;
      dds_return_loan(reader_, samples, n);
    }
    return count;
  }

  bool waitForData(Duration timeout) override {
    alloc_probe::InVendor vendor;
    return dds_waitset_wait(waitset_, nullptr, 0, toDds(timeout)) > 0;
  }

 private:
  std::shared_ptr<CycloneParticipant> participant_;
  const TypeSupport& support_;
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
  std::size_t max_held_ = 0;
  static constexpr std::size_t kTakeBatch = 32;
  std::mutex take_m_;
  std::unique_ptr<ReadSamples> taken_ = support_.makeReadSamples(kTakeBatch);  // take()'s
  std::mutex read_m_;
  std::vector<void*> read_samples_;  // readAlive's
  std::vector<dds_sample_info_t> read_infos_;
};

std::unique_ptr<detail::WriterImpl> CycloneParticipant::createWriter(TypeId type, const TopicSpec& topic) {
  return std::make_unique<CycloneWriter>(shared_from_this(), type, topic);
}

std::unique_ptr<detail::ReaderImpl> CycloneParticipant::createReader(TypeId type, const TopicSpec& topic) {
  return std::make_unique<CycloneReader>(shared_from_this(), type, topic);
}

}  // namespace

std::shared_ptr<detail::ParticipantImpl> makeParticipant(int domain, const std::string& config,
                                                         const std::string& name) {
  return std::make_shared<CycloneParticipant>(domain, config, name);
}

}  // namespace rhid::dds::cyclone
