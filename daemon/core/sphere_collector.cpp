// Mode sphere: the full tumble. Per sensor: spacing filter -> MomentAccumulator (O(1)) + retained samples
// (bounded by a per-cell cap of the coverage grid) -> live refits that re-bin the coverage with the
// current estimate -> the final calibrate() with outlier removal and verdict (lib/fit). Simultaneous
// samples of all sensors (equal lockstep stamps) are kept, thinned, for the inter-sensor alignment
// (Wahba, lib/heading), which runs after the fits. Done once min_samples and min_coverage are met.
#include "collector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Eigenvalues>
#include "common/eigen_solvers.hpp"  // their solvers compiled once

#include <fmt/format.h>
#include "log/log.hpp"

#include "fit/calibrator.hpp"
#include "fit/coverage.hpp"
#include "fit/ellipsoid_fit.hpp"
#include "fit/moment_accumulator.hpp"
#include "fit/robust_start.hpp"
#include "heading/alignment.hpp"
#include "heading/frames.hpp"
#include "heading/mounting_suspect.hpp"

namespace magcald {

namespace {

constexpr int kGridSubdivisions = 1;                  // 80 cells, the calibrator's coverage grid
constexpr std::int64_t kEpochSpacingNs = 100'000'000; // simultaneous samples kept for alignment: 10 Hz
constexpr std::size_t kMaxEpochs = 3000;
constexpr std::int64_t kPendingForgetNs = 2'000'000'000;
constexpr std::size_t kNoiseValues = 4096;            // |second differences| kept for the noise estimate
constexpr int kLiveRobustSubsample = 400;             // live refit's robust start: bounded cost (< 5 ms)

struct SensorRun {
    SweepSensor sensor;
    magcal::MomentAccumulator acc;
    std::vector<magcal::Vec3> retained;        // exactly the samples in acc
    std::vector<std::int64_t> retained_t_ns;   // their lockstep stamps
    magcal::CoverageGrid grid;                 // platform-frame directions of the retained samples
    int seen = 0;
    int cap_per_cell = 0;
    // Current estimate used to turn raw samples into directions: h = P(raw − b).
    magcal::Mat3 P = magcal::Mat3::Identity();
    magcal::Vec3 b = magcal::Vec3::Zero();
    bool have_fit = false;
    std::int64_t last_fit_ns = 0;
    magcal::Vec3 last_dir = magcal::Vec3::Zero();   // of the last kept sample (spacing)
    bool have_last = false;
    // Noise: |x_{k+1} − 2x_k + x_{k−1}| per axis of successive offered samples (variance 6σ² for white
    // noise, plus motion); bounded: when full, every other value goes and the stride doubles.
    std::vector<double> noise_abs;
    std::uint64_t noise_seen = 0, noise_stride = 1;
    magcal::Vec3 prev1 = magcal::Vec3::Zero(), prev2 = magcal::Vec3::Zero();
    int prev_count = 0;

    explicit SensorRun(SweepSensor s)
        : sensor(std::move(s)), grid(magcal::CoverageGrid::Options{kGridSubdivisions, 1, 0, true}) {
        noise_abs.reserve(kNoiseValues);
    }

    void note_noise(const magcal::Vec3& raw) {
        if (prev_count > 0 && raw == prev1) return;   // a repeated reading (read faster than measured)
        if (prev_count >= 2) {
            const magcal::Vec3 e = (raw - 2.0 * prev1 + prev2).cwiseAbs();
            if (noise_seen++ % noise_stride == 0) {
                if (noise_abs.size() + 3 > kNoiseValues) {
                    std::size_t k = 0;
                    for (std::size_t i = 0; i < noise_abs.size(); i += 6)
                        for (std::size_t j = i; j < i + 3 && j < noise_abs.size(); ++j) noise_abs[k++] = noise_abs[j];
                    noise_abs.resize(k);
                    noise_stride *= 2;
                }
                for (int i = 0; i < 3; ++i) noise_abs.push_back(e[i]);
            }
        }
        prev2 = prev1;
        prev1 = raw;
        prev_count = std::min(prev_count + 1, 2);
    }

    // σ = 1.4826·median|e|/√6 (robust; an upper bound when the platform turns fast between samples),
    // floored at the quantisation noise of one count, q/√12. NaN with fewer than 30 differences.
    double measured_noise() const {
        if (noise_abs.size() < 90) return std::numeric_limits<double>::quiet_NaN();
        std::vector<double> v = noise_abs;
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
        return std::max(1.4826 * v[v.size() / 2] / std::sqrt(6.0), sensor.lsb_uT / std::sqrt(12.0));
    }

    magcal::Vec3 direction(const magcal::Vec3& raw) const {
        const magcal::Vec3 d = raw - (have_fit ? b : sensor.prior_bias_uT);
        const magcal::Vec3 h = sensor.mounting * (have_fit ? magcal::Vec3(P * d) : d);
        double n = h.norm();
        return n > 1e-9 ? magcal::Vec3(h / n) : magcal::Vec3::Zero();
    }
};

struct Epoch {
    std::int64_t t_ns = 0;
    std::vector<magcal::Vec3> raw;
    std::vector<char> present;
    std::size_t count = 0;
};

class SphereCollector final : public Collector {
public:
    SphereCollector(const std::vector<SweepSensor>& sensors, const SweepOptions& options) : options_(options) {
        for (const SweepSensor& s : sensors) runs_.emplace_back(s);
        const int cells = magcal::CoverageGrid(magcal::CoverageGrid::Options{kGridSubdivisions, 1, 0, true}).cell_count();
        const int cap = std::max(4, options_.thresholds.max_samples / cells);
        for (SensorRun& r : runs_) {
            r.cap_per_cell = cap;
            r.retained.reserve(static_cast<std::size_t>(options_.thresholds.max_samples));
            r.retained_t_ns.reserve(static_cast<std::size_t>(options_.thresholds.max_samples));
        }
    }

    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw) override {
        SensorRun& r = runs_[index];
        ++r.seen;
        r.note_noise(raw);
        collect_epoch(index, t_ns, raw);
        const magcal::Vec3 d = r.direction(raw);
        if (d.isZero()) return;
        // Minimum spacing: a still platform repeats one direction; those samples add nothing but weight.
        const double min_cos = std::cos(options_.thresholds.min_spacing_deg * M_PI / 180.0);
        if (r.have_last && d.dot(r.last_dir) > min_cos) return;
        const int cell = r.grid.cell_of(d);
        if (cell < 0 || static_cast<int>(r.grid.counts()[static_cast<std::size_t>(cell)]) >= r.cap_per_cell) return;
        if (static_cast<int>(r.retained.size()) >= options_.thresholds.max_samples) return;
        if (!r.acc.add(raw)) return;
        r.retained.push_back(raw);
        r.retained_t_ns.push_back(t_ns);
        r.grid.add(d);
        r.last_dir = d;
        r.have_last = true;
        if (t_ns - r.last_fit_ns >= kLiveRefitEveryNs && r.acc.count() >= static_cast<std::int64_t>(kLiveFirstFitSamples)) live_refit(r, t_ns);
    }

    magcal::Status input(const CollectorInput& in) override {
        if (std::holds_alternative<HeadingHoldInput>(in)) return refuse_heading_hold(CalibrationMode::sphere);
        return {};   // gravity: the tumble needs none
    }

    bool done(std::size_t index) const override {
        const SensorRun& r = runs_[index];
        return static_cast<int>(r.retained.size()) >= options_.thresholds.min_samples && r.grid.fraction() >= options_.thresholds.min_coverage;
    }

    double progress(std::size_t index) const override {
        const SensorRun& r = runs_[index];
        const double s = std::min(1.0, double(r.retained.size()) / std::max(1, options_.thresholds.min_samples));
        const double c = options_.thresholds.min_coverage > 0 ? std::min(1.0, r.grid.fraction() / options_.thresholds.min_coverage) : 1.0;
        return std::min(s, c);
    }

    void fill_progress(std::size_t index, SweepSensorProgress& p) const override {
        const SensorRun& r = runs_[index];
        p.samples = static_cast<int>(r.acc.count());
        p.seen = r.seen;
        p.coverage = r.grid.fraction();
        for (const magcal::MissingRegion& m : r.grid.missing_regions()) p.missing_regions.push_back(m.phrase);
    }

    std::string not_done(std::size_t index) const override {
        const SensorRun& r = runs_[index];
        std::string why = fmt::format(" {} has {} of {} samples and {:.0f}% of {:.0f}% coverage", r.sensor.name, r.retained.size(),
                                      options_.thresholds.min_samples, 100 * r.grid.fraction(), 100 * options_.thresholds.min_coverage);
        auto missing = r.grid.missing_regions();
        if (!missing.empty()) why += " (missing: " + missing.front().phrase + ")";
        return why;
    }

    std::vector<SweepResult> fit(std::int64_t start_ns) override {
        std::vector<SweepResult> results;
        for (const SensorRun& r : runs_) results.push_back(final_fit(r, start_ns));
        run_alignment(results);
        // The results own the samples now (for the report); the runs' copies go (bounded memory).
        for (SensorRun& r : runs_) {
            std::vector<magcal::Vec3>().swap(r.retained);
            std::vector<std::int64_t>().swap(r.retained_t_ns);
        }
        std::vector<Epoch>().swap(epochs_);
        pending_.clear();
        return results;
    }

private:
    void live_refit(SensorRun& r, std::int64_t t_ns) {
        r.last_fit_ns = t_ns;
        std::optional<double> hm;
        if (options_.field_norm_uT > 0) hm = options_.field_norm_uT;
        // Accept the estimate only when it is a plausible magnetometer (als.md §7 row 7); early in a
        // sweep the data may support no ellipsoid yet.
        auto plausible = [](const magcal::EllipsoidFit& f) {
            Eigen::SelfAdjointEigenSolver<magcal::Mat3> es(f.distortion);
            const auto ev = es.eigenvalues();
            return ev.minCoeff() > 0.5 && ev.maxCoeff() < 2.0 && f.bias_uT.allFinite() && f.conditioning >= 1e-4;
        };
        auto fit = magcal::fit_ellipsoid(r.acc, magcal::FitMethod::als, hm);
        if (!fit || !plausible(*fit)) {
            // A few samples of another state (iron moved) can turn the quadric into a hyperboloid: the
            // consistent majority still gives the directions (bounded subsample, lib/fit/robust_start).
            magcal::RobustStartOptions ro;
            ro.subsample = kLiveRobustSubsample;
            fit = magcal::fit_ellipsoid_robust(r.retained, magcal::FitMethod::als, hm, ro);
        }
        if (!fit || !plausible(*fit)) return;
        const double hm_used = fit->field_norm_uT > 0 ? fit->field_norm_uT : 1.0;
        r.P = fit->correction / hm_used;   // directions only: scale does not matter
        r.b = fit->bias_uT;
        r.have_fit = true;
        // Re-bin what was kept with the better estimate, so the coverage says where data really is.
        r.grid.clear();
        for (const magcal::Vec3& x : r.retained) r.grid.add(r.direction(x));
    }

    SweepResult final_fit(const SensorRun& r, std::int64_t start_ns) const {
        SweepResult out;
        out.name = r.sensor.name;
        out.samples = static_cast<int>(r.retained.size());
        out.coverage = r.grid.fraction();
        magcal::CalibratorOptions opt;
        if (options_.field_norm_uT > 0) {
            opt.field_norm_uT = options_.field_norm_uT;
            opt.field_norm_source = options_.field_norm_source;
        }
        opt.outlier_sigmas = options_.thresholds.outlier_sigma;
        if (r.sensor.range_uT > 0) opt.sensor_range_uT = r.sensor.range_uT;
        out.measured_noise_uT = r.measured_noise();
        if (std::isfinite(out.measured_noise_uT)) opt.expected_noise_uT = out.measured_noise_uT;
        if (r.retained.empty()) {
            out.reasons = {ReasonCode{"too_few_samples"}};   // the fit's code (lib/fit), as calibrate() names it
            out.explanations = {"no samples arrived from this sensor during the sweep; check that it is connected and not faulted"};
            return out;
        }
        out.sample_t_s.reserve(r.retained_t_ns.size());
        for (std::int64_t t : r.retained_t_ns) out.sample_t_s.push_back((t - start_ns) * 1e-9);
        magcal::CalibrationReport rep = magcal::calibrate(r.acc, r.retained, opt, out.sample_t_s);
        if (rep.has_reason("state_change"))
            for (std::size_t i = 1; i < rep.segments.size(); ++i) out.state_changes_s.push_back(rep.segments[i].start);
        copy_report(rep, out);
        out.samples_uT = r.retained;
        // The fit's own bound, over the samples it used (outliers and other segments left out).
        if (rep.fitted) out.covariance = rep.covariance;
        return out;
    }

    void collect_epoch(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw) {
        if (runs_.size() < 2 || epochs_.size() >= kMaxEpochs) return;
        auto it = pending_.find(t_ns);
        if (it == pending_.end()) {
            if (t_ns - last_epoch_ns_ < kEpochSpacingNs) return;   // thinned: consecutive cycles are nearly equal
            Epoch e;
            e.t_ns = t_ns;
            e.raw.assign(runs_.size(), magcal::Vec3::Zero());
            e.present.assign(runs_.size(), 0);
            it = pending_.emplace(t_ns, std::move(e)).first;
            // Cycles that will never complete (a faulted sensor) are forgotten.
            while (!pending_.empty() && pending_.begin()->first < t_ns - kPendingForgetNs) pending_.erase(pending_.begin());
        }
        Epoch& e = it->second;
        if (!e.present[index]) {
            e.present[index] = 1;
            e.raw[index] = raw;
            ++e.count;
        }
        if (e.count == runs_.size()) {
            last_epoch_ns_ = t_ns;
            epochs_.push_back(std::move(e));
            pending_.erase(it);
        }
    }

    void run_alignment(std::vector<SweepResult>& results) const {
        std::vector<std::size_t> usable;
        for (std::size_t i = 0; i < results.size(); ++i)
            if (results[i].fitted && results[i].verdict != magcal::Verdict::rejected) usable.push_back(i);
        if (usable.size() < 2 || epochs_.size() < 10) return;
        std::vector<std::vector<magcal::Vec3>> samples;
        std::vector<std::vector<char>> valid;
        for (const Epoch& e : epochs_) {
            std::vector<magcal::Vec3> row;
            std::vector<char> ok;
            for (std::size_t i : usable) {
                row.push_back(runs_[i].sensor.mounting * results[i].calibration.apply(e.raw[i]));
                ok.push_back(1);
            }
            samples.push_back(std::move(row));
            valid.push_back(std::move(ok));
        }
        magcal::AlignmentResult a = magcal::estimate_alignment(samples, &valid);
        if (!a.ok) {
            magcald::log::warn("inter-sensor alignment not determined: {}", a.message);
            for (std::size_t i : usable) results[i].alignment_warnings.push_back(a.message);
            return;
        }
        for (std::size_t k = 0; k < usable.size() && k < a.sensors.size(); ++k) {
            const magcal::SensorAlignment& s = a.sensors[k];
            SweepResult& res = results[usable[k]];
            Alignment al;
            al.angle_deg = s.angle_deg;
            magcal::Mat3 q = magcal::Mat3::Identity();
            al.applied = options_.thresholds.apply_alignment && magcal::apply_alignment(s, q);
            al.rotation = al.applied ? q : s.rotation;
            res.alignment = al;
            if (s.gross_error || !s.observable) {
                // lib/heading numbers the sensors of its input ("sensor 1: ..."); say which one this is.
                const auto colon = s.message.find(": ");
                res.alignment_warnings.push_back(res.name + (colon == std::string::npos ? ": " + s.message : s.message.substr(colon)));
            }
        }
        for (std::size_t k = 0; k < usable.size() && k < a.sensors.size(); ++k)
            if (a.sensors[k].gross_error) name_mounting(k, usable, a, samples, results);
    }

    // Which mounting explains sensor usable[k]'s gross error: its calibrated sensor-frame samples h_t against
    // the mean of the other sensors' aligned platform-frame samples (the non-gross, observable ones: the
    // array frame the alignment defined), scored over the 24 right-angle rotations and the configured one.
    void name_mounting(std::size_t k, const std::vector<std::size_t>& usable, const magcal::AlignmentResult& a,
                       const std::vector<std::vector<magcal::Vec3>>& samples, std::vector<SweepResult>& results) const {
        SweepResult& res = results[usable[k]];
        const magcal::Mat3& configured = runs_[usable[k]].sensor.mounting;
        std::vector<magcal::Vec3> h, r;
        h.reserve(samples.size());
        r.reserve(samples.size());
        for (const auto& row : samples) {
            magcal::Vec3 sum = magcal::Vec3::Zero();
            int n = 0;
            for (std::size_t j = 0; j < row.size() && j < a.sensors.size(); ++j) {
                if (j == k || a.sensors[j].gross_error || !a.sensors[j].observable) continue;
                sum += a.sensors[j].rotation * row[j];
                ++n;
            }
            if (n == 0) return;   // no sensor left to compare with: nothing to name
            h.push_back(configured.transpose() * row[k]);   // back to the sensor frame (mounting is a rotation)
            r.push_back(sum / n);
        }
        magcal::MountingSuspect m = magcal::suspect_mounting(h, r, configured);
        res.alignment_warnings.push_back(res.name + ": " + m.message);
        magcald::log::warn("sensor {}: {}", res.name, m.message);
        res.mounting_suspect = std::move(m);
    }

    SweepOptions options_;
    std::vector<SensorRun> runs_;
    std::map<std::int64_t, Epoch> pending_;
    std::vector<Epoch> epochs_;
    std::int64_t last_epoch_ns_ = INT64_MIN / 2;
};

}  // namespace

std::unique_ptr<Collector> make_sphere_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options) {
    return std::make_unique<SphereCollector>(sensors, options);
}

}  // namespace magcald
