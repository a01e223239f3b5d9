// Per-type support for the Cyclone backend; the table is generated from the IDL
// (cyclone_convert.cpp, by tools/rhid_idl_gen.py).
#pragma once

#include <cstddef>
#include <memory>

#include <dds/dds.h>

#include "rhid/dds/messages.hpp"

namespace rhid::dds::cyclone {

// One idlc C sample owned by a writer, with inline storage for its sequences.
class SampleBuffer {
 public:
  virtual ~SampleBuffer() = default;
  // Fills the C sample from a neutral message and returns it.
  virtual const void* fromNeutral(const void* message) = 0;
};

// Samples a reader takes into (instead of Cyclone's loans), each sequence with its buffer at its
// bound: a take then deserializes without allocating.
class ReadSamples {
 public:
  virtual ~ReadSamples() = default;
  virtual void* sample(std::size_t k) = 0;
};

struct TypeSupport {
  const dds_topic_descriptor_t* descriptor;
  std::unique_ptr<SampleBuffer> (*makeBuffer)();
  std::unique_ptr<ReadSamples> (*makeReadSamples)(std::size_t n);
  void (*toNeutral)(const void* sample, void* message);
};

const TypeSupport& typeSupport(TypeId id);

}  // namespace rhid::dds::cyclone
