#pragma once
// One calibration sweep over some sensors, from its start to accepted, cancelled or failed: the Sweep
// owns its state and changes it only through transition() (the table in sweep_state.hpp), owns the
// collector of its mode (collector.hpp: what a sample does, when a sensor is done, the fit), the
// timeout, the results and which of them are accepted. The sweep ends by itself once every sensor's
// collector is done (-> fitted), or fails with a reason at timeout_s; a mode that never ends by itself
// (heading) is ended by AcceptCalibration (end_for_accept()). Loop thread only; with
// SweepOptions::fit_in_background the collector's fit runs on a thread of its own, and the sweep stays
// collecting (touching nothing of the collector) until a tick() finds the fit done.
#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "common/types.hpp"
#include "collector.hpp"   // CollectorInput
#include "sweep_state.hpp"
#include "sweep_types.hpp"

namespace magcald {

class Sweep {
public:
    // A sweep collecting from start_ns (failed at once, "no sensors selected", when `sensors` is empty).
    Sweep(std::vector<SweepSensor> sensors, SweepOptions options, std::int64_t start_ns);
    ~Sweep();
    Sweep(Sweep&&) noexcept;
    Sweep& operator=(Sweep&&) noexcept;

    // A raw sample of sensor `index` (position in the constructor's list). Ignored unless collecting.
    void add(std::size_t index, std::int64_t t_ns, const magcal::Vec3& raw_uT);
    // Advances time: ends the sweep when thresholds are met (-> fitted) or at the timeout (-> failed).
    // Returns true when the state changed (in the background, at the tick that finds the fit done).
    bool tick(std::int64_t now_ns);
    // Ends collecting now and fits what there is (-> fitted, or failed when nothing can be fitted); waits
    // for a fit running in the background.
    void finish();
    // AcceptCalibration's end of a mode that never ends by itself (heading): the collector prepares its
    // end (or refuses, not_allowed), then finish(). Nothing happens in other modes or states.
    magcal::Status end_for_accept();
    void cancel();                       // -> cancelled (from collecting or fitted)
    // fitted|accepted -> accepted: the Service has applied and stored the results of these sensors.
    void mark_accepted(const std::vector<std::string>& names = {});
    bool accepted(const std::string& name) const;

    SweepState state() const;
    const std::string& failure_reason() const;   // set when failed
    // What a person must know about the last sweep: the failure, or (fitted) a state change during it
    // naming the sensor and the time; empty otherwise.
    const std::string& message() const;
    double progress() const;             // 0..1 over all sensors (the slowest one counts)
    std::vector<SweepSensorProgress> sensor_progress() const;
    const std::vector<SweepResult>& results() const;   // after fitted/failed, one per sensor
    const std::vector<SweepSensor>& sensors() const;
    std::optional<std::size_t> index_of(const std::string& name) const;

    CalibrationMode mode() const;
    void set_gravity(const std::optional<magcal::Vec3>& gravity_platform);   // SetAttitude while collecting
    // A command's input for the collector (collector.hpp): not_running unless collecting; else the mode's
    // answer (not_allowed for an input it does not take).
    magcal::Status input(const CollectorInput& input);
    // A hold of mode heading: input(HeadingHoldInput).
    magcal::Status next_heading(double heading_deg);
    std::vector<double> headings_done() const;

private:
    // The one writer of the state: false (and no change) when the table has no such transition.
    bool transition(SweepEvent event);
    void end_collecting(bool timed_out);
    // The fit's results judged: the message, and collecting -> fitted or failed.
    void complete_fit(std::vector<SweepResult> results, bool timed_out);
    void wait_for_fit();                 // a background fit still owed to a collecting sweep, waited for
    bool fitting() const { return fit_.valid(); }

    SweepState state_ = SweepState::idle;
    SweepOptions options_;
    std::int64_t start_ns_;
    std::vector<SweepSensor> sensors_;
    std::unique_ptr<Collector> collector_;
    std::vector<SweepResult> results_;
    std::vector<double> final_progress_;   // each sensor's progress as collecting ended
    std::set<std::string> accepted_;       // results in force
    std::string failure_;
    std::string message_;                  // notes on a fitted sweep (state changes)
    // The collector's state as collecting ended, shown while its fit runs (the collector is the fit's then).
    std::vector<SweepSensorProgress> final_sensor_progress_;
    std::vector<double> final_headings_;
    bool fit_timed_out_ = false;
    // Last: destroyed first, so a running fit is waited for before the collector it reads goes.
    std::future<std::vector<SweepResult>> fit_;
};

// The sweep's earlier name, which its tests use.
using CalibrationSession = Sweep;

}  // namespace magcald
