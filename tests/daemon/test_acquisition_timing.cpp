// Acquisition timing: watermarks that let the loop publish a cycle as soon as it is whole, samples
// stamped with the cycle they were read in, and missed deadlines split into the machine's (late
// wake-ups) and the daemon's own (a pass that overran). A bus that stalls on some transfers stands in
// for the daemon overrunning its period.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <thread>

#include "core/acquisition.hpp"
#include "acquisition_helpers.hpp"
#include "emulated_platform.hpp"
#include "sample_period.hpp"

using namespace magcald;
using magcald::test::drain_for;
using magcald::test::EmulatedRig;
using magcald::test::realtime_permitted;
using magcald::test::RunningAcquisition;

namespace {

using magcald::test::kPeriod;

// Every `every`-th data read (a write_read) sleeps `stall` before it answers.
class StallingBus final : public magcal::io::I2cBus {
public:
    StallingBus(std::shared_ptr<magcal::io::I2cBus> inner, int every, std::chrono::milliseconds stall, std::atomic<int>& stalls)
        : inner_(std::move(inner)), every_(every), stall_(stall), stalls_(stalls) {}
    magcal::io::I2cError write(std::uint8_t a, std::span<const std::uint8_t> b) override { return inner_->write(a, b); }
    magcal::io::I2cError read(std::uint8_t a, std::span<std::uint8_t> o) override { return inner_->read(a, o); }
    magcal::io::I2cError write_read(std::uint8_t a, std::span<const std::uint8_t> w, std::span<std::uint8_t> r) override {
        if (r.size() == 6 && ++reads_ % every_ == 0) {   // a data burst
            std::this_thread::sleep_for(stall_);
            ++stalls_;
        }
        return inner_->write_read(a, w, r);
    }
    std::string describe() const override { return inner_->describe(); }

private:
    std::shared_ptr<magcal::io::I2cBus> inner_;
    int every_;
    std::chrono::milliseconds stall_;
    std::atomic<int>& stalls_;
    int reads_ = 0;
};

class StallingFactory final : public BusFactory {
public:
    StallingFactory(std::shared_ptr<BusFactory> inner, int every, std::chrono::milliseconds stall)
        : inner_(std::move(inner)), every_(every), stall_(stall) {}
    magcal::Result<std::shared_ptr<magcal::io::I2cBus>> open(const std::string& device) override {
        auto bus = inner_->open(device);
        if (!bus) return bus.error();
        return std::shared_ptr<magcal::io::I2cBus>(std::make_shared<StallingBus>(bus.value(), every_, stall_, stalls));
    }
    std::atomic<int> stalls{0};

private:
    std::shared_ptr<BusFactory> inner_;
    int every_;
    std::chrono::milliseconds stall_;
};

}  // namespace

TEST(AcquisitionTiming, EveryWatermarkFollowsAllEarlierStampsOfItsBus) {
    auto rig = EmulatedRig::paper_like(12);
    RunningAcquisition run(AcquisitionConfig{}, rig->factory, rig->sensors);
    std::vector<AcqEvent> ev;
    drain_for(run.queue, ev, 1.0);
    Acquisition& acq = run.acq;
    acq.stop();
    // Known answer: one bus, so each watermark W promises that no sample after it is stamped before W,
    // and it comes after the samples of the pass before it (stamped before W).
    std::int64_t watermark = 0;
    std::size_t watermarks = 0, samples = 0;
    for (const AcqEvent& e : ev) {
        if (e.kind == AcqEventKind::watermark) {
            EXPECT_GE(e.t_ns, watermark) << "watermarks go forward";
            watermark = e.t_ns;
            ++watermarks;
        } else if (e.kind == AcqEventKind::sample) {
            EXPECT_GE(e.t_ns, watermark) << "a sample stamped before a watermark already queued";
            ++samples;
        }
    }
    EXPECT_GE(samples, 12u * 40);        // about 50 cycles of twelve in one second
    EXPECT_GE(watermarks, 40u);          // one per pass
    std::vector<std::uint32_t> ids;
    acq.bus_ids(ids);
    EXPECT_TRUE(ids.empty());            // stopped: no running bus worker
}

TEST(AcquisitionTiming, APassThatOverrunsIsTheDaemonsMissAndLateReadsCarryTheirCycle) {
    auto rig = EmulatedRig::paper_like(2);
    auto stalling = std::make_shared<StallingFactory>(rig->factory, 10, std::chrono::milliseconds(45));
    RunningAcquisition run(AcquisitionConfig{}, stalling, rig->sensors);
    Acquisition& acq = run.acq;
    std::vector<AcqEvent> ev;
    drain_for(run.queue, ev, 2.0);
    const SensorHealth h0 = *acq.health(100), h1 = *acq.health(101);
    acq.stop();
    const int stalls = stalling->stalls.load();
    ASSERT_GE(stalls, 5);
    // A 45 ms stall in a 20 ms period ends after the next deadline, so the worker does not sleep: the
    // deadline it skips is the daemon's (missed - late_wakeups), never blamed on the kernel. Each stall
    // skips at least one deadline of both sensors (they are read in the same pass).
    for (const SensorHealth& h : {h0, h1}) {
        EXPECT_LE(h.counters.late_wakeups, h.counters.missed_deadlines);
        EXPECT_GE(h.counters.missed_deadlines - h.counters.late_wakeups, static_cast<std::uint64_t>(stalls - 1));
        EXPECT_FALSE(h.faulted);
    }
    // Stamps: on the 50 Hz grid, never after the read, and a read that waited behind a stall is stamped
    // with the cycle it was read in (lag below a period), not with the deadline it waited for. Only the
    // read that contains a stall lags by more (known answer: at most one per stall).
    std::int64_t first = -1;
    int long_lags = 0;
    for (const AcqEvent& e : ev) {
        if (e.kind != AcqEventKind::sample) continue;
        if (first < 0) first = e.t_ns;
        EXPECT_EQ((e.t_ns - first) % kPeriod, 0);
        EXPECT_LE(e.t_ns, e.read_ns);
        long_lags += e.read_ns - e.t_ns >= kPeriod;
    }
    EXPECT_LE(long_lags, stalls + 2);   // +2: the machine may preempt a read at the edges
}

TEST(AcquisitionTiming, WorkersRunRealTimeWhenTheSystemAllowsIt) {
    auto rig = EmulatedRig::paper_like(1);
    const bool permitted = realtime_permitted();
    for (int priority : {0, 10}) {
        AcquisitionConfig cfg;
        cfg.realtime_priority = priority;
        RunningAcquisition run(cfg, rig->factory, rig->sensors);
        std::vector<AcqEvent> ev;
        drain_for(run.queue, ev, 0.3);
        auto h = run.acq.health(100);
        ASSERT_TRUE(h.has_value());
        // Known answer: priority 0 asks for nothing; 10 gets SCHED_FIFO exactly when this process may.
        EXPECT_EQ(h->realtime, priority > 0 && permitted) << "priority " << priority << ", permitted " << permitted;
        EXPECT_GT(h->counters.samples, 5u);
    }
}
