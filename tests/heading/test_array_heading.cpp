// Array heading against simulator truth: tilted platforms on a smooth path, a strong magnet next to one
// sensor, a sensor whose configured mounting is 90° wrong, and the 0/360 wrap of the consensus.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "array_sim.hpp"

using namespace magcal;
using namespace magcal::test;

TEST(ArrayHeading, TiltCompensatedArrayFollowsTruthOnASmoothPath) {
    // The calibrated screw array along the simulator's smooth random rotation path (tilts of any size),
    // gravity from the true attitude. Known answer: the true yaw; tolerance from the noise: twelve sensors
    // at σ = 0.39 µT give ≈ 0.4° per sample when level, more when tilted (the levelled horizontal field
    // collects noise from the vertical axis too), so RMS ≤ 0.6° and no sample beyond 2.5°.
    const auto& c = calibrated();
    const auto path = emu::make_sweep(40.0, 21);
    const auto frames = along_path(*path, c.truths, 3000, 25.0, 77);
    ArrayHeadingEstimator est(c.sensors, FieldReference::from_ned(kFieldNed));
    ArrayHeading out;
    double se = 0, worst = 0, worst_tilt = 0;
    int n = 0, quadrant[4] = {0, 0, 0, 0};
    for (const auto& f : frames) {
        const Vec3 g = gravity_platform(f.attitude);
        if (std::abs(g.x()) > std::sin(70.0 * std::numbers::pi / 180.0)) continue;   // pitch beyond ±70°
        est.estimate(readings(c.sensors, f), &g, out);
        ASSERT_TRUE(out.valid);
        const double truth = true_yaw_deg(f.attitude);
        const double e = wrap_180(out.true_deg - truth);
        se += e * e;
        worst = std::max(worst, std::abs(e));
        worst_tilt = std::max(worst_tilt, std::acos(std::clamp(g.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi);
        ++quadrant[static_cast<int>(truth / 90.0) % 4];
        ++n;
    }
    const double rms = std::sqrt(se / n);
    std::printf("tilted path: %d samples, tilt up to %.0f deg, RMS %.3f deg, max %.3f deg\n", n, worst_tilt, rms, worst);
    EXPECT_GT(n, 1500);
    EXPECT_GT(worst_tilt, 60.0);
    for (int q : quadrant) EXPECT_GT(q, 100);
    EXPECT_LE(rms, 0.6);
    EXPECT_LT(worst, 2.5);
}

TEST(ArrayHeading, StrongMagnetNearOneSensorIsFlaggedAndDoesNotMoveTheHeading) {
    // A magnet fixed next to sensor 3 adds (25, −20, 15) µT in the platform frame to that sensor only.
    // Known answers, over a full level turn: the array heading with the magnet stays within 1° of the
    // array heading of the same samples without it (every frame), and its RMS error against the truth
    // stays ≤ 0.5°; sensor 3 is flagged (norm and outlier, not used) in every frame and the scope is
    // "local"; a plain mean of the vectors would be off by several degrees.
    // (Per-frame errors against the truth reach ~1.4° without any magnet: 12 × σ = 0.39 µT give 0.38°
    // 1-σ per frame, and 1800 frames reach 3.5σ; so the 1° bound is on what the magnet does.)
    const auto& c = calibrated();
    const auto clean = level_turn(c.truths, 1800, 12.0, 9);
    auto frames = clean;
    const Vec3 magnet_platform(25.0, -20.0, 15.0);
    for (auto& f : frames) f.raw_uT[3] += c.truths[3].A * (c.truths[3].mounting.transpose() * magnet_platform);
    ArrayHeadingEstimator est(c.sensors, FieldReference::from_ned(kFieldNed));
    ArrayHeading out, ref;
    double worst_shift = 0, se = 0, worst_mean = 0;
    int flagged = 0, local = 0, others_flagged = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
        const auto& f = frames[k];
        est.estimate(readings(c.sensors, clean[k]), nullptr, ref);
        est.estimate(readings(c.sensors, f), nullptr, out);
        const double truth = true_yaw_deg(f.attitude);
        worst_shift = std::max(worst_shift, std::abs(wrap_180(out.true_deg - ref.true_deg)));
        se += std::pow(wrap_180(out.true_deg - truth), 2);
        const auto& s3 = out.sensors[3];
        flagged += (s3.disturbance.flags & kDisturbNorm) && (s3.disturbance.flags & kDisturbOutlier) && !s3.used;
        local += out.scope == DisturbanceScope::local;
        for (std::size_t i = 0; i < out.sensors.size(); ++i)
            if (i != 3 && out.sensors[i].disturbance.flags != kDisturbNone) ++others_flagged;
        Vec3 mean = Vec3::Zero();
        for (const auto& s : out.sensors) mean += s.field_platform_uT / 12.0;
        worst_mean = std::max(worst_mean, std::abs(wrap_180(magnetic_heading_level(mean) + declination_deg(kFieldNed) - truth)));
    }
    const double rms = std::sqrt(se / frames.size());
    std::printf("magnet: array heading moved by at most %.3f deg, RMS error %.3f deg (plain mean: max %.2f deg); "
                "sensor 3 flagged in %d/%zu frames, disagreement %.1f deg; other sensors flagged %d times\n",
                worst_shift, rms, worst_mean, flagged, frames.size(), out.sensors[3].disagreement_deg, others_flagged);
    EXPECT_LT(worst_shift, 1.0);
    EXPECT_LE(rms, 0.5);
    EXPECT_GT(worst_mean, 3.0);
    EXPECT_EQ(flagged, static_cast<int>(frames.size()));
    EXPECT_EQ(local, static_cast<int>(frames.size()));
    EXPECT_LT(others_flagged, 5);   // 11 clean sensors × 1800 frames: false alarms are rare
}

TEST(ArrayHeading, NinetyDegreeMountingErrorIsDetectedAndNotSilentlyCorrected) {
    // Sensor 7's config says its mounting is the true one turned by 90° about the platform's z.
    // Known answers: estimate_alignment reports ~90° and gross_error for sensor 7 only; apply_alignment
    // refuses it; the array heading, with sensor 7 still wrongly mounted, is unaffected (sensor 7 rejected).
    const auto& c = calibrated();
    auto sensors = c.sensors;
    sensors[7].mounting = rotation_from_rpy_deg(Vec3(0, 0, 90)) * sensors[7].mounting;
    sensors[7].alignment = Mat3::Identity();
    const auto turn = level_turn(c.truths, 1500, 14.4, 12);
    auto vectors = platform_vectors(sensors, turn);
    for (auto& row : vectors)   // the others already carry their alignment; give them the aligned view
        for (std::size_t i = 0; i < sensors.size(); ++i) row[i] = sensors[i].alignment * row[i];
    const AlignmentResult al = estimate_alignment(vectors);
    for (std::size_t i = 0; i < sensors.size(); ++i) {
        if (i == 7) continue;
        EXPECT_FALSE(al.sensors[i].gross_error) << al.sensors[i].message;
        EXPECT_LT(al.sensors[i].angle_deg, 0.3) << al.sensors[i].message;
    }
    const SensorAlignment& a7 = al.sensors[7];
    std::printf("%s\n", a7.message.c_str());
    EXPECT_TRUE(a7.gross_error);
    EXPECT_NEAR(a7.angle_deg, 90.0, 0.5);
    EXPECT_NEAR(std::abs(a7.axis.z()), 1.0, 1e-3);
    EXPECT_NE(a7.message.find("mounting"), std::string::npos);
    Mat3 alignment7 = sensors[7].alignment;
    EXPECT_FALSE(apply_alignment(a7, alignment7));
    EXPECT_TRUE(alignment7.isIdentity());

    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kFieldNed));
    ArrayHeadingEstimator right(c.sensors, FieldReference::from_ned(kFieldNed));
    double worst_shift = 0, se = 0;
    int rejected = 0;
    for (const auto& f : turn) {
        const ArrayHeading h = est.estimate(readings(sensors, f));
        worst_shift = std::max(worst_shift, std::abs(wrap_180(h.true_deg - right.estimate(readings(c.sensors, f)).true_deg)));
        se += std::pow(wrap_180(h.true_deg - true_yaw_deg(f.attitude)), 2);
        rejected += !h.sensors[7].used && (h.sensors[7].disturbance.flags & kDisturbOutlier);
    }
    EXPECT_LT(worst_shift, 1.0);                   // against the correctly configured array
    EXPECT_LE(std::sqrt(se / turn.size()), 0.5);   // against the truth
    EXPECT_EQ(rejected, static_cast<int>(turn.size()));
}

TEST(ArrayHeading, ConsensusWrapsAt0And360) {
    // Sensors straddling north (359.8° .. 0.2°): the consensus must be ~0°, never ~180° (a naive mean of
    // angles would give 180°); it works on vectors, and the result is in [0, 360).
    std::vector<ArraySensor> sensors(5);
    for (auto& s : sensors) s.calibration = Calibration::identity(55.5);
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kFieldNed));
    std::vector<SensorReading> r(5);
    const double psi[5] = {359.8, 359.9, 0.0, 0.1, 0.2};
    for (int i = 0; i < 5; ++i) {
        const double a = psi[i] * std::numbers::pi / 180.0;
        r[i].field_sensor_uT = Vec3(17 * std::cos(a), -17 * std::sin(a), 52.9);
    }
    const ArrayHeading h = est.estimate(r);
    EXPECT_NEAR(wrap_180(h.magnetic_deg), 0.0, 1e-9);
    EXPECT_GE(h.magnetic_deg, 0.0);
    EXPECT_LT(h.magnetic_deg, 360.0);
    EXPECT_NEAR(h.sensors[0].disagreement_deg, -0.2, 1e-9);
    EXPECT_NEAR(h.sensors[4].disagreement_deg, 0.2, 1e-9);
}

TEST(ArrayHeading, UnhealthySensorsAreIgnoredAndNoneGivesInvalid) {
    std::vector<ArraySensor> sensors(3);
    for (auto& s : sensors) s.calibration = Calibration::identity(55.5);
    ArrayHeadingEstimator est(sensors, FieldReference::from_ned(kFieldNed));
    std::vector<SensorReading> r(3);
    r[0].field_sensor_uT = Vec3(17, 0, 52.9);
    r[1].field_sensor_uT = Vec3(0, 17, 52.9);          // would pull the heading to 270°
    r[1].healthy = false;
    r[2].field_sensor_uT = Vec3(NAN, 0, 0);             // a broken reading
    ArrayHeading h = est.estimate(r);
    EXPECT_TRUE(h.valid);
    EXPECT_EQ(h.sensors_used, 1);
    EXPECT_NEAR(h.magnetic_deg, 0.0, 1e-9);
    EXPECT_FALSE(h.sensors[1].used);
    r[0].healthy = false;
    h = est.estimate(r);
    EXPECT_FALSE(h.valid);
    EXPECT_TRUE(std::isnan(h.magnetic_deg));
    EXPECT_FALSE(est.estimate(std::vector<SensorReading>(2)).valid);   // wrong count
}
