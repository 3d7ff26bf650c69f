// Mode level: full turns about the vertical, for platforms that cannot tumble. Per sensor: samples spaced
// by heading (1° steps of the horizontal direction about the live ellipse centre), the gravity in force
// with each (SetAttitude, else assumed level), a live ellipse fit twice a second that re-bins the heading
// circle (fit/heading_coverage.hpp). Done when min_samples are kept and the heading circle is covered (a
// full turn, no gap over 30°); the final fit is fit/level_fit.hpp, keeping a previous sphere result's z
// terms. Bounded memory: at most max_samples per sensor.
#include "collector.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "fit/ellipse_fit.hpp"
#include "fit/heading_coverage.hpp"
#include "fit/level_fit.hpp"
#include "heading/heading.hpp"
#include "sweep_reasons.hpp"

namespace magcald {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLevelSpacingDeg = 1.0;          // heading step between kept samples (the coverage bins)
// A level sweep ends this far past one full turn: the live headings are measured about the live ellipse,
// the final fit's about its own; the overlap keeps the final fit's "a full turn" true when the live one was.
constexpr double kLevelOverlapDeg = 10.0;

struct LevelRun : SampleRun {
    std::vector<magcal::Vec3> gravity_sensor;   // with each kept sample
    std::vector<char> gravity_given;
    magcal::HeadingCoverage coverage;
    magcal::Vec2 centre = magcal::Vec2::Zero();
    magcal::Mat2 map = magcal::Mat2::Identity();
    bool have_fit = false;
    std::int64_t last_fit_ns = 0;
    double last_angle = 0;
    bool have_last = false;
};

class LevelCollector final : public Collector {
public:
    LevelCollector(const std::vector<SweepSensor>& sensors, const SweepOptions& options)
        : options_(options), runs_(runs_for<LevelRun>(sensors)) {}

    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw) override {
        LevelRun& r = runs_[index];
        if (!r.offer(options_.thresholds.max_samples)) return;
        const magcal::Vec3 g = sensor_gravity(r.sensor, gravity_);
        const double a = angle_of(r, raw, g);
        // Spacing by heading: a still or slowly turning platform adds one sample per degree.
        if (r.have_last && std::abs(magcal::wrap_180(a - r.last_angle)) < kLevelSpacingDeg) return;
        r.keep(t_ns, raw);
        r.gravity_sensor.push_back(g);
        r.gravity_given.push_back(gravity_.has_value());
        r.coverage.add(a);
        r.last_angle = a;
        r.have_last = true;
        if (t_ns - r.last_fit_ns >= kLiveRefitEveryNs && r.raw.size() >= kLiveFirstFitSamples) refit(r, t_ns);
    }

    magcal::Status input(const CollectorInput& in) override {
        if (const auto* g = std::get_if<GravityInput>(&in)) {
            gravity_ = g->gravity_platform;
            return {};
        }
        const auto* hold = std::get_if<HeadingHoldInput>(&in);
        if (!hold) return {};   // a state input the turn does not need (the load)
        const double heading_deg = hold->heading_deg;
        if (!std::isfinite(heading_deg)) return fail(Errc::invalid_argument, "the heading must be a finite number of degrees");
        return refuse_heading_hold(CalibrationMode::level);
    }

    bool done(std::size_t index) const override {
        const LevelRun& r = runs_[index];
        return r.have_fit && static_cast<int>(r.raw.size()) >= options_.thresholds.min_samples && r.coverage.covered() &&
               r.coverage.turned_deg() >= magcal::HeadingCoverage::kFullTurnDeg + kLevelOverlapDeg;
    }

    double progress(std::size_t index) const override {
        const LevelRun& r = runs_[index];
        const double s = std::min(1.0, double(r.raw.size()) / std::max(1, options_.thresholds.min_samples));
        const double c = std::min(1.0, r.coverage.turned_deg() / magcal::HeadingCoverage::kFullTurnDeg);
        return std::min(s, c);
    }

    void fill_progress(std::size_t index, SweepSensorProgress& p) const override {
        const LevelRun& r = runs_[index];
        p.seen = r.seen;
        p.samples = static_cast<int>(r.raw.size());
        p.coverage = r.coverage.fraction();
        p.heading_max_gap_deg = r.coverage.max_gap_deg();
        p.heading_turned_deg = r.coverage.turned_deg();
        // The gaps of the heading circle, as "heading 120-180" (10° resolution), widest first.
        std::vector<std::pair<int, int>> gaps;
        int start = -1;
        for (int k = 0; k < 72; ++k) {
            bool seen10 = false;
            for (int d = 0; d < 10; ++d) seen10 = seen10 || r.coverage.seen((k % 36) * 10 + d);
            if (!seen10 && start < 0) start = k;
            if ((seen10 || k == 71) && start >= 0) {
                if (start < 36 && k - start < 36) gaps.emplace_back(start * 10, (k % 36) * 10);
                start = -1;
            }
        }
        std::sort(gaps.begin(), gaps.end(), [](auto a, auto b) { return (a.second - a.first + 360) % 360 > (b.second - b.first + 360) % 360; });
        for (const auto& [a, b] : gaps) p.missing_regions.push_back(fmt::format("heading {:03d}-{:03d}", a, b == 0 ? 360 : b));
    }

    std::string not_done(std::size_t index) const override {
        const LevelRun& r = runs_[index];
        return fmt::format(" {} has {} of {} samples, turned {:.0f}° with a widest heading gap of {:.0f}°", r.sensor.name, r.raw.size(),
                           options_.thresholds.min_samples, r.coverage.turned_deg(), r.coverage.max_gap_deg());
    }

    std::vector<SweepResult> fit(std::int64_t start_ns) override {
        std::vector<SweepResult> results;
        for (const LevelRun& r : runs_) results.push_back(fit_one(r, start_ns));
        return results;
    }

private:
    // The horizontal angle of a levelled raw sample about the live centre (the raw heading before a fit).
    double angle_of(const LevelRun& r, const magcal::Vec3& raw, const magcal::Vec3& g) const {
        const magcal::Vec3 v = magcal::level_rotation_of(g) * raw;
        const magcal::Vec3 prior = magcal::level_rotation_of(g) * r.sensor.prior_bias_uT;
        const magcal::Vec2 p = v.head<2>() - (r.have_fit ? r.centre : magcal::Vec2(prior.head<2>()));
        const magcal::Vec2 h = r.have_fit ? magcal::Vec2(r.map * p) : p;
        return std::atan2(-h.y(), h.x()) / kDeg;
    }

    void refit(LevelRun& r, std::int64_t t) {
        r.last_fit_ns = t;
        std::vector<magcal::Vec2> p;
        p.reserve(r.raw.size());
        for (std::size_t i = 0; i < r.raw.size(); ++i)
            p.push_back((magcal::level_rotation_of(r.gravity_sensor[i]) * r.raw[i]).head<2>());
        auto f = magcal::fit_ellipse(p);
        if (!f || !(f->conditioning >= 1e-4)) return;
        r.centre = f->centre;
        r.map = f->circle_map(1.0);
        r.have_fit = true;
        r.coverage.clear();
        for (std::size_t i = 0; i < r.raw.size(); ++i) r.coverage.add(angle_of(r, r.raw[i], r.gravity_sensor[i]));
    }

    SweepResult fit_one(const LevelRun& r, std::int64_t start_ns) const {
        const SweepOptions& o = options_;
        SweepResult out;
        out.name = r.sensor.name;
        out.mode = o.mode;
        const bool have_model = o.field_norm_uT > 0 && std::isfinite(o.inclination_deg);
        const magcal::Mat3& mount = r.sensor.mounting;
        magcal::LevelFitOptions lo;
        if (have_model) {
            lo.field_norm_uT = o.field_norm_uT;
            lo.inclination_deg = o.inclination_deg;
        }
        lo.min_samples = std::min<std::int64_t>(100, o.thresholds.min_samples);
        lo.recommended_samples = o.thresholds.min_samples;
        lo.previous = r.sensor.previous_sphere;
        lo.gravity_given = !r.gravity_given.empty() &&
                           std::all_of(r.gravity_given.begin(), r.gravity_given.end(), [](char c) { return c != 0; });
        const bool any_given = std::any_of(r.gravity_given.begin(), r.gravity_given.end(), [](char c) { return c != 0; });
        // Per-sample gravity whenever some came from SetAttitude (the rest is the mounting's level).
        const auto f = magcal::fit_level(r.raw, any_given ? r.gravity_sensor : std::vector<magcal::Vec3>{mount.transpose() * magcal::Vec3::UnitZ()}, lo);
        const magcal::CalibrationReport& rep = f.report;
        out.determined = f.determined;
        out.samples = static_cast<int>(r.raw.size());
        out.samples_uT = r.raw;
        for (std::int64_t t : r.t_ns) out.sample_t_s.push_back((t - start_ns) * 1e-9);
        // The turn is its own reference: "before" is the calibration in force checked on this turn.
        if (rep.fitted)
            out.deviation = magcal::turn_deviation(r.raw, r.gravity_sensor, rep.calibration(), r.sensor.current, rep.calibration(), mount);
        copy_report(rep, out);
        if (!f.kept.empty()) {   // info, after the fit's own reasons: the verdict is the fit's
            out.reasons.push_back(SweepReason::kept_sphere_terms);
            out.explanations.push_back("the z terms (" + fmt::format("{}", fmt::join(f.kept, ", ")) +
                                       ") were kept from the previous sphere calibration; the turn determined the rest");
        }
        return out;
    }

    SweepOptions options_;
    std::vector<LevelRun> runs_;
    std::optional<magcal::Vec3> gravity_;   // platform frame, from SetAttitude
};

}  // namespace

std::unique_ptr<Collector> make_level_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options) {
    return std::make_unique<LevelCollector>(sensors, options);
}

}  // namespace magcald
