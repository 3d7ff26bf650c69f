#include "fit/state_change.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fit/ellipsoid_fit.hpp"
#include "fit/moment_accumulator.hpp"

namespace magcal {

namespace {

// ALS σ̂ of a segment's moments, or none when the segment does not support a usable ellipsoid fit.
std::optional<double> segment_sigma(const MomentAccumulator& acc, double conditioning_min) {
    auto f = fit_ellipsoid(acc, FitMethod::als);
    if (!f || f->root_fallback || !(f->conditioning >= conditioning_min)) return std::nullopt;
    return f->sigma_uT;
}

struct Split {
    std::size_t at = 0;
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
            std::size_t at = 0;
            if (int(done.size() + todo.size()) + 1 < o_.max_segments && split(s, at)) {
                todo.push_back({at, s.end, 0.0});  // later part examined after the earlier one
                todo.push_back({s.begin, at, 0.0});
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

    // Evaluates the splits at `at` (ascending, inside (a, b)); prefix moments are built from `from`,
    // whose own prefix (x[a, from)) is `base`. total = moments of x[a, b).
    void evaluate(std::size_t a, std::size_t b, std::size_t from, const MomentAccumulator& base,
                  const MomentAccumulator& total, const std::vector<std::size_t>& at, Split& best) const {
        MomentAccumulator prefix = base;
        std::size_t i = from;
        const double n = double(b - a);
        for (std::size_t k : at) {
            for (; i < k; ++i) prefix.add(x_[i]);
            if (k - a < min_len_ || b - k < min_len_) continue;
            MomentAccumulator rest = total;
            rest -= prefix;
            const auto s1 = segment_sigma(prefix, o_.conditioning_min);
            if (!s1) continue;
            const auto s2 = segment_sigma(rest, o_.conditioning_min);
            if (!s2) continue;
            const double v1 = std::max(*s1 * *s1, floor_ * floor_), v2 = std::max(*s2 * *s2, floor_ * floor_);
            const double k1 = double(k - a);
            const double cost = k1 * std::log(v1) + (n - k1) * std::log(v2);
            if (cost < best.cost) best = {k, cost, std::sqrt((k1 * v1 + (n - k1) * v2) / n)};
        }
    }

    bool split(const StateSegment& s, std::size_t& at_out) const {
        const std::size_t a = s.begin, b = s.end, n = b - a;
        if (n < 2 * min_len_) return false;
        MomentAccumulator total = make();
        for (std::size_t i = a; i < b; ++i) total.add(x_[i]);
        const auto joint = segment_sigma(total, o_.conditioning_min);
        if (!joint) return false;  // not one usable ellipsoid: outliers are the robust start's business
        const std::size_t g = std::size_t(std::max(o_.grid, 4));
        std::vector<std::size_t> coarse;
        for (std::size_t j = 1; j < g; ++j) coarse.push_back(a + j * n / g);
        Split best;
        evaluate(a, b, a, make(), total, coarse, best);
        if (!std::isfinite(best.cost)) return false;
        // Refine between the coarse neighbours of the best point.
        const std::size_t step = n / g + 1;
        const std::size_t lo = best.at > a + step ? best.at - step : a;
        const std::size_t hi = std::min(b, best.at + step);
        MomentAccumulator base = make();
        for (std::size_t i = a; i < lo; ++i) base.add(x_[i]);
        std::vector<std::size_t> fine;
        for (std::size_t j = 1; j < g; ++j) fine.push_back(lo + j * (hi - lo) / g);
        fine.erase(std::unique(fine.begin(), fine.end()), fine.end());
        evaluate(a, b, lo, base, total, fine, best);
        const double ref = std::max({best.pooled, o_.expected_noise_uT.value_or(0.0), floor_});
        if (!(*joint > o_.sigma_ratio * ref)) return false;
        at_out = best.at;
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
