#include "fit/heading_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/angles.hpp"
#include "fit/level_fit.hpp"

namespace magcal {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;


double angle_between_deg(double a, double b) { return std::abs(wrap_180(a - b)); }

}  // namespace

Vec3 expected_field_sensor(const Vec3& f_ned, double heading_deg, const Vec3& gravity_platform, const Mat3& mounting) {
    const Mat3 rz = Eigen::AngleAxisd(heading_deg * kDeg, Vec3::UnitZ()).toRotationMatrix();
    const Mat3 l = level_rotation_of(gravity_platform);
    return mounting.transpose() * (l.transpose() * (rz.transpose() * f_ned));
}

HeadingFitReport fit_heading(std::span<const HeadingObservation> obs, const HeadingFitOptions& o) {
    HeadingFitReport out;
    CalibrationReport& rep = out.report;
    rep.method = FitMethod::ols;
    std::vector<HeadingObservation> ok;
    for (const auto& ob : obs) {
        rep.samples += ob.samples;
        if (ob.samples < o.min_samples_per_heading || !ob.mean_raw_uT.allFinite() || !ob.expected_uT.allFinite()) {
            add_reason(rep, "too_few_samples",
                       "the hold at " + std::to_string(int(std::lround(ob.heading_deg))) + "° has too few samples; it was left out",
                       Severity::warning);
            continue;
        }
        ok.push_back(ob);
        rep.used_samples += ob.samples;
    }
    if (ok.empty()) {
        add_reason(rep, "too_few_samples", "no heading hold with enough samples", Severity::fatal);
        set_verdict(rep);
        return out;
    }
    for (size_t i = 0; i < ok.size(); ++i)
        for (size_t j = i + 1; j < ok.size(); ++j)
            out.heading_spread_deg = std::max(out.heading_spread_deg, angle_between_deg(ok[i].heading_deg, ok[j].heading_deg));

    const Calibration cur = o.current ? *o.current : Calibration::identity();
    Vec3 gmean = Vec3::Zero();
    for (const auto& ob : ok) gmean += ob.gravity_sensor.normalized();
    const Mat3 l0 = level_rotation_of(gmean);
    Mat3 a = l0 * cur.distortion() * l0.transpose();  // in F0
    Vec3 b = l0 * cur.bias_uT;
    std::vector<Vec3> xs, hs;
    for (const auto& ob : ok) {
        xs.push_back(l0 * ob.mean_raw_uT);
        hs.push_back(l0 * ob.expected_uT);
    }
    const bool far = out.heading_spread_deg >= o.far_apart_deg;
    const size_t m = ok.size();
    if (far && m >= 2) {
        // Horizontal rows: x_xy − A_xy,z h_z = A2 h_xy + b_xy (least squares).
        const int k = m >= 3 ? 5 : 3;
        Eigen::MatrixXd d = Eigen::MatrixXd::Zero(2 * Eigen::Index(m), k);
        Eigen::VectorXd y(2 * Eigen::Index(m));
        for (size_t i = 0; i < m; ++i) {
            const Vec3& h = hs[i];
            const auto r = Eigen::Index(2 * i);
            y(r) = xs[i].x() - a(0, 2) * h.z();
            y(r + 1) = xs[i].y() - a(1, 2) * h.z();
            if (k == 5) {
                d.row(r) << h.x(), h.y(), 0, 1, 0;
                d.row(r + 1) << 0, h.x(), h.y(), 0, 1;
            } else {
                d.row(r) << h.x(), 1, 0;
                d.row(r + 1) << h.y(), 0, 1;
            }
        }
        const Eigen::VectorXd sol = d.colPivHouseholderQr().solve(y);
        if (k == 5) {
            a(0, 0) = sol(0);
            a(0, 1) = a(1, 0) = sol(1);
            a(1, 1) = sol(2);
            b.x() = sol(3);
            b.y() = sol(4);
            out.determined = {"bx", "by", "a_xx", "a_xy", "a_yy"};
        } else {
            a(0, 0) = a(1, 1) = sol(0);
            a(0, 1) = a(1, 0) = 0;
            b.x() = sol(1);
            b.y() = sol(2);
            out.determined = {"bx", "by", "a_xx", "a_yy"};
            add_reason(rep, "soft_iron_isotropic",
                       "two headings determine one horizontal scale (a_xx = a_yy, a_xy = 0); hold three or more for the full "
                       "horizontal soft iron", Severity::info);
        }
        const double dof = double(2 * m) - double(k);
        if (dof > 0) rep.sigma_uT = std::sqrt((d * sol - y).squaredNorm() / dof);
    } else {
        Eigen::Vector2d bxy = Eigen::Vector2d::Zero();
        for (size_t i = 0; i < m; ++i) bxy += (xs[i] - a * hs[i]).head<2>();
        b.head<2>() = bxy / double(m);
        out.determined = {"bx", "by"};
        if (m >= 2)
            add_reason(rep, "headings_close",
                       "the headings are less than " + std::to_string(int(o.far_apart_deg)) +
                           "° apart: only the bias was estimated", Severity::info);
    }
    double bz = 0;
    for (size_t i = 0; i < m; ++i) bz += xs[i].z() - a.row(2).head<2>().dot(hs[i].head<2>()) - a(2, 2) * hs[i].z();
    b.z() = bz / double(m);
    out.determined.insert(out.determined.begin() + 2, "bz");
    for (const char* name : {"a_xx", "a_xy", "a_yy", "a_xz", "a_yz", "a_zz"})
        if (std::find(out.determined.begin(), out.determined.end(), name) == out.determined.end())
            out.kept.push_back(name);
    if (!std::isfinite(rep.sigma_uT)) {
        double s = 0;
        for (const auto& ob : ok) s += ob.scatter_uT * ob.scatter_uT;
        rep.sigma_uT = std::sqrt(s / double(m));
    }

    const Mat3 a_s = l0.transpose() * a * l0;
    Mat3 corr = a_s.inverse();
    corr = 0.5 * (corr + corr.transpose()).eval();
    rep.fitted = true;
    rep.bias_uT = l0.transpose() * b;
    rep.correction = corr;
    rep.distortion = a_s;
    rep.field_norm_uT = hs.front().norm();
    rep.field_norm_source = FieldNormSource::model;
    Eigen::SelfAdjointEigenSolver<Mat3> ea(0.5 * (a_s + a_s.transpose()), Eigen::EigenvaluesOnly);
    rep.distortion_eigenvalues = ea.eigenvalues();
    rep.sigma_dof_corrected_uT = rep.sigma_uT;
    double rr = 0;
    for (size_t i = 0; i < m; ++i) rr += (a * hs[i] + b - xs[i]).squaredNorm();
    rep.residual_rms_uT = std::sqrt(rr / double(m));
    rep.coverage = double(m) / 4.0 > 1.0 ? 1.0 : double(m) / 4.0;
    if (ea.eigenvalues().minCoeff() < 0.5 || ea.eigenvalues().maxCoeff() > 2.0)
        add_reason(rep, "implausible_scale", "the fitted horizontal scale is outside [0.5, 2]: check the headings given",
                   Severity::fatal);
    const double range = o.sensor_range_uT ? *o.sensor_range_uT : 10.0 * rep.field_norm_uT;
    if (rep.bias_uT.norm() > range)
        add_reason(rep, "implausible_bias", "the fitted bias exceeds the sensor range: check the headings given",
                   Severity::fatal);
    set_verdict(rep);
    return out;
}

}  // namespace magcal
