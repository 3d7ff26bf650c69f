// Mode heading: holds at known headings, for platforms that can neither tumble nor turn freely. Per
// sensor: a ring of the last kHoldSamples raw samples; NextHeading(ψ) turns the ring into one hold (mean,
// scatter, gravity) at heading ψ. Never done by itself: AcceptCalibration ends it (the start option's
// heading is recorded first when no hold was). The final fit is fit/heading_fit.hpp through the
// calibration in force. Bounded memory: kHoldSamples per sensor plus one mean per hold.
#include "collector.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "fit/heading_fit.hpp"
#include "heading/heading.hpp"

namespace magcald {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kHoldSamples = 64;          // the still period a hold averages
constexpr std::size_t kMinHoldSamples = 10;

struct Ring {
    std::vector<magcal::Vec3> ring;
    std::size_t next = 0;
    void add(const magcal::Vec3& x) {
        if (ring.size() < kHoldSamples) ring.push_back(x);
        else ring[next] = x;
        next = (next + 1) % kHoldSamples;
    }
};

struct HeadingRun : CollectorRun {
    Ring hold;
    std::vector<magcal::HeadingObservation> holds;
};

class HeadingCollector final : public Collector {
public:
    HeadingCollector(const std::vector<SweepSensor>& sensors, const SweepOptions& options)
        : options_(options), runs_(runs_for<HeadingRun>(sensors)) {}

    void add(std::size_t index, std::int64_t, const magcal::Vec3& raw) override {
        HeadingRun& r = runs_[index];
        ++r.seen;
        r.hold.add(raw);
    }

    magcal::Status input(const CollectorInput& in) override {
        if (const auto* g = std::get_if<GravityInput>(&in)) {
            gravity_ = g->gravity_platform;
            return {};
        }
        if (const auto* hold = std::get_if<HeadingHoldInput>(&in)) return record(hold->heading_deg);
        return {};   // a state input the holds do not need (the load)
    }

    bool done(std::size_t) const override { return false; }
    double progress(std::size_t index) const override { return std::min(1.0, double(runs_[index].holds.size()) / 4.0); }

    void fill_progress(std::size_t index, SweepSensorProgress& p) const override {
        const HeadingRun& r = runs_[index];
        p.seen = r.seen;
        p.samples = static_cast<int>(r.hold.ring.size());
        p.coverage = progress(index);
    }

    std::string not_done(std::size_t index) const override {
        const HeadingRun& r = runs_[index];
        return fmt::format(" {} has {} heading hold(s)", r.sensor.name, r.holds.size());
    }

    bool ends_on_accept() const override { return true; }
    magcal::Status prepare_end() override {
        if (options_.held_heading_deg && headings_.empty())
            if (magcal::Status st = record(*options_.held_heading_deg); !st) return st;
        if (headings_.empty())
            return fail(Errc::not_allowed, "no heading hold was recorded; call NextHeading at each heading first");
        return {};
    }
    std::vector<double> headings_done() const override { return headings_; }

    std::vector<SweepResult> fit(std::int64_t) override {
        std::vector<SweepResult> results;
        for (const HeadingRun& r : runs_) results.push_back(fit_one(r));
        return results;
    }

private:
    // Records the current still period of every sensor as a hold at heading_deg. Errors: not_allowed
    // (too few recent samples, or the platform is not still), invalid_argument (not finite).
    magcal::Status record(double heading_deg) {
        if (!std::isfinite(heading_deg)) return fail(Errc::invalid_argument, "the heading must be a finite number of degrees");
        std::vector<magcal::HeadingObservation> obs;
        for (HeadingRun& r : runs_) {
            const auto& ring = r.hold.ring;
            if (ring.size() < kMinHoldSamples)
                return fail(Errc::not_allowed, fmt::format("sensor {} has only {} samples of this hold; wait a moment and try again",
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
            const double limit = std::max(1.0, 0.05 * (options_.field_norm_uT > 0 ? options_.field_norm_uT : 50.0));
            if (o.scatter_uT > limit)
                return fail(Errc::not_allowed, fmt::format("sensor {} is not still (scatter {:.2f} µT over the last {} samples); "
                                                           "hold the heading and try again", r.sensor.name, o.scatter_uT, ring.size()));
            o.samples = std::int64_t(ring.size());
            o.heading_deg = magcal::wrap_360(heading_deg);
            o.gravity_sensor = sensor_gravity(r.sensor, gravity_);
            const double hm = options_.field_norm_uT, inc = options_.inclination_deg * kDeg;
            const double dec = std::isfinite(options_.declination_deg) ? options_.declination_deg * kDeg : 0.0;
            const magcal::Vec3 ned(hm * std::cos(inc) * std::cos(dec), hm * std::cos(inc) * std::sin(dec), hm * std::sin(inc));
            o.expected_uT = magcal::expected_field_sensor(ned, o.heading_deg, gravity_ ? *gravity_ : magcal::Vec3::UnitZ(), r.sensor.mounting);
            obs.push_back(o);
        }
        for (std::size_t i = 0; i < runs_.size(); ++i) {
            runs_[i].holds.push_back(obs[i]);
            runs_[i].hold = Ring{};   // the next hold starts fresh
        }
        headings_.push_back(magcal::wrap_360(heading_deg));
        return {};
    }

    SweepResult fit_one(const HeadingRun& r) const {
        SweepResult out;
        out.name = r.sensor.name;
        out.mode = options_.mode;
        const double decl = std::isfinite(options_.declination_deg) ? options_.declination_deg : 0.0;
        const magcal::Mat3& mount = r.sensor.mounting;
        auto heading_of = [&](const magcal::Calibration& c, const magcal::Vec3& raw, const magcal::Vec3& g_sensor) {
            return magcal::true_heading(magcal::magnetic_heading_tilted(mount * c.apply(raw), mount * g_sensor), decl);
        };
        out.samples = 0;
        for (const auto& h : r.holds) out.samples += static_cast<int>(h.samples);
        magcal::HeadingFitOptions ho;
        ho.current = r.sensor.current;
        const auto f = magcal::fit_heading(r.holds, ho);
        const magcal::CalibrationReport& rep = f.report;
        out.determined = f.determined;
        if (rep.fitted) {
            magcal::DeviationAccumulator acc;
            const magcal::Calibration after = rep.calibration();
            for (const auto& h : r.holds)
                acc.add(h.heading_deg, heading_of(r.sensor.current, h.mean_raw_uT, h.gravity_sensor),
                        heading_of(after, h.mean_raw_uT, h.gravity_sensor));
            out.deviation = acc.table();
        }
        copy_report(rep, out);
        return out;
    }

    SweepOptions options_;
    std::vector<HeadingRun> runs_;
    std::optional<magcal::Vec3> gravity_;   // platform frame, from SetAttitude
    std::vector<double> headings_;
};

}  // namespace

std::unique_ptr<Collector> make_heading_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options) {
    return std::make_unique<HeadingCollector>(sensors, options);
}

}  // namespace magcald
