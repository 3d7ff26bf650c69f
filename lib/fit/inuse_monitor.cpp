#include "fit/inuse_monitor.hpp"

#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once
#include <cmath>
#include <limits>

namespace magcal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// P(χ²_k > x) for k = 1, 2, 3 (closed forms).
double chi2_survival(int k, double x) {
    const double e = std::erfc(std::sqrt(x / 2));
    if (k == 1) return e;
    if (k == 2) return std::exp(-x / 2);
    return e + std::sqrt(2 * x / M_PI) * std::exp(-x / 2);
}

// The χ²_k quantile with survival p (bisection; the survival is decreasing).
double chi2_limit(int k, double p) {
    double lo = 0, hi = 1000;
    for (int i = 0; i < 100; ++i) {
        const double mid = (lo + hi) / 2;
        (chi2_survival(k, mid) > p ? lo : hi) = mid;
    }
    return (lo + hi) / 2;
}

}  // namespace

const char* to_string(MonitorHealth h) {
    switch (h) {
        case MonitorHealth::ok: return "ok";
        case MonitorHealth::drifting: return "drifting";
        case MonitorHealth::unknown: return "unknown";
    }
    return "unknown";
}

LearnedHardIron::LearnedHardIron()
    : centre_uT(Vec3::Constant(kNaN)), drift_uT(Vec3::Constant(kNaN)), covariance_uT2(Mat3::Constant(kNaN)),
      residual_sigma_uT(kNaN), radius_uT(kNaN) {}

InUseMonitor::InUseMonitor(const MonitorCalibration& cal, const MonitorOptions& options) : o_(options) {
    decay_ = std::exp(-1.0 / (std::max(o_.tau_s, 1e-3) * std::max(o_.rate_hz, 1e-3)));
    for (int k = 1; k <= 3; ++k) chi2_limits_[k] = chi2_limit(k, o_.false_alarm_probability);
    reset(cal);
}

void InUseMonitor::reset(const MonitorCalibration& cal) {
    cal_ = cal;
    a_ = cal.correction.inverse();
    noise_cov_ = cal.sigma_uT * cal.sigma_uT * cal.correction * cal.correction.transpose();
    cal_cov_h_ = cal.correction * cal.bias_covariance_uT2 * cal.correction.transpose();
    clear_summaries();
    significant_for_s_ = 0;
    health_ = MonitorHealth::unknown;
    last_ = LearnedHardIron();
}

void InUseMonitor::add(const Vec3& h) noexcept {
    if (!h.allFinite()) return;
    if (have_last_ && h == last_h_) return;  // a chip's sample-and-hold repeat: no new information
    last_h_ = h;
    have_last_ = true;
    const double d = decay_, q = h.squaredNorm();
    w_ = d * w_ + 1;
    w2_ = d * d * w2_ + 1;
    sq_ = d * sq_ + q;
    sq2_ = d * sq2_ + q * q;
    s1_ = d * s1_ + h;
    s3_ = d * s3_ + q * h;
    s2_ = d * s2_ + h * h.transpose();
}

double InUseMonitor::effective_samples() const { return w2_ > 0 ? w_ * w_ / w2_ : 0.0; }

LearnedHardIron InUseMonitor::learn() const {
    LearnedHardIron r;
    const double neff = effective_samples();
    r.effective_samples = neff;
    if (!(neff >= o_.min_effective_samples)) return r;
    const double hm = cal_.field_norm_uT;
    const Vec3 m = s1_ / w_;
    const double mq = sq_ / w_;
    const Mat3 cov_raw = s2_ / w_ - m * m.transpose();
    const Vec3 cross_raw = s3_ / w_ - m * mq;   // Cov(h, |h|²)
    const double var_q = sq2_ / w_ - mq * mq;
    const Mat3 cov = cov_raw - noise_cov_;
    const Vec3 cross = cross_raw - 2 * noise_cov_ * m;
    Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
    const Vec3 lam = eig.eigenvalues();  // ascending
    const Mat3 v = eig.eigenvectors();
    const double sigma_cal = cal_.sigma_uT;
    // Judged directions: spread and ĉ's standard deviation along them (with the calibration's σ̂).
    bool judged[3];
    for (int k = 0; k < 3; ++k) {
        const double sd = hm * sigma_cal / std::sqrt(neff * std::max(lam[k], 1e-300));
        judged[k] = lam[k] >= o_.min_spread * hm * hm && sd <= sigma_cal;
    }
    // The largest eigenvalues are judged first: the judged set is a trailing range.
    int first = 3;
    while (first > 0 && judged[first - 1]) --first;
    r.judged_directions = 3 - first;
    if (r.judged_directions < 2) return r;
    r.determined = true;
    r.plane_only = r.judged_directions == 2;
    if (r.plane_only) r.normal = v.col(0);
    // c in the judged subspace: c = V diag(1/λ) Vᵀ cross/2.
    Vec3 c = Vec3::Zero();
    Mat3 cinv = Mat3::Zero();  // V diag(1/λ) Vᵀ over the judged directions
    for (int k = first; k < 3; ++k) cinv += v.col(k) * v.col(k).transpose() / lam[k];
    c = 0.5 * cinv * cross;
    // Residual of the raw window about that sphere: Var(q) − 4c·Cov(h,q) + 4cᵀCov(h)c, in µT via 2Hm.
    const double rss = std::max(0.0, var_q - 4 * c.dot(cross_raw) + 4 * c.dot(cov_raw * c));
    r.residual_sigma_uT = std::sqrt(rss) / (2 * hm);
    const double k0 = mq - 2 * m.dot(c);
    r.radius_uT = std::sqrt(std::max(0.0, k0 + c.squaredNorm()));
    const double sigma = std::max(sigma_cal, r.residual_sigma_uT);
    Mat3 proj = Mat3::Zero();
    for (int k = first; k < 3; ++k) proj += v.col(k) * v.col(k).transpose();
    const Mat3 cov_c = hm * hm * sigma * sigma / neff * cinv + proj * cal_cov_h_ * proj;
    r.centre_uT = c;
    r.drift_uT = a_ * c;
    r.covariance_uT2 = a_ * cov_c * a_.transpose();
    // d² in the judged subspace (pseudo-inverse through its eigenbasis).
    Eigen::SelfAdjointEigenSolver<Mat3> ec(cov_c);
    double d2 = 0;
    for (int k = 3 - r.judged_directions; k < 3; ++k) {
        const double t = ec.eigenvectors().col(k).dot(c);
        d2 += t * t / ec.eigenvalues()[k];
    }
    r.chi2 = d2;
    r.chi2_limit = chi2_limits_[r.judged_directions];
    r.significant = d2 > r.chi2_limit;
    r.consistent = r.residual_sigma_uT <= o_.sigma_ratio * sigma_cal;
    return r;
}

void InUseMonitor::clear_summaries() {
    w_ = w2_ = sq_ = sq2_ = 0;
    s1_.setZero();
    s3_.setZero();
    s2_.setZero();
    have_last_ = false;
}

MonitorHealth InUseMonitor::update(double dt_s) {
    LearnedHardIron now = learn();
    if (health_ == MonitorHealth::drifting) {
        // Drifting holds until a judged window finds no significant change. The summaries were
        // restarted when it began, so the old state's samples no longer mix into the new estimate;
        // until the new window is judged, the last estimate stands.
        if (now.determined) {
            last_ = now;
            if (!now.significant) health_ = MonitorHealth::ok, significant_for_s_ = 0;
        }
        return health_;
    }
    last_ = now;
    if (!now.determined) {
        significant_for_s_ = 0;
        health_ = MonitorHealth::unknown;
        return health_;
    }
    significant_for_s_ = now.significant ? significant_for_s_ + dt_s : 0.0;
    health_ = MonitorHealth::ok;
    if (significant_for_s_ >= o_.persist_s) {
        health_ = MonitorHealth::drifting;
        clear_summaries();  // learn the new state from its own samples only
    }
    return health_;
}

Vec3 InUseMonitor::drift_uT() const { return last_.determined ? last_.drift_uT : Vec3::Constant(kNaN); }

}  // namespace magcal
