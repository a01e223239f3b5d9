#pragma once
// Checks of a process's result file for the heap allocations of its loop (process::
// LoopAllocations), counted when the test preloaded the allocation probe (tools/alloc_probe).

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "read_files.hpp"

namespace rhid::test {

// LD_PRELOAD with the allocation probe added in front of what the test's environment has.
inline std::string preloadWithProbe(const char* probe) {
  const char* existing = std::getenv("LD_PRELOAD");
  return existing && *existing ? std::string(probe) + ":" + existing : std::string(probe);
}

// The loop made no heap allocation of its own once warm, over at least min_iterations (the DDS
// vendor's and Bullet's are reported, not judged); prints what was counted.
inline void expectNoLoopAllocations(const std::filesystem::path& result_file, const std::string& tag,
                                    long min_iterations) {
  const nlohmann::json r = readJsonOrNull(result_file);
  ASSERT_TRUE(r.is_object() && r.contains("loop_heap_allocations")) << result_file << ": " << r.dump();
  const nlohmann::json& a = r["loop_heap_allocations"];
  ASSERT_TRUE(a.value("measured", false)) << result_file << ": " << a.dump();
  const long n = a.value("iterations", 0L);
  EXPECT_GE(n, min_iterations) << result_file << ": " << a.dump();
  EXPECT_EQ(a.value("own", 1UL), 0U) << result_file << ": the loop allocated: " << a.dump();
  const std::string physics =
      a.contains("in_physics") ? ", " + std::to_string(a["in_physics"].get<unsigned long>()) + " in Bullet" : "";
  std::printf("[%s] %s: %ld iterations from %ld: %lu own heap allocations, %.2f per iteration in DDS%s\n", tag.c_str(),
              result_file.filename().c_str(), n, a.value("from", -1L), a.value("own", 0UL),
              n > 0 ? a.value("in_dds", 0.0) / static_cast<double>(n) : 0.0, physics.c_str());
}

}  // namespace rhid::test
