// Known answers for the in-use monitor (inuse_monitor.hpp), on calibrated streams at 50 Hz
// (monitor_runs.hpp: free tumbling or a level vehicle's turns; the calibration in force is the truth,
// σ̂ = the noise):
//  * no false `drifting` in ten clean 30-minute runs (noise 0.1–2 µT);
//  * steps of 2–20 µT at noise 0.1–2 µT from t = 120 s: `drifting`, within 90 s, and 150 s (5τ) after
//    the step the learned drift is within 4σ of its own covariance of the truth,
//    good() holds;
//  * a level vehicle: plane_only with the normal along z, the horizontal part learned within 0.3 µT,
//    nothing learned vertically;
//  * a platform at rest: unknown, Drift NaN×3.
#include <gtest/gtest.h>

#include <cstdio>

#include "fit/inuse_monitor.hpp"
#include "fit/calibrator.hpp"
#include "monitor_runs.hpp"

namespace magcal {
namespace {

TEST(InUseMonitor, NoFalseDriftingInTenCleanHalfHourRuns) {
    const double noises[] = {0.1, 0.4, 0.7, 1.0, 2.0};
    double worst = 0;
    for (int run = 0; run < 10; ++run) {
        const double noise = noises[run % 5];
        const auto x = test::tumbling_run(1800, noise, 500 + run);
        InUseMonitor m(test::truth_calibration(noise));
        int drifting = 0, unknown = 0;
        for (std::size_t k = 0; k < x.size(); ++k) {
            m.add(x[k]);
            if (k % 50 == 49) {
                const auto h = m.update(1.0);
                drifting += h == MonitorHealth::drifting;
                unknown += h == MonitorHealth::unknown && k > 50 * 60;
                if (m.learned().determined) worst = std::max(worst, m.learned().chi2 / m.learned().chi2_limit);
            }
        }
        EXPECT_EQ(drifting, 0) << "run " << run << " noise " << noise;
        EXPECT_EQ(unknown, 0) << "run " << run;  // tumbling covers every direction within a minute
    }
    std::printf("clean runs: largest d2 / limit %.3f\n", worst);
}

TEST(InUseMonitor, StepsAreDetectedAndLearned) {
    std::printf("step uT | noise uT | delay s | |learned - truth| uT | bound uT\n");
    for (double step : {2.0, 5.0, 10.0, 20.0})
        for (double noise : {0.1, 0.5, 1.0, 2.0}) {
            const Vec3 db = step * Vec3(0.6, -0.64, 0.48);
            const auto x = test::tumbling_run(270, noise, std::uint64_t(step * 10 + noise * 100), 120.0, db);
            InUseMonitor m(test::truth_calibration(noise));
            double detected = -1;
            for (std::size_t k = 0; k < x.size(); ++k) {
                m.add(x[k]);
                if (k % 50 == 49) {
                    const double t = double(k + 1) / 50;
                    if (m.update(1.0) == MonitorHealth::drifting && detected < 0) detected = t;
                    if (t <= 120) {
                        EXPECT_NE(m.health(), MonitorHealth::drifting) << step << "/" << noise << " at " << t;
                    }
                }
            }
            const auto& l = m.learned();
            ASSERT_TRUE(l.determined);
            EXPECT_FALSE(l.plane_only);
            const double err = (l.drift_uT - db).norm();
            const double bound = 4 * std::sqrt(l.covariance_uT2.trace());
            std::printf("%7.1f | %8.1f | %7.1f | %8.3f | %8.3f\n", step, noise, detected - 120, err, bound);
            EXPECT_GT(detected, 120) << step << "/" << noise;
            EXPECT_LT(detected, 210) << step << "/" << noise;
            EXPECT_LT(err, bound) << step << "/" << noise;
            EXPECT_TRUE(l.good()) << step << "/" << noise << " sigma_w " << l.residual_sigma_uT;
            EXPECT_EQ(m.health(), MonitorHealth::drifting);
            EXPECT_NEAR((m.drift_uT() - db).norm(), 0.0, bound);
        }
}

TEST(InUseMonitor, LevelVehicleLearnsTheHorizontalPartOnly) {
    const Vec3 db(3.0, -2.0, 4.0);
    const auto x = test::level_run(400, 0.4, 77, 100.0, db);
    InUseMonitor m(test::truth_calibration(0.4));
    for (std::size_t k = 0; k < x.size(); ++k) {
        m.add(x[k]);
        if (k % 50 == 49) m.update(1.0);
    }
    const auto& l = m.learned();
    ASSERT_TRUE(l.determined);
    EXPECT_TRUE(l.plane_only);
    EXPECT_NEAR(std::abs(l.normal.z()), 1.0, 1e-3);
    EXPECT_NEAR(l.drift_uT.x(), 3.0, 0.3);
    EXPECT_NEAR(l.drift_uT.y(), -2.0, 0.3);
    EXPECT_NEAR(l.drift_uT.z(), 0.0, 0.05);  // the 4 µT vertical step is not learned
    EXPECT_TRUE(l.good());
    EXPECT_EQ(m.health(), MonitorHealth::drifting);
    std::printf("level: learned (%.3f, %.3f, %.3f) of (3, -2, [4])\n", l.drift_uT.x(), l.drift_uT.y(), l.drift_uT.z());
}

TEST(InUseMonitor, AtRestIsUnknown) {
    InUseMonitor m(test::truth_calibration(0.4));
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g;
    for (int k = 0; k < 50 * 120; ++k) m.add(test::kMonitorField + 0.4 * Vec3(g(rng), g(rng), g(rng)));
    EXPECT_EQ(m.update(1.0), MonitorHealth::unknown);
    EXPECT_TRUE(m.drift_uT().array().isNaN().all());
    EXPECT_STREQ(to_string(m.health()), "unknown");
}

}  // namespace
}  // namespace magcal

namespace magcal {
namespace {

TEST(InUseMonitor, FittedCalibrationGivesNoFalseDriftingInHalfAnHour) {
    // Known answer: a calibration fitted (ALS, with its Cramér–Rao covariance) from the first 120 s of
    // a tumbling run with soft iron, then 30 minutes of the same state: never drifting.
    for (std::uint64_t seed : {901, 902}) {
        test::HandSweep s;
        s.duration_s = 1920;
        s.rate_hz = 50;
        s.noise_uT = 0.4;
        s.tilt_pull = 0.0;
        s.rate_dps = 40;
        s.field_uT = test::kMonitorField;
        s.A << 1.05, 0.02, 0.0, 0.02, 0.97, -0.01, 0.0, -0.01, 1.0;
        s.seed = seed;
        const auto r = test::hand_sweep(s);
        const std::vector<Vec3> sweep(r.x.begin(), r.x.begin() + 6000);
        CalibratorOptions co;
        co.field_norm_uT = test::kMonitorField.norm();
        const auto rep = calibrate(sweep, co);
        ASSERT_TRUE(rep.fitted && rep.covariance);
        MonitorCalibration cal;
        cal.correction = rep.correction;
        cal.field_norm_uT = rep.field_norm_uT;
        cal.sigma_uT = rep.sigma_uT;
        cal.bias_covariance_uT2 = rep.covariance->bottomRightCorner<3, 3>();
        InUseMonitor m(cal);
        int drifting = 0;
        double worst = 0;
        for (std::size_t k = 6000; k < r.x.size(); ++k) {
            m.add(rep.correction * (r.x[k] - rep.bias_uT));
            if (k % 50 == 49) {
                drifting += m.update(1.0) == MonitorHealth::drifting;
                if (m.learned().determined) worst = std::max(worst, m.learned().chi2 / m.learned().chi2_limit);
            }
        }
        std::printf("fitted calibration, seed %d: largest d2 / limit %.3f\n", int(seed), worst);
        EXPECT_EQ(drifting, 0) << seed;
    }
}

}  // namespace
}  // namespace magcal
