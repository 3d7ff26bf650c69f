// The per-sample path allocates nothing once warmed up (no allocation per sample). Known answer:
// zero calls of the global operator new during 1000 estimates, counted by replacing it in this binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "array_sim.hpp"
#include "heading/consistency.hpp"

// GCC 12 inlines the replaced operators into std::allocator and then warns that malloc'd memory is freed
// by free() "from a mismatched allocation function": a known false positive for replacement operators.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (std::stable_sort's temporary buffer uses them): left to the runtime, their
// memory would come from ASan's allocator and go back through the free() above.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

using namespace magcal;
using namespace magcal::test;

TEST(NoAllocation, ArrayEstimateAfterTheFirstCall) {
    std::vector<FittedSensor> fits;
    const auto truths = screw_array();
    for (std::size_t i = 0; i < truths.size(); ++i) fits.push_back(fit_sensor(truths[i], 700 + i));
    auto sensors = array_sensors(fits, paper_mountings());
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kFieldNed));
    const auto turn = level_turn(truths, 1000, 36.0, 5);
    std::vector<std::vector<SensorReading>> r;
    for (const auto& f : turn) r.push_back(readings(sensors, f));
    const Vec3 g(0.1, -0.2, 9.8);
    ArrayHeading out;
    est.estimate(r[0], &g, out);   // sizes out.sensors once
    const long before = g_allocations.load();
    double sum = 0;
    for (const auto& x : r) {
        est.estimate(x, &g, out);
        sum += out.magnetic_deg;
    }
    EXPECT_EQ(g_allocations.load() - before, 0);
    EXPECT_TRUE(std::isfinite(sum));
}

TEST(NoAllocation, ConsistencyUpdate) {
    // Known answer: zero calls of operator new in 1000 cycles of twelve sensors (fixed capacity, std::array).
    ConsistencyMonitor mon(12);
    std::vector<ConsistencyInput> in(12);
    for (std::size_t i = 0; i < in.size(); ++i) {
        in[i].field_platform_uT = Vec3(16.5 + 0.01 * i, 4.0, 52.9);
        in[i].covariance_platform = 0.16 * Mat3::Identity();
        in[i].valid = true;
    }
    in[5].field_platform_uT.x() += 20;
    const long before = g_allocations.load();
    for (int k = 0; k < 1000; ++k) mon.update(in, 0.1);
    EXPECT_EQ(g_allocations.load() - before, 0);
    EXPECT_TRUE(mon.result().inconsistent(5));
}
