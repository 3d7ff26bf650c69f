// Mode interference: the hard-iron change per ampere of load, against the calibration in force, while the
// load varies (SetLoad) and the platform is still or turns slowly. Per sensor: every raw sample with its
// stamp (at most max_samples); the load is a timeline of SetLoad's values with their arrival times, and a
// sample takes the load in force at its stamp. A sample near a step of the load is left out: the current
// reading and the field settle at different moments (SetLoad arrives after the change, or before it).
// The fit is model/interference.hpp's (a piecewise-linear baseline with knots 5 s apart and k·load), once a
// second live for done/progress and once at the end. Done when the data span two knots, the load's
// variation is not one the baseline can imitate, and σ(k) over the load range is ≤ 0.1 µT on each axis;
// AcceptCalibration may end it earlier (refused while the load has not changed). The result keeps the
// calibration in force and adds k (SweepResult::interference).
#include "collector.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "limits.hpp"
#include "model/interference.hpp"
#include "sweep_reasons.hpp"

namespace magcald {

namespace {

constexpr std::int64_t kSettleAfterNs = 300'000'000;    // after a step: the load reading, the chip's next sample
constexpr std::int64_t kSettleBeforeNs = 100'000'000;   // before it: a SetLoad sent just after the change
constexpr double kStepShare = 0.05;                     // a step: a change of 5 % of the load range or more
constexpr double kBaselineKnotS = 5.0;
constexpr double kMinSpanS = 2 * kBaselineKnotS;        // done: the data span two knots at least
constexpr double kMinLoadShare = 0.05;                  // of the load's variation faster than the baseline
constexpr double kDonePrecisionUT = 0.1;                // σ(k)·(load range), per axis: done
constexpr double kGoodPrecisionUT = 0.2;                // ... and good; above: poor
constexpr double kMovingResidualUT = 1.0;               // rms about baseline + k·load: above, the platform turned too fast
constexpr std::int64_t kLiveFitEveryNs = 1'000'000'000;
constexpr int kLiveMaxKnots = 100;                      // the live fit's cost: one (K+1)² solve a second
constexpr std::size_t kMaxLoadSteps = 65536;

struct LoadStep {
    std::int64_t t_ns;
    double load_a;
};

struct InterferenceRun : SampleRun {
    magcal::InterferenceFit live;
    std::int64_t last_fit_ns = 0;
};

// The worst axis of σ(k)·(load range): what the load term of this fit may be wrong by, in µT.
double worst_precision_uT(const magcal::InterferenceFit& f) {
    return f.k_sigma.maxCoeff() * (f.load_max - f.load_min);
}

// The fit's options, live (at most kLiveMaxKnots knots: its cost) and final (the fit's own limit).
magcal::InterferenceOptions fit_options(int max_knots = magcal::InterferenceOptions{}.max_knots) {
    magcal::InterferenceOptions o;
    o.baseline_knot_s = kBaselineKnotS;
    o.max_knots = max_knots;
    o.min_load_share = kMinLoadShare;
    return o;
}

// The stored record of a fit, its figures copied in one place (as copy_fit_figures, sweep_result.hpp):
// k and its σ, the load range, samples used, residual, and the result's verdict. When, who and forced
// are the acceptance's (Service).
Interference interference_record(const magcal::InterferenceFit& f, magcal::Verdict verdict) {
    Interference i;
    i.k_uT_per_A = f.k;
    i.k_sigma = f.k_sigma;
    i.load_min_a = f.load_min;
    i.load_max_a = f.load_max;
    i.samples = f.samples;
    i.residual_rms_uT = f.residual_rms_uT;
    i.verdict = verdict;
    return i;
}

class InterferenceCollector final : public Collector {
public:
    InterferenceCollector(const std::vector<SweepSensor>& sensors, const SweepOptions& options)
        : options_(options), runs_(runs_for<InterferenceRun>(sensors)) {}

    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw) override {
        InterferenceRun& r = runs_[index];
        if (!r.offer(options_.thresholds.max_samples)) return;
        r.keep(t_ns, raw);
        if (t_ns - r.last_fit_ns >= kLiveFitEveryNs && r.raw.size() >= kLiveFirstFitSamples) {
            r.last_fit_ns = t_ns;
            const std::vector<magcal::InterferenceSample> samples = samples_of(r);
            r.live = magcal::fit_interference(samples, fit_options(kLiveMaxKnots));
        }
    }

    magcal::Status input(const CollectorInput& in) override {
        if (const auto* l = std::get_if<LoadInput>(&in)) {
            if (!loads_.empty() && l->t_ns < loads_.back().t_ns) return {};   // out of order: the clock is monotonic
            // Bounded memory: a sweep's timeline holds at most kMaxLoadSteps changes (22 min of changes at 50 Hz).
            if ((loads_.empty() || loads_.back().load_a != l->load_a) && loads_.size() < kMaxLoadSteps) loads_.push_back({l->t_ns, l->load_a});
            return {};
        }
        if (std::holds_alternative<HeadingHoldInput>(in)) return refuse_heading_hold(CalibrationMode::interference);
        return {};   // gravity: the load term is in the sensor frame, whatever the attitude
    }

    bool done(std::size_t index) const override {
        const InterferenceRun& r = runs_[index];
        return r.live.determined && span_s(r) >= kMinSpanS && worst_precision_uT(r.live) <= kDonePrecisionUT;
    }

    double progress(std::size_t index) const override {
        const InterferenceRun& r = runs_[index];
        const double time = std::min(1.0, span_s(r) / kMinSpanS);
        if (!r.live.determined) return 0.5 * time;
        const double w = worst_precision_uT(r.live);
        return std::min({1.0, time, w > 0 ? kDonePrecisionUT / w : 1.0});
    }

    void fill_progress(std::size_t index, SweepSensorProgress& p) const override {
        const InterferenceRun& r = runs_[index];
        p.seen = r.seen;
        p.samples = static_cast<int>(r.raw.size());
        p.coverage = progress(index);   // the share of what it needs, as the other modes' coverage
        if (loads_.size() < 2) p.missing_regions.push_back("load change");
        else if (!r.live.determined && r.raw.size() >= kLiveFirstFitSamples) p.missing_regions.push_back("faster load change");
    }

    std::string not_done(std::size_t index) const override {
        const InterferenceRun& r = runs_[index];
        if (loads_.size() < 2) return fmt::format(" {} saw no change of the load (SetLoad)", r.sensor.name);
        if (!r.live.determined) return fmt::format(" {} has {} samples: {}", r.sensor.name, r.raw.size(), r.live.message);
        return fmt::format(" {} has {} samples over {:.0f} s, load {:.3g} to {:.3g} A, the load term known to {:.2f} µT (wanted {:.2f})",
                           r.sensor.name, r.raw.size(), span_s(r), r.live.load_min, r.live.load_max, worst_precision_uT(r.live),
                           kDonePrecisionUT);
    }

    bool ends_on_accept() const override { return true; }
    magcal::Status prepare_end() override {
        if (loads_.size() < 2)
            return fail(Errc::not_allowed, "the load has not changed since the interference calibration started: vary it (and "
                                           "tell magcald with SetLoad) first, or cancel");
        return {};
    }

    std::vector<SweepResult> fit(std::int64_t) override {
        std::vector<SweepResult> results;
        for (const InterferenceRun& r : runs_) results.push_back(fit_one(r));
        return results;
    }

private:
    double span_s(const InterferenceRun& r) const { return r.t_ns.empty() ? 0.0 : (r.t_ns.back() - r.t_ns.front()) * 1e-9; }

    // The samples of `r` with the load in force at each stamp, without those near a step of the load.
    std::vector<magcal::InterferenceSample> samples_of(const InterferenceRun& r) const {
        std::vector<magcal::InterferenceSample> out;
        if (loads_.empty() || r.raw.empty()) return out;
        double lo = loads_.front().load_a, hi = lo;
        for (const LoadStep& s : loads_) {
            lo = std::min(lo, s.load_a);
            hi = std::max(hi, s.load_a);
        }
        const double step = kStepShare * (hi - lo);
        std::vector<std::int64_t> steps;   // the stamps of the steps
        for (std::size_t i = 1; i < loads_.size(); ++i)
            if (std::abs(loads_[i].load_a - loads_[i - 1].load_a) >= step) steps.push_back(loads_[i].t_ns);
        out.reserve(r.raw.size());
        const std::int64_t t0 = r.t_ns.front();
        std::size_t li = 0, si = 0;   // both timelines and the samples are in time order
        for (std::size_t k = 0; k < r.raw.size(); ++k) {
            const std::int64_t t = r.t_ns[k];
            while (li + 1 < loads_.size() && loads_[li + 1].t_ns <= t) ++li;
            while (si < steps.size() && steps[si] + kSettleAfterNs < t) ++si;
            if (si < steps.size() && t >= steps[si] - kSettleBeforeNs) continue;   // within a step's settling window
            out.push_back({(t - t0) * 1e-9, r.raw[k], loads_[li].load_a});
        }
        return out;
    }

    SweepResult fit_one(const InterferenceRun& r) const {
        SweepResult out;
        out.name = r.sensor.name;
        out.mode = CalibrationMode::interference;
        out.samples = static_cast<int>(r.raw.size());
        out.samples_uT = r.raw;
        for (std::int64_t t : r.t_ns) out.sample_t_s.push_back(r.t_ns.empty() ? 0.0 : (t - r.t_ns.front()) * 1e-9);
        out.calibration = r.sensor.current;   // unchanged: the load term is measured against it
        out.sigma_uT = r.sensor.current.sigma_uT;
        out.field_norm_source = options_.field_norm_source;
        const std::vector<magcal::InterferenceSample> samples = samples_of(r);
        const magcal::InterferenceFit f = magcal::fit_interference(samples, fit_options());
        out.used_samples = f.samples;
        out.residual_rms_uT = f.residual_rms_uT;
        auto reason = [&](SweepReason code, std::string sentence) {
            out.reasons.push_back(code);
            out.explanations.push_back(std::move(sentence));
        };
        if (!f.determined) {
            reason(SweepReason::load_not_varied, f.message);
            return out;
        }
        if (f.k.cwiseAbs().maxCoeff() > limits::kInterferenceMaxUTPerA) {
            reason(SweepReason::interference_implausible,
                   fmt::format("{}: beyond {:g} µT/A on some axis, no wiring does that (is the load in A?)", f.message,
                               limits::kInterferenceMaxUTPerA));
            return out;
        }
        out.fitted = true;
        out.verdict = magcal::Verdict::good;
        if (worst_precision_uT(f) > kGoodPrecisionUT) {
            out.verdict = magcal::Verdict::poor;
            reason(SweepReason::interference_uncertain,
                   fmt::format("the load term is known to {:.2f} µT over the load range (wanted {:.2f}): vary the load more, or longer",
                               worst_precision_uT(f), kGoodPrecisionUT));
        }
        if (f.residual_rms_uT > kMovingResidualUT) {
            out.verdict = magcal::Verdict::poor;
            reason(SweepReason::platform_moving,
                   fmt::format("the field moved {:.2f} µT rms about the fit: keep the platform still, or turn it slower than a few "
                               "degrees a second", f.residual_rms_uT));
        }
        const Interference i = interference_record(f, out.verdict);
        out.interference = i;
        out.reasons.insert(out.reasons.begin(), SweepReason::interference_fitted);
        out.explanations.insert(out.explanations.begin(), f.message);
        return out;
    }

    SweepOptions options_;
    std::vector<InterferenceRun> runs_;
    std::vector<LoadStep> loads_;   // SetLoad's values in time order, the first the load in force at the start
};

}  // namespace

std::unique_ptr<Collector> make_interference_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options) {
    return std::make_unique<InterferenceCollector>(sensors, options);
}

}  // namespace magcald
