// The sweep state machine. Per sensor: spacing filter -> MomentAccumulator (O(1)) + retained samples
// (bounded by a per-cell cap of the coverage grid) -> live refits that re-bin the coverage with the
// current estimate -> the final calibrate() with outlier removal and verdict (lib/fit). Simultaneous
// samples of all sensors (equal lockstep stamps) are kept, thinned, for the inter-sensor alignment.
#include "calibration_session.hpp"

#include "calibration_modes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Eigenvalues>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "fit/calibrator.hpp"
#include "fit/coverage.hpp"
#include "fit/ellipsoid_fit.hpp"
#include "fit/moment_accumulator.hpp"
#include "fit/robust_start.hpp"
#include "heading/alignment.hpp"
#include "heading/frames.hpp"
#include "io/chips.hpp"

namespace magcald {

void copy_report(const magcal::CalibrationReport& rep, SweepResult& out) {
    out.fitted = rep.fitted;
    out.method = std::string(magcal::to_string(rep.method));
    out.verdict = rep.verdict;
    for (const magcal::Reason& reason : rep.reasons) {
        out.reasons.push_back(reason.code);
        out.explanations.push_back(reason.sentence);
    }
    out.used_samples = static_cast<int>(rep.used_samples);
    out.sigma_uT = rep.sigma_uT;
    out.residual_rms_uT = rep.residual_rms_uT;
    out.coverage = rep.coverage;
    out.conditioning = rep.conditioning;
    out.field_norm_source = rep.field_norm_source;
    if (rep.fitted) out.calibration = rep.calibration();
}

const char* to_string(SweepState s) {
    switch (s) {
        case SweepState::idle: return "idle";
        case SweepState::collecting: return "collecting";
        case SweepState::fitted: return "fitted";
        case SweepState::accepted: return "accepted";
        case SweepState::failed: return "failed";
        case SweepState::cancelled: return "cancelled";
    }
    return "idle";
}

void set_chip_limits(SweepSensor& sensor, const std::string& chip, const magcal::io::ChipSettings& settings) {
    const magcal::io::ChipInfo* c = magcal::io::find_chip(chip);
    if (!c) return;
    sensor.range_uT = c->full_scale_uT(*c, settings);
    sensor.lsb_uT = c->lsb_uT(*c, settings);
}

void set_chip_limits(SweepSensor& sensor, const std::string& chip, int gain) {
    magcal::io::ChipSettings settings;
    settings.gain = gain;
    set_chip_limits(sensor, chip, settings);
}

void set_chip_limits(SweepSensor& sensor, const SensorConfig& config) {
    set_chip_limits(sensor, config.chip, config.chip_settings());
}

namespace {

constexpr int kGridSubdivisions = 1;                  // 80 cells, the calibrator's coverage grid
constexpr std::int64_t kRefitEveryNs = 500'000'000;   // live refit twice a second (sample time)
constexpr int kFirstFitSamples = 50;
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

}  // namespace

class CalibrationSession::Impl {
public:
    Impl(std::vector<SweepSensor> sensors, SweepOptions options, std::int64_t start_ns)
        : options_(std::move(options)), start_ns_(start_ns) {
        for (SweepSensor& s : sensors) {
            runs_.emplace_back(std::move(s));
            sensors_.push_back(runs_.back().sensor);
        }
        const int cells = magcal::CoverageGrid(magcal::CoverageGrid::Options{kGridSubdivisions, 1, 0, true}).cell_count();
        const int cap = std::max(4, options_.thresholds.max_samples / cells);
        for (SensorRun& r : runs_) {
            r.cap_per_cell = cap;
            r.retained.reserve(static_cast<std::size_t>(options_.thresholds.max_samples));
            r.retained_t_ns.reserve(static_cast<std::size_t>(options_.thresholds.max_samples));
        }
        state_ = runs_.empty() ? SweepState::failed : SweepState::collecting;
        if (runs_.empty()) failure_ = "no sensors selected";
        if (options_.mode != CalibrationMode::sphere) modes_.emplace(sensors_, options_);
    }

    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw) {
        if (state_ != SweepState::collecting || index >= runs_.size() || !raw.allFinite()) return;
        if (modes_) return modes_->add(index, t_ns, raw);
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
        if (t_ns - r.last_fit_ns >= kRefitEveryNs && r.acc.count() >= kFirstFitSamples) live_refit(r, t_ns);
    }

    bool tick(std::int64_t now_ns) {
        if (state_ != SweepState::collecting) return false;
        bool all_done = true;
        for (const SensorRun& r : runs_) all_done = all_done && done(r);
        if (modes_) return tick_mode(now_ns);
        if (all_done) {
            finish_now(false);
            return true;
        }
        if (elapsed_s(now_ns) >= options_.thresholds.timeout_s) {
            std::string why = fmt::format("timed out after {:.0f} s:", options_.thresholds.timeout_s);
            for (const SensorRun& r : runs_) {
                if (done(r)) continue;
                why += fmt::format(" {} has {} of {} samples and {:.0f}% of {:.0f}% coverage", r.sensor.name, r.retained.size(),
                                   options_.thresholds.min_samples, 100 * r.grid.fraction(), 100 * options_.thresholds.min_coverage);
                auto missing = r.grid.missing_regions();
                if (!missing.empty()) why += " (missing: " + missing.front().phrase + ")";
                why += ";";
            }
            why.pop_back();
            failure_ = why;
            finish_now(true);
            return true;
        }
        return false;
    }

    void finish_now(bool timed_out) {
        results_.clear();
        int fitted = 0;
        for (SensorRun& r : runs_) {
            results_.push_back(modes_ ? fit_mode(r) : final_fit(r));
            fitted += results_.back().fitted;
        }
        run_alignment();
        message_.clear();
        for (const SweepResult& s : results_) {
            if (s.state_changes_s.empty()) continue;
            std::string when;
            for (double t : s.state_changes_s) when += fmt::format("{}{:.1f} s", when.empty() ? "" : ", ", t);
            message_ += fmt::format("{}{}: the magnetic distortion changed {} into the sweep; only the longest consistent part was "
                                    "fitted. Keep the platform away from moving iron (doors, tools, magnets, vehicles) and repeat the sweep.",
                                    message_.empty() ? "" : " ", s.name, when);
        }
        if (timed_out) {
            state_ = SweepState::failed;
        } else if (fitted == 0) {
            state_ = SweepState::failed;
            failure_ = "no sensor could be calibrated:";
            for (const SweepResult& s : results_)
                failure_ += fmt::format(" {}: {};", s.name, s.explanations.empty() ? std::string("no samples") : s.explanations.front());
            failure_.pop_back();
        } else {
            state_ = SweepState::fitted;
        }
        // The results own the samples now (for the report); the runs' copies go (bounded memory).
        for (SensorRun& r : runs_) {
            std::vector<magcal::Vec3>().swap(r.retained);
            std::vector<std::int64_t>().swap(r.retained_t_ns);
        }
        std::vector<Epoch>().swap(epochs_);
        pending_.clear();
    }

    bool done(const SensorRun& r) const {
        return static_cast<int>(r.retained.size()) >= options_.thresholds.min_samples && r.grid.fraction() >= options_.thresholds.min_coverage;
    }

    double progress_of(const SensorRun& r) const {
        if (modes_ && state_ == SweepState::collecting) return modes_->progress(static_cast<std::size_t>(&r - runs_.data()));
        if (state_ != SweepState::collecting) return state_ == SweepState::fitted || state_ == SweepState::accepted ? 1.0 : progress_at_end(r);
        const double s = std::min(1.0, double(r.retained.size()) / std::max(1, options_.thresholds.min_samples));
        const double c = options_.thresholds.min_coverage > 0 ? std::min(1.0, r.grid.fraction() / options_.thresholds.min_coverage) : 1.0;
        return std::min(s, c);
    }
    double progress_at_end(const SensorRun& r) const {
        for (std::size_t i = 0; i < runs_.size(); ++i)
            if (&runs_[i] == &r && i < final_progress_.size()) return final_progress_[i];
        return 0.0;
    }

    SweepState state_ = SweepState::idle;
    std::string failure_;
    std::string message_;   // notes on a fitted sweep (state changes)
    SweepOptions options_;
    std::int64_t start_ns_;
    std::vector<SensorRun> runs_;
    std::vector<SweepSensor> sensors_;
    std::vector<SweepResult> results_;
    std::vector<double> final_progress_;

    double elapsed_s(std::int64_t now_ns) const { return (now_ns - start_ns_) * 1e-9; }

    std::optional<ModeCollector> modes_;   // modes level and heading

    bool tick_mode(std::int64_t now_ns) {
        bool all_done = true;
        for (std::size_t i = 0; i < runs_.size(); ++i) all_done = all_done && modes_->done(i);
        if (all_done) {
            finish_now(false);
            return true;
        }
        if (elapsed_s(now_ns) < options_.thresholds.timeout_s) return false;
        std::string why = fmt::format("timed out after {:.0f} s:", options_.thresholds.timeout_s);
        for (std::size_t i = 0; i < runs_.size(); ++i)
            if (!modes_->done(i)) why += modes_->not_done(i) + ";";
        why.pop_back();
        failure_ = why;
        finish_now(true);
        return true;
    }

    SweepResult fit_mode(const SensorRun& r) {
        final_progress_.push_back(modes_->progress(static_cast<std::size_t>(&r - runs_.data())));
        return modes_->fit(static_cast<std::size_t>(&r - runs_.data()), start_ns_);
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

    SweepResult final_fit(const SensorRun& r) {
        SweepResult out;
        out.name = r.sensor.name;
        out.samples = static_cast<int>(r.retained.size());
        out.coverage = r.grid.fraction();
        final_progress_.push_back(progress_of(r));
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
            out.reasons = {"too_few_samples"};
            out.explanations = {"no samples arrived from this sensor during the sweep; check that it is connected and not faulted"};
            return out;
        }
        out.sample_t_s.reserve(r.retained_t_ns.size());
        for (std::int64_t t : r.retained_t_ns) out.sample_t_s.push_back((t - start_ns_) * 1e-9);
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

    void run_alignment() {
        std::vector<std::size_t> usable;
        for (std::size_t i = 0; i < results_.size(); ++i)
            if (results_[i].fitted && results_[i].verdict != magcal::Verdict::rejected) usable.push_back(i);
        if (usable.size() < 2 || epochs_.size() < 10) return;
        std::vector<std::vector<magcal::Vec3>> samples;
        std::vector<std::vector<char>> valid;
        for (const Epoch& e : epochs_) {
            std::vector<magcal::Vec3> row;
            std::vector<char> ok;
            for (std::size_t i : usable) {
                row.push_back(runs_[i].sensor.mounting * results_[i].calibration.apply(e.raw[i]));
                ok.push_back(1);
            }
            samples.push_back(std::move(row));
            valid.push_back(std::move(ok));
        }
        magcal::AlignmentResult a = magcal::estimate_alignment(samples, &valid);
        if (!a.ok) {
            spdlog::warn("inter-sensor alignment not determined: {}", a.message);
            for (std::size_t i : usable) results_[i].alignment_warnings.push_back(a.message);
            return;
        }
        for (std::size_t k = 0; k < usable.size() && k < a.sensors.size(); ++k) {
            const magcal::SensorAlignment& s = a.sensors[k];
            SweepResult& res = results_[usable[k]];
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
    }

    std::map<std::int64_t, Epoch> pending_;
    std::vector<Epoch> epochs_;
    std::int64_t last_epoch_ns_ = INT64_MIN / 2;
};

CalibrationSession::CalibrationSession(std::vector<SweepSensor> sensors, SweepOptions options, std::int64_t start_ns)
    : impl_(std::make_unique<Impl>(std::move(sensors), std::move(options), start_ns)) {}
CalibrationSession::~CalibrationSession() = default;
CalibrationSession::CalibrationSession(CalibrationSession&&) noexcept = default;
CalibrationSession& CalibrationSession::operator=(CalibrationSession&&) noexcept = default;

void CalibrationSession::add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw_uT) { impl_->add(index, t_ns, raw_uT); }
bool CalibrationSession::tick(std::int64_t now_ns) { return impl_->tick(now_ns); }
void CalibrationSession::finish() {
    if (impl_->state_ == SweepState::collecting) impl_->finish_now(false);
}
void CalibrationSession::cancel() {
    if (impl_->state_ == SweepState::collecting || impl_->state_ == SweepState::fitted) impl_->state_ = SweepState::cancelled;
}
void CalibrationSession::mark_accepted() {
    if (impl_->state_ == SweepState::fitted) impl_->state_ = SweepState::accepted;
}
SweepState CalibrationSession::state() const { return impl_->state_; }
const std::string& CalibrationSession::failure_reason() const { return impl_->failure_; }
const std::string& CalibrationSession::message() const {
    return impl_->failure_.empty() ? impl_->message_ : impl_->failure_;
}
double CalibrationSession::progress() const {
    double p = impl_->runs_.empty() ? 0.0 : 1.0;
    for (const SensorRun& r : impl_->runs_) p = std::min(p, impl_->progress_of(r));
    return p;
}
std::vector<SweepSensorProgress> CalibrationSession::sensor_progress() const {
    std::vector<SweepSensorProgress> out;
    for (const SensorRun& r : impl_->runs_) {
        SweepSensorProgress p;
        p.name = r.sensor.name;
        p.samples = static_cast<int>(r.acc.count());
        p.seen = r.seen;
        p.coverage = r.grid.fraction();
        p.progress = impl_->progress_of(r);
        p.done = impl_->state_ == SweepState::collecting ? impl_->done(r) : p.progress >= 1.0;
        if (impl_->modes_) {
            impl_->modes_->fill_progress(out.size(), p);
            if (impl_->state_ != SweepState::collecting) p.progress = impl_->progress_of(r);
            out.push_back(std::move(p));
            continue;
        }
        for (const magcal::MissingRegion& m : r.grid.missing_regions()) p.missing_regions.push_back(m.phrase);
        out.push_back(std::move(p));
    }
    return out;
}
const std::vector<SweepResult>& CalibrationSession::results() const { return impl_->results_; }
const std::vector<SweepSensor>& CalibrationSession::sensors() const { return impl_->sensors_; }
std::optional<std::size_t> CalibrationSession::index_of(const std::string& name) const {
    for (std::size_t i = 0; i < impl_->sensors_.size(); ++i)
        if (impl_->sensors_[i].name == name) return i;
    return std::nullopt;
}
double CalibrationSession::elapsed_s(std::int64_t now_ns) const { return impl_->elapsed_s(now_ns); }
CalibrationMode CalibrationSession::mode() const { return impl_->options_.mode; }
void CalibrationSession::set_gravity(const std::optional<magcal::Vec3>& g) {
    if (impl_->modes_) impl_->modes_->set_gravity(g);
}
magcal::Status CalibrationSession::next_heading(double heading_deg) {
    if (impl_->state_ != SweepState::collecting)
        return magcal::Status::fail("not_running", "no calibration is collecting; start one in mode heading first");
    if (!impl_->modes_)
        return magcal::Status::fail("not_allowed", "NextHeading belongs to mode heading; this calibration is mode sphere");
    return impl_->modes_->next_heading(heading_deg);
}
std::vector<double> CalibrationSession::headings_done() const {
    return impl_->modes_ ? impl_->modes_->headings_done() : std::vector<double>{};
}

}  // namespace magcald
