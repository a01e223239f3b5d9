// Fast DDS backend (DomainParticipantFactory / DataWriter / DataReader API, 2.9).
#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <fastdds/dds/core/LoanableCollection.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutConsumer.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "backend.hpp"
#include "fast_types.hpp"
#include "log.hpp"
#include "rhid/common/alloc_probe.hpp"
#include "rhid/dds/participant.hpp"

namespace rhid::dds::fast {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

constexpr const char* kProfileName = "rhid_participant";

Duration_t toFast(Duration d) {
  if (d == kInfinite) return eprosima::fastrtps::c_TimeInfinite;
  const auto ns = d.count();
  return Duration_t(static_cast<int32_t>(ns / 1'000'000'000), static_cast<uint32_t>(ns % 1'000'000'000));
}

// The same QoS the Cyclone backend sets (cyclone_participant.cpp: makeQos).
template <class EndpointQos>
void commonQos(EndpointQos& x, const Qos& q) {
  x.reliability().kind =
      q.reliability == Reliability::Reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  x.reliability().max_blocking_time = toFast(q.max_blocking_time);
  x.durability().kind =
      q.durability == Durability::TransientLocal ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  const bool keep_last = q.history == History::KeepLast;
  x.history().kind = keep_last ? fdds::KEEP_LAST_HISTORY_QOS : fdds::KEEP_ALL_HISTORY_QOS;
  x.history().depth = q.depth;
  x.resource_limits().max_instances = q.max_instances;
  x.resource_limits().max_samples_per_instance = keep_last ? q.depth : fdds::LENGTH_UNLIMITED;
  x.resource_limits().max_samples = keep_last ? q.depth * q.max_instances : fdds::LENGTH_UNLIMITED;
  x.resource_limits().allocated_samples = std::min(keep_last ? q.depth * q.max_instances : 100, 100);
  x.deadline().period = toFast(q.deadline);
  x.liveliness().kind = q.liveliness == Liveliness::Automatic             ? fdds::AUTOMATIC_LIVELINESS_QOS
                        : q.liveliness == Liveliness::ManualByParticipant ? fdds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS
                                                                          : fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  x.liveliness().lease_duration = toFast(q.lease);
  // Shared-memory data sharing would bypass the loopback-only transport: off.
  x.data_sharing().off();
}

fdds::DataWriterQos writerQos(const Qos& q) {
  fdds::DataWriterQos x;
  commonQos(x, q);
  // Automatic liveliness is announced at this period; it must be shorter than the lease.
  x.liveliness().announcement_period = q.lease == kInfinite ? eprosima::fastrtps::c_TimeInfinite : toFast(q.lease / 3);
  if (q.reliability == Reliability::Reliable && q.heartbeat_period != kInfinite)
    x.reliable_writer_qos().times.heartbeatPeriod = toFast(q.heartbeat_period);
  x.writer_data_lifecycle().autodispose_unregistered_instances = false;
  return x;
}

fdds::DataReaderQos readerQos(const Qos& q) {
  fdds::DataReaderQos x;
  commonQos(x, q);
  // One read must be able to return the whole cache (readAlive).
  x.reader_resource_limits().max_samples_per_read =
      q.history == History::KeepLast ? std::max(32, q.depth * q.max_instances) : 4096;
  return x;
}

// Fast DDS's log, with a window in which entries are kept instead of printed: while a profiles
// file loads, so that the parser's reasons go into our one-line error. The first window replaces
// Fast DDS's default consumer (stdout in Debian's build) by one that prints through a
// StdoutConsumer outside windows. No window is opened when a profiles file Fast DDS loads by
// itself exists (FASTRTPS_DEFAULT_PROFILES_FILE, or DEFAULT_FASTRTPS_PROFILES.xml in the working
// directory unless SKIP_DEFAULT_XML_FILE=1): its <log> section may have set up consumers of its
// own. A <log> section in the loaded file still applies: its consumers come on top, and with
// <use_default>FALSE</use_default> it removes this one (later errors then say "see the Fast DDS
// log above").
class LogWindow {
 public:
  // Opens the window unless another profiles file is in charge of the log (see above).
  LogWindow() {
    const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    const char* skip = std::getenv("SKIP_DEFAULT_XML_FILE");
    std::error_code ec;
    if ((env && *env) || ((!skip || std::string(skip) != "1") && std::filesystem::exists("DEFAULT_FASTRTPS_PROFILES.xml", ec)))
      return;
    static const bool installed = [] {
      state();  // before the consumer can be called
      Log::ClearConsumers();
      Log::RegisterConsumer(std::make_unique<Consumer>());
      return true;
    }();
    (void)installed;
    std::lock_guard lock(state().m);
    state().keeping = true;
    state().kept.clear();
    open_ = true;
  }
  ~LogWindow() {  // closed without close() (an exception): what was kept is printed, not lost
    if (open_) close(std::string(), true);
  }
  LogWindow(const LogWindow&) = delete;
  LogWindow& operator=(const LogWindow&) = delete;

  // Closes it: the entries' messages since it opened, without the generic ones that only repeat
  // the file's name ("" when no window was opened); with `print`, they are printed as Fast DDS
  // would have.
  std::string close(const std::string& file, bool print) {
    if (!open_) return {};
    open_ = false;
    Log::Flush();  // every entry logged so far has reached the consumer
    std::lock_guard lock(state().m);
    state().keeping = false;
    std::string out;
    for (const Log::Entry& e : state().kept) {
      if (print) state().stdout_consumer.Consume(e);
      if (e.message == "Error parsing '" + file + "'" || e.message == "Problem loading XML file '" + file + "'") continue;
      out += (out.empty() ? "" : "; ") + e.message;
    }
    state().kept.clear();
    return out;
  }

 private:
  using Log = eprosima::fastdds::dds::Log;
  struct State {
    std::mutex m;
    bool keeping = false;
    std::vector<Log::Entry> kept;
    eprosima::fastdds::dds::StdoutConsumer stdout_consumer;
  };
  // Never destroyed: Fast DDS's logging thread may still hand entries to the consumer while the
  // process's static objects are destroyed.
  static State& state() {
    static State* s = new State;
    return *s;
  }
  class Consumer : public eprosima::fastdds::dds::LogConsumer {
   public:
    void Consume(const Log::Entry& entry) override {
      std::lock_guard lock(state().m);
      if (state().keeping)
        state().kept.push_back(entry);
      else
        state().stdout_consumer.Consume(entry);
    }
  };
  bool open_ = false;
};

// The participant QoS from the XML: the shipped loopback profile (compiled in) or the user's
// file. Profiles live in one process-wide registry, so load each source once.
fdds::DomainParticipantQos participantQos(const std::string& config_file, const std::string& shipped_xml) {
  static std::mutex m;
  static bool shipped_loaded = false;
  std::lock_guard lock(m);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Loads what FASTRTPS_DEFAULT_PROFILES_FILE names (Fast DDS would do it implicitly on the
  // first create_participant); the participant QoS below does not come from it.
  factory->load_profiles();
  if (config_file.empty()) {
    if (!shipped_loaded) {
      if (factory->load_XML_profiles_string(shipped_xml.data(), shipped_xml.size()) != ReturnCode::RETCODE_OK)
        throw Error("fast: the shipped profile (" + std::string(shippedConfigPath(Vendor::Fast)) +
                    ") does not load; see the Fast DDS log above");
      shipped_loaded = true;
    }
  } else {
    // What the XML parser logs goes into the error message instead of onto stdout around it.
    LogWindow window;
    const bool loaded = factory->load_XML_profiles_file(config_file) == ReturnCode::RETCODE_OK;
    const std::string why = window.close(config_file, loaded);
    if (!loaded)
      throw Error("fast: cannot load the Fast DDS profiles file '" + config_file + "'" +
                  (why.empty() ? std::string("; see the Fast DDS log above") : ": " + why));
  }
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kProfileName, qos) == ReturnCode::RETCODE_OK) return qos;
  if (!config_file.empty()) return factory->get_default_participant_qos();
  throw Error(std::string("fast: the shipped profile has no participant profile '") + kProfileName + "'");
}

// The IPv4 addresses of this host's interfaces (of this network namespace), as strings.
std::vector<std::string> localIpv4Addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    if (inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr, buf, sizeof buf))
      out.emplace_back(buf);
  }
  freeifaddrs(list);
  return out;
}

// Fast DDS 2.9 logs "All whitelist interfaces were filtered out" for a whitelist address this
// host does not have, and then creates a participant that can neither send nor receive: a
// process given another host's profile would wait for its peers in silence. Cyclone refuses
// such a config itself. So: every IPv4 address of the UDPv4 transports' whitelists and of the
// unicast locators must be one of this host's.
void requireLocalAddresses(const fdds::DomainParticipantQos& qos, const std::string& source) {
  const std::vector<std::string> local = localIpv4Addresses();
  const auto check = [&](const std::string& address, const std::string& where) {
    in_addr parsed{};
    if (inet_pton(AF_INET, address.c_str(), &parsed) != 1 || parsed.s_addr == htonl(INADDR_ANY)) return;
    if (std::find(local.begin(), local.end(), address) != local.end()) return;
    std::string have;
    for (const std::string& l : local) have += (have.empty() ? "" : ", ") + l;
    throw Error("fast: " + source + ": " + where + ": " + address + " is not an address of this host (it has " +
                (have.empty() ? std::string("none") : have) + ")");
  };
  for (const auto& t : qos.transport().user_transports)
    if (const auto* udp = dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(t.get()))
      for (const std::string& a : udp->interfaceWhiteList) check(a, "the UDPv4 transport's interfaceWhiteList");
  using eprosima::fastrtps::rtps::IPLocator;
  const auto locators = [&](const auto& list, const std::string& what) {
    for (const auto& l : list)
      if (l.kind == LOCATOR_KIND_UDPv4) check(IPLocator::toIPv4string(l), what);
  };
  locators(qos.wire_protocol().default_unicast_locator_list, "defaultUnicastLocatorList");
  locators(qos.wire_protocol().builtin.metatrafficUnicastLocatorList, "metatrafficUnicastLocatorList");
}

// A collection that only ever holds loans from the reader.
class LoanedSamples final : public fdds::LoanableCollection {
 protected:
  void resize(size_type) override {}
};

class FastParticipant final : public detail::ParticipantImpl, public std::enable_shared_from_this<FastParticipant> {
 public:
  FastParticipant(int domain, const std::string& config_file, const std::string& shipped_xml,
                  const std::string& name) {
    fdds::DomainParticipantQos qos = participantQos(config_file, shipped_xml);
    requireLocalAddresses(qos, config_file.empty() ? std::string(shippedConfigPath(Vendor::Fast)) : config_file);
    qos.name(name);
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos, nullptr,
                                               fdds::StatusMask::none());
    if (!participant_)
      throw Error("fast: cannot create a participant on domain " + std::to_string(domain) +
                  "; see the Fast DDS log above");
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_) {
      participant_->delete_contained_entities();
      factory->delete_participant(participant_);
      throw Error("fast: cannot create the publisher/subscriber of the participant on domain " +
                  std::to_string(domain));
    }
  }

  ~FastParticipant() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  // The default-partition publisher (subscriber), or the one of a named partition, one per name.
  fdds::Publisher* publisher(const std::string& partition) {
    if (partition.empty()) return publisher_;
    return ofPartition(publishers_, partition, fdds::PUBLISHER_QOS_DEFAULT, "publisher",
                       [this](const fdds::PublisherQos& q) { return participant_->create_publisher(q); });
  }
  fdds::Subscriber* subscriber(const std::string& partition) {
    if (partition.empty()) return subscriber_;
    return ofPartition(subscribers_, partition, fdds::SUBSCRIBER_QOS_DEFAULT, "subscriber",
                       [this](const fdds::SubscriberQos& q) { return participant_->create_subscriber(q); });
  }

  fdds::Topic* topic(TypeId type, const std::string& name) {
    std::lock_guard lock(m_);
    auto it = topics_.find(name);
    if (it != topics_.end()) {
      if (it->second.type != type)
        throw Error("fast: topic '" + name + "' is already used with type " + std::string(typeName(it->second.type)));
      return it->second.topic;
    }
    fdds::TypeSupport ts(typeSupport(type).makeTopicDataType());
    // No XTypes type information: Cyclone 0.10 rejects Fast 2.9's (dds-notes.md section 3).
    ts->auto_fill_type_information(false);
    ts->auto_fill_type_object(false);
    if (ts.register_type(participant_) != ReturnCode::RETCODE_OK)
      throw Error("fast: cannot register type " + ts.get_type_name());
    fdds::Topic* t = participant_->create_topic(name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw Error("fast: cannot create topic '" + name + "' of type " + ts.get_type_name());
    topics_[name] = TopicEntry{t, type};
    return t;
  }

  std::unique_ptr<detail::WriterImpl> createWriter(TypeId type, const TopicSpec& topic) override;
  std::unique_ptr<detail::ReaderImpl> createReader(TypeId type, const TopicSpec& topic) override;

 private:
  template <class Entity, class EntityQos, class Create>
  Entity* ofPartition(std::map<std::string, Entity*>& cache, const std::string& partition, EntityQos qos,
                      const char* what, Create create) {
    std::lock_guard lock(m_);
    if (auto it = cache.find(partition); it != cache.end()) return it->second;
    qos.partition().push_back(partition.c_str());
    Entity* e = create(qos);
    if (!e) throw Error(std::string("fast: cannot create the ") + what + " of partition '" + partition + "'");
    cache[partition] = e;
    return e;
  }

  struct TopicEntry {
    fdds::Topic* topic;
    TypeId type;
  };
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex m_;
  std::map<std::string, TopicEntry> topics_;
  std::map<std::string, fdds::Publisher*> publishers_;  // by partition; deleted with the participant
  std::map<std::string, fdds::Subscriber*> subscribers_;
};

class FastWriter final : public detail::WriterImpl, private fdds::DataWriterListener {
 public:
  FastWriter(std::shared_ptr<FastParticipant> participant, TypeId type, const TopicSpec& spec)
      : WriterImpl(spec), participant_(std::move(participant)), buffer_(typeSupport(type).makeBuffer()) {
    fdds::Topic* topic = participant_->topic(type, spec.name);
    publisher_ = participant_->publisher(spec.qos.partition);
    writer_ = publisher_->create_datawriter(topic, writerQos(spec.qos), this, fdds::StatusMask::all());
    if (!writer_)
      throw Error("fast: cannot create a writer on '" + spec.name + "' (" + describe(spec.qos) +
                  "); see the Fast DDS log above");
  }

  ~FastWriter() override {
    writer_->set_listener(nullptr);
    publisher_->delete_datawriter(writer_);
  }

  bool write(const void* message) override {
    std::lock_guard lock(m_);
    void* sample = buffer_->fromNeutral(message);
    bool ok;
    {
      alloc_probe::InVendor vendor;
      ok = writer_->write(sample);
    }
    events_.countWrite(ok);
    return ok;
  }
  bool dispose(const void* message) override {
    std::lock_guard lock(m_);
    void* sample = buffer_->fromNeutral(message);
    alloc_probe::InVendor vendor;
    return writer_->dispose(sample, fdds::HANDLE_NIL) == ReturnCode::RETCODE_OK;
  }
  bool unregister(const void* message) override {
    std::lock_guard lock(m_);
    void* sample = buffer_->fromNeutral(message);
    alloc_probe::InVendor vendor;
    return writer_->unregister_instance(sample, fdds::HANDLE_NIL) == ReturnCode::RETCODE_OK;
  }
  bool assertLiveliness() override {
    alloc_probe::InVendor vendor;
    return writer_->assert_liveliness() == ReturnCode::RETCODE_OK;
  }
  bool waitForAcknowledgments(Duration timeout) override {
    alloc_probe::InVendor vendor;
    return writer_->wait_for_acknowledgments(toFast(timeout)) == ReturnCode::RETCODE_OK;
  }

 private:
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    events_.matched(s.current_count);
  }
  void on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& s) override {
    events_.deadlineMissed(s.total_count);
  }
  void on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus& s) override {
    events_.livelinessLost(s.total_count);
  }
  void on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& s) override {
    events_.incompatibleQos(s.total_count, static_cast<int>(s.last_policy_id));
  }

  std::shared_ptr<FastParticipant> participant_;
  std::unique_ptr<SampleBuffer> buffer_;
  std::mutex m_;
  fdds::Publisher* publisher_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
};

class FastReader final : public detail::ReaderImpl, private fdds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<FastParticipant> participant, TypeId type, const TopicSpec& spec)
      : ReaderImpl(spec), participant_(std::move(participant)), support_(typeSupport(type)) {
    fdds::Topic* topic = participant_->topic(type, spec.name);
    subscriber_ = participant_->subscriber(spec.qos.partition);
    reader_ = subscriber_->create_datareader(topic, readerQos(spec.qos), this, fdds::StatusMask::all());
    if (!reader_)
      throw Error("fast: cannot create a reader on '" + spec.name + "' (" + describe(spec.qos) +
                  "); see the Fast DDS log above");
  }

  ~FastReader() override {
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
  }

  std::size_t take(detail::SampleSink sink, std::size_t max) override {
    std::size_t count = 0;
    while (count < max) {
      const Batch b = readOrTake(true, sink, max - count, fdds::ANY_INSTANCE_STATE);
      count += b.valid;
      if (b.handed == 0) break;
    }
    events_.countTaken(count);
    return count;
  }

  std::size_t readAlive(detail::SampleSink sink, std::size_t max) override {
    return readOrTake(false, sink, max, fdds::ALIVE_INSTANCE_STATE).valid;
  }

  bool waitForData(Duration timeout) override {
    alloc_probe::InVendor vendor;
    return reader_->wait_for_unread_message(toFast(timeout));
  }

 private:
  struct Batch {
    std::size_t handed = 0;  // samples the middleware returned, dispose notices included
    std::size_t valid = 0;   // of which carried data
  };

  Batch readOrTake(bool take, detail::SampleSink sink, std::size_t max, fdds::InstanceStateMask instances) {
    LoanedSamples data;
    fdds::SampleInfoSeq infos;
    const int32_t limit = max >= static_cast<std::size_t>(INT32_MAX) ? fdds::LENGTH_UNLIMITED : static_cast<int32_t>(max);
    ReturnCode rc;
    {
      alloc_probe::InVendor vendor;
      rc = take ? reader_->take(data, infos, limit, fdds::ANY_SAMPLE_STATE, fdds::ANY_VIEW_STATE, instances)
                : reader_->read(data, infos, limit, fdds::ANY_SAMPLE_STATE, fdds::ANY_VIEW_STATE, instances);
    }
    Batch b;
    if (rc == ReturnCode::RETCODE_NO_DATA) return b;
    if (rc != ReturnCode::RETCODE_OK) {
      detail::log()->warn("fast: {} on '{}' failed (return code {})", take ? "take" : "read", topic_.name, rc());
      return b;
    }
    const auto n = infos.length();
    b.handed = static_cast<std::size_t>(n);
    for (fdds::LoanableCollection::size_type i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      support_.toNeutral(data.buffer()[i], sink.slot(sink.ctx));
      sink.done(sink.ctx);
      ++b.valid;
    }
    {
      alloc_probe::InVendor vendor;
      reader_->return_loan(data, infos);
    }
    return b;
  }

  void on_data_available(fdds::DataReader*) override { events_.dataAvailable(); }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    events_.matched(s.current_count);
  }
  void on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& s) override {
    events_.deadlineMissed(s.total_count);
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    events_.livelinessChanged(s.alive_count, s.not_alive_count);
  }
  void on_sample_lost(fdds::DataReader*, const fdds::SampleLostStatus& s) override {
    events_.sampleLost(static_cast<std::uint64_t>(s.total_count));
  }
  void on_requested_incompatible_qos(fdds::DataReader*, const fdds::RequestedIncompatibleQosStatus& s) override {
    events_.incompatibleQos(s.total_count, static_cast<int>(s.last_policy_id));
  }

  std::shared_ptr<FastParticipant> participant_;
  const TypeSupport& support_;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

std::unique_ptr<detail::WriterImpl> FastParticipant::createWriter(TypeId type, const TopicSpec& topic) {
  return std::make_unique<FastWriter>(shared_from_this(), type, topic);
}

std::unique_ptr<detail::ReaderImpl> FastParticipant::createReader(TypeId type, const TopicSpec& topic) {
  return std::make_unique<FastReader>(shared_from_this(), type, topic);
}

}  // namespace

std::shared_ptr<detail::ParticipantImpl> makeParticipant(int domain, const std::string& config_file,
                                                         const std::string& shipped_xml, const std::string& name) {
  return std::make_shared<FastParticipant>(domain, config_file, shipped_xml, name);
}

}  // namespace rhid::dds::fast
