// Internals shared by the typed handles and the vendor backends. Not for applications.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>

#include "rhid/dds/messages.hpp"
#include "rhid/dds/qos.hpp"
#include "rhid/dds/status.hpp"
#include "rhid/dds/topics.hpp"

namespace rhid::dds::detail {

// Status counters and user callbacks of one writer or reader. The backends feed it from the
// middleware's listener threads; user callbacks run on those threads.
class EndpointEvents {
 public:
  // --- from the backends
  void matched(int current);
  void deadlineMissed(std::uint64_t total);
  void livelinessLost(std::uint64_t total);
  void livelinessChanged(int alive, int not_alive);
  void sampleLost(std::uint64_t total);
  void incompatibleQos(std::uint64_t total, int policy);
  void dataAvailable();
  void countWrite(bool ok) { (ok ? written_ : write_errors_).fetch_add(1, std::memory_order_relaxed); }
  void countTaken(std::size_t n) { taken_.fetch_add(n, std::memory_order_relaxed); }

  // --- for the handles
  bool waitForMatched(int count, Duration timeout);
  WriterStatus writerStatus() const;
  ReaderStatus readerStatus() const;
  void setOnData(std::function<void()> fn);
  void setOnMatched(std::function<void(int)> fn);
  void setOnDeadlineMissed(std::function<void(std::uint64_t)> fn);
  void setOnLivelinessLost(std::function<void(std::uint64_t)> fn);
  void setOnLivelinessChanged(std::function<void(int, int)> fn);

 private:
  mutable std::mutex m_;
  std::condition_variable cv_;
  int matched_ = 0;
  std::uint64_t deadline_missed_ = 0;
  std::uint64_t liveliness_lost_ = 0;
  int alive_ = 0;
  int not_alive_ = 0;
  std::uint64_t liveliness_changes_ = 0;
  std::uint64_t samples_lost_ = 0;
  std::uint64_t incompatible_qos_ = 0;
  std::uint64_t partition_reports_ = 0;  // PARTITION "incompatibilities": other partitions, not counted
  int last_incompatible_policy_ = 0;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> write_errors_{0};
  std::atomic<std::uint64_t> taken_{0};
  std::shared_ptr<const std::function<void()>> on_data_;
  std::shared_ptr<const std::function<void(int)>> on_matched_;
  std::shared_ptr<const std::function<void(std::uint64_t)>> on_deadline_;
  std::shared_ptr<const std::function<void(std::uint64_t)>> on_liveliness_lost_;
  std::shared_ptr<const std::function<void(int, int)>> on_liveliness_changed_;
};

// Where a reader puts samples: slot() returns storage for one neutral message, the backend
// converts into it and calls done().
struct SampleSink {
  void* ctx;
  void* (*slot)(void* ctx);
  void (*done)(void* ctx);
};

class WriterImpl {
 public:
  explicit WriterImpl(TopicSpec topic) : topic_(std::move(topic)) {}
  virtual ~WriterImpl() = default;
  virtual bool write(const void* message) = 0;
  virtual bool dispose(const void* message) = 0;
  virtual bool unregister(const void* message) = 0;
  virtual bool assertLiveliness() = 0;
  virtual bool waitForAcknowledgments(Duration timeout) = 0;
  EndpointEvents& events() { return events_; }
  const TopicSpec& topic() const { return topic_; }

 protected:
  EndpointEvents events_;
  TopicSpec topic_;
};

class ReaderImpl {
 public:
  explicit ReaderImpl(TopicSpec topic) : topic_(std::move(topic)) {}
  virtual ~ReaderImpl() = default;
  // Valid samples only (dispose/unregister notifications are consumed silently).
  virtual std::size_t take(SampleSink sink, std::size_t max) = 0;
  // Non-destructive: every sample of every alive instance.
  virtual std::size_t readAlive(SampleSink sink, std::size_t max) = 0;
  virtual bool waitForData(Duration timeout) = 0;
  EndpointEvents& events() { return events_; }
  const TopicSpec& topic() const { return topic_; }

 protected:
  EndpointEvents events_;
  TopicSpec topic_;
};

class ParticipantImpl {
 public:
  virtual ~ParticipantImpl() = default;
  virtual std::unique_ptr<WriterImpl> createWriter(TypeId type, const TopicSpec& topic) = 0;
  virtual std::unique_ptr<ReaderImpl> createReader(TypeId type, const TopicSpec& topic) = 0;
};

}  // namespace rhid::dds::detail
