#include "model/interference.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace magcal {

const char* to_string(LoadKind k) { return k == LoadKind::throttle ? "throttle" : "current_a"; }

InterferenceFit fit_interference(std::span<const InterferenceSample> samples, const InterferenceOptions& o) {
    InterferenceFit out;
    double t0 = 0, t1 = 0;
    bool any = false;
    for (const auto& s : samples) {
        if (!s.field_uT.allFinite() || !std::isfinite(s.load) || !std::isfinite(s.t_s)) continue;
        if (!any) {
            t0 = t1 = s.t_s;
            out.load_min = out.load_max = s.load;
            any = true;
        }
        t0 = std::min(t0, s.t_s);
        t1 = std::max(t1, s.t_s);
        out.load_min = std::min(out.load_min, s.load);
        out.load_max = std::max(out.load_max, s.load);
        ++out.samples;
    }
    const double span = t1 - t0;
    const double dt = std::max({o.baseline_knot_s, span / std::max(1, o.max_knots - 1), 1e-9});
    const int kn = any ? static_cast<int>(std::ceil(span / dt)) + 1 : 0;
    out.knots = kn;
    const int p = kn + 1;
    if (out.samples < p + 3) {
        out.message = "too few samples for the baseline and the load coefficient";
        return out;
    }
    if (!(out.load_max - out.load_min > o.min_load_span) || out.load_max == out.load_min) {
        out.message = "the load did not change: vary it during the interference calibration";
        return out;
    }

    // Normal equations: XᵀX (p×p, banded: each row has two hat functions and the load) and XᵀY (p×3).
    Eigen::MatrixXd xtx = Eigen::MatrixXd::Zero(p, p);
    Eigen::MatrixXd xty = Eigen::MatrixXd::Zero(p, 3);
    Vec3 yty = Vec3::Zero();
    for (const auto& s : samples) {
        if (!s.field_uT.allFinite() || !std::isfinite(s.load) || !std::isfinite(s.t_s)) continue;
        const double u = (s.t_s - t0) / dt;
        const int j = std::min(static_cast<int>(u), kn - 1);
        const double f = u - j;   // φ_j = 1 − f, φ_{j+1} = f
        int idx[3] = {j, std::min(j + 1, kn - 1), kn};
        double val[3] = {1.0 - f, j + 1 < kn ? f : 0.0, s.load};
        for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) xtx(idx[a], idx[b]) += val[a] * val[b];
            xty.row(idx[a]) += val[a] * s.field_uT.transpose();
        }
        yty += s.field_uT.cwiseProduct(s.field_uT);
    }
    // The hat functions sum to 1, so the knots are always determined when every interval has samples; a
    // tiny ridge keeps an empty interval (a gap in the data) from making XᵀX singular without moving k.
    const double ridge = 1e-9 * xtx.diagonal().maxCoeff();
    for (int i = 0; i < kn; ++i) xtx(i, i) += ridge;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(xtx);
    if (ldlt.info() != Eigen::Success) {
        out.message = "the baseline and the load cannot be told apart";
        return out;
    }
    const Eigen::MatrixXd beta = ldlt.solve(xty);
    Eigen::VectorXd e = Eigen::VectorXd::Zero(p);
    e(kn) = 1.0;
    const double inv_ll = ldlt.solve(e)(kn);
    // Σ(L − L̂)² = 1/[(XᵀX)⁻¹]_LL against the load's own variation about its mean: the share of the load
    // the baseline cannot imitate.
    double lsum = 0, l2 = 0;
    for (const auto& s : samples)
        if (s.field_uT.allFinite() && std::isfinite(s.load) && std::isfinite(s.t_s)) {
            lsum += s.load;
            l2 += s.load * s.load;
        }
    const double lvar = l2 - lsum * lsum / out.samples;
    out.load_share = inv_ll > 0 && lvar > 0 ? 1.0 / (inv_ll * lvar) : 0.0;
    if (!(out.load_share >= o.min_load_share)) {
        out.message = "the load changed only as slowly as the field: change it in steps faster than the baseline knots";
        return out;
    }
    const int dof = out.samples - p;
    double rss_total = 0;
    for (int a = 0; a < 3; ++a) {
        // RSS = yᵀy − βᵀXᵀy (normal equations)
        const double rss = std::max(0.0, yty(a) - beta.col(a).dot(xty.col(a)));
        out.k(a) = beta(kn, a);
        out.k_sigma(a) = std::sqrt(rss / dof * inv_ll);
        rss_total += rss;
    }
    out.residual_rms_uT = std::sqrt(rss_total / (3.0 * dof));
    out.determined = true;
    char buf[240];
    std::snprintf(buf, sizeof buf, "k = (%.3f, %.3f, %.3f) +- (%.3f, %.3f, %.3f) uT per unit load, %d samples, load %.3g..%.3g, "
                  "%.0f%% of its variation faster than the baseline",
                  out.k.x(), out.k.y(), out.k.z(), out.k_sigma.x(), out.k_sigma.y(), out.k_sigma.z(), out.samples,
                  out.load_min, out.load_max, 100 * out.load_share);
    out.message = buf;
    return out;
}

Calibration calibration_at_load(const Calibration& c, const Vec3& k, double load) {
    Calibration out = c;
    out.bias_uT = bias_at_load(c.bias_uT, k, load);
    return out;
}

ArduPilotMot to_ardupilot_mot(const Vec3& k, const Calibration& c, LoadKind kind) {
    ArduPilotMot m;
    m.motct = kind == LoadKind::throttle ? 1 : 2;
    m.mot_mG = -10.0 * (c.correction * k);
    return m;
}

std::string ardupilot_mot_params(const ArduPilotMot& m, int slot) {
    const std::string n = slot <= 1 ? "" : std::to_string(slot);
    std::string out = "COMPASS_MOTCT " + std::to_string(m.motct) + "\n";
    const char* axes = "XYZ";
    char buf[64];
    for (int a = 0; a < 3; ++a) {
        std::snprintf(buf, sizeof buf, "COMPASS_MOT%s_%c %.6g\n", n.c_str(), axes[a], m.mot_mG(a) + 0.0);
        out += buf;
    }
    return out;
}

}  // namespace magcal
