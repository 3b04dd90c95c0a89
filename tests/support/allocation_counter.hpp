// Counts every heap allocation the calling thread makes while counting is on: replacement operator new (all
// forms) and C malloc / calloc / realloc, forwarding to glibc's __libc_* entry points (so nothing counts
// twice or recurses). The allocation proofs (tests/alloc, tests/bridge/bridge_io_alloc_test) use it; each
// first checks that the counter sees a known allocation, or a zero would prove nothing.
//
// It defines the global replacement functions: include it in exactly one translation unit of a test binary.
// Not with the sanitizers (they replace the allocator themselves).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

// The replacement operators below pair with malloc/free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace airec::test {

inline std::atomic<long> g_allocations{0};
// Per thread: a real-time path is proven on its own thread while helpers (a log writer, a fake device)
// may allocate on theirs.
inline thread_local bool t_counting_allocations = false;

inline void note_allocation() {
  if (t_counting_allocations) g_allocations.fetch_add(1, std::memory_order_relaxed);
}

// The allocations the calling thread made in f().
template <typename F>
long count_allocations_in(F&& f) {
  g_allocations = 0;
  t_counting_allocations = true;
  f();
  t_counting_allocations = false;
  return g_allocations.load();
}

// True if the counter sees a malloc and an operator new (call it before trusting a zero).
inline bool allocation_counter_works() {
  const long seen = count_allocations_in([] {
    void* p = std::malloc(64);
    void* q = ::operator new(4);  // a call, not a new-expression: the compiler may not elide it
    std::free(p);
    ::operator delete(q);
  });
  return seen == 2;
}

}  // namespace airec::test

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

void* operator new(std::size_t n) {
  airec::test::note_allocation();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  airec::test::note_allocation();
  return __libc_malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

extern "C" void* malloc(std::size_t n) {
  airec::test::note_allocation();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  airec::test::note_allocation();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  airec::test::note_allocation();
  return __libc_realloc(p, n);
}
