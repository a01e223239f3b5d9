// Status counters of writers and readers: what dead-peer and overload detection reads.
#pragma once

#include <cstdint>

namespace rhid::dds {

struct WriterStatus {
  int matched = 0;                      // readers currently matched
  std::uint64_t deadline_missed = 0;    // offered deadline missed, total over all instances
  std::uint64_t liveliness_lost = 0;    // this writer failed to assert liveliness within its lease
  std::uint64_t incompatible_qos = 0;   // readers found with incompatible QoS (a reader of another partition is none)
  int last_incompatible_policy = 0;     // DDS policy id of the last incompatibility (11 = reliability)
  std::uint64_t written = 0;            // successful writes
  std::uint64_t write_errors = 0;       // failed writes (e.g. reliable history full past max_blocking_time)
};

struct ReaderStatus {
  int matched = 0;                      // writers currently matched
  std::uint64_t deadline_missed = 0;    // requested deadline missed, total over all instances
  int alive_writers = 0;                // matched writers whose liveliness holds
  int not_alive_writers = 0;            // matched writers whose lease expired (dead or silent peers)
  std::uint64_t liveliness_changes = 0; // liveliness-changed events seen
  std::uint64_t samples_lost = 0;
  std::uint64_t incompatible_qos = 0;
  int last_incompatible_policy = 0;
  std::uint64_t taken = 0;              // valid samples handed to the application by take()
};

}  // namespace rhid::dds
