// A sweep fitted on a thread of its own (SweepOptions::fit_in_background, as the daemon runs it): the
// sweep stays collecting while the fit runs, ignores samples and inputs meanwhile, shows the progress
// it ended with, and then turns fitted with the very results the same sweep fitted at once gives
// (known answer: bit-identical bias, correction and σ̂ on the same samples).
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "core/calibration_session.hpp"
#include "emulation/simulator.hpp"
#include "sample_period.hpp"

using namespace magcald;
using magcal::Mat3;
using magcal::Vec3;
using magcald::test::kPeriod;

namespace {

SweepOptions options(bool background) {
    SweepOptions o;
    o.field_norm_uT = Vec3(16.5, 4.0, 52.9).norm();
    o.field_norm_source = magcal::FieldNormSource::model;
    o.thresholds.timeout_s = 120;
    o.fit_in_background = background;
    return o;
}

std::vector<magcal::emu::SimSample> sweep_samples() {
    magcal::emu::SimOptions s;
    s.samples = 20000;
    s.rate_hz = 50;
    s.seed = 3;
    s.orientations = magcal::emu::Orientations::smooth;
    s.rate_dps = 90;
    s.counts_per_gauss = 1300;
    return magcal::emu::simulate(s, magcal::emu::paper_screw());
}

// Feeds samples (a tick every 25) until the collector is done: the tick that ends collecting is the
// last; returns the index after it.
std::size_t feed_until_ended(Sweep& s, const std::vector<magcal::emu::SimSample>& samples, bool background) {
    for (std::size_t k = 0; k < samples.size(); ++k) {
        if (!samples[k].overflow) s.add(0, static_cast<std::int64_t>(k) * kPeriod, samples[k].raw_uT);
        if (k % 25 != 0) continue;
        const bool changed = s.tick(static_cast<std::int64_t>(k) * kPeriod);
        if (!background && changed) return k + 1;
        // In the background the ending tick reports no change: the collector is done, the fit runs.
        if (background && !changed && s.state() == SweepState::collecting && s.sensor_progress()[0].done) return k + 1;
    }
    return samples.size();
}

}  // namespace

TEST(SweepBackgroundFit, StaysCollectingUntilTheFitIsDoneThenGivesTheSameResults) {
    const auto samples = sweep_samples();

    Sweep at_once({{"s03", Mat3::Identity()}}, options(false), 0);
    const std::size_t ended_at = feed_until_ended(at_once, samples, false);
    ASSERT_EQ(at_once.state(), SweepState::fitted) << at_once.failure_reason();

    Sweep background({{"s03", Mat3::Identity()}}, options(true), 0);
    const std::size_t ended_bg = feed_until_ended(background, samples, true);
    EXPECT_EQ(ended_bg, ended_at);   // collecting ended at the same tick
    // The fit runs: still collecting, nothing of the collector touched, the progress as it ended.
    EXPECT_EQ(background.state(), SweepState::collecting);
    EXPECT_TRUE(background.results().empty());
    const double progress = background.progress();
    EXPECT_GT(progress, 0.9);
    const int kept = background.sensor_progress()[0].samples;
    background.add(0, static_cast<std::int64_t>(ended_bg) * kPeriod, samples[ended_bg].raw_uT);   // ignored
    EXPECT_EQ(background.sensor_progress()[0].samples, kept);
    EXPECT_EQ(background.progress(), progress);
    EXPECT_FALSE(background.input(GravityInput{Vec3(0, 0, 1)}));   // not_running: being fitted

    // Ticks go on as the loop turns; one of them finds the fit done and reports the change.
    std::int64_t t = static_cast<std::int64_t>(ended_bg) * kPeriod;
    bool changed = false;
    for (int i = 0; i < 60000 && !changed; ++i) {
        t += kPeriod;
        changed = background.tick(t);
        if (!changed) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_TRUE(changed);
    ASSERT_EQ(background.state(), SweepState::fitted) << background.failure_reason();
    ASSERT_EQ(background.results().size(), 1u);
    const SweepResult& a = at_once.results()[0];
    const SweepResult& b = background.results()[0];
    EXPECT_EQ(b.verdict, a.verdict);
    EXPECT_EQ(b.samples, a.samples);
    EXPECT_EQ(b.calibration.bias_uT, a.calibration.bias_uT);
    EXPECT_EQ(b.calibration.correction, a.calibration.correction);
    EXPECT_EQ(b.sigma_uT, a.sigma_uT);
}

TEST(SweepBackgroundFit, FinishWaitsForTheFitAndCancelLeavesItBehind) {
    const auto samples = sweep_samples();
    Sweep s({{"s03", Mat3::Identity()}}, options(true), 0);
    feed_until_ended(s, samples, true);
    ASSERT_EQ(s.state(), SweepState::collecting);
    s.finish();   // as a shutdown or an accept does: waits
    EXPECT_EQ(s.state(), SweepState::fitted);
    EXPECT_TRUE(s.results()[0].fitted);

    Sweep c({{"s03", Mat3::Identity()}}, options(true), 0);
    feed_until_ended(c, samples, true);
    c.cancel();   // while the fit runs: cancelled at once; the fit's end is never reported
    EXPECT_EQ(c.state(), SweepState::cancelled);
    EXPECT_FALSE(c.tick(1'000'000'000'000));
    EXPECT_EQ(c.state(), SweepState::cancelled);
}   // destroying `c` waits for its fit before the collector goes
