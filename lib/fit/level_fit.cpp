#include "fit/level_fit.hpp"

#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "fit/ellipse_fit.hpp"
#include "fit/heading_coverage.hpp"

namespace magcal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}


// Out-of-plane spread of the points, as an angle of the turn's radius (95th percentile).
double tilt_variation_deg(std::span<const Vec3> v, double noise_uT) {
    Vec3 mean = Vec3::Zero();
    for (const auto& p : v) mean += p;
    mean /= double(v.size());
    Mat3 cov = Mat3::Zero();
    for (const auto& p : v) cov += (p - mean) * (p - mean).transpose();
    cov /= double(v.size());
    Eigen::SelfAdjointEigenSolver<Mat3> es(cov);
    const Vec3 normal = es.eigenvectors().col(0);
    const double radius = std::sqrt(es.eigenvalues()(1) + es.eigenvalues()(2));
    std::vector<double> d(v.size());
    for (size_t i = 0; i < v.size(); ++i) d[i] = std::abs(normal.dot(v[i] - mean));
    const auto k = d.begin() + std::ptrdiff_t(0.95 * double(d.size() - 1));
    std::nth_element(d.begin(), k, d.end());
    // Noise alone spreads ~2σ at the 95th percentile; only the excess is tilt.
    const double excess = std::sqrt(std::max(0.0, (*k) * (*k) - 4.0 * noise_uT * noise_uT));
    return std::asin(std::min(1.0, excess / radius)) / kDeg;
}

// Groups of nearly equal gravity directions (greedy, 1°); returns the group means of groups holding ≥ 10%.
std::vector<Vec3> tilt_groups(std::span<const Vec3> g) {
    std::vector<Vec3> sums;
    std::vector<int> counts;
    for (const auto& x : g) {
        const Vec3 u = x.normalized();
        size_t j = 0;
        for (; j < sums.size(); ++j)
            if (sums[j].normalized().dot(u) > std::cos(1.0 * kDeg)) break;
        if (j == sums.size()) {
            sums.push_back(Vec3::Zero());
            counts.push_back(0);
        }
        sums[j] += u;
        ++counts[j];
    }
    std::vector<Vec3> out;
    for (size_t j = 0; j < sums.size(); ++j)
        if (10 * counts[j] >= int(g.size())) out.push_back(sums[j].normalized());
    return out;
}

double max_angle_deg(const std::vector<Vec3>& dirs) {
    double best = 0;
    for (size_t i = 0; i < dirs.size(); ++i)
        for (size_t j = i + 1; j < dirs.size(); ++j)
            best = std::max(best, std::acos(std::clamp(dirs[i].dot(dirs[j]), -1.0, 1.0)) / kDeg);
    return best;
}

}  // namespace

Mat3 level_rotation_of(const Vec3& g) {
    const double roll = std::atan2(g.y(), g.z());
    const double pitch = std::atan2(-g.x(), std::hypot(g.y(), g.z()));
    return (Eigen::AngleAxisd(pitch, Vec3::UnitY()) * Eigen::AngleAxisd(roll, Vec3::UnitX())).toRotationMatrix();
}

LevelFitReport::LevelFitReport()
    : tilt_variation_deg(kNaN), heading_max_gap_deg(kNaN), heading_turned_deg(kNaN), horizontal_field_uT(kNaN),
      vertical_field_uT(kNaN) {}

LevelFitReport fit_level(std::span<const Vec3> raw_uT, std::span<const Vec3> gravity_sensor, const LevelFitOptions& o) {
    LevelFitReport out;
    CalibrationReport& rep = out.report;
    rep.method = FitMethod::als;
    rep.samples = std::int64_t(raw_uT.size());
    const bool per_sample = gravity_sensor.size() == raw_uT.size() && !raw_uT.empty();
    out.tilt_source = o.gravity_given && !gravity_sensor.empty() ? "given" : "assumed_level";

    // Valid rows and their gravity.
    std::vector<Vec3> x, g;
    x.reserve(raw_uT.size());
    g.reserve(raw_uT.size());
    for (size_t i = 0; i < raw_uT.size(); ++i) {
        const Vec3 gi = per_sample ? gravity_sensor[i] : gravity_sensor.empty() ? Vec3::UnitZ() : gravity_sensor[0];
        if (!raw_uT[i].allFinite() || !gi.allFinite() || gi.norm() == 0) {
            ++rep.invalid_samples;
            continue;
        }
        x.push_back(raw_uT[i]);
        g.push_back(gi.normalized());
    }
    if (rep.invalid_samples > 0)
        add_reason(rep, "invalid_samples", std::to_string(rep.invalid_samples) + " rows with NaN/inf were ignored",
                   Severity::info);
    rep.used_samples = std::int64_t(x.size());
    const std::int64_t n = rep.used_samples;
    if (n < o.min_samples) {
        add_reason(rep, "too_few_samples",
                   std::to_string(n) + " samples are too few for a level-turn fit (at least " +
                       std::to_string(o.min_samples) + ")", Severity::fatal);
        set_verdict(rep);
        return out;
    }
    if (n < o.recommended_samples)
        add_reason(rep, "too_few_samples", std::to_string(n) + " samples: " + std::to_string(o.recommended_samples) +
                                               " or more are recommended", Severity::warning);

    // F0 and the per-sample levelled points.
    Vec3 gmean = Vec3::Zero();
    for (const auto& gi : g) gmean += gi;
    const Mat3 l0 = level_rotation_of(gmean);
    out.level_from_sensor = l0;
    std::vector<Vec3> v(x.size());     // levelled raw
    std::vector<Vec3> xf(x.size());    // raw in F0
    std::vector<Mat3> rel;             // per-sample tilt relative to F0 (only when per-sample gravity)
    if (per_sample) rel.resize(x.size());
    std::vector<Vec2> p(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
        xf[i] = l0 * x[i];
        if (per_sample) {
            rel[i] = level_rotation_of(g[i]) * l0.transpose();
            v[i] = rel[i] * xf[i];
        } else {
            v[i] = xf[i];
        }
        p[i] = v[i].head<2>();
    }

    auto ell = fit_ellipse(p);
    if (!ell.ok()) {
        add_reason(rep, ell.error().code == "not_an_ellipse" ? "not_an_ellipse" : ell.error().code,
                   ell.error().message + ": the samples are not a level turn", Severity::fatal);
        set_verdict(rep);
        return out;
    }
    const EllipseFit& e = *ell;

    // Field components.
    const bool have_model = o.field_norm_uT && o.inclination_deg && *o.field_norm_uT > 0;
    const double hh = have_model ? *o.field_norm_uT * std::cos(*o.inclination_deg * kDeg) : e.mean_radius;
    const double zz = have_model ? *o.field_norm_uT * std::sin(*o.inclination_deg * kDeg) : kNaN;
    out.horizontal_field_uT = hh;
    out.vertical_field_uT = zz;
    const Mat2 m2 = e.circle_map(hh);
    const Mat2 a2 = m2.inverse();

    // Tilt: the levelled points lie in one plane for a level turn, whatever the soft iron.
    // The noise allowance: the chip's if known, else σ̂ capped at the noise_too_high warning level (a
    // tumbling sweep inflates σ̂ and must not excuse its own spread).
    const double noise = o.expected_noise_uT ? *o.expected_noise_uT : std::min(e.sigma, 0.05 * hh);
    out.tilt_variation_deg = tilt_variation_deg(v, noise);
    if (out.tilt_variation_deg > o.max_tilt_variation_deg)
        add_reason(rep, "tilt_unknown",
                   "the platform tilted by up to " + fmt("%.1f", out.tilt_variation_deg) + "° during the turn" +
                       (out.tilt_source == "given" ? " beyond the attitude given" : " and no attitude was given") +
                       ": a level calibration needs level turns (or SetAttitude); a tumbling sweep needs mode sphere",
                   Severity::fatal);
    else if (out.tilt_source == "assumed_level")
        add_reason(rep, "level_assumed", "no attitude was given: the turn was assumed level", Severity::info);

    // Heading coverage, in sample order, of the corrected horizontal direction.
    HeadingCoverage cov;
    std::vector<Vec2> hxy(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
        hxy[i] = m2 * (p[i] - e.centre);
        cov.add(std::atan2(-hxy[i].y(), hxy[i].x()) / kDeg);
    }
    out.heading_max_gap_deg = cov.max_gap_deg();
    out.heading_turned_deg = cov.turned_deg();
    rep.coverage = cov.fraction();

    // The z row and the horizontal bias.
    Mat3 a = Mat3::Identity();
    Vec3 b = Vec3::Zero();
    a.topLeftCorner<2, 2>() = a2;
    const auto groups = tilt_groups(g);
    out.tilt_groups = int(groups.size());
    double mean_vz = 0;
    for (const auto& vi : v) mean_vz += vi.z();
    mean_vz /= double(v.size());
    out.determined = {"bx", "by", "a_xx", "a_xy", "a_yy"};
    if (o.previous) {
        const Mat3 ap = l0 * o.previous->distortion() * l0.transpose();
        const Vec3 bp = l0 * o.previous->bias_uT;
        a.row(2) = ap.row(2);
        a.col(2) = ap.col(2);
        b.z() = bp.z();
        const double hz = std::isfinite(zz) ? zz : (mean_vz - bp.z()) / ap(2, 2);
        b.head<2>() = e.centre - a.block<2, 1>(0, 2) * hz;
        out.kept = {"bz", "a_xz", "a_yz", "a_zz"};
    } else if (std::isfinite(zz) && per_sample && groups.size() >= 2 && max_angle_deg(groups) >= o.distinct_tilt_deg) {
        // Several tilts: z row by least squares on the predicted field (in F0).
        Eigen::Matrix4d nn = Eigen::Matrix4d::Zero();
        Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
        std::vector<Vec3> hf(x.size());
        for (size_t i = 0; i < x.size(); ++i) {
            const Vec2 u = hxy[i].normalized() * hh;
            hf[i] = rel[i].transpose() * Vec3(u.x(), u.y(), zz);
            const Eigen::Vector4d row(hf[i].x(), hf[i].y(), hf[i].z(), 1.0);
            nn += row * row.transpose();
            rhs += row * xf[i].z();
        }
        const Eigen::Vector4d sc = nn.diagonal().cwiseSqrt().cwiseInverse();
        const Eigen::Matrix4d nn_s = sc.asDiagonal() * nn * sc.asDiagonal();
        const auto ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(nn_s, Eigen::EigenvaluesOnly).eigenvalues();
        if (ev(0) > 1e-8 * ev(3)) {
            const Eigen::Vector4d sol = nn.ldlt().solve(rhs);
            a(2, 0) = a(0, 2) = sol(0);
            a(2, 1) = a(1, 2) = sol(1);
            a(2, 2) = sol(2);
            b.z() = sol(3);
            Vec2 bxy = Vec2::Zero();
            for (size_t i = 0; i < x.size(); ++i)
                bxy += xf[i].head<2>() - a.topLeftCorner<2, 2>() * hf[i].head<2>() - a.block<2, 1>(0, 2) * hf[i].z();
            b.head<2>() = bxy / double(x.size());
            out.determined.insert(out.determined.end(), {"bz", "a_xz", "a_yz", "a_zz"});
        } else {
            b.head<2>() = e.centre;
            b.z() = mean_vz - zz;
            out.determined.push_back("bz");
            out.assumed = {"a_xz", "a_yz", "a_zz"};
        }
    } else {
        b.head<2>() = e.centre;
        if (std::isfinite(zz)) {
            b.z() = mean_vz - zz;
            out.determined.push_back("bz");
            out.assumed = {"a_xz", "a_yz", "a_zz"};
        } else {
            out.assumed = {"bz", "a_xz", "a_yz", "a_zz"};
            add_reason(rep, "vertical_assumed",
                       "no field model (norm and inclination) was given: the z offset is assumed zero", Severity::warning);
        }
    }

    // Back to the sensor frame.
    const Mat3 a_s = l0.transpose() * a * l0;
    Mat3 corr = a_s.inverse();
    corr = 0.5 * (corr + corr.transpose()).eval();
    rep.fitted = true;
    rep.field_norm_uT = std::isfinite(zz) ? std::hypot(hh, zz) : hh;
    rep.field_norm_source = have_model ? FieldNormSource::model : FieldNormSource::estimated;
    rep.bias_uT = l0.transpose() * b;
    rep.correction = corr;
    rep.distortion = a_s;
    Eigen::SelfAdjointEigenSolver<Mat3> ea(0.5 * (a_s + a_s.transpose()), Eigen::EigenvaluesOnly);
    rep.distortion_eigenvalues = ea.eigenvalues();
    rep.sigma_uT = e.sigma;
    rep.sigma_dof_corrected_uT = n > 5 ? e.sigma * std::sqrt(double(n) / double(n - 5)) : kNaN;
    rep.conditioning = e.conditioning;
    rep.s_hat = e.s_hat;
    double rr = 0, rr_raw = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        const double r = (corr * (x[i] - rep.bias_uT)).norm() - rep.field_norm_uT;
        const double r0 = x[i].norm() - rep.field_norm_uT;
        rr += r * r;
        rr_raw += r0 * r0;
    }
    rep.residual_rms_uT = std::sqrt(rr / double(n));
    rep.raw_residual_rms_uT = std::sqrt(rr_raw / double(n));

    // Judgement.
    if (e.conditioning < 1e-4)
        add_reason(rep, "ill_conditioned",
                   "the turn does not pin down the ellipse (conditioning " + fmt("%.2g", e.conditioning) + ")",
                   Severity::fatal);
    if (out.heading_max_gap_deg > o.max_gap_reject_deg)
        add_reason(rep, "poor_coverage",
                   "the headings have a gap of " + fmt("%.0f", out.heading_max_gap_deg) +
                       "°: turn through a full circle", Severity::fatal);
    else if (!cov.covered())
        add_reason(rep, "poor_coverage",
                   "the platform turned " + fmt("%.0f", out.heading_turned_deg) + "° with a widest heading gap of " +
                       fmt("%.0f", out.heading_max_gap_deg) + "°: a full turn with no gap over 30° is needed for a good fit",
                   Severity::warning);
    if (ea.eigenvalues().minCoeff() < 0.5 || ea.eigenvalues().maxCoeff() > 2.0)
        add_reason(rep, "implausible_scale",
                   "the fitted scale factors (" + fmt("%.3g", ea.eigenvalues().minCoeff()) + " to " +
                       fmt("%.3g", ea.eigenvalues().maxCoeff()) + ") are outside [0.5, 2]: check units and the field model",
                   Severity::fatal);
    const double range = o.sensor_range_uT ? *o.sensor_range_uT : 10.0 * rep.field_norm_uT;
    if (rep.bias_uT.norm() > range)
        add_reason(rep, "implausible_bias",
                   "the fitted bias (" + fmt("%.1f", rep.bias_uT.norm()) + " µT) exceeds the sensor range", Severity::fatal);
    const double rel_noise = e.sigma / hh;
    if (rel_noise > 0.25)
        add_reason(rep, "noise_too_high", "the scatter about the ellipse (" + fmt("%.3g", e.sigma) + " µT) is too large",
                   Severity::fatal);
    else if (rel_noise > 0.05)
        add_reason(rep, "noise_too_high", "the scatter about the ellipse (" + fmt("%.3g", e.sigma) + " µT) is high",
                   Severity::warning);
    if (e.root_fallback)
        add_reason(rep, "root_not_bracketed", "the ALS noise root was not bracketed; the ordinary least-squares ellipse is used",
                   Severity::warning);
    set_verdict(rep);
    return out;
}

}  // namespace magcal
