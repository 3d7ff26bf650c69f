// Acquisition on emulated buses (emulation register models behind the real lib/io drivers): lockstep
// deadlines on one grid, a sensor that disconnects is faulted and comes back by itself while the others
// keep their rate, idle chips when inactive, a bus that cannot be opened affects only its sensors, and a
// reconfiguration leaves unchanged buses running.
#include <gtest/gtest.h>
#include <poll.h>

#include <chrono>
#include <functional>
#include <map>
#include <set>

#include "core/acquisition.hpp"
#include "acquisition_helpers.hpp"
#include "emulated_platform.hpp"

using namespace magcald;
using magcald::test::acquired;
using magcald::test::drain_until;
using magcald::test::EmulatedRig;

namespace {

std::size_t count(const std::vector<AcqEvent>& ev, std::uint32_t id, AcqEventKind kind) {
    return static_cast<std::size_t>(std::count_if(ev.begin(), ev.end(), [&](const AcqEvent& e) { return e.sensor_id == id && e.kind == kind; }));
}

std::vector<std::int64_t> stamps(const std::vector<AcqEvent>& ev, std::uint32_t id) {
    std::vector<std::int64_t> out;
    for (const AcqEvent& e : ev)
        if (e.sensor_id == id && e.kind == AcqEventKind::sample) out.push_back(e.t_ns);
    return out;
}

// Whole periods missing between consecutive stamps.
std::uint64_t grid_gaps(const std::vector<std::int64_t>& t, std::int64_t period) {
    std::uint64_t gaps = 0;
    for (std::size_t k = 1; k < t.size(); ++k) gaps += static_cast<std::uint64_t>((t[k] - t[k - 1]) / period - 1);
    return gaps;
}

// The missed-deadline counter read before and after draining for a while: a miss is counted just before
// the next sample is pushed, so the gaps seen in the drained stamps lie between the two readings.
struct MissedBracket {
    std::uint64_t before = 0, after = 0;
};
MissedBracket bracket_missed(Acquisition& acq, SampleQueue& q, std::vector<AcqEvent>& ev, std::uint32_t id) {
    MissedBracket m;
    m.before = acq.health(id)->counters.missed_deadlines;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
    drain_until(q, ev, [&] { return std::chrono::steady_clock::now() >= end; });
    m.after = acq.health(id)->counters.missed_deadlines;
    return m;
}

}  // namespace

TEST(Acquisition, TwelveSensorsInLockstepOnOneGrid) {
    auto rig = EmulatedRig::paper_like(12);
    SampleQueue q;
    Acquisition acq(AcquisitionConfig{}, rig->factory, q);
    acq.set_active(true);
    acq.configure(acquired(rig->sensors));
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] {
        for (std::uint32_t id = 100; id < 112; ++id)
            if (count(ev, id, AcqEventKind::sample) < 60) return false;
        return true;
    });
    acq.stop();
    const std::int64_t period = 20'000'000;   // 50 Hz
    std::set<std::int64_t> first = {};
    for (std::uint32_t id = 100; id < 112; ++id) {
        auto t = stamps(ev, id);
        ASSERT_GE(t.size(), 60u) << "sensor " << id;
        auto h = acq.health(id);   // stopped workers forget their sensors
        EXPECT_FALSE(h.has_value());
        // Known answer: every stamp is on the 50 Hz grid, strictly increasing by whole periods.
        for (std::size_t k = 1; k < t.size(); ++k) {
            EXPECT_EQ((t[k] - t[0]) % period, 0) << "sensor " << id;
            EXPECT_GT(t[k], t[k - 1]);
        }
        if (id == 100) first.insert(t.begin(), t.end());
        // Lockstep: sensors share their stamps (a cycle reads all twelve at one deadline).
        std::size_t shared = 0;
        for (auto x : t) shared += first.count(x);
        EXPECT_GT(shared, t.size() * 8 / 10) << "sensor " << id;
        for (const AcqEvent& e : ev)
            if (e.sensor_id == id && e.kind == AcqEventKind::sample) {
                // Raw field of the emulated platform: |raw| within the plausible 20..120 µT.
                EXPECT_GT(e.raw_uT.norm(), 20.0);
                EXPECT_LT(e.raw_uT.norm(), 120.0);
            }
    }
    EXPECT_EQ(q.dropped(), 0u);
}

TEST(Acquisition, DisconnectedSensorIsFaultedAndRecoversWhileOthersKeepTheirRate) {
    auto rig = EmulatedRig::paper_like(6);
    SampleQueue q;
    AcquisitionConfig cfg;
    cfg.retry_initial_s = 0.05;
    cfg.retry_max_s = 0.4;
    Acquisition acq(cfg, rig->factory, q);
    acq.set_active(true);
    acq.configure(acquired(rig->sensors));
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] { return count(ev, 100, AcqEventKind::sample) >= 20; });
    // s02 stops acknowledging from now + 0.3 s until now + 1.5 s (emulated platform time).
    const double now = rig->hardware->now_s();
    magcal::emu::SensorFaults f;
    f.disconnect_after_s = now + 0.3;
    f.reconnect_after_s = now + 1.5;
    rig->set_faults("s02", f);
    drain_until(q, ev, [&] { return count(ev, 102, AcqEventKind::recovered) >= 1 && count(ev, 102, AcqEventKind::sample) > 0 &&
                                    stamps(ev, 102).back() > stamps(ev, 100).back() - 100'000'000; });
    auto h2 = acq.health(102);
    const MissedBracket missed0 = bracket_missed(acq, q, ev, 100);
    auto h0 = acq.health(100);
    acq.stop();
    ASSERT_TRUE(h2 && h0);
    ASSERT_EQ(count(ev, 102, AcqEventKind::faulted), 1u);
    ASSERT_EQ(count(ev, 102, AcqEventKind::recovered), 1u);
    EXPECT_EQ(h2->counters.faults, 1u);
    EXPECT_EQ(h2->counters.recoveries, 1u);
    EXPECT_GE(h2->counters.no_ack, 3u);   // fault_after_errors reads, then the failed re-initialisations
    EXPECT_EQ(h2->counters.timeouts, 0u);   // the driver counted NACKs, nothing else
    EXPECT_FALSE(h2->faulted);
    EXPECT_EQ(h0->counters.faults, 0u);
    EXPECT_EQ(h0->counters.errors, 0u);

    // While s02 was faulted, the others kept their 50 Hz grid: every gap in their stamps is explained by
    // the missed-deadline counter (here: none expected on an idle machine, but the counter must tell the truth).
    std::int64_t t_fault = 0, t_back = 0;
    for (const AcqEvent& e : ev)
        if (e.sensor_id == 102 && e.kind == AcqEventKind::faulted) t_fault = e.t_ns;
        else if (e.sensor_id == 102 && e.kind == AcqEventKind::recovered) t_back = e.t_ns;
    ASSERT_GT(t_back, t_fault);
    const std::uint64_t gaps0 = grid_gaps(stamps(ev, 100), 20'000'000);
    EXPECT_GE(gaps0, missed0.before);
    EXPECT_LE(gaps0, missed0.after);
    for (std::uint32_t id : {100u, 101u, 103u, 104u, 105u}) {
        auto t = stamps(ev, id);
        std::int64_t during = 0;
        for (std::size_t k = 1; k < t.size(); ++k) during += t[k] > t_fault && t[k] < t_back;
        // Known answer: the others sampled throughout the fault (about 50 per second of it).
        const double fault_s = (t_back - t_fault) * 1e-9;
        EXPECT_GE(during, static_cast<std::int64_t>(fault_s * 50 * 0.5)) << "sensor " << id << " stalled during the fault";
    }
}

TEST(Acquisition, InactiveChipsIdleUnlessAlwaysOn) {
    auto rig = EmulatedRig::paper_like(3);
    rig->sensors[2].always_on = true;
    SampleQueue q;
    Acquisition acq(AcquisitionConfig{}, rig->factory, q);
    acq.configure(acquired(rig->sensors));   // inactive from the start
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] { return count(ev, 102, AcqEventKind::sample) >= 10; });
    EXPECT_EQ(count(ev, 100, AcqEventKind::sample), 0u);
    EXPECT_EQ(count(ev, 101, AcqEventKind::sample), 0u);
    auto mode = [&](const char* n) { return rig->mode_of(n); };
    drain_until(q, ev, [&] { return acq.health(100) && acq.health(101) && !acq.health(100)->measuring && mode("s00") == 2; }, 5);
    EXPECT_EQ(mode("s00"), 2);   // MR = idle
    EXPECT_EQ(mode("s01"), 2);
    EXPECT_EQ(mode("s02"), 0);   // continuous: always_on
    acq.set_active(true);
    drain_until(q, ev, [&] { return count(ev, 100, AcqEventKind::sample) >= 10; });
    EXPECT_GE(count(ev, 100, AcqEventKind::sample), 10u);
    EXPECT_EQ(mode("s00"), 0);
    acq.set_active(false);
    drain_until(q, ev, [&] { return mode("s00") == 2; }, 5);
    EXPECT_EQ(mode("s00"), 2);
}

TEST(Acquisition, ABusThatCannotBeOpenedFaultsOnlyItsSensors) {
    auto rig = EmulatedRig::paper_like(2);
    auto sensors = rig->sensors;
    SensorConfig other = sensors[0];
    other.name = "x00";
    other.device = "/dev/i2c-7";   // not emulated: the factory says no_device
    sensors.push_back(other);
    SampleQueue q;
    AcquisitionConfig cfg;
    cfg.retry_initial_s = 0.05;
    cfg.retry_max_s = 0.2;
    Acquisition acq(cfg, rig->factory, q);
    acq.set_active(true);
    acq.configure(acquired(sensors));
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] {
        auto h = acq.health(102);
        return count(ev, 100, AcqEventKind::sample) >= 25 && count(ev, 101, AcqEventKind::sample) >= 25 &&
               count(ev, 102, AcqEventKind::faulted) >= 1 && h && h->counters.errors >= 2;
    });
    auto hx = acq.health(102);
    ASSERT_TRUE(hx);
    EXPECT_TRUE(hx->faulted);
    EXPECT_EQ(count(ev, 102, AcqEventKind::faulted), 1u);   // reported once, retried quietly
    EXPECT_GE(hx->counters.errors, 2u);                       // and retried
    EXPECT_NE(hx->last_error.find("/dev/i2c-7"), std::string::npos) << hx->last_error;
    EXPECT_EQ(acq.devices(), (std::vector<std::string>{"/dev/i2c-1", "/dev/i2c-7"}));
}

TEST(Acquisition, ReconfigureKeepsUnchangedSensorsRunning) {
    auto rig = EmulatedRig::paper_like(3);
    SampleQueue q;
    Acquisition acq(AcquisitionConfig{}, rig->factory, q);
    acq.set_active(true);
    auto list = acquired(rig->sensors);
    list.pop_back();   // s02 comes later
    acq.configure(list);
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] { return count(ev, 100, AcqEventKind::sample) >= 10; });
    acq.configure(list);   // the same sensors: nothing happens
    // s01 changes its rate, s02 is added: s00 on the same bus must not notice.
    list[1].config.rate_hz = 20;
    list.push_back(acquired(rig->sensors)[2]);
    acq.configure(list);
    const std::size_t before = count(ev, 101, AcqEventKind::sample) + 1;   // at most one old-rate sample may still come
    drain_until(q, ev, [&] { return count(ev, 101, AcqEventKind::sample) >= before + 8 && count(ev, 102, AcqEventKind::sample) >= 10; });
    const MissedBracket missed = bracket_missed(acq, q, ev, 100);
    acq.stop();
    EXPECT_EQ(rig->factory->opens, 1);   // the bus was never reopened
    // Known answer: s00's stamps stay on its 50 Hz grid without a gap the missed-deadline counter does
    // not explain, across the reconfiguration.
    // (A deadline counted as missed may still deliver its sample late, on its grid stamp, so the counter
    // bounds the gaps from above only.)
    const std::uint64_t gaps = grid_gaps(stamps(ev, 100), 20'000'000);
    EXPECT_LE(gaps, missed.after);
    EXPECT_LE(gaps, 5u);   // and there are (almost) none
    // s01 now on the 20 Hz grid (its last stamps), s02 running.
    auto t1 = stamps(ev, 101);
    ASSERT_GE(t1.size(), before + 8);
    for (std::size_t k = before + 1; k < t1.size(); ++k) EXPECT_EQ((t1[k] - t1[k - 1]) % 50'000'000, 0);
}
