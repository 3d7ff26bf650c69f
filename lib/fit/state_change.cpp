#include "fit/state_change.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fit/ellipsoid_fit.hpp"
#include "fit/coverage.hpp"
#include "fit/moment_accumulator.hpp"
#include "fit/uncertainty.hpp"

namespace magcal {

namespace {

// ALS σ̂ of a segment's moments, or none when the segment does not support a usable ellipsoid fit.
std::optional<double> segment_sigma(const MomentAccumulator& acc, double conditioning_min) {
    auto f = fit_ellipsoid(acc, FitMethod::als);
    if (!f || f->root_fallback || !(f->conditioning >= conditioning_min)) return std::nullopt;
    return f->sigma_uT;
}

struct Split {
    std::size_t i = 0, j = 0;  // the second state is x[i, j) (i = begin or j = end: a single step)
    double cost = std::numeric_limits<double>::infinity();
    double pooled = 0.0;
};

class Segmenter {
public:
    Segmenter(std::span<const Vec3> x, const StateChangeOptions& o) : x_(x), o_(o) {
        Vec3 mean = Vec3::Zero();
        for (const Vec3& p : x) mean += p;
        mean /= double(x.size());
        double ms = 0;
        for (const Vec3& p : x) ms += (p - mean).squaredNorm();
        centre_ = mean;
        scale_ = std::max(std::sqrt(ms / double(x.size())), 1e-9);
        floor_ = 1e-6 * scale_;
        min_len_ = std::max<std::size_t>(std::size_t(std::max<std::int64_t>(o.min_segment, 10)),
                                         std::size_t(std::ceil(o.min_fraction * double(x.size()))));
    }

    std::vector<StateSegment> run() {
        std::vector<StateSegment> done, todo{{0, x_.size(), 0.0}};
        while (!todo.empty()) {
            StateSegment s = todo.back();
            todo.pop_back();
            Split sp;
            const int pieces = int(done.size() + todo.size()) + 1;
            if (pieces < o_.max_segments && split(s, sp) &&
                pieces + (sp.i > s.begin) + (sp.j < s.end) <= o_.max_segments) {
                // Later parts examined after the earlier ones.
                if (sp.j < s.end) todo.push_back({sp.j, s.end, 0.0});
                todo.push_back({sp.i, sp.j, 0.0});
                if (sp.i > s.begin) todo.push_back({s.begin, sp.i, 0.0});
            } else {
                s.sigma_uT = sigma_of(s.begin, s.end).value_or(std::numeric_limits<double>::quiet_NaN());
                done.push_back(s);
            }
        }
        std::sort(done.begin(), done.end(), [](const StateSegment& a, const StateSegment& b) { return a.begin < b.begin; });
        return done;
    }

private:
    MomentAccumulator make() const { return MomentAccumulator(centre_, scale_); }

    std::optional<double> sigma_of(std::size_t a, std::size_t b) const {
        MomentAccumulator acc = make();
        for (std::size_t i = a; i < b; ++i) acc.add(x_[i]);
        return segment_sigma(acc, o_.conditioning_min);
    }

    // Moments of x[a, k) for every k in `at` (ascending, inside [a, b]), by one pass of additions.
    std::vector<MomentAccumulator> prefixes(std::size_t a, const std::vector<std::size_t>& at) const {
        std::vector<MomentAccumulator> out;
        MomentAccumulator p = make();
        std::size_t i = a;
        for (std::size_t k : at) {
            for (; i < k; ++i) p.add(x_[i]);
            out.push_back(p);
        }
        return out;
    }

    // Two states: x[i, j) in one, the rest of [a, b) in the other (j = b or i = a: a single step; else
    // an interval, e.g. a magnet put on and taken off again). inner = moments of x[i, j).
    void consider(std::size_t a, std::size_t b, std::size_t i, std::size_t j, const MomentAccumulator& inner,
                  const MomentAccumulator& total, Split& best) const {
        if (j - i < min_len_ || (i > a && i - a < min_len_) || (j < b && b - j < min_len_)) return;
        if ((i - a) + (b - j) < min_len_) return;
        const auto s1 = segment_sigma(inner, o_.conditioning_min);
        if (!s1) return;
        MomentAccumulator rest = total;
        rest -= inner;
        const auto s2 = segment_sigma(rest, o_.conditioning_min);
        if (!s2) return;
        const double v1 = std::max(*s1 * *s1, floor_ * floor_), v2 = std::max(*s2 * *s2, floor_ * floor_);
        const double n1 = double(j - i), n = double(b - a);
        const double cost = n1 * std::log(v1) + (n - n1) * std::log(v2);
        if (cost < best.cost) best = {i, j, cost, std::sqrt((n1 * v1 + (n - n1) * v2) / n)};
    }

    // Best (i, j) over the grid points `gi` × `gj` (each ascending, within [a, b]).
    void search(std::size_t a, std::size_t b, const std::vector<std::size_t>& gi, const std::vector<std::size_t>& gj,
                const MomentAccumulator& total, Split& best) const {
        const auto pi = prefixes(a, gi), pj = prefixes(a, gj);
        for (std::size_t u = 0; u < gi.size(); ++u)
            for (std::size_t v = 0; v < gj.size(); ++v) {
                if (gj[v] <= gi[u] || (gi[u] == a && gj[v] == b)) continue;
                MomentAccumulator inner = pj[v];
                inner -= pi[u];
                consider(a, b, gi[u], gj[v], inner, total, best);
            }
    }

    static std::vector<std::size_t> grid(std::size_t lo, std::size_t hi, std::size_t g) {
        std::vector<std::size_t> out;
        for (std::size_t k = 0; k <= g; ++k) out.push_back(lo + k * (hi - lo) / g);
        out.erase(std::unique(out.begin(), out.end()), out.end());
        return out;
    }

    // Samples that are not a repeat of the one before (a chip's sample-and-hold in a faster stream
    // repeats readings: they carry no new noise, so they count once in the significance test).
    double distinct(std::size_t a, std::size_t b) const {
        std::size_t d = 1;
        for (std::size_t i = a + 1; i < b; ++i) d += x_[i] != x_[i - 1];
        return double(d);
    }

    // Each state's ellipsoid must misfit the other state's samples: the mean square of
    // r = ‖A⁻¹(x − b)‖ − Hm over them must exceed sigma_ratio² × (their own σ̂² + the variance the model's
    // own uncertainty predicts there, gᵀCg with C its Cramér–Rao covariance). A part with poor coverage
    // fits itself too well (nine parameters on an arc absorb the model's errors) and extrapolates badly:
    // its small σ̂ and large cross residual are no evidence of a change, and its C says so.
    bool crosses(std::size_t a, std::size_t b, const Split& sp) const {
        std::vector<Vec3> in, out;
        for (std::size_t k = a; k < b; ++k) (k >= sp.i && k < sp.j ? in : out).push_back(x_[k]);
        auto fit = [&](const std::vector<Vec3>& v) {
            MomentAccumulator acc = make();
            for (const Vec3& p : v) acc.add(p);
            return fit_ellipsoid(acc, FitMethod::als);
        };
        const auto fi = fit(in), fo = fit(out);
        if (!fi || !fo) return false;
        const double noise = std::max(o_.expected_noise_uT.value_or(0.0), floor_);
        // Mean square misfit of model m (fitted to `own`) over `other`, and the variance m's
        // uncertainty predicts there.
        auto misfits = [&](const EllipsoidFit& m, const std::vector<Vec3>& own, const std::vector<Vec3>& other,
                           double other_sigma) {
            const auto crb = cramer_rao_bound(own, m.correction, m.bias_uT, m.field_norm_uT, m.sigma_uT);
            if (!crb.determined) return false;
            CoverageGrid grid;
            for (const Vec3& x : own) grid.add(m.correction * (x - m.bias_uT));
            if (!(grid.fraction() >= o_.coverage_min)) return false;
            double ms = 0, pred = 0;
            for (const Vec3& x : other) {
                const Vec3 h = m.correction * (x - m.bias_uT);
                const double hn = h.norm();
                const double e = hn - m.field_norm_uT;
                ms += e * e;
                const Vec3 u = h / hn;
                Eigen::Matrix<double, 9, 1> g;  // ∂r/∂θ, θ = (p11, p12, p22, p13, p23, p33, b)
                const Vec3 d = x - m.bias_uT;
                static constexpr int kPair[6][2] = {{0, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}, {2, 2}};
                for (int k = 0; k < 6; ++k) {
                    const int i = kPair[k][0], j = kPair[k][1];
                    g[k] = i == j ? u[i] * d[i] : u[i] * d[j] + u[j] * d[i];
                }
                g.tail<3>() = -(m.correction * u);
                pred += g.dot(crb.covariance * g);
            }
            const double n = double(other.size());
            const double s2 = std::max(other_sigma, noise);
            return ms / n > o_.sigma_ratio * o_.sigma_ratio * (s2 * s2 + pred / n);
        };
        const bool c1 = misfits(*fi, in, out, fo->sigma_uT);
        const bool c2 = misfits(*fo, out, in, fi->sigma_uT);
        return c1 && c2;
    }

    bool split(const StateSegment& s, Split& out) const {
        const std::size_t a = s.begin, b = s.end, n = b - a;
        if (n < 2 * min_len_) return false;
        MomentAccumulator total = make();
        for (std::size_t i = a; i < b; ++i) total.add(x_[i]);
        const auto joint = segment_sigma(total, o_.conditioning_min);
        if (!joint) return false;  // not one usable ellipsoid: outliers are the robust start's business
        const std::size_t g = std::size_t(std::max(o_.grid, 4));
        const auto coarse = grid(a, b, g);
        Split best;
        search(a, b, coarse, coarse, total, best);
        if (!std::isfinite(best.cost)) return false;
        // Refine each boundary between its coarse neighbours, the other held; twice.
        const std::size_t step = n / g + 1;
        auto around = [&](std::size_t k) {
            if (k == a || k == b) return std::vector<std::size_t>{k};
            return grid(k > a + step ? k - step : a, std::min(b, k + step), g);
        };
        for (int pass = 0; pass < 2; ++pass) {
            search(a, b, around(best.i), {best.j}, total, best);
            search(a, b, {best.i}, around(best.j), total, best);
        }
        // Effect size: one ellipsoid over both states scatters sigma_ratio× more than each state about
        // its own (a step |Δb| adds ≈ f(1−f)|Δb|²/3 to the joint variance, f the fraction of samples in
        // one state: 1.5 ⇔ a step of ≈ 4σ when f = ½). Significance: the likelihood ratio
        // N·log(σ̂²/pooled²) against a BIC penalty for a second ellipsoid (9 parameters) and its
        // boundaries, with N counted in distinct samples.
        const double ref = std::max({best.pooled, o_.expected_noise_uT.value_or(0.0), floor_});
        if (!(*joint > o_.sigma_ratio * ref)) return false;
        const double neff = distinct(a, b);
        const double lr = neff / double(n) * (double(n) * std::log(std::max(*joint * *joint, floor_ * floor_)) - best.cost);
        const double params = 9.0 + (best.i > a) + (best.j < b);
        if (!(lr > params * std::log(neff))) return false;
        if (!crosses(a, b, best)) return false;
        out = best;
        return true;
    }

    std::span<const Vec3> x_;
    StateChangeOptions o_;
    Vec3 centre_;
    double scale_ = 1.0;
    double floor_ = 0.0;
    std::size_t min_len_ = 100;
};

}  // namespace

std::vector<StateSegment> find_state_segments(std::span<const Vec3> x, const StateChangeOptions& options) {
    if (x.empty()) return {};
    return Segmenter(x, options).run();
}

}  // namespace magcal
