#include "model/validate.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace magcal {
namespace {

bool name_char(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'; }

std::string g(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

}  // namespace

bool valid_sensor_name(std::string_view name) {
    return !name.empty() && name.size() <= kSensorNameBytes && std::all_of(name.begin(), name.end(), name_char);
}

std::string escaped_name(std::string_view name) {
    constexpr std::size_t kShown = 64;
    std::string out;
    for (char c : name.substr(0, kShown)) {
        if (name_char(c) || c == '.' || c == ':' || c == '/' || c == '-') {
            out += c;
        } else {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned char>(c));
            out += buf;
        }
    }
    if (name.size() > kShown) out += "...";
    return out;
}

Status validate(const Calibration& c) {
    const Mat3& m = c.correction;
    if (!m.allFinite()) return Status::fail("not_finite", "the correction holds a NaN or infinite number");
    if (!c.bias_uT.allFinite()) return Status::fail("not_finite", "the bias (bias_uT) holds a NaN or infinite number");
    if (!std::isfinite(c.field_norm_uT)) return Status::fail("not_finite", "the field norm (field_norm_uT) is not a finite number");
    if (!std::isfinite(c.sigma_uT)) return Status::fail("not_finite", "σ̂ (sigma_uT) is not a finite number");
    if (c.bias_uT.cwiseAbs().maxCoeff() > kBiasMaxUT)
        return Status::fail("bias_out_of_range", "a bias component (bias_uT) exceeds " + g(kBiasMaxUT) +
                                                     " µT, far beyond any magnetometer's range");
    const double largest = m.cwiseAbs().maxCoeff();
    if (largest > kCorrectionElementMax)
        return Status::fail("correction_out_of_range", "the correction has an element beyond ±" + g(kCorrectionElementMax) +
                                                           "; a correction scales by about 1");
    if ((m - m.transpose()).cwiseAbs().maxCoeff() > kCorrectionSymmetryTolerance * std::max(1.0, largest))
        return Status::fail("not_symmetric", "the correction is not a symmetric matrix (h = correction·(raw − bias), A⁻¹ row-major)");
    const Mat3 sym = 0.5 * (m + m.transpose());
    if (Eigen::LLT<Mat3>(sym).info() != Eigen::Success)
        return Status::fail("not_positive_definite", "the correction is not positive definite (h = correction·(raw − bias), A⁻¹ row-major)");
    const double smallest = Eigen::SelfAdjointEigenSolver<Mat3>(sym, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
    if (!(smallest > 0))
        return Status::fail("not_positive_definite", "the correction is not positive definite (h = correction·(raw − bias), A⁻¹ row-major)");
    if (smallest < kCorrectionEigenvalueMin)
        return Status::fail("singular", "the correction is singular: an eigenvalue of " + g(smallest) + " (below " +
                                            g(kCorrectionEigenvalueMin) + ") erases the field along one axis");
    if (c.sigma_uT < 0) return Status::fail("negative_sigma", "σ̂ (sigma_uT) is negative");
    if (c.field_norm_uT < 0) return Status::fail("negative_field_norm", "the field norm (field_norm_uT) is negative");
    return {};
}

Status validate_import(const Calibration& c) {
    if (Status st = validate(c); !st) return st;
    if (c.field_norm_uT != 0 && !(c.field_norm_uT >= kFieldNormMinUT && c.field_norm_uT <= kFieldNormMaxUT))
        return Status::fail("field_norm_out_of_range", "the field norm (field_norm_uT) " + g(c.field_norm_uT) + " µT is outside " + g(kFieldNormMinUT) +
                                                           ".." + g(kFieldNormMaxUT) + " µT (0 = magcald's); no magnetic field on Earth is that");
    if (c.field_norm_uT > 0 && c.sigma_uT > c.field_norm_uT)
        return Status::fail("sigma_above_field", "σ̂ (sigma_uT) " + g(c.sigma_uT) + " µT is larger than the field it measures (" +
                                                     g(c.field_norm_uT) + " µT)");
    return {};
}

}  // namespace magcal
