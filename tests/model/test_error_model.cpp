// Known answers for the paper's error model (eqs. 7–9) and the symmetric factors of als.md §8.1.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "model/calibration.hpp"
#include "model/error_model.hpp"

namespace magcal {
namespace {

Mat3 table3_A() {
    Mat3 a;
    a << 1.0321, 0.0199, -0.0241, -0.0199, 1.0114, -0.0083, -0.0241, -0.0083, 1.0035;
    return a;
}

TEST(ErrorModel, IdentityComponentsGiveIdentity) {
    const ErrorModel m;
    EXPECT_TRUE(m.A().isApprox(Mat3::Identity()));
    EXPECT_TRUE(m.b_uT().isZero());
}

TEST(ErrorModel, CombinesAsEquation9) {
    // Known answer, by hand: S = diag(2,1,1), M = I, A_si = I + 0.1·e1e2ᵀ, b_hi = (1,2,3), b_so = (0,0,5):
    // A = [[2,0.2,0],[0,1,0],[0,0,1]], b = (2,2,8).
    ErrorModel m;
    m.scale = Vec3(2, 1, 1);
    m.soft_iron(0, 1) = 0.1;
    m.hard_iron_uT = Vec3(1, 2, 3);
    m.offset_uT = Vec3(0, 0, 5);
    Mat3 want;
    want << 2, 0.2, 0, 0, 1, 0, 0, 0, 1;
    EXPECT_TRUE(m.A().isApprox(want, 1e-15));
    EXPECT_TRUE(m.b_uT().isApprox(Vec3(2, 2, 8), 1e-15));
    // eq. 7 evaluated directly equals eq. 8.
    const Vec3 h(10, -20, 30);
    const Vec3 eq7 = m.scale.asDiagonal() * m.non_orthogonality * (m.soft_iron * h + m.hard_iron_uT) + m.offset_uT;
    EXPECT_TRUE(m.distort(h).isApprox(eq7, 1e-14));
}

TEST(ErrorModel, NonOrthogonalityFromAxes) {
    // Known answer: orthonormal axes give M = I; a y axis tilted by 1° toward x makes N·M = I and
    // M maps the tilted axis onto e2.
    EXPECT_TRUE(non_orthogonality_from_axes(Mat3::Identity()).isApprox(Mat3::Identity()));
    Mat3 n = Mat3::Identity();
    const double t = 1.0 * M_PI / 180;
    n.col(1) = Vec3(std::sin(t), std::cos(t), 0);
    const Mat3 m = non_orthogonality_from_axes(2.0 * n);  // lengths do not matter
    EXPECT_TRUE((m * n).isApprox(Mat3::Identity(), 1e-14));
    EXPECT_TRUE((m * n.col(1)).isApprox(Vec3::UnitY(), 1e-14));
}

TEST(ErrorModel, SymmetricFactorsOfTable3) {
    // Known answers: als.md §8.1 P = (AAᵀ)^½, P⁻¹, and the unrecoverable rotation U = P⁻¹A of 1.1160°.
    Mat3 p, p_inv;
    p << 1.0322899466, -0.0001990690, -0.0241796729, -0.0001990690, 1.0115976468, -0.0080635762,
        -0.0241796729, -0.0080635762, 1.0035000110;
    p_inv << 0.9692672718, 0.0003769274, 0.0233578522, 0.0003769274, 0.9885987844, 0.0079529203,
        0.0233578522, 0.0079529203, 0.9971389170;
    EXPECT_LT((symmetric_distortion(table3_A()) - p).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((symmetric_correction(table3_A()) - p_inv).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(unrecoverable_rotation_deg(table3_A()), 1.1160, 5e-4);
    // A symmetric positive-definite A is its own factor: no hidden rotation.
    const Mat3 s = symmetric_distortion(table3_A());
    EXPECT_NEAR(unrecoverable_rotation_deg(s), 0.0, 1e-6);
}

TEST(ErrorModel, CalibrationInvertsTheSymmetricModel) {
    // Known answer: with A symmetric, Calibration{A⁻¹, b}.apply(A h + b) = h.
    ErrorModel m;
    m.soft_iron = symmetric_distortion(table3_A());
    m.hard_iron_uT = Vec3(4.29, 44.15, -27.86);
    Calibration c;
    c.correction = symmetric_correction(m.A());
    c.bias_uT = m.b_uT();
    const Vec3 h(16.5, 4.0, 52.9);
    EXPECT_TRUE(c.apply(m.distort(h)).isApprox(h, 1e-12));
    EXPECT_TRUE(c.distortion().isApprox(m.A(), 1e-12));
}

}  // namespace
}  // namespace magcal
