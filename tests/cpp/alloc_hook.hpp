// Counting allocation hook: include in exactly one translation unit of a program. Every global
// operator new then counts in aofc_test::allocations().
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace aofc_test {
inline std::atomic<long> g_allocations{0};
inline long allocations() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace aofc_test

// Not inlined, like the deletes: GCC 12 at -O3 would otherwise see malloc's pointer reach the
// sized operator delete (-Wmismatched-new-delete), although the pair is this file's own.
[[gnu::noinline]] void* operator new(std::size_t n) {
    aofc_test::g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new[](std::size_t n) { return operator new(n); }
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
