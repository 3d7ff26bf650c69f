#include "calibration_modes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "fit/ellipse_fit.hpp"
#include "fit/heading_coverage.hpp"
#include "fit/heading_fit.hpp"
#include "fit/level_fit.hpp"
#include "heading/heading.hpp"

namespace magcald {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kRefitEveryNs = 500'000'000;
constexpr std::size_t kFirstFitSamples = 50;
constexpr std::size_t kHoldSamples = 64;          // the still period a hold averages
constexpr std::size_t kMinHoldSamples = 10;
constexpr double kLevelSpacingDeg = 1.0;          // heading step between kept samples (the coverage bins)
// A level sweep ends this far past one full turn: the live headings are measured about the live ellipse,
// the final fit's about its own; the overlap keeps the final fit's "a full turn" true when the live one was.
constexpr double kLevelOverlapDeg = 10.0;

struct Hold {
    std::vector<magcal::Vec3> ring;
    std::size_t next = 0;
    void add(const magcal::Vec3& x) {
        if (ring.size() < kHoldSamples) ring.push_back(x);
        else ring[next] = x;
        next = (next + 1) % kHoldSamples;
    }
};

struct Run {
    SweepSensor sensor;
    // level
    std::vector<magcal::Vec3> raw;
    std::vector<magcal::Vec3> gravity_sensor;
    std::vector<char> gravity_given;
    std::vector<std::int64_t> t_ns;
    magcal::HeadingCoverage coverage;
    magcal::Vec2 centre = magcal::Vec2::Zero();
    magcal::Mat2 map = magcal::Mat2::Identity();
    bool have_fit = false;
    std::int64_t last_fit_ns = 0;
    double last_angle = 0;
    bool have_last = false;
    int seen = 0;
    // heading
    Hold hold;
    std::vector<magcal::HeadingObservation> holds;
};

}  // namespace

struct ModeCollector::Impl {
    SweepOptions options;
    std::vector<Run> runs;
    std::optional<magcal::Vec3> gravity;   // platform frame, from SetAttitude
    std::vector<double> headings;

    magcal::Vec3 sensor_gravity(const Run& r) const {
        return r.sensor.mounting.transpose() * (gravity ? gravity->normalized() : magcal::Vec3::UnitZ());
    }
    // The horizontal angle of a levelled raw sample about the live centre (the raw heading before a fit).
    double angle_of(const Run& r, const magcal::Vec3& raw, const magcal::Vec3& g) const {
        const magcal::Vec3 v = magcal::level_rotation_of(g) * raw;
        const magcal::Vec3 prior = magcal::level_rotation_of(g) * r.sensor.prior_bias_uT;
        const magcal::Vec2 p = v.head<2>() - (r.have_fit ? r.centre : magcal::Vec2(prior.head<2>()));
        const magcal::Vec2 h = r.have_fit ? magcal::Vec2(r.map * p) : p;
        return std::atan2(-h.y(), h.x()) / kDeg;
    }
    void refit(Run& r, std::int64_t t) {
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
};

ModeCollector::ModeCollector(const std::vector<SweepSensor>& sensors, const SweepOptions& options)
    : impl_(std::make_unique<Impl>()) {
    impl_->options = options;
    for (const SweepSensor& s : sensors) {
        Run r;
        r.sensor = s;
        impl_->runs.push_back(std::move(r));
    }
}
ModeCollector::~ModeCollector() = default;
ModeCollector::ModeCollector(ModeCollector&&) noexcept = default;
ModeCollector& ModeCollector::operator=(ModeCollector&&) noexcept = default;

void ModeCollector::set_gravity(const std::optional<magcal::Vec3>& g) { impl_->gravity = g; }

void ModeCollector::add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw) {
    if (index >= impl_->runs.size() || !raw.allFinite()) return;
    Run& r = impl_->runs[index];
    ++r.seen;
    if (impl_->options.mode == CalibrationMode::heading) {
        r.hold.add(raw);
        return;
    }
    if (static_cast<int>(r.raw.size()) >= impl_->options.thresholds.max_samples) return;
    const magcal::Vec3 g = impl_->sensor_gravity(r);
    const double a = impl_->angle_of(r, raw, g);
    // Spacing by heading: a still or slowly turning platform adds one sample per degree.
    if (r.have_last && std::abs(magcal::wrap_180(a - r.last_angle)) < kLevelSpacingDeg) return;
    r.raw.push_back(raw);
    r.gravity_sensor.push_back(g);
    r.gravity_given.push_back(impl_->gravity.has_value());
    r.t_ns.push_back(t_ns);
    r.coverage.add(a);
    r.last_angle = a;
    r.have_last = true;
    if (t_ns - r.last_fit_ns >= kRefitEveryNs && r.raw.size() >= kFirstFitSamples) impl_->refit(r, t_ns);
}

bool ModeCollector::done(std::size_t index) const {
    if (impl_->options.mode == CalibrationMode::heading || index >= impl_->runs.size()) return false;
    const Run& r = impl_->runs[index];
    return r.have_fit && static_cast<int>(r.raw.size()) >= impl_->options.thresholds.min_samples && r.coverage.covered() &&
           r.coverage.turned_deg() >= magcal::HeadingCoverage::kFullTurnDeg + kLevelOverlapDeg;
}

double ModeCollector::progress(std::size_t index) const {
    if (index >= impl_->runs.size()) return 0.0;
    const Run& r = impl_->runs[index];
    if (impl_->options.mode == CalibrationMode::heading) return std::min(1.0, double(r.holds.size()) / 4.0);
    const double s = std::min(1.0, double(r.raw.size()) / std::max(1, impl_->options.thresholds.min_samples));
    const double c = std::min(1.0, r.coverage.turned_deg() / magcal::HeadingCoverage::kFullTurnDeg);
    return std::min(s, c);
}

void ModeCollector::fill_progress(std::size_t index, SweepSensorProgress& p) const {
    if (index >= impl_->runs.size()) return;
    const Run& r = impl_->runs[index];
    p.seen = r.seen;
    p.progress = progress(index);
    p.done = done(index);
    if (impl_->options.mode == CalibrationMode::heading) {
        p.samples = static_cast<int>(r.hold.ring.size());
        p.coverage = progress(index);
        return;
    }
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

std::string ModeCollector::not_done(std::size_t index) const {
    const Run& r = impl_->runs[index];
    if (impl_->options.mode == CalibrationMode::heading) return fmt::format(" {} has {} heading hold(s)", r.sensor.name, r.holds.size());
    return fmt::format(" {} has {} of {} samples, turned {:.0f}° with a widest heading gap of {:.0f}°", r.sensor.name, r.raw.size(),
                       impl_->options.thresholds.min_samples, r.coverage.turned_deg(), r.coverage.max_gap_deg());
}

magcal::Status ModeCollector::next_heading(double heading_deg) {
    if (!std::isfinite(heading_deg)) return magcal::Status::fail("invalid_argument", "the heading must be a finite number of degrees");
    if (impl_->options.mode != CalibrationMode::heading)
        return magcal::Status::fail("not_allowed", "NextHeading belongs to mode heading; this calibration is mode " + std::string(to_string(impl_->options.mode)));
    std::vector<magcal::HeadingObservation> obs;
    for (Run& r : impl_->runs) {
        const auto& ring = r.hold.ring;
        if (ring.size() < kMinHoldSamples)
            return magcal::Status::fail("not_allowed", fmt::format("sensor {} has only {} samples of this hold; wait a moment and try again",
                                                                   r.sensor.name, ring.size()));
        magcal::HeadingObservation o;
        magcal::Vec3 sq = magcal::Vec3::Zero();
        for (const auto& x : ring) {
            o.mean_raw_uT += x;
            sq += x.cwiseProduct(x);
        }
        o.mean_raw_uT /= double(ring.size());
        const magcal::Vec3 var = sq / double(ring.size()) - o.mean_raw_uT.cwiseProduct(o.mean_raw_uT);
        o.scatter_uT = std::sqrt(std::max(0.0, var.mean()));
        // Still: the scatter of a hold must be noise, not a turn (a few µT of the field sweeping by).
        const double limit = std::max(1.0, 0.05 * (impl_->options.field_norm_uT > 0 ? impl_->options.field_norm_uT : 50.0));
        if (o.scatter_uT > limit)
            return magcal::Status::fail("not_allowed", fmt::format("sensor {} is not still (scatter {:.2f} µT over the last {} samples); "
                                                                   "hold the heading and try again", r.sensor.name, o.scatter_uT, ring.size()));
        o.samples = std::int64_t(ring.size());
        o.heading_deg = magcal::wrap_360(heading_deg);
        o.gravity_sensor = impl_->sensor_gravity(r);
        const double hm = impl_->options.field_norm_uT, inc = impl_->options.inclination_deg * kDeg;
        const double dec = std::isfinite(impl_->options.declination_deg) ? impl_->options.declination_deg * kDeg : 0.0;
        const magcal::Vec3 ned(hm * std::cos(inc) * std::cos(dec), hm * std::cos(inc) * std::sin(dec), hm * std::sin(inc));
        o.expected_uT = magcal::expected_field_sensor(ned, o.heading_deg, impl_->gravity ? *impl_->gravity : magcal::Vec3::UnitZ(),
                                                      r.sensor.mounting);
        obs.push_back(o);
    }
    for (std::size_t i = 0; i < impl_->runs.size(); ++i) {
        impl_->runs[i].holds.push_back(obs[i]);
        impl_->runs[i].hold = Hold{};   // the next hold starts fresh
    }
    impl_->headings.push_back(magcal::wrap_360(heading_deg));
    return {};
}

const std::vector<double>& ModeCollector::headings_done() const { return impl_->headings; }

SweepResult ModeCollector::fit(std::size_t index, std::int64_t start_ns) const {
    const Run& r = impl_->runs[index];
    const SweepOptions& o = impl_->options;
    SweepResult out;
    out.name = r.sensor.name;
    out.mode = o.mode;
    const bool have_model = o.field_norm_uT > 0 && std::isfinite(o.inclination_deg);
    magcal::CalibrationReport rep;
    const double decl = std::isfinite(o.declination_deg) ? o.declination_deg : 0.0;
    const magcal::Mat3& mount = r.sensor.mounting;
    auto heading_of = [&](const magcal::Calibration& c, const magcal::Vec3& raw, const magcal::Vec3& g_sensor) {
        return magcal::true_heading(magcal::magnetic_heading_tilted(mount * c.apply(raw), mount * g_sensor), decl);
    };
    if (o.mode == CalibrationMode::heading) {
        out.samples = 0;
        for (const auto& h : r.holds) out.samples += static_cast<int>(h.samples);
        magcal::HeadingFitOptions ho;
        ho.current = r.sensor.current;
        const auto f = magcal::fit_heading(r.holds, ho);
        rep = f.report;
        out.determined = f.determined;
        out.kept = f.kept;
        if (rep.fitted) {
            magcal::DeviationAccumulator acc;
            const magcal::Calibration after = rep.calibration();
            for (const auto& h : r.holds)
                acc.add(h.heading_deg, heading_of(r.sensor.current, h.mean_raw_uT, h.gravity_sensor),
                        heading_of(after, h.mean_raw_uT, h.gravity_sensor));
            out.deviation = acc.table();
        }
    } else {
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
        rep = f.report;
        out.determined = f.determined;
        out.kept = f.kept;
        out.samples = static_cast<int>(r.raw.size());
        out.samples_uT = r.raw;
        for (std::int64_t t : r.t_ns) out.sample_t_s.push_back((t - start_ns) * 1e-9);
        if (!f.kept.empty())
            rep.reasons.push_back({"kept_sphere_terms",
                                   "the z terms (" + fmt::format("{}", fmt::join(f.kept, ", ")) +
                                       ") were kept from the previous sphere calibration; the turn determined the rest",
                                   magcal::Severity::info});
        // The turn is its own reference: "before" is the calibration in force checked on this turn.
        if (rep.fitted)
            out.deviation = magcal::turn_deviation(r.raw, r.gravity_sensor, rep.calibration(), r.sensor.current, rep.calibration(), mount);
    }
    copy_report(rep, out);
    return out;
}

}  // namespace magcald
