#include "fit/calibrator.hpp"

#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "fit/robust_start.hpp"
#include "fit/state_change.hpp"
#include "fit/uncertainty.hpp"

namespace magcal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}


double median_in_place(std::vector<double>& v) {
    if (v.empty()) return kNaN;
    const auto mid = v.begin() + v.size() / 2;
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

// |‖h‖ − Hm| for every retained sample under a fit.
std::vector<double> radial_residuals(std::span<const Vec3> x, const EllipsoidFit& f) {
    std::vector<double> r(x.size());
    for (size_t i = 0; i < x.size(); ++i) r[i] = (f.correction * (x[i] - f.bias_uT)).norm() - f.field_norm_uT;
    return r;
}

double rms_of(const std::vector<double>& r, const std::vector<char>& keep) {
    double s = 0;
    std::int64_t n = 0;
    for (size_t i = 0; i < r.size(); ++i)
        if (keep[i]) {
            s += r[i] * r[i];
            ++n;
        }
    return n ? std::sqrt(s / double(n)) : kNaN;
}

void coverage_sentence_and_fill(CalibrationReport& rep, const CoverageGrid& grid) {
    rep.coverage = grid.fraction();
    rep.missing_regions = grid.missing_regions();
}

std::string missing_phrase(const std::vector<MissingRegion>& regions) {
    std::string s;
    for (size_t i = 0; i < regions.size() && i < 3; ++i) {
        if (i) s += "; ";
        s += regions[i].phrase;
    }
    return s;
}

// Fills the numbers of the report from a successful fit.
void fill_fit(CalibrationReport& rep, const EllipsoidFit& f, const CalibratorOptions& o) {
    rep.fitted = true;
    rep.field_norm_uT = f.field_norm_uT;
    rep.field_norm_source = f.field_norm_estimated ? FieldNormSource::estimated : o.field_norm_source;
    rep.bias_uT = f.bias_uT;
    rep.correction = f.correction;
    rep.distortion = f.distortion;
    Eigen::SelfAdjointEigenSolver<Mat3> e(f.distortion, Eigen::EigenvaluesOnly);
    rep.distortion_eigenvalues = e.eigenvalues();
    rep.sigma_uT = f.sigma_uT;
    rep.sigma_dof_corrected_uT = f.sigma_dof_corrected_uT;
    rep.conditioning = f.conditioning;
    rep.s_hat = f.s_hat;
    rep.lambda_min_psi0 = f.lambda_min_psi0;
    rep.used_samples = f.samples;
}

}  // namespace

void judge_calibration(CalibrationReport& rep, const CalibratorOptions& o, double data_radius_uT) {
    const Vec3& ev = rep.distortion_eigenvalues;
    if (ev.minCoeff() < o.scale_min || ev.maxCoeff() > o.scale_max)
        add_reason(rep, "implausible_scale",
                   "the fitted scale factors (" + fmt("%.3g", ev.minCoeff()) + " to " + fmt("%.3g", ev.maxCoeff()) +
                       ") are outside [" + fmt("%.2g", o.scale_min) + ", " + fmt("%.2g", o.scale_max) +
                       "]: check the units of the samples and the field norm", Severity::fatal);

    if (o.sensor_range_uT) {
        // Axis i reads at most |b_i| + Hm·‖row i of A‖ (the ellipsoid's extent along it).
        int axis = 0;
        double peak = -1;
        for (int i = 0; i < 3; ++i) {
            const double v = std::abs(rep.bias_uT[i]) + rep.field_norm_uT * rep.distortion.row(i).norm();
            if (v > peak) peak = v, axis = i;
        }
        if (peak > *o.sensor_range_uT) {
            const char* name[3] = {"x", "y", "z"};
            add_reason(rep, "implausible_bias",
                       std::string("the ") + name[axis] + " axis would read up to " + fmt("%.1f", peak) + " µT (bias " +
                           fmt("%.1f", rep.bias_uT[axis]) + " µT plus the field), beyond the sensor's range of ±" +
                           fmt("%.1f", *o.sensor_range_uT) + " µT: it saturates. Move the magnet or steel away from the "
                           "sensor, or choose a gain with a larger range", Severity::fatal);
        }
    } else if (rep.bias_uT.norm() > 10.0 * rep.field_norm_uT) {
        add_reason(rep, "implausible_bias",
                   "the fitted bias (" + fmt("%.1f", rep.bias_uT.norm()) + " µT) is more than 10× the field (" +
                       fmt("%.1f", rep.field_norm_uT) + " µT); the sensor's range is not known, so whether it "
                       "saturates cannot be judged: give it (--range-uT)", Severity::warning);
    }

    if (o.field_norm_uT && o.units_trusted && std::isfinite(data_radius_uT)) {
        const double radius = data_radius_uT;
        const double hm = *o.field_norm_uT;
        if (std::abs(radius - hm) > o.field_norm_tolerance * hm)
            add_reason(rep, "field_norm_mismatch",
                       "the samples' mean radius is " + fmt("%.2f", radius) + " µT but the field norm Hm is " +
                           fmt("%.2f", hm) + " µT (" + fmt("%+.1f", 100 * (radius / hm - 1)) +
                           "%): the field here is not the model's (indoors, near steel) or the location or units are wrong",
                       Severity::warning);
    }

    const double rel = rep.sigma_uT / rep.field_norm_uT;
    if (rel > o.relative_noise_reject)
        add_reason(rep, "noise_too_high",
                   "the scatter about the ellipsoid (" + fmt("%.3g", rep.sigma_uT) + " µT) is too large for a calibration: "
                   "the field changed during the sweep, or iron moved near the sensor", Severity::fatal);
    else if (rel > o.relative_noise_warn)
        add_reason(rep, "noise_too_high",
                   "the scatter about the ellipsoid (" + fmt("%.3g", rep.sigma_uT) + " µT) is high for a magnetometer",
                   Severity::warning);
    else if (o.expected_noise_uT && rep.sigma_uT > o.expected_noise_factor * *o.expected_noise_uT)
        add_reason(rep, "noise_too_high",
                   "the estimated noise (" + fmt("%.3g", rep.sigma_uT) + " µT) is more than " +
                       fmt("%.3g", o.expected_noise_factor) + "× the sensor's " + fmt("%.3g", *o.expected_noise_uT) +
                       " µT: the field changed during the sweep (moving iron, a second distortion state) or the "
                       "ellipsoid model does not hold", Severity::warning);
}

namespace {

void judge(CalibrationReport& rep, const EllipsoidFit& f, const CalibratorOptions& o, bool have_samples) {
    // The count is of the samples the sweep collected (the fitted ones and the outliers removed from
    // them): how long the platform was turned is what min/recommended_samples ask of the person holding
    // it. The outliers have their own rule (outliers_removed, too_many_outliers); counting only the
    // inliers made a sweep that stopped at exactly 300 "poor" when the refit dropped one spike (VM test).
    const std::int64_t n = rep.used_samples + rep.outliers_removed;
    if (n < o.min_samples)
        add_reason(rep, "too_few_samples",
                   std::to_string(n) + " samples are too few for a trustworthy fit (at least " +
                       std::to_string(o.min_samples) + ")", Severity::fatal);
    else if (n < o.recommended_samples)
        add_reason(rep, "too_few_samples",
                   std::to_string(n) + " samples: the fit works, but " + std::to_string(o.recommended_samples) +
                       " or more are recommended", Severity::warning);

    const char* cond_what = f.method == FitMethod::sphere ? "the sphere fit's normal matrix" : "Ψ(ŝ)";
    if (f.conditioning < o.conditioning_reject)
        add_reason(rep, "ill_conditioned",
                   "the samples do not pin down the ellipsoid (conditioning " + fmt("%.2g", f.conditioning) + " of " +
                       cond_what + "): turn the sensor through many more orientations, not only about one axis",
                   Severity::fatal);
    else if (f.conditioning < o.conditioning_warn)
        add_reason(rep, "ill_conditioned",
                   "the ellipsoid is only weakly determined (conditioning " + fmt("%.2g", f.conditioning) +
                       "): more varied orientations would help", Severity::warning);

    if (have_samples) {
        const std::string where = rep.missing_regions.empty() ? std::string()
                                                              : " Missing: " + missing_phrase(rep.missing_regions) + ".";
        if (rep.coverage < o.coverage_min)
            add_reason(rep, "poor_coverage",
                       "only " + fmt("%.0f", 100 * rep.coverage) + "% of the directions were seen." + where,
                       Severity::fatal);
        else if (rep.coverage < o.coverage_good)
            add_reason(rep, "poor_coverage",
                       fmt("%.0f", 100 * rep.coverage) + "% of the directions were seen; the fit is less certain." + where,
                       Severity::warning);
    }

    // The field norm the data show: the fitted ellipsoid's geometric-mean radius det(E_x)^(−1/6).
    const double radius = f.shape.allFinite() && f.shape.determinant() > 0 ? std::pow(f.shape.determinant(), -1.0 / 6.0) : kNaN;
    judge_calibration(rep, o, radius);

    if (f.root_fallback)
        add_reason(rep, "root_not_bracketed",
                   "the ALS noise root was not bracketed; the ordinary least-squares solution is reported", Severity::warning);
}

CalibrationReport calibrate_single(const MomentAccumulator& acc0, std::span<const Vec3> kept_samples,
                                   const CalibratorOptions& o, CalibrationReport rep) {
    rep.method = o.method;
    const bool have_samples = !kept_samples.empty();
    MomentAccumulator acc = acc0;
    rep.used_samples = acc.count();

    auto fit = fit_ellipsoid(acc, o.method, o.field_norm_uT);
    std::vector<char> keep(kept_samples.size(), 1);
    // The outlier gate of a fit over the kept samples: k·max(min(σ̂, 1.4826·MAD), 1e-6·Hm).
    auto gate_of = [&](const EllipsoidFit& f, const std::vector<double>& r) {
        std::vector<double> a;
        a.reserve(r.size());
        for (size_t i = 0; i < r.size(); ++i)
            if (keep[i]) a.push_back(std::abs(r[i]));
        const double mad_sigma = 1.4826 * median_in_place(a);
        const double fit_sigma = o.method == FitMethod::als ? f.sigma_uT : rms_of(r, keep);
        return o.outlier_sigmas * std::max(std::min(fit_sigma, mad_sigma), 1e-6 * f.field_norm_uT);
    };
    // Robust start: the consistent majority begins the outlier rounds. A plain fit pulled off by many
    // outliers can hide them all inside its own gate, so this does not depend on the first fit; on clean
    // data the first round takes back every sample within the gate and the result is the plain fit's.
    std::string plain_failure;
    if (have_samples && o.robust_start && o.outlier_sigmas > 0 && kept_samples.size() >= 20) {
        const RobustStart rs = robust_start(kept_samples);
        if (rs.found && 2 * rs.inliers >= std::int64_t(kept_samples.size())) {
            MomentAccumulator trial = acc;
            for (size_t i = 0; i < kept_samples.size(); ++i)
                if (!rs.inlier[i]) trial.remove(kept_samples[i]);
            auto refit = fit_ellipsoid(trial, o.method, o.field_norm_uT);
            if (refit.ok()) {
                if (!fit.ok()) plain_failure = fit.error().code;
                acc = trial;
                keep = rs.inlier;
                fit = std::move(refit);
                rep.robust_start_used = true;
            }
        }
    }
    // Outlier rounds (als.md §7 row 2).
    if (fit.ok() && have_samples && o.outlier_sigmas > 0) {
        for (int round = 0; round < o.outlier_rounds; ++round) {
            const auto r = radial_residuals(kept_samples, *fit);
            const double gate = gate_of(*fit, r);
            std::vector<char> next(keep.size());
            std::int64_t n_out = 0;
            for (size_t i = 0; i < r.size(); ++i) {
                next[i] = std::abs(r[i]) <= gate;
                n_out += !next[i];
            }
            if (next == keep || 2 * n_out > std::int64_t(r.size())) break;
            MomentAccumulator trial = acc;
            for (size_t i = 0; i < r.size(); ++i)
                if (keep[i] && !next[i]) trial.remove(kept_samples[i]);
                else if (!keep[i] && next[i]) trial.add(kept_samples[i]);
            auto refit = fit_ellipsoid(trial, o.method, o.field_norm_uT);
            if (!refit.ok()) break;  // keep the last good fit rather than a failed refit
            acc = trial;
            keep = std::move(next);
            fit = std::move(refit);
        }
    }
    rep.used_samples = acc.count();
    rep.outliers_removed = std::count(keep.begin(), keep.end(), 0);

    CoverageGrid grid(o.coverage);
    if (!fit.ok()) {
        add_reason(rep, fit.error().code, fit.error().message, Severity::fatal);
        if (have_samples) {  // where the samples are, relative to their mean: explains most failures
            const Vec3 m = acc.mean_uT();
            for (const auto& x : kept_samples) grid.add(x - m);
            coverage_sentence_and_fill(rep, grid);
            if (rep.coverage < o.coverage_min)
                add_reason(rep, "poor_coverage",
                           "only " + fmt("%.0f", 100 * rep.coverage) + "% of the directions were seen. Missing: " +
                               missing_phrase(rep.missing_regions) + ".", Severity::fatal);
        }
        if (rep.used_samples < o.min_samples && fit.error().code != "too_few_samples")
            add_reason(rep, "too_few_samples",
                       std::to_string(rep.used_samples) + " samples are too few (at least " +
                           std::to_string(o.min_samples) + ")", Severity::fatal);
        set_verdict(rep);
        return rep;
    }
    fill_fit(rep, *fit, o);

    if (have_samples) {
        const Calibration cal = fit->calibration();
        double raw_sum = 0, raw_sq = 0, cal_sum = 0, cal_sq = 0, res_sq = 0, raw_res_sq = 0;
        std::vector<Vec3> used;
        used.reserve(kept_samples.size());
        for (size_t i = 0; i < kept_samples.size(); ++i) {
            if (!keep[i]) continue;
            const Vec3& x = kept_samples[i];
            const Vec3 h = cal.apply(x);
            const double rn = x.norm(), hn = h.norm();
            raw_sum += rn, raw_sq += rn * rn, cal_sum += hn, cal_sq += hn * hn;
            res_sq += (hn - rep.field_norm_uT) * (hn - rep.field_norm_uT);
            raw_res_sq += (rn - rep.field_norm_uT) * (rn - rep.field_norm_uT);
            grid.add(h);
            used.push_back(x);
        }
        // A wrong calibration can spread the directions of poor data (a flat circle) over the sphere;
        // the directions about the data's mean cannot. Report the smaller coverage of the two.
        CoverageGrid about_mean(o.coverage);
        const Vec3 m = acc.mean_uT();
        for (const auto& x : used) about_mean.add(x - m);
        const double n = double(used.size());
        auto rel_spread = [n](double sum, double sq) {
            const double mean = sum / n;
            return std::sqrt(std::max(0.0, sq / n - mean * mean)) / mean;
        };
        rep.residual_rms_uT = std::sqrt(res_sq / n);
        rep.raw_residual_rms_uT = std::sqrt(raw_res_sq / n);
        rep.raw_norm_rel_spread = rel_spread(raw_sum, raw_sq);
        rep.calibrated_norm_rel_spread = rel_spread(cal_sum, cal_sq);
        coverage_sentence_and_fill(rep, about_mean.fraction() < grid.fraction() ? about_mean : grid);
        if (o.method != FitMethod::als) rep.sigma_uT = rep.sigma_dof_corrected_uT = rep.residual_rms_uT;
        if (o.compute_uncertainty) {
            const auto crb = cramer_rao_bound(used, rep.correction, rep.bias_uT, rep.field_norm_uT, rep.sigma_uT);
            rep.bias_rms_bound_uT = crb.bias_rms_uT;
            rep.correction_rel_rms_bound = crb.correction_rel_rms;
            if (crb.determined && crb.covariance.allFinite()) rep.covariance = crb.covariance;
        }
    } else {
        add_reason(rep, "no_retained_samples",
                   "no samples were retained: residuals, coverage and outlier removal are not available", Severity::info);
    }

    judge(rep, *fit, o, have_samples);
    if (rep.outliers_removed > 0) {
        const double frac = double(rep.outliers_removed) / double(kept_samples.size());
        const bool rescued = !plain_failure.empty();
        add_reason(rep, "outliers_removed",
                   std::to_string(rep.outliers_removed) + " samples (" + fmt("%.1f", 100 * frac) +
                       "%) far from the ellipsoid were left out" +
                       (rescued ? std::string(": with them the samples form no ellipsoid (") + plain_failure +
                                      "), without them they do; a brief disturbance during the sweep"
                                : std::string()),
                   frac > 0.1 || rescued ? Severity::warning : Severity::info);
        if (frac > o.outlier_fraction_reject)
            add_reason(rep, "too_many_outliers",
                       fmt("%.0f", 100 * frac) + "% of the samples had to be removed (more than " +
                           fmt("%.0f", 100 * o.outlier_fraction_reject) +
                           "%): they do not come from one ellipsoid. Repeat the sweep away from moving iron",
                       Severity::fatal);
    }
    set_verdict(rep);
    return rep;
}

std::string where_text(double v, bool seconds) { return seconds ? fmt("%.1f s", v) : "sample " + fmt("%.0f", v); }

// State changes first (state_change.hpp): the longest consistent segment is fitted, the others are
// reported. index: input index of each kept sample; t: their times (seconds) or empty.
CalibrationReport calibrate_core(const MomentAccumulator& acc0, std::span<const Vec3> kept, std::span<const double> t,
                                 std::span<const std::int64_t> index, const CalibratorOptions& o, CalibrationReport rep) {
    rep.times_given = !t.empty();
    if (kept.empty()) return calibrate_single(acc0, kept, o, std::move(rep));
    std::vector<StateSegment> segs;
    if (o.detect_state_change) {
        StateChangeOptions so;
        so.sigma_ratio = o.state_change_sigma_ratio;
        so.min_segment = o.min_samples;
        so.expected_noise_uT = o.expected_noise_uT;
        so.conditioning_min = o.conditioning_reject;
        so.coverage_min = o.coverage_min;
        segs = find_state_segments(kept, so);
    }
    if (segs.empty()) segs.push_back({0, kept.size(), 0.0});
    std::size_t used = 0;
    // The longest good segment: one whose own ALS fit is usable (finite σ̂) before any that is not.
    auto better = [&](const StateSegment& x, const StateSegment& y) {
        const bool gx = std::isfinite(x.sigma_uT), gy = std::isfinite(y.sigma_uT);
        return gx != gy ? gx : x.end - x.begin > y.end - y.begin;
    };
    for (std::size_t i = 1; i < segs.size(); ++i)
        if (better(segs[i], segs[used])) used = i;
    auto at = [&](std::size_t k) { return t.empty() ? double(index[k]) : t[k]; };
    for (std::size_t i = 0; i < segs.size(); ++i) {
        FitSegment f;
        f.first = index[segs[i].begin];
        f.last = index[segs[i].end - 1];
        f.start = at(segs[i].begin);
        f.end = at(segs[i].end - 1);
        f.samples = std::int64_t(segs[i].end - segs[i].begin);
        f.used = i == used;
        rep.segments.push_back(f);
    }
    if (segs.size() == 1) return calibrate_single(acc0, kept, o, std::move(rep));

    const StateSegment& u = segs[used];
    MomentAccumulator acc(acc0.centre_uT(), acc0.scale_uT());
    for (std::size_t k = u.begin; k < u.end; ++k) acc.add(kept[k]);
    rep = calibrate_single(acc, kept.subspan(u.begin, u.end - u.begin), o, std::move(rep));
    std::string changes;
    for (std::size_t i = 1; i < segs.size(); ++i) changes += (i > 1 ? ", " : "") + where_text(at(segs[i].begin), !t.empty());
    add_reason(rep, "state_change",
               "the distortion changed during the recording (at " + changes + "): the fit uses the longest consistent part, " +
                   where_text(at(u.begin), !t.empty()) + " to " + where_text(at(u.end - 1), !t.empty()) + " (" +
                   std::to_string(u.end - u.begin) + " of " + std::to_string(kept.size()) +
                   " samples). Keep the platform away from moving iron (doors, tools, magnets, vehicles) and repeat the sweep",
               Severity::warning);
    set_verdict(rep);
    return rep;
}

}  // namespace

void add_reason(CalibrationReport& r, std::string code, std::string sentence, Severity s) {
    for (auto& existing : r.reasons)
        if (existing.code == code) {  // one entry per code: keep the most severe
            if (s > existing.severity) existing = Reason{std::move(code), std::move(sentence), s};
            return;
        }
    r.reasons.push_back(Reason{std::move(code), std::move(sentence), s});
}

void set_verdict(CalibrationReport& r) {
    Severity worst = Severity::info;
    for (const auto& x : r.reasons) worst = std::max(worst, x.severity);
    r.verdict = worst == Severity::fatal ? Verdict::rejected : worst == Severity::warning ? Verdict::poor : Verdict::good;
}

std::string_view to_string(FieldNormSource s) {
    switch (s) {
        case FieldNormSource::given: return "given";
        case FieldNormSource::model: return "model";
        case FieldNormSource::estimated: return "estimated";
    }
    return "?";
}

std::optional<FieldNormSource> parse_field_norm_source(std::string_view name) {
    for (FieldNormSource s : {FieldNormSource::given, FieldNormSource::model, FieldNormSource::estimated})
        if (name == to_string(s)) return s;
    return std::nullopt;
}

std::string_view to_string(CalibrationMode m) {
    switch (m) {
        case CalibrationMode::sphere: return "sphere";
        case CalibrationMode::level: return "level";
        case CalibrationMode::heading: return "heading";
        case CalibrationMode::interference: return "interference";
    }
    return "?";
}

std::optional<CalibrationMode> parse_calibration_mode(std::string_view name) {
    for (CalibrationMode m : {CalibrationMode::sphere, CalibrationMode::level, CalibrationMode::heading, CalibrationMode::interference})
        if (name == to_string(m)) return m;
    return std::nullopt;
}

std::string_view to_string(Verdict v) {
    switch (v) {
        case Verdict::good: return "good";
        case Verdict::poor: return "poor";
        case Verdict::rejected: return "rejected";
    }
    return "?";
}

std::string_view to_string(Severity s) {
    switch (s) {
        case Severity::info: return "info";
        case Severity::warning: return "warning";
        case Severity::fatal: return "fatal";
    }
    return "?";
}

CalibrationReport::CalibrationReport()
    : field_norm_uT(kNaN),
      bias_uT(Vec3::Constant(kNaN)),
      correction(Mat3::Constant(kNaN)),
      distortion(Mat3::Constant(kNaN)),
      distortion_eigenvalues(Vec3::Constant(kNaN)),
      sigma_uT(kNaN),
      sigma_dof_corrected_uT(kNaN),
      residual_rms_uT(kNaN),
      raw_residual_rms_uT(kNaN),
      raw_norm_rel_spread(kNaN),
      calibrated_norm_rel_spread(kNaN),
      coverage(kNaN),
      conditioning(kNaN),
      s_hat(kNaN),
      lambda_min_psi0(kNaN),
      bias_rms_bound_uT(kNaN),
      correction_rel_rms_bound(kNaN) {}

std::vector<std::string> CalibrationReport::reason_codes() const {
    std::vector<std::string> c;
    for (const auto& r : reasons) c.push_back(r.code);
    return c;
}

bool CalibrationReport::has_reason(std::string_view code) const {
    return std::any_of(reasons.begin(), reasons.end(), [&](const Reason& r) { return r.code == code; });
}

Calibration CalibrationReport::calibration() const {
    Calibration c;
    c.correction = correction;
    c.bias_uT = bias_uT;
    c.field_norm_uT = field_norm_uT;
    c.sigma_uT = sigma_uT;
    return c;
}

CalibrationReport calibrate(std::span<const Vec3> raw_uT, const CalibratorOptions& options) {
    return calibrate(raw_uT, std::span<const double>{}, options);
}

CalibrationReport calibrate(std::span<const Vec3> raw_uT, std::span<const double> t_s, const CalibratorOptions& options) {
    CalibrationReport rep;
    rep.method = options.method;
    rep.samples = std::int64_t(raw_uT.size());
    rep.field_norm_source = options.field_norm_uT ? options.field_norm_source : FieldNormSource::estimated;
    const bool timed = !t_s.empty() && t_s.size() == raw_uT.size();
    std::vector<Vec3> valid;
    std::vector<double> valid_t;
    std::vector<std::int64_t> index;
    valid.reserve(raw_uT.size());
    index.reserve(raw_uT.size());
    for (size_t i = 0; i < raw_uT.size(); ++i)
        if (raw_uT[i].allFinite()) {
            valid.push_back(raw_uT[i]);
            index.push_back(std::int64_t(i));
            if (timed) valid_t.push_back(t_s[i]);
        }
    rep.invalid_samples = rep.samples - std::int64_t(valid.size());
    if (rep.invalid_samples > 0)
        add_reason(rep, "invalid_samples",
                   std::to_string(rep.invalid_samples) + " rows with NaN or infinite values were ignored", Severity::info);
    // Provisional centre and scale: the data's own mean and RMS radius (als.md §2).
    Vec3 mean = Vec3::Zero();
    for (const auto& x : valid) mean += x;
    if (!valid.empty()) mean /= double(valid.size());
    double ms = 0;
    for (const auto& x : valid) ms += (x - mean).squaredNorm();
    const double rms = valid.empty() ? 0.0 : std::sqrt(ms / double(valid.size()));
    if (!mean.allFinite() || !std::isfinite(rms)) {  // finite values so large that their sums overflow
        add_reason(rep, "invalid_samples", "the sample values are too large to fit (overflow)", Severity::fatal);
        set_verdict(rep);
        return rep;
    }
    const double scale = std::max(rms, 1e-3 * (1.0 + mean.norm()));
    MomentAccumulator acc(mean, scale);
    for (const auto& x : valid) acc.add(x);
    return calibrate_core(acc, valid, valid_t, index, options, std::move(rep));
}

CalibrationReport calibrate(const MomentAccumulator& acc, std::span<const Vec3> retained_uT,
                            const CalibratorOptions& options, std::span<const double> retained_t_s) {
    CalibrationReport rep;
    rep.method = options.method;
    rep.samples = acc.count();
    rep.field_norm_source = options.field_norm_uT ? options.field_norm_source : FieldNormSource::estimated;
    const bool timed = !retained_t_s.empty() && retained_t_s.size() == retained_uT.size();
    std::vector<Vec3> valid;
    std::vector<double> valid_t;
    std::vector<std::int64_t> index;
    valid.reserve(retained_uT.size());
    for (size_t i = 0; i < retained_uT.size(); ++i)
        if (retained_uT[i].allFinite()) {
            valid.push_back(retained_uT[i]);
            index.push_back(std::int64_t(i));
            if (timed) valid_t.push_back(retained_t_s[i]);
        }
    return calibrate_core(acc, valid, valid_t, index, options, std::move(rep));
}

}  // namespace magcal
