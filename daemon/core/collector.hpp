#pragma once
// What a calibration mode does while a sweep collects, behind one interface: a Collector gets every
// sample with its stamp, the other inputs of the sweep (SetAttitude's gravity, NextHeading's holds, and
// whatever a new mode needs), says per sensor how far it is and when it is done, and at the end fits one
// result per sensor. The sweep (calibration_session.hpp) owns the state and the timeout; it never asks
// which mode it runs. One implementation per mode, each in its own file:
//   sphere   sphere_collector.cpp    the full tumble: spacing filter, moment accumulator, coverage grid,
//                                    live refits, final fit with outlier removal, inter-sensor alignment
//   level    level_collector.cpp     full turns about the vertical: samples spaced by heading, the
//                                    ellipse fit of the heading circle, z terms kept from a sphere result
//   heading  heading_collector.cpp   holds at known headings (NextHeading), never done by itself:
//                                    AcceptCalibration ends it
//   interference interference_collector.cpp  raw samples with the load SetLoad gave at their time; the fit
//                                    of the hard-iron change per ampere against a slow baseline
// make_collector() (collector.cpp) is the one place that maps a CalibrationMode to its collector.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "common/result.hpp"
#include "common/types.hpp"
#include "errc.hpp"
#include "sweep_types.hpp"

namespace magcald {

// Live refits, every collector that fits while it collects: twice a second of sample time, once this many
// samples are kept.
inline constexpr std::int64_t kLiveRefitEveryNs = 500'000'000;
inline constexpr std::size_t kLiveFirstFitSamples = 50;

// The inputs of a sweep other than samples. A mode takes those it needs; a command input it does not take
// is refused (not_allowed), a state input (gravity) is simply kept or ignored. A new kind of input is a new
// alternative here and a case in the collectors that take it.
struct GravityInput {                    // SetAttitude: platform frame, any scale; none = assume level
    std::optional<magcal::Vec3> gravity_platform;
};
struct HeadingHoldInput {                // NextHeading: the platform is held still at this heading now
    double heading_deg = 0.0;
};
struct LoadInput {                       // SetLoad: the present current, A, since t_ns (CLOCK_MONOTONIC)
    double load_a = 0.0;
    std::int64_t t_ns = 0;
};
using CollectorInput = std::variant<GravityInput, HeadingHoldInput, LoadInput>;

class Collector {
public:
    virtual ~Collector() = default;

    // A raw sample (sensor frame, µT, finite) of sensor `index` (position in the sweep's list) at its
    // lockstep cycle stamp (CLOCK_MONOTONIC ns).
    virtual void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw_uT) = 0;
    // Any other input; errors are the command's (not_allowed, invalid_argument).
    virtual magcal::Status input(const CollectorInput& input) = 0;

    // Progress of sensor `index`: done when its thresholds are met; progress 0..1; the figures of its
    // SweepSensorProgress (samples, seen, coverage, missing regions, the mode's own); and, for the
    // timeout message, what it lacks (" s00 has 120 of 300 samples ...", with a leading space).
    virtual bool done(std::size_t index) const = 0;
    virtual double progress(std::size_t index) const = 0;
    virtual void fill_progress(std::size_t index, SweepSensorProgress& progress) const = 0;
    virtual std::string not_done(std::size_t index) const = 0;

    // Modes that never end by themselves (heading): AcceptCalibration ends them, after prepare_end() (which
    // may record a last input, or refuse with not_allowed when there is nothing to fit).
    virtual bool ends_on_accept() const { return false; }
    virtual magcal::Status prepare_end() { return {}; }
    // Mode heading: the holds recorded so far (ManagerView::calibration_heading_done); empty otherwise.
    virtual std::vector<double> headings_done() const { return {}; }

    // One result per sensor, in the sweep's order; called once, when collecting ends (the collector may
    // hand its samples over to the results). start_ns: the sweep's start, for the samples' times.
    virtual std::vector<SweepResult> fit(std::int64_t start_ns) = 0;
};

// The collector of options.mode for these sensors.
std::unique_ptr<Collector> make_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options);

// Helpers more than one collector uses.
// What every collector keeps per sensor: the sensor, and how many of its samples were offered (seen).
struct CollectorRun {
    SweepSensor sensor;
    int seen = 0;
};
// ... and, in the modes that fit the raw samples as they came (level, interference), those kept with
// their stamps, at most max_samples.
struct SampleRun : CollectorRun {
    std::vector<magcal::Vec3> raw;
    std::vector<std::int64_t> t_ns;
    // Counts an offered sample; false when max_samples are kept already (it is seen, not kept).
    bool offer(int max_samples) {
        ++seen;
        return static_cast<int>(raw.size()) < max_samples;
    }
    void keep(std::int64_t t, const magcal::Vec3& x) {
        raw.push_back(x);
        t_ns.push_back(t);
    }
};
// One Run (a CollectorRun) per sensor, in the sweep's order.
template <class Run>
std::vector<Run> runs_for(const std::vector<SweepSensor>& sensors) {
    std::vector<Run> runs(sensors.size());
    for (std::size_t i = 0; i < sensors.size(); ++i) runs[i].sensor = sensors[i];
    return runs;
}
// Gravity in the sensor frame: the platform's (SetAttitude) turned by the mounting, else the platform's z.
magcal::Vec3 sensor_gravity(const SweepSensor& sensor, const std::optional<magcal::Vec3>& gravity_platform);
// NextHeading in a mode that takes no holds.
magcal::Status refuse_heading_hold(CalibrationMode mode);

}  // namespace magcald
