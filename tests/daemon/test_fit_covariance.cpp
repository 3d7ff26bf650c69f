// The fit's Cramér–Rao covariance travels from the sweep to the heading accuracy: a sweep result carries
// it (the calibrator's own, over the samples the fit used), the calibration file stores it (9×9, optional
// key) and reads it back bit-exact, and the Service's HeadingAccuracy uses it instead of the full-sphere
// approximation.
#include <gtest/gtest.h>
#include <poll.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/calibration_session.hpp"
#include "core/service.hpp"
#include "core/store.hpp"
#include "fit/calibrator.hpp"
#include "fit/uncertainty.hpp"
#include "emulation/simulator.hpp"
#include "emulated_platform.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;
using magcal::Mat3;
using magcal::Vec3;

TEST(FitCovariance, ASweepResultCarriesTheCramerRaoCovariance) {
    magcal::emu::SimOptions o;
    o.samples = 20000;
    o.seed = 3;
    o.orientations = magcal::emu::Orientations::smooth;
    o.rate_dps = 90;
    o.counts_per_gauss = 1300;
    const auto truth = magcal::emu::paper_screw();
    const auto samples = magcal::emu::simulate(o, truth);
    SweepOptions opt;
    opt.field_norm_uT = o.field_ned_uT.norm();
    opt.thresholds.timeout_s = 600;
    CalibrationSession s({{"s00", Mat3::Identity()}}, opt, 0);
    for (std::size_t k = 0; k < samples.size() && s.state() == SweepState::collecting; ++k) {
        if (!samples[k].overflow) s.add(0, static_cast<std::int64_t>(k) * 20'000'000, samples[k].raw_uT);
        if (k % 25 == 0) s.tick(static_cast<std::int64_t>(k) * 20'000'000);
    }
    ASSERT_EQ(s.state(), SweepState::fitted);
    const SweepResult& r = s.results()[0];
    ASSERT_TRUE(r.covariance);
    // Known answer (uncertainty.md §1): on a well covered sphere the bias RMS bound is near 3σ/√N·… ;
    // here: within a factor 2 of the full-sphere value 3σ̂/√N·(1/√3)·√3 = σ̂·√(3/N).
    const double n = static_cast<double>(r.samples_uT.size());
    const double rms_b = std::sqrt(r.covariance->block<3, 3>(6, 6).trace());
    const double sphere = r.sigma_uT * std::sqrt(9.0 / n);   // √(trace(3σ²/N·I))
    EXPECT_GT(rms_b, 0.5 * sphere);
    EXPECT_LT(rms_b, 2.0 * sphere);
    EXPECT_EQ(r.samples_uT.size(), r.sample_t_s.size());
    EXPECT_EQ(static_cast<int>(r.samples_uT.size()), r.samples);
    std::printf("bias RMS bound %.4f µT (full-sphere approximation %.4f µT) over %zu samples\n", rms_b, sphere, r.samples_uT.size());
}

// One Cramér–Rao computation: the sweep result carries the calibrator's covariance, over the samples the
// fit used. Known answer: spikes of 20 µT on every 40th sample are removed as outliers by the fit, so
// the stored covariance equals that of calibrate() on the same samples with the same options, and
// differs from the bound over all retained samples (outliers included, the old second computation).
TEST(FitCovariance, TheStoredCovarianceIsTheFitsOwn) {
    magcal::emu::SimOptions o;
    o.samples = 20000;
    o.seed = 5;
    o.orientations = magcal::emu::Orientations::smooth;
    o.rate_dps = 90;
    o.counts_per_gauss = 1300;
    const auto samples = magcal::emu::simulate(o, magcal::emu::paper_screw());
    SweepOptions opt;
    opt.field_norm_uT = o.field_ned_uT.norm();
    opt.thresholds.timeout_s = 600;
    CalibrationSession s({{"s00", Mat3::Identity()}}, opt, 0);
    for (std::size_t k = 0; k < samples.size() && s.state() == SweepState::collecting; ++k) {
        Vec3 raw = samples[k].raw_uT;
        if (k % 40 == 7) raw.x() += 20.0;
        if (!samples[k].overflow) s.add(0, static_cast<std::int64_t>(k) * 20'000'000, raw);
        if (k % 25 == 0) s.tick(static_cast<std::int64_t>(k) * 20'000'000);
    }
    ASSERT_EQ(s.state(), SweepState::fitted);
    const SweepResult& r = s.results()[0];
    ASSERT_TRUE(r.covariance);
    ASSERT_NE(std::find(r.reasons.begin(), r.reasons.end(), "outliers_removed"), r.reasons.end());
    ASSERT_LT(r.used_samples, static_cast<int>(r.samples_uT.size()));

    magcal::CalibratorOptions co;   // as the sweep's final fit sets them
    co.field_norm_uT = opt.field_norm_uT;
    co.field_norm_source = opt.field_norm_source;
    co.outlier_sigmas = opt.thresholds.outlier_sigma;
    if (std::isfinite(r.measured_noise_uT)) co.expected_noise_uT = r.measured_noise_uT;
    const magcal::CalibrationReport fit = magcal::calibrate(r.samples_uT, r.sample_t_s, co);
    ASSERT_TRUE(fit.covariance);
    EXPECT_EQ(fit.used_samples, r.used_samples);
    const double scale = fit.covariance->cwiseAbs().maxCoeff();
    EXPECT_LT((*r.covariance - *fit.covariance).cwiseAbs().maxCoeff(), 1e-9 * scale);

    const magcal::CramerRaoBound all = magcal::cramer_rao_bound(r.samples_uT, r.calibration.correction, r.calibration.bias_uT,
                                                                r.calibration.field_norm_uT, r.calibration.sigma_uT);
    ASSERT_TRUE(all.determined);
    EXPECT_GT((*r.covariance - all.covariance).cwiseAbs().maxCoeff(), 1e-3 * scale);
}

TEST(FitCovariance, TheCalibrationFileStoresItExactly) {
    CalibrationRecord rec;
    rec.calibration.field_norm_uT = 55.0;
    rec.calibration.sigma_uT = 0.39;
    rec.provenance.time_utc = "2026-12-12T12:00:00Z";
    rec.provenance.verdict = magcal::Verdict::good;
    FitCovariance c = FitCovariance::Identity() * 1e-4;
    c(0, 7) = c(7, 0) = 1.0 / 3.0;
    rec.covariance = c;
    SensorFile f;
    f.sensor = "s00";
    f.current = rec;
    f.history.push_back(rec);
    f.history.back().covariance.reset();   // an older record without one stays without
    auto back = parse_calibration_file(serialize_calibration_file(f));
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_TRUE(back->current->covariance);
    EXPECT_EQ(*back->current->covariance, c);   // bit-exact (JSON doubles round-trip)
    EXPECT_FALSE(back->history[0].covariance);
    EXPECT_EQ(back->current->provenance.origin, "sweep");
    // A negative variance is a corrupt file.
    std::string text = serialize_calibration_file(f);
    const auto at = text.find("0.0001");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 6, "-0.0001");
    EXPECT_FALSE(parse_calibration_file(text));
}

namespace {

// Heading accuracy of a service whose stored calibrations (identity, the emulated rig is undistorted
// enough for a heading) carry `covariance`, after samples have streamed for a moment.
double accuracy_with(const std::optional<FitCovariance>& covariance) {
    auto rig = EmulatedRig::paper_like(2, magcal::emu::Phase::Kind::still);
    TempDir d;
    Config c;
    c.field_norm_uT = Vec3(16.5, 4.0, 52.9).norm();
    c.daemon.state_dir = (d / "state").string();
    c.sensors = rig->sensors;
    Store store(d / "state");
    EXPECT_TRUE(store.prepare());
    for (std::size_t i = 0; i < 2; ++i) {
        const auto& t = rig->emulation.buses[0].sensors[i];
        CalibrationRecord rec;
        rec.calibration.correction = t.A.inverse();
        rec.calibration.correction = 0.5 * (rec.calibration.correction + rec.calibration.correction.transpose()).eval();
        rec.calibration.bias_uT = t.b_uT;
        rec.calibration.field_norm_uT = *c.field_norm_uT;
        rec.calibration.sigma_uT = 0.39;
        Provenance& p = rec.provenance;
        p.time_utc = "2026-12-12T12:00:00Z";
        p.time_unix_s = 1796990400;
        p.field_norm_source = magcal::FieldNormSource::given;
        p.field_norm_uT = *c.field_norm_uT;
        p.samples = p.used_samples = 700;
        p.verdict = magcal::Verdict::good;
        p.sigma_uT = 0.39;
        p.sensor = {rig->sensors[i].name, "/dev/i2c-1", "hmc5843", 0x70, static_cast<int>(i), 0x1e, 1};
        rec.covariance = covariance;
        EXPECT_TRUE(store.save(rig->sensors[i].name, rec));
    }
    ServiceOptions o;
    o.bus_factory = rig->factory;
    Service s(c, o);
    EXPECT_TRUE(s.start().empty());
    EXPECT_TRUE(s.claim_stream("c"));
    double acc = NAN;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);   // safety net only
    int batches = 0;
    while (std::chrono::steady_clock::now() < end && batches < 25) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 50);
        batches += static_cast<int>(s.process().batches.size());
        acc = s.manager().heading_accuracy_deg;
    }
    s.stop();
    return acc;
}

}  // namespace

TEST(FitCovariance, HeadingAccuracyUsesTheStoredCovariance) {
    // Known answers: without a covariance the full-sphere approximation at N = 700, σ = 0.39 µT gives a
    // bias error of ~0.04 µT per axis; the sample noise dominates: 0.39/17 rad ≈ 1.3° per sensor on the
    // ~17 µT horizontal field, ≈ 0.9° for two: under 2°. A stored covariance with 2 µT per bias axis (and
    // the P block at the same relative size) adds ≈ 2/17 rad ≈ 6.7° per sensor: over 4° for two.
    const double sphere = accuracy_with(std::nullopt);
    FitCovariance big = FitCovariance::Zero();
    for (int i = 0; i < 6; ++i) big(i, i) = std::pow(2.0 / 56.0, 2);
    for (int i = 6; i < 9; ++i) big(i, i) = 4.0;
    const double stored = accuracy_with(big);
    std::printf("HeadingAccuracy: %.3f° with the full-sphere approximation, %.3f° with the stored covariance\n", sphere, stored);
    ASSERT_TRUE(std::isfinite(sphere));
    ASSERT_TRUE(std::isfinite(stored));
    EXPECT_LT(sphere, 2.0);
    EXPECT_GT(stored, 4.0);
}
