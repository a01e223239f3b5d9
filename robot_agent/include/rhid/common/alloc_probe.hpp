#pragma once
// The processes' side of the heap-allocation probe (tools/alloc_probe, preloaded by the tests):
// a process arms its loop thread after a warm-up, the DDS backends mark their calls into the
// vendor libraries and sim_world its calls into Bullet, and at the end the process reports what
// the thread allocated, its own and each library's apart (docs/processes.md, "Heap allocations
// in the loops"). Without the probe
// preloaded, every function here does nothing (one test of a null pointer).
//
// resolve() looks the probe up (dlsym, which may allocate): call it once at start-up, before
// the loop; the others use what it found.

#include <dlfcn.h>

namespace rhid::alloc_probe {

struct Api {
  void (*arm)(int) = nullptr;
  void (*scope)(int, int) = nullptr;
  void (*counts)(unsigned long*) = nullptr;
};

inline Api& api() {
  static Api a;
  return a;
}

// True when the probe is preloaded.
inline bool resolve() {
  Api& a = api();
  a.arm = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "rhid_alloc_probe_arm"));
  a.scope = reinterpret_cast<void (*)(int, int)>(dlsym(RTLD_DEFAULT, "rhid_alloc_probe_scope"));
  a.counts = reinterpret_cast<void (*)(unsigned long*)>(dlsym(RTLD_DEFAULT, "rhid_alloc_probe_counts"));
  if (!a.arm || !a.scope || !a.counts) a = Api{};
  return a.arm != nullptr;
}
inline bool available() { return api().arm != nullptr; }

// Counts the calling thread's allocations from now on (from 0), or stops counting.
inline void arm(bool on) {
  if (api().arm) api().arm(on ? 1 : 0);
}

struct Counts {
  unsigned long own = 0;      // made by the project's code (and the C++ and C runtimes on its behalf)
  unsigned long dds = 0;      // made inside a DDS vendor's call
  unsigned long physics = 0;  // made inside Bullet's
};
// The calling thread's counts since it was armed.
inline Counts counts() {
  Counts c;
  if (api().counts) {
    unsigned long k[3] = {0, 0, 0};
    api().counts(k);
    c = {k[0], k[1], k[2]};
  }
  return c;
}

enum class Library { kDds = 1, kPhysics = 2 };

// Marks a call into a library: allocations inside it count as that library's.
template <Library L>
class In {
 public:
  In() {
    if (api().scope) api().scope(static_cast<int>(L), 1);
  }
  ~In() {
    if (api().scope) api().scope(static_cast<int>(L), -1);
  }
  In(const In&) = delete;
  In& operator=(const In&) = delete;
};
using InVendor = In<Library::kDds>;     // a DDS vendor's call
using InPhysics = In<Library::kPhysics>;  // Bullet's

}  // namespace rhid::alloc_probe
