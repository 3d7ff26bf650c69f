// The sample path from the bus workers to the stream's batches: no allocation per sample once warmed up,
// one wake-up of the loop per acquisition cycle, whole cycles only.
//
// What is counted: every call of the global operator new (and so of every std container and string) made
// by the test's own thread (the loop thread: poll, Service::process(ProcessResult&) with a stream claimed
// and the batches it returns). Not counted: the bus workers and the emulated chips (other threads, and
// their hand-over allocates nothing either: a fixed ring), nor sd-bus's message building, which this
// binary does not link (the D-Bus adaptor only copies the batch into its reused signal buffer).
#include <gtest/gtest.h>
#include <poll.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <new>

#include "service_fixture.hpp"
#include "temp_dir.hpp"

// GCC 12 inlines the replaced operators into std::allocator and then warns that malloc'd memory is freed
// by free() "from a mismatched allocation function": a known false positive for replacement operators.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<long> g_sample_path_allocations{0};
thread_local bool t_sample_path_counting = false;   // only the loop thread, only inside the measured window
}  // namespace

void* operator new(std::size_t n) {
    if (t_sample_path_counting) g_sample_path_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (std::stable_sort's temporary buffer uses them): left to the runtime, their
// memory would come from ASan's allocator and go back through the free() above.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
    if (t_sample_path_counting) g_sample_path_allocations.fetch_add(1, std::memory_order_relaxed);
    return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }

namespace magcald::test {
namespace {

struct SamplePathCounts {
    long allocations = 0;
    std::size_t wakeups = 0;                    // polls that found the queue readable
    std::map<std::int64_t, std::size_t> cycles;   // stamp -> entries streamed
};

// Runs the loop (poll on wake_fd, process into one reused result) until `batches` batches came out;
// counts allocations when `count`.
void run_sample_path(Service& s, ProcessResult& r, std::size_t batches, bool count, SamplePathCounts& c) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);   // safety net only
    std::size_t seen = 0;
    while (seen < batches && std::chrono::steady_clock::now() < end) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        const bool woke = ::poll(&p, 1, 100) > 0;
        const long before = g_sample_path_allocations.load();
        t_sample_path_counting = count;
        s.process(r);
        t_sample_path_counting = false;
        c.allocations += g_sample_path_allocations.load() - before;
        c.wakeups += woke;
        for (const SampleBatch& b : r.batches) c.cycles[b.t_ns] += b.entries.size();
        seen += r.batches.size();
    }
}

TEST(SamplePath, NoAllocationPerStreamedCycleAfterWarmUp) {
    // Known answer: zero calls of operator new on the loop thread over 100 streamed 12-sensor cycles
    // (the emulated paper platform, calibrated sensors, so the array heading, its disturbance test and
    // the run-time consistency check run on every cycle).
    auto rig = EmulatedRig::paper_like(12);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    // Each sensor its own bias (the rig's), so the run-time consistency check finds them all ok and no
    // Health changes during the measurement (a change, like a State change, names the sensor in
    // changed_sensors: that allocates, once per change, not per sample).
    const auto& emulated = rig->emulation.buses[0].sensors;
    for (std::size_t i = 0; i < rig->sensors.size(); ++i) {
        magcal::Calibration cal = plausible_calibration(kHm);
        cal.bias_uT = emulated[i].b_uT;
        ASSERT_TRUE(s.import_calibration(rig->sensors[i].name, cal, "test", true));
    }
    ASSERT_TRUE(s.claim_stream(":1.5"));
    ProcessResult r;
    SamplePathCounts warm, measured;
    run_sample_path(s, r, 50, false, warm);   // buffers grow to their size
    ASSERT_GE(warm.cycles.size(), 50u);
    run_sample_path(s, r, 100, true, measured);
    EXPECT_GE(measured.cycles.size(), 100u);
    EXPECT_EQ(measured.allocations, 0) << "operator new calls on the loop thread over " << measured.cycles.size() << " cycles";
    for (const SensorView& v : s.sensors()) EXPECT_EQ(v.health, HealthState::ok) << v.name << ": the consistency check ran on every cycle";
    std::size_t entries = 0;
    for (const auto& [t, n] : measured.cycles) entries += n;
    EXPECT_GE(entries, 12 * measured.cycles.size() * 9 / 10) << "whole cycles of 12 entries (a missed deadline removes one)";
    s.stop();
}

TEST(SamplePath, OneWakeUpOfTheLoopPerCycle) {
    // Known answer: a bus worker hands a whole pass (12 samples and its watermark) over at once, so the
    // loop wakes once per 20 ms cycle, not per sample: at most 1.1 wake-ups per cycle (a fault event or a
    // pass that straddles a poll adds one), and every cycle comes out whole (12 entries, one batch).
    auto rig = EmulatedRig::paper_like(12);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream(":1.5"));
    ProcessResult r;
    SamplePathCounts warm, c;
    run_sample_path(s, r, 10, false, warm);
    run_sample_path(s, r, 100, false, c);
    ASSERT_GE(c.cycles.size(), 100u);
    EXPECT_LE(static_cast<double>(c.wakeups), 1.1 * static_cast<double>(c.cycles.size()) + 2);
    std::size_t whole = 0;
    for (const auto& [t, n] : c.cycles) whole += n == 12;
    EXPECT_GE(whole, c.cycles.size() * 9 / 10);
    s.stop();
}

TEST(SamplePath, TheCounterSeesTheAllocationsOfANewResultPerCall) {
    // Known answer: the by-value process() builds a new ProcessResult (its batch vector, each batch's
    // entries) every call, so the same count over streamed cycles is above zero: the counter can fail.
    auto rig = EmulatedRig::paper_like(3);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream(":1.5"));
    long allocations = 0;
    std::size_t batches = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (batches < 20 && std::chrono::steady_clock::now() < end) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 100);
        const long before = g_sample_path_allocations.load();
        t_sample_path_counting = true;
        const std::size_t n = s.process().batches.size();
        t_sample_path_counting = false;
        if (n > 0) allocations += g_sample_path_allocations.load() - before, batches += n;
    }
    EXPECT_GE(batches, 20u);
    EXPECT_GT(allocations, 0);
    s.stop();
}

TEST(SamplePath, UnclaimedSamplesWakeTheLoopAtMostEveryLazyPeriod) {
    // Known answer: always_on sensors with no stream and no sweep read 50 cycles a second, but wake the
    // loop at most every SampleQueue::kLazyWakeNs (100 ms): ≤ 10 wake-ups a second, plus a few for the
    // start; their values stay fresh (the last sample is younger than its staleness limit, 1 s).
    auto rig = EmulatedRig::paper_like(3);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    for (SensorConfig& sc : c.sensors) sc.always_on = true;
    Service s(c, rig_options(*rig));
    s.start();
    ProcessResult r;
    SamplePathCounts warm, counted;
    const auto run_for = [&](double seconds, SamplePathCounts& k) {
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        while (std::chrono::steady_clock::now() < end) {
            pollfd p{s.wake_fd(), POLLIN, 0};
            k.wakeups += ::poll(&p, 1, 20) > 0;
            s.process(r);
        }
    };
    run_for(0.5, warm);
    const std::uint64_t samples_before = s.sensor("s00")->counters.samples;
    run_for(2.0, counted);
    EXPECT_GE(s.sensor("s00")->counters.samples - samples_before, 80u) << "the chip reads at 50 Hz";
    EXPECT_LE(counted.wakeups, 2 * 10 + 3u);
    EXPECT_TRUE(std::isfinite(s.sensor("s00")->raw_sensor_uT.norm()));
    s.stop();
}

}  // namespace
}  // namespace magcald::test
