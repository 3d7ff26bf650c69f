// Wahba's problem and the inter-sensor alignment against rotations made for the test.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "array_sim.hpp"
#include "heading/alignment.hpp"
#include "heading/frames.hpp"

using namespace magcal;
using namespace magcal::test;

namespace {
Mat3 rot(double deg, const Vec3& axis) { return Eigen::AngleAxisd(deg * kDeg, axis.normalized()).toRotationMatrix(); }
}  // namespace

TEST(Wahba, RecoversAKnownRotation) {
    const Mat3 r = rot(37.0, Vec3(1, -2, 0.5));
    std::vector<Vec3> v, ref;
    for (int k = 0; k < 50; ++k) {
        const Vec3 d(std::cos(0.7 * k), std::sin(1.3 * k), std::cos(0.4 * k + 1));
        v.push_back(d);
        ref.push_back(r * d);
    }
    const WahbaResult w = solve_wahba(v, ref);
    EXPECT_TRUE(w.observable);
    EXPECT_LT(rotation_angle_deg(w.rotation.transpose() * r), 1e-9);
    EXPECT_NEAR(w.angle_deg, 37.0, 1e-9);
    EXPECT_TRUE(w.axis.isApprox(Vec3(1, -2, 0.5).normalized(), 1e-9));
    EXPECT_LT(w.rms_residual_uT, 1e-12);
    EXPECT_TRUE(is_rotation(w.rotation, 1e-12));
}

TEST(Wahba, PlanarVectorsStillDetermineAProperRotation) {
    // All vectors in one plane: s₃ = 0, the det correction must give a rotation, not a reflection.
    const Mat3 r = rot(-20.0, Vec3(0.3, 0.2, 1));
    std::vector<Vec3> v, ref;
    for (int k = 0; k < 12; ++k) {
        const Vec3 d(std::cos(k * 0.5), std::sin(k * 0.5), 0);
        v.push_back(d);
        ref.push_back(r * d);
    }
    const WahbaResult w = solve_wahba(v, ref);
    EXPECT_TRUE(w.observable);
    EXPECT_GT(w.rotation.determinant(), 0.0);
    EXPECT_LT(rotation_angle_deg(w.rotation.transpose() * r), 1e-9);
}

TEST(Wahba, OneDirectionIsNotObservable) {
    std::vector<Vec3> v(20, Vec3(16.5, 4, 52.9)), ref(20, rot(5, Vec3::UnitZ()) * Vec3(16.5, 4, 52.9));
    EXPECT_FALSE(solve_wahba(v, ref).observable);
    EXPECT_FALSE(solve_wahba({}, {}).observable);
}

TEST(InterSensorAlignment, RecoversSmallMountingErrorsRelativeToTheArray) {
    // Six ideal sensors (A = I, b = 0, σ = 0.39 µT) whose true mountings differ from the configured ones
    // by known small rotations E_i. Known answer: Q_i = Ē⁻¹·E_i (relative to the chordal mean Ē), and the
    // common Ē itself is not observable from the sensors. Tolerance: each rotation axis is estimated to
    // ≈ σ/(|h|·√(N/2)) = 0.39/(55.6·√1000) rad ≈ 0.013°, plus the reference's own noise: 0.05° is ~3σ.
    const std::vector<Mat3> errors = {rot(0.5, Vec3(1, 0, 0)), rot(1.0, Vec3(0, 1, 0)), rot(1.5, Vec3(0, 0, 1)),
                                      rot(0.8, Vec3(1, 1, 0)), rot(2.0, Vec3(-1, 0, 1)), Mat3::Identity()};
    std::vector<emu::SensorTruth> truths;
    std::vector<ArraySensor> sensors;
    for (std::size_t i = 0; i < errors.size(); ++i) {
        const Mat3 configured = paper_mountings()[2 * i];
        emu::SensorTruth t;
        t.noise_uT = 0.39;
        t.mounting = errors[i] * configured;
        truths.push_back(t);
        ArraySensor s;
        s.calibration = Calibration::identity(kFieldNed.norm());
        s.mounting = configured;
        sensors.push_back(s);
    }
    const auto path = emu::make_sweep(40.0, 3);
    const auto frames = along_path(*path, truths, 2000, 25.0, 5);
    const AlignmentResult al = estimate_alignment(platform_vectors(sensors, frames));
    ASSERT_TRUE(al.ok) << al.message;
    EXPECT_EQ(al.reference_sensors, 6);
    Mat3 sum = Mat3::Zero();
    for (const Mat3& e : errors) sum += e;
    const Mat3 mean = nearest_rotation(sum);
    for (std::size_t i = 0; i < errors.size(); ++i) {
        const Mat3 expected = mean.transpose() * errors[i];
        EXPECT_LT(rotation_angle_deg(al.sensors[i].rotation.transpose() * expected), 0.05) << al.sensors[i].message;
        EXPECT_FALSE(al.sensors[i].gross_error);
        EXPECT_NEAR(al.sensors[i].rms_residual_uT, 0.39 * std::sqrt(3.0), 0.1);   // only the noise is left
    }
}

TEST(InterSensorAlignment, AStillPlatformCannotBeAligned) {
    std::vector<std::vector<Vec3>> still(100, std::vector<Vec3>(4, Vec3(16.5, 4, 52.9)));
    const AlignmentResult al = estimate_alignment(still);
    EXPECT_FALSE(al.ok);
    for (const auto& a : al.sensors) {
        EXPECT_FALSE(a.observable);
        Mat3 m = Mat3::Identity();
        EXPECT_FALSE(apply_alignment(a, m));
        EXPECT_NE(a.message.find("not observable"), std::string::npos);
    }
    EXPECT_FALSE(estimate_alignment({}).ok);
}

TEST(Boresight, RecoversTheArrayRotationFromReferenceAttitudes) {
    // Consensus vectors rotated by a known 1.116° about −z (the Table 3 symmetric-root rotation, als.md §8.1)
    // against reference attitudes of a level turn: the boresight is its inverse.
    const Mat3 u = rot(1.116, Vec3(0.0120, 0.0041, -0.9999));
    const auto path = emu::make_yaw(12.0, 0.0);
    std::vector<Vec3> consensus;
    std::vector<Quat> att;
    for (int k = 0; k < 600; ++k) {
        const Quat q = path->attitude(k * 0.05);
        att.push_back(q);
        consensus.push_back(u * (q.toRotationMatrix().transpose() * kFieldNed));
    }
    const WahbaResult b = estimate_boresight(consensus, att, kFieldNed);
    EXPECT_TRUE(b.observable);
    EXPECT_LT(rotation_angle_deg(b.rotation * u), 1e-9);
    EXPECT_NEAR(b.angle_deg, 1.116, 1e-9);
}
