// Known answers for an emulated vehicle calibrated in mode `level` (emulation platform, simulated time):
// four sensors with the paper's hard and soft iron (Tables 2 and 3, symmetric part, each with its own extra bias), the
// platform only yawing (two turns at 10 °/s, 50 Hz). After fit_level, the median heading error held still
// at 8 headings is at most 0.5° per sensor, against more than 10° raw; the same with a fixed 3° roll
// given as gravity; without it the result says the turn was assumed level, and its heading error stays
// within what the untold tilt predicts (tilt·tan I on the heading plus the fit's own error).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "emulation/platform.hpp"
#include "emulation/simulator.hpp"
#include "fit/level_fit.hpp"

namespace magcal {
namespace {

constexpr double kRate = 50.0;

emu::EmulationConfig vehicle(double roll_deg, emu::Phase::Kind kind = emu::Phase::Kind::yaw, double rate_dps = 10.0) {
    emu::EmulationConfig e;
    e.seed = 23;
    emu::Phase ph;
    ph.kind = kind;
    ph.rate_dps = rate_dps;
    ph.attitude_rpy_deg = Vec3(roll_deg, 0, 0);
    e.phases = {ph};
    emu::EmulatedBus bus;
    bus.muxes = {0x70};
    for (int i = 0; i < 4; ++i) {
        const auto t = i == 3 ? emu::paper_screw() : emu::paper_void();
        emu::EmulatedSensor s;
        s.name = "s0" + std::to_string(i);
        s.mux = 0x70;
        s.channel = i;
        // The symmetric polar factor of the paper's A: its rotation part (1.1° for the screw) is a mounting
        // misalignment, which no field-only calibration (sphere or level) can see; the array alignment does.
        Eigen::SelfAdjointEigenSolver<Mat3> es(t.A * t.A.transpose());
        s.A = es.operatorSqrt();
        s.b_uT = t.b_uT + Vec3(0.5 * i, -0.3 * i, 0.2 * i);
        s.noise_uT = 0.39;
        bus.sensors.push_back(s);
    }
    e.buses = {bus};
    return e;
}

LevelFitOptions model_of(const emu::EmulationConfig& e) {
    LevelFitOptions o;
    const Vec3& f = e.field_ned_uT;
    o.field_norm_uT = f.norm();
    o.inclination_deg = std::atan2(f.z(), f.head<2>().norm()) * 180 / M_PI;
    return o;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return 0.5 * (v[(v.size() - 1) / 2] + v[v.size() / 2]);
}

// |heading error| at 8 held headings (50 samples each, tilt-compensated with the true gravity when
// compensate), calibrated and raw.
std::pair<double, double> held_errors(const emu::Platform& p, std::size_t i, const CalibrationReport& rep, double roll_deg,
                                      bool compensate) {
    const Vec3& f = p.field_ned_uT();
    const double decl = std::atan2(f.y(), f.x()) * 180 / M_PI;
    const Mat3 roll = Eigen::AngleAxisd(roll_deg * M_PI / 180, Vec3::UnitX()).toRotationMatrix();
    const Mat3 level = compensate ? roll : Mat3::Identity();   // levelling rotation of the gravity Rx(φ)ᵀ·e_z
    std::vector<double> cal, raw;
    std::uint64_t k = 1'000'000;
    for (int h = 0; h < 360; h += 45) {
        const Mat3 att = (Eigen::AngleAxisd(h * M_PI / 180, Vec3::UnitZ()) * roll).eval();
        Vec3 mean = Vec3::Zero();
        for (int n = 0; n < 50; ++n) {
            const Vec3 hs = att.transpose() * f;
            mean += p.sensor(i).A * hs + p.sensor(i).b_uT + p.noise_uT(i, k++);
        }
        mean /= 50;
        auto heading = [&](const Vec3& v) {
            const Vec3 l = level * v;
            return std::atan2(-l.y(), l.x()) * 180 / M_PI;
        };
        const double truth = h - decl;
        cal.push_back(std::abs(std::remainder(heading(rep.correction * (mean - rep.bias_uT)) - truth, 360.0)));
        raw.push_back(std::abs(std::remainder(heading(mean) - truth, 360.0)));
    }
    return {median(cal), median(raw)};
}

struct Recording {
    std::vector<Vec3> raw;
};

Recording record(const emu::Platform& p, std::size_t i, double seconds) {
    Recording r;
    for (std::uint64_t k = 0; k < std::uint64_t(seconds * kRate); ++k) r.raw.push_back(p.raw_field_uT(i, double(k) / kRate, k));
    return r;
}

TEST(LevelVehicle, TwoLevelTurnsHeadingErrorBelowHalfDegree) {
    const auto e = vehicle(0.0);
    const emu::Platform p(e);
    for (std::size_t i = 0; i < 4; ++i) {
        const auto rec = record(p, i, 72.0);   // two turns at 10 °/s
        const auto r = fit_level(rec.raw, {}, model_of(e));
        ASSERT_NE(r.report.verdict, Verdict::rejected) << i << " " << ::testing::PrintToString(r.report.reason_codes());
        const auto [cal, raw] = held_errors(p, i, r.report, 0.0, false);
        std::printf("sensor %zu: median heading error %.3f° calibrated, %.1f° raw; σ̂ %.3f µT; %s\n", i, cal, raw,
                    r.report.sigma_uT, ::testing::PrintToString(r.determined).c_str());
        EXPECT_LE(cal, 0.5) << i;
        EXPECT_GT(raw, 10.0) << i;
    }
}

TEST(LevelVehicle, FixedRollGivenAsGravityGivesTheSameResult) {
    const auto e = vehicle(3.0);
    const emu::Platform p(e);
    const Vec3 g = Eigen::AngleAxisd(3.0 * M_PI / 180, Vec3::UnitX()).toRotationMatrix().transpose() * Vec3::UnitZ();
    for (std::size_t i = 0; i < 4; ++i) {
        const auto rec = record(p, i, 72.0);
        auto o = model_of(e);
        o.gravity_given = true;
        const std::vector<Vec3> grav{g};
        const auto r = fit_level(rec.raw, grav, o);
        ASSERT_NE(r.report.verdict, Verdict::rejected) << i << " " << ::testing::PrintToString(r.report.reason_codes());
        EXPECT_EQ(r.tilt_source, "given");
        const auto [cal, raw] = held_errors(p, i, r.report, 3.0, true);
        std::printf("sensor %zu, 3° roll given: median heading error %.3f° calibrated, %.1f° raw\n", i, cal, raw);
        EXPECT_LE(cal, 0.5) << i;
        EXPECT_GT(raw, 10.0) << i;
    }
}

TEST(LevelVehicle, UntoldRollIsAssumedLevelAndStaysWithinTheTiltError) {
    // A fixed 3° roll that nobody reports: the turn is still planar, so the fit cannot see it; it says
    // level_assumed. Read level, the heading error is bounded by the tilt error: 3°·tan I (I ≈ 72°:
    // ≈ 9.3°) plus 0.5° of fit error, never more.
    const auto e = vehicle(3.0);
    const emu::Platform p(e);
    const double incl = *model_of(e).inclination_deg;
    for (std::size_t i = 0; i < 4; ++i) {
        const auto rec = record(p, i, 72.0);
        const auto r = fit_level(rec.raw, {}, model_of(e));
        EXPECT_TRUE(r.report.has_reason("level_assumed"));
        const auto [cal, raw] = held_errors(p, i, r.report, 3.0, false);
        (void)raw;
        EXPECT_LE(cal, 3.0 * std::tan(incl * M_PI / 180) + 0.5) << i;
    }
}

TEST(LevelVehicle, TumblingSweepSubmittedAsLevelIsRefused) {
    // The platform waved through every orientation, fitted as `level`: known answer rejected with
    // tilt_unknown, never a calibration.
    const auto e = vehicle(0.0, emu::Phase::Kind::sweep, 60.0);
    const emu::Platform p(e);
    const auto rec = record(p, 0, 60.0);
    const auto r = fit_level(rec.raw, {}, model_of(e));
    EXPECT_EQ(r.report.verdict, Verdict::rejected);
    EXPECT_TRUE(r.report.has_reason("tilt_unknown")) << ::testing::PrintToString(r.report.reason_codes());
}

}  // namespace
}  // namespace magcal
