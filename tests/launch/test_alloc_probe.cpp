// The heap-allocation probe (tools/alloc_probe) and its client (rhid/common/alloc_probe.hpp,
// process::LoopAllocations). ctest runs the "Preloaded" cases with the probe in LD_PRELOAD and
// the "Absent" ones without it.

#include <cstdlib>
#include <thread>

#include <gtest/gtest.h>

#include "rhid/common/alloc_probe.hpp"
#include "rhid/common/process.hpp"

namespace rhid {
namespace {

// An allocation the compiler cannot leave out.
void allocate(std::size_t n = 64) {
  void* volatile p = std::malloc(n);
  std::free(p);
}

TEST(Preloaded, CountsTheArmedThreadsAllocationsByLibrary) {
  ASSERT_TRUE(alloc_probe::resolve()) << "run with the probe in LD_PRELOAD";
  allocate();  // not armed: not counted
  alloc_probe::arm(true);
  allocate();
  {
    int* volatile q = new int(3);  // operator new goes through malloc
    delete q;
  }
  {
    alloc_probe::InVendor dds;
    allocate();
    {
      alloc_probe::InVendor nested;
      allocate();
    }
    allocate();
  }
  {
    alloc_probe::InPhysics physics;
    allocate();
  }
  allocate();
  const alloc_probe::Counts c = alloc_probe::counts();
  alloc_probe::arm(false);
  allocate();
  EXPECT_EQ(c.own, 3U);
  EXPECT_EQ(c.dds, 3U);
  EXPECT_EQ(c.physics, 1U);
  const alloc_probe::Counts after = alloc_probe::counts();
  EXPECT_EQ(after.own, 3U) << "a disarmed thread counts nothing";
}

TEST(Preloaded, EveryAllocationFunctionIsCounted) {
  ASSERT_TRUE(alloc_probe::resolve());
  alloc_probe::arm(true);
  void* volatile a = std::calloc(4, 16);
  void* volatile b = std::realloc(nullptr, 32);
  b = std::realloc(b, 4096);
  void* volatile c = std::aligned_alloc(64, 128);
  void* d = nullptr;
  ASSERT_EQ(posix_memalign(&d, 64, 100), 0);
  const alloc_probe::Counts n = alloc_probe::counts();
  alloc_probe::arm(false);
  std::free(a);
  std::free(b);
  std::free(c);
  std::free(d);
  EXPECT_EQ(n.own, 5U);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(d) % 64, 0U);
}

TEST(Preloaded, OtherThreadsAreNotCounted) {
  ASSERT_TRUE(alloc_probe::resolve());
  alloc_probe::arm(true);
  std::thread t([] {
    for (int i = 0; i < 1000; ++i) allocate();
  });
  t.join();
  const unsigned long here = alloc_probe::counts().own;
  alloc_probe::arm(false);
  // Creating the thread allocates a little on this one; the other thread's 1000 are not here.
  EXPECT_LT(here, 10U);
}

TEST(Preloaded, LoopAllocationsReportsTheArmedIterations) {
  process::LoopAllocations loop;
  for (long i = 0; i < 10; ++i) {
    if (i >= 4) loop.begin(i);
    if (i == 6) allocate();
  }
  loop.end(10);
  const nlohmann::json j = loop.json(true);
  EXPECT_EQ(j.value("measured", false), true) << j.dump();
  EXPECT_EQ(j.value("from", -1L), 4) << j.dump();
  EXPECT_EQ(j.value("iterations", -1L), 6) << j.dump();
  EXPECT_EQ(j.value("own", 99UL), 1U) << j.dump();
  EXPECT_EQ(j.value("in_dds", 99UL), 0U) << j.dump();
  EXPECT_EQ(j.value("in_physics", 99UL), 0U) << j.dump();
}

TEST(Preloaded, ALoopThatNeverWarmedUpSaysSo) {
  process::LoopAllocations loop;
  EXPECT_FALSE(loop.begun());
  loop.end(3);
  EXPECT_EQ(loop.json(), (nlohmann::json{{"measured", false}, {"why", "the loop did not get past its warm-up"}}));
}

TEST(Absent, NothingIsCountedAndTheReportSaysSo) {
  ASSERT_EQ(std::getenv("LD_PRELOAD"), nullptr);
  EXPECT_FALSE(alloc_probe::resolve());
  alloc_probe::arm(true);  // no-ops
  { alloc_probe::InVendor dds; allocate(); }
  EXPECT_EQ(alloc_probe::counts().own, 0U);
  process::LoopAllocations loop;
  loop.begin(0);
  allocate();
  loop.end(5);
  EXPECT_EQ(loop.json(), (nlohmann::json{{"measured", false}, {"why", "the allocation probe is not preloaded"}}));
}

}  // namespace
}  // namespace rhid
