// The seed paper's heading experiment (§6, Figs. 14–15), simulated: twelve HMC5843 with the screw
// configuration (Table 3 as printed, σ = 0.39 µT, gain-1 quantisation) on two perpendicular circles,
// a full level turn, the heading compared with the reference ("GNSS/INS" = the simulator's truth).
//   uncalibrated: a large heading error (the paper: up to 239°);
//   calibrated (ALS, lib/fit) + inter-sensor alignment + boresight: RMS ≤ 0.5° (the paper: ~5°).
// Why the boresight: Table 3's A is not symmetric, so the symmetric-root calibration leaves every sensor
// rotated by U = P⁻¹A, 1.116° about the sensor's −z (als.md §4.3, §8.1). Inter-sensor alignment removes
// the differences between the sensors' U (their mountings differ) but not the mean, which only an
// attitude reference can see: the boresight is estimated on one reference turn and the error measured on
// another turn with other noise, rate and sample times.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "array_sim.hpp"
#include "heading/alignment.hpp"

using namespace magcal;
using namespace magcal::test;

namespace {

struct HeadingStats {
    double rms = 0, max = 0, mean = 0;
};

HeadingStats heading_errors(ArrayHeadingEstimator& est, const std::vector<ArraySensor>& sensors,
                            const std::vector<ArrayFrame>& frames) {
    HeadingStats s;
    ArrayHeading out;
    int n = 0;
    for (const auto& f : frames) {
        const auto r = readings(sensors, f);
        est.estimate(r, nullptr, out);
        const double e = wrap_180(out.true_deg - true_yaw_deg(f.attitude));
        s.rms += e * e;
        s.mean += e;
        s.max = std::max(s.max, std::abs(e));
        ++n;
    }
    s.rms = std::sqrt(s.rms / n);
    s.mean /= n;
    return s;
}

class PaperHeading : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        truths_ = new std::vector<emu::SensorTruth>(screw_array());
        fits_ = new std::vector<FittedSensor>();
        for (std::size_t i = 0; i < truths_->size(); ++i) fits_->push_back(fit_sensor((*truths_)[i], 500 + i));
    }
    static void TearDownTestSuite() {
        delete truths_;
        delete fits_;
    }
    static std::vector<emu::SensorTruth>* truths_;
    static std::vector<FittedSensor>* fits_;
};
std::vector<emu::SensorTruth>* PaperHeading::truths_ = nullptr;
std::vector<FittedSensor>* PaperHeading::fits_ = nullptr;

}  // namespace

TEST_F(PaperHeading, UncalibratedScrewConfigurationHasALargeHeadingError) {
    FittedSensor none;
    none.calibration = Calibration::identity(kFieldNed.norm());   // raw readings taken as calibrated
    std::vector<FittedSensor> raw(truths_->size(), none);
    auto sensors = array_sensors(raw, paper_mountings());
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kFieldNed));
    const auto turn = level_turn(*truths_, 1800, 12.0, 2);   // 30 s at 12°/s: one full turn
    const HeadingStats s = heading_errors(est, sensors, turn);
    std::printf("uncalibrated: heading error RMS %.1f deg, max %.1f deg\n", s.rms, s.max);
    EXPECT_GT(s.rms, 20.0);
    EXPECT_GT(s.max, 45.0);
}

TEST_F(PaperHeading, CalibratedAlignedAndBoresightedArrayIsWithinHalfADegreeRms) {
    for (const auto& f : *fits_) {
        EXPECT_EQ(f.verdict, Verdict::good);
        ASSERT_TRUE(f.covariance.has_value());   // the fit's Cramér–Rao covariance feeds the uncertainty
    }
    auto sensors = array_sensors(*fits_, paper_mountings());
    const FieldReference ref = FieldReference::from_ned(kFieldNed);

    // (a) calibration only: the common symmetric-root rotation remains.
    ArrayHeadingEstimator calibrated_only(sensors, ref);
    const auto eval = level_turn(*truths_, 1800, 12.0, 3);       // evaluation turn
    const HeadingStats a = heading_errors(calibrated_only, sensors, eval);

    // (b) inter-sensor alignment from a reference turn (simultaneous samples of all twelve).
    const auto ref_turn = level_turn(*truths_, 1500, 14.4, 4);   // 30 s at 14.4°/s, other noise
    const AlignmentResult al = estimate_alignment(platform_vectors(sensors, ref_turn));
    ASSERT_TRUE(al.ok) << al.message;
    for (std::size_t i = 0; i < sensors.size(); ++i) {
        EXPECT_FALSE(al.sensors[i].gross_error) << al.sensors[i].message;
        EXPECT_LT(al.sensors[i].angle_deg, 2.5) << al.sensors[i].message;   // |U_i − U_j| ≤ 2·1.116°
        ASSERT_TRUE(apply_alignment(al.sensors[i], sensors[i].alignment));
    }
    ArrayHeadingEstimator aligned(sensors, ref);
    const HeadingStats b = heading_errors(aligned, sensors, eval);

    // (c) boresight against the reference attitudes of the reference turn.
    std::vector<Vec3> consensus;
    std::vector<Quat> attitude;
    for (const auto& f : ref_turn) {
        consensus.push_back(aligned.estimate(readings(sensors, f)).field_platform_uT);
        attitude.push_back(f.attitude);
    }
    const WahbaResult bs = estimate_boresight(consensus, attitude, kFieldNed);
    ASSERT_TRUE(bs.observable);
    for (auto& s : sensors) s.alignment = bs.rotation * s.alignment;
    ArrayHeadingEstimator boresighted(sensors, ref);
    const HeadingStats c = heading_errors(boresighted, sensors, eval);

    std::printf("calibrated only:    RMS %.3f deg, mean %+.3f, max %.3f\n", a.rms, a.mean, a.max);
    std::printf("+ alignment:        RMS %.3f deg, mean %+.3f, max %.3f\n", b.rms, b.mean, b.max);
    std::printf("+ boresight %.3f deg about (%.3f %.3f %.3f): RMS %.3f deg, mean %+.3f, max %.3f\n", bs.angle_deg,
                bs.axis.x(), bs.axis.y(), bs.axis.z(), c.rms, c.mean, c.max);
    // The reported 1-σ must be honest: the RMS error is within ±30 % of the mean reported σ.
    double sigma = 0;
    for (const auto& f : eval) sigma += boresighted.estimate(readings(sensors, f)).sigma_deg / eval.size();
    std::printf("reported 1-sigma %.3f deg\n", sigma);
    EXPECT_NEAR(c.rms / sigma, 1.0, 0.3);
    EXPECT_LE(c.rms, 0.5);
    EXPECT_LT(std::abs(c.mean), 0.1);
    EXPECT_GT(a.rms, c.rms);   // the symmetric-root rotation is visible before the boresight
}
