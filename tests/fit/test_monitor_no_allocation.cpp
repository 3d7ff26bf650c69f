// The monitor's per-sample path allocates nothing (constant memory per sensor). Known answer: zero
// calls of the global operator new during 100 000 add()s and 2000 update()s, counted by replacing it
// in this binary (the pattern of tests/heading/test_no_allocation.cpp).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "fit/inuse_monitor.hpp"

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_monitor_allocations{0};
}

void* operator new(std::size_t n) {
    g_monitor_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (std::stable_sort's temporary buffer uses them): left to the runtime, their
// memory would come from ASan's allocator and go back through the free() above.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    g_monitor_allocations.fetch_add(1, std::memory_order_relaxed);
    return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

TEST(InUseMonitorNoAllocation, AddAndUpdate) {
    using namespace magcal;
    InUseMonitor m(MonitorCalibration{});
    const long before = g_monitor_allocations.load();
    for (int k = 0; k < 100000; ++k) {
        const double a = 0.01 * k, b = 0.0037 * k;
        m.add(50.0 * Vec3(std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b)));
        if (k % 50 == 0) m.update(1.0);
    }
    EXPECT_EQ(g_monitor_allocations.load() - before, 0);
    EXPECT_NE(m.health(), MonitorHealth::unknown);
}
