// The heap-allocation probe: a library the tests preload (LD_PRELOAD) into sim_world, the hub and
// robot_agent to count the heap allocations of their main loops (docs/processes.md, "Heap
// allocations in the loops"). It replaces glibc's allocation functions with ones that count the
// call on the calling thread, while that thread is armed, then forward to glibc's own
// (__libc_malloc and friends, which glibc exports for exactly this). A call made while the thread
// is inside a library's function that the process marked (rhid_alloc_probe_scope: a DDS vendor's,
// or Bullet's) is counted apart, as that library's allocation, not the project's. free() is not
// counted.
//
// The counters are thread-local with the initial-exec TLS model: a preloaded library gets static
// TLS, so reading them never calls into the dynamic linker (which may allocate).
#define _GNU_SOURCE
#include <errno.h>
#include <stddef.h>

extern void* __libc_malloc(size_t size);
extern void* __libc_calloc(size_t count, size_t size);
extern void* __libc_realloc(void* p, size_t size);
extern void __libc_free(void* p);
extern void* __libc_memalign(size_t alignment, size_t size);
extern void* __libc_valloc(size_t size);
extern void* __libc_pvalloc(size_t size);

#define TLS __thread __attribute__((tls_model("initial-exec")))
enum { kOwn = 0, kDds = 1, kPhysics = 2, kKinds = 3 };
static TLS int armed;
static TLS int depth[kKinds];  // of marked calls, by library (the project's entry unused)
static TLS unsigned long counts[kKinds];

static inline void count(void) {
  if (!armed) return;
  ++counts[depth[kDds] > 0 ? kDds : depth[kPhysics] > 0 ? kPhysics : kOwn];
}

void* malloc(size_t size) {
  count();
  return __libc_malloc(size);
}
void* calloc(size_t n, size_t size) {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, size_t size) {
  count();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
void* memalign(size_t alignment, size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
  count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
  count();
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(size_t size) {
  count();
  return __libc_valloc(size);
}
void* pvalloc(size_t size) {
  count();
  return __libc_pvalloc(size);
}

// The interface (rhid/common/alloc_probe.hpp finds these with dlsym).
// Arms (1) or disarms (0) the calling thread; arming restarts its counts from 0.
void rhid_alloc_probe_arm(int on) {
  armed = on != 0;
  if (armed)
    for (int k = 0; k < kKinds; ++k) counts[k] = 0;
}
// Entering (+1) or leaving (-1) a call into library 1 (a DDS vendor) or 2 (the physics engine);
// calls nest.
void rhid_alloc_probe_scope(int library, int delta) {
  if (library == kDds || library == kPhysics) depth[library] += delta;
}
// The calling thread's counts since it was last armed: the project's, in DDS, in physics.
void rhid_alloc_probe_counts(unsigned long* out) {
  for (int k = 0; k < kKinds; ++k) out[k] = counts[k];
}
