#pragma once
// Test support: an array of sensors on the simulator (emulation) and calibrated by the real fit (lib/fit).
//
// Geometry like the paper's platform (§6: twelve HMC5843 "on two perpendicular circles"): six sensors in
// the horizontal plane turned by 60° steps about the platform's z, six in the vertical x–z plane, each
// rolled by 90° (sensor z along the platform's −y) and then turned by 60° steps about the platform's y.
#include <cmath>
#include <numbers>
#include <vector>

#include "common/types.hpp"
#include "emulation/simulator.hpp"
#include "emulation/trajectory.hpp"
#include "fit/calibrator.hpp"
#include "fit/ellipsoid_fit.hpp"
#include "fit/moment_accumulator.hpp"
#include "fit/uncertainty.hpp"
#include "heading/alignment.hpp"
#include "heading/array_heading.hpp"
#include "heading/frames.hpp"
#include "heading/heading.hpp"

namespace magcal::test {

inline constexpr double kHmc5843Gain1 = 1300.0;   // counts per gauss at gain 1
inline constexpr double kDeg = std::numbers::pi / 180.0;   // radians per degree
inline const Vec3 kFieldNed{16.5, 4.0, 52.9};      // the simulator's default field (µT), D = +13.62°

inline double declination_deg(const Vec3& f) { return std::atan2(f.y(), f.x()) * 180.0 / std::numbers::pi; }

// Yaw (true heading of the platform's x axis) of an attitude platform -> NED, degrees [0, 360).
inline double true_yaw_deg(const Quat& q) {
    const Mat3 r = q.toRotationMatrix();
    return wrap_360(std::atan2(r(1, 0), r(0, 0)) * 180.0 / std::numbers::pi);
}
// Gravity (down) in the platform frame.
inline Vec3 gravity_platform(const Quat& q) { return q.toRotationMatrix().transpose() * Vec3::UnitZ(); }

inline std::vector<Mat3> paper_mountings() {
    std::vector<Mat3> m;
    for (int k = 0; k < 6; ++k) m.push_back(rotation_from_rpy_deg(Vec3(0, 0, 60.0 * k)));
    for (int k = 0; k < 6; ++k)
        m.push_back(Eigen::AngleAxisd(60.0 * k * std::numbers::pi / 180.0, Vec3::UnitY()).toRotationMatrix() *
                    rotation_from_rpy_deg(Vec3(90, 0, 0)));
    return m;
}

// Twelve sensors with the screw configuration (paper Table 3, σ = 0.39 µT) in their own frames.
inline std::vector<emu::SensorTruth> screw_array() {
    std::vector<emu::SensorTruth> t;
    for (const Mat3& m : paper_mountings()) {
        emu::SensorTruth s = emu::paper_screw();
        s.mounting = m;
        t.push_back(s);
    }
    return t;
}

// Calibration of one sensor by lib/fit's calibrator (ALS, outlier rounds, verdict) from a uniform
// full-sphere sweep, HMC5843-quantised, Hm = |field| ("model"), with the fit's Cramér–Rao covariance.
struct FittedSensor {
    Calibration calibration;
    int samples = 0;
    std::optional<ParamCovariance> covariance;
    Verdict verdict = Verdict::rejected;
};
inline FittedSensor fit_sensor(const emu::SensorTruth& truth, std::uint64_t seed, int n = 3000,
                               const Vec3& field = kFieldNed) {
    emu::SimOptions o;
    o.samples = n;
    o.seed = seed;
    o.orientations = emu::Orientations::uniform;
    o.field_ned_uT = field;
    o.counts_per_gauss = kHmc5843Gain1;
    std::vector<Vec3> raw;
    for (const auto& s : emu::simulate(o, truth))
        if (!s.overflow) raw.push_back(s.raw_uT);
    CalibratorOptions opt;
    opt.field_norm_uT = field.norm();
    opt.field_norm_source = magcal::FieldNormSource::model;
    const CalibrationReport rep = calibrate(raw, opt);
    FittedSensor f;
    f.verdict = rep.verdict;
    if (!rep.fitted) return f;
    f.calibration = rep.calibration();
    f.samples = static_cast<int>(rep.used_samples);
    const CramerRaoBound crb = cramer_rao_bound(raw, rep.correction, rep.bias_uT, field.norm(), rep.sigma_uT);
    if (crb.determined) f.covariance = crb.covariance;
    return f;
}

// Simultaneous frames of all sensors.
struct ArrayFrame {
    double t_s = 0;
    Quat attitude = Quat::Identity();
    std::vector<Vec3> raw_uT;
};

// A level turn from emu::simulate (yaw_only: the same path for every seed), one noise seed per sensor.
inline std::vector<ArrayFrame> level_turn(const std::vector<emu::SensorTruth>& truths, int n, double rate_dps,
                                          std::uint64_t seed, const Vec3& field = kFieldNed) {
    std::vector<ArrayFrame> frames(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < truths.size(); ++i) {
        emu::SimOptions o;
        o.samples = n;
        o.seed = seed * 1000 + i;
        o.orientations = emu::Orientations::yaw_only;
        o.rate_dps = rate_dps;
        o.field_ned_uT = field;
        o.counts_per_gauss = kHmc5843Gain1;
        const auto s = emu::simulate(o, truths[i]);
        for (int k = 0; k < n; ++k) {
            frames[k].t_s = s[k].t_s;
            frames[k].attitude = s[k].attitude;
            frames[k].raw_uT.push_back(s[k].raw_uT);
        }
    }
    return frames;
}

// Simultaneous frames along any emu trajectory (tilted attitudes). emu::simulate draws a new path for each
// seed, so for independent noise per sensor on one common path the forward model raw = A·h + b + σ·n
// (paper eq. 8, as simulate() applies it) is evaluated here with emu's own counter-based normal numbers.
inline std::vector<ArrayFrame> along_path(const emu::Trajectory& path, const std::vector<emu::SensorTruth>& truths,
                                          int n, double rate_hz, std::uint64_t seed, const Vec3& field = kFieldNed) {
    std::vector<ArrayFrame> frames(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) {
        ArrayFrame& f = frames[k];
        f.t_s = k / rate_hz;
        f.attitude = path.attitude(f.t_s);
        const Vec3 h_platform = f.attitude.toRotationMatrix().transpose() * field;
        for (std::size_t i = 0; i < truths.size(); ++i) {
            const auto& t = truths[i];
            const std::uint64_t key = (static_cast<std::uint64_t>(k) * 64 + i) * 3;
            const Vec3 noise(emu::normal_from_key(seed, 7, key), emu::normal_from_key(seed, 7, key + 1),
                             emu::normal_from_key(seed, 7, key + 2));
            f.raw_uT.push_back(t.A * (t.mounting.transpose() * h_platform) + t.b_uT + t.noise_uT * noise);
        }
    }
    return frames;
}

// The array as lib/heading sees it: calibrations and the CONFIGURED mountings (may differ from the truth).
inline std::vector<ArraySensor> array_sensors(const std::vector<FittedSensor>& fits, const std::vector<Mat3>& mountings) {
    std::vector<ArraySensor> a;
    for (std::size_t i = 0; i < fits.size(); ++i) {
        ArraySensor s;
        s.calibration = fits[i].calibration;
        s.quality.samples = fits[i].samples;
        s.quality.covariance = fits[i].covariance;
        s.mounting = mountings[i];
        a.push_back(s);
    }
    return a;
}

inline std::vector<SensorReading> readings(const std::vector<ArraySensor>& sensors, const ArrayFrame& f) {
    std::vector<SensorReading> r(sensors.size());
    for (std::size_t i = 0; i < sensors.size(); ++i) r[i].field_sensor_uT = sensors[i].calibration.apply(f.raw_uT[i]);
    return r;
}

// Platform-frame calibrated vectors per frame and sensor, for estimate_alignment (configured mounting only).
inline std::vector<std::vector<Vec3>> platform_vectors(const std::vector<ArraySensor>& sensors,
                                                       const std::vector<ArrayFrame>& frames) {
    std::vector<std::vector<Vec3>> v;
    for (const auto& f : frames) {
        std::vector<Vec3> row;
        for (std::size_t i = 0; i < sensors.size(); ++i)
            row.push_back(sensors[i].mounting * sensors[i].calibration.apply(f.raw_uT[i]));
        v.push_back(row);
    }
    return v;
}

// The full pipeline of test_paper_heading.cpp: ALS calibration of each sensor, inter-sensor alignment and
// boresight from one reference level turn (seed 4). Used where a well-calibrated array is the starting point.
struct CalibratedArray {
    std::vector<emu::SensorTruth> truths;
    std::vector<ArraySensor> sensors;
};
inline CalibratedArray calibrated_screw_array() {
    CalibratedArray c;
    c.truths = screw_array();
    std::vector<FittedSensor> fits;
    for (std::size_t i = 0; i < c.truths.size(); ++i) fits.push_back(fit_sensor(c.truths[i], 500 + i));
    c.sensors = array_sensors(fits, paper_mountings());
    const auto turn = level_turn(c.truths, 1500, 14.4, 4);
    const AlignmentResult al = estimate_alignment(platform_vectors(c.sensors, turn));
    for (std::size_t i = 0; i < c.sensors.size(); ++i) apply_alignment(al.sensors[i], c.sensors[i].alignment);
    ArrayHeadingEstimator est(c.sensors, FieldReference::from_ned(kFieldNed));
    std::vector<Vec3> consensus;
    std::vector<Quat> attitude;
    for (const auto& f : turn) {
        consensus.push_back(est.estimate(readings(c.sensors, f)).field_platform_uT);
        attitude.push_back(f.attitude);
    }
    const Mat3 b = estimate_boresight(consensus, attitude, kFieldNed).rotation;
    for (auto& s : c.sensors) s.alignment = b * s.alignment;
    return c;
}

// The calibrated screw array, made once per test program (the fit of twelve sensors is not free).
inline const CalibratedArray& calibrated() {
    static const CalibratedArray c = calibrated_screw_array();
    return c;
}

}  // namespace magcal::test
