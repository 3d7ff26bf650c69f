// The sweep: its state (through the transition table only), its timeout and its results; what a sample
// does and how a sensor is fitted is the collector's (collector.hpp).
#include "calibration_session.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "errc.hpp"

namespace magcald {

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

Sweep::Sweep(std::vector<SweepSensor> sensors, SweepOptions options, std::int64_t start_ns)
    : options_(std::move(options)), start_ns_(start_ns), sensors_(std::move(sensors)),
      collector_(make_collector(sensors_, options_)) {
    transition(SweepEvent::start);
    if (sensors_.empty()) {
        failure_ = "no sensors selected";
        transition(SweepEvent::fail);
    }
}
Sweep::~Sweep() = default;
Sweep::Sweep(Sweep&&) noexcept = default;
Sweep& Sweep::operator=(Sweep&&) noexcept = default;

bool Sweep::transition(SweepEvent event) {
    const std::optional<SweepState> to = next_state(state_, event);
    if (!to) return false;
    state_ = *to;
    return true;
}

void Sweep::add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw_uT) {
    if (state_ != SweepState::collecting || fitting() || index >= sensors_.size() || !raw_uT.allFinite()) return;
    collector_->add(index, t_ns, raw_uT);
}

bool Sweep::tick(std::int64_t now_ns) {
    if (state_ != SweepState::collecting) return false;
    if (fitting()) {
        if (fit_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
        complete_fit(fit_.get(), fit_timed_out_);
        return true;
    }
    bool all_done = true;
    for (std::size_t i = 0; i < sensors_.size(); ++i) all_done = all_done && collector_->done(i);
    if (all_done) {
        end_collecting(false);
        return !fitting();   // in the background the state changes at the tick that finds the fit done
    }
    if ((now_ns - start_ns_) * 1e-9 < options_.thresholds.timeout_s) return false;
    std::string why = fmt::format("timed out after {:.0f} s:", options_.thresholds.timeout_s);
    for (std::size_t i = 0; i < sensors_.size(); ++i)
        if (!collector_->done(i)) why += collector_->not_done(i) + ";";
    why.pop_back();
    failure_ = why;
    end_collecting(true);
    return !fitting();
}

void Sweep::end_collecting(bool timed_out) {
    final_sensor_progress_ = sensor_progress();
    final_headings_ = collector_->headings_done();
    final_progress_.clear();
    for (std::size_t i = 0; i < sensors_.size(); ++i) final_progress_.push_back(collector_->progress(i));
    if (options_.fit_in_background) {
        fit_timed_out_ = timed_out;
        fit_ = std::async(std::launch::async, [collector = collector_.get(), start_ns = start_ns_] { return collector->fit(start_ns); });
        return;
    }
    complete_fit(collector_->fit(start_ns_), timed_out);
}

void Sweep::wait_for_fit() {
    if (fitting() && state_ == SweepState::collecting) complete_fit(fit_.get(), fit_timed_out_);
}

void Sweep::complete_fit(std::vector<SweepResult> results, bool timed_out) {
    results_ = std::move(results);
    int fitted = 0;
    for (const SweepResult& s : results_) fitted += s.fitted;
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
        transition(SweepEvent::fail);
    } else if (fitted == 0) {
        failure_ = "no sensor could be calibrated:";
        for (const SweepResult& s : results_)
            failure_ += fmt::format(" {}: {};", s.name, s.explanations.empty() ? std::string("no samples") : s.explanations.front());
        failure_.pop_back();
        transition(SweepEvent::fail);
    } else {
        transition(SweepEvent::complete);
    }
}

void Sweep::finish() {
    if (state_ == SweepState::collecting && !fitting()) end_collecting(false);
    wait_for_fit();
}

magcal::Status Sweep::end_for_accept() {
    if (fitting()) {   // ended already: AcceptCalibration waits for the fit
        wait_for_fit();
        return {};
    }
    if (state_ != SweepState::collecting || !collector_->ends_on_accept()) return {};
    if (magcal::Status st = collector_->prepare_end(); !st) return st;
    end_collecting(false);
    wait_for_fit();   // the accept that ended it needs the results now (a heading fit is small)
    return {};
}

void Sweep::cancel() { transition(SweepEvent::cancel); }

void Sweep::mark_accepted(const std::vector<std::string>& names) {
    if (transition(SweepEvent::accept)) accepted_.insert(names.begin(), names.end());
}

bool Sweep::accepted(const std::string& name) const { return accepted_.count(name) > 0; }

SweepState Sweep::state() const { return state_; }
const std::string& Sweep::failure_reason() const { return failure_; }
const std::string& Sweep::message() const { return failure_.empty() ? message_ : failure_; }

namespace {

// A sensor's progress: live while collecting, complete once fitted, else as collecting ended.
double progress_of(SweepState state, const Collector& collector, const std::vector<double>& final_progress, std::size_t i) {
    if (state == SweepState::collecting) return collector.progress(i);
    if (state == SweepState::fitted || state == SweepState::accepted) return 1.0;
    return i < final_progress.size() ? final_progress[i] : 0.0;
}

}  // namespace

double Sweep::progress() const {
    double p = sensors_.empty() ? 0.0 : 1.0;
    for (std::size_t i = 0; i < sensors_.size(); ++i)
        p = std::min(p, fitting() ? final_progress_[i] : progress_of(state_, *collector_, final_progress_, i));
    return p;
}

std::vector<SweepSensorProgress> Sweep::sensor_progress() const {
    if (fitting()) return final_sensor_progress_;
    std::vector<SweepSensorProgress> out;
    for (std::size_t i = 0; i < sensors_.size(); ++i) {
        SweepSensorProgress p;
        p.name = sensors_[i].name;
        collector_->fill_progress(i, p);
        p.progress = progress_of(state_, *collector_, final_progress_, i);
        p.done = state_ == SweepState::collecting ? collector_->done(i) : p.progress >= 1.0;
        out.push_back(std::move(p));
    }
    return out;
}

const std::vector<SweepResult>& Sweep::results() const { return results_; }
const std::vector<SweepSensor>& Sweep::sensors() const { return sensors_; }

std::optional<std::size_t> Sweep::index_of(const std::string& name) const {
    for (std::size_t i = 0; i < sensors_.size(); ++i)
        if (sensors_[i].name == name) return i;
    return std::nullopt;
}

CalibrationMode Sweep::mode() const { return options_.mode; }

void Sweep::set_gravity(const std::optional<magcal::Vec3>& g) {
    if (!fitting()) collector_->input(GravityInput{g});
}

magcal::Status Sweep::input(const CollectorInput& in) {
    if (fitting()) return fail(Errc::not_running, "the sweep has ended and is being fitted");
    if (!next_state(state_, SweepEvent::record))
        return fail(Errc::not_running, "no calibration is collecting; start one in mode heading first");
    if (magcal::Status st = collector_->input(in); !st) return st;
    transition(SweepEvent::record);
    return {};
}

magcal::Status Sweep::next_heading(double heading_deg) { return input(HeadingHoldInput{heading_deg}); }

std::vector<double> Sweep::headings_done() const { return fitting() ? final_headings_ : collector_->headings_done(); }

}  // namespace magcald
