#pragma once
// The temperature side of one sensor in the daemon: its die temperature, smoothed (Sensor1.Temperature),
// the mean over a sweep's samples (stored in the calibration's provenance), and the bias temperature
// coefficients fitted from its stored calibrations (Sensor1.TemperatureCoefficients; the math is
// lib/model/temperature_compensation.hpp). In use the bias of the calibration in force follows the
// temperature: b(T) = b_cal + c·(T − T_cal) (temperature_bias below). Loop thread; nothing here allocates
// per sample.
#include <cstdint>
#include <limits>
#include <vector>

#include "common/types.hpp"
#include "fit/inuse_monitor.hpp"
#include "model/temperature_compensation.hpp"
#include "store.hpp"

namespace magcald {

// Running mean of the temperatures of a sweep's samples (NaN ones skipped).
struct TemperatureMean {
    double sum = 0.0;
    std::int64_t count = 0;
    void add(double t_c) {
        if (t_c == t_c) {   // not NaN
            sum += t_c;
            ++count;
        }
    }
    double mean() const { return count > 0 ? sum / static_cast<double>(count) : std::numeric_limits<double>::quiet_NaN(); }
};

class SensorTemperature {
public:
    // Smoothing time constant of now_c(): the thermometers are read once a second or quantised to
    // 0.01–0.008 °C, a die temperature moves over minutes; 2 s keeps a step visible within ~10 s.
    static constexpr double kSmoothingS = 2.0;
    // A gap longer than this (the chip idled) restarts the smoothing at the new reading.
    static constexpr std::int64_t kRestartAfterNs = 10'000'000'000;

    // One sample's temperature (NaN: the chip has no thermometer or has not read it yet), at t_ns.
    void add(double t_c, std::int64_t t_ns);
    // Smoothed °C as of the last finite reading; NaN when none.
    double now_c() const { return now_c_; }

    // The sweep's samples: start_sweep() forgets the previous sweep; the mean is kept until the next one.
    void start_sweep() { sweep_ = {}; }
    void add_sweep(double t_c) { sweep_.add(t_c); }
    double sweep_mean_c() const { return sweep_.mean(); }

    // Refits c from the stored calibrations of this sensor (the current one and its history) that were
    // made at a known temperature for the same chip at the same bus position and gain (`identity`);
    // imported ones have no temperature. No current calibration, or one without a temperature: unknown.
    void refit(const SensorFile& file, const SensorIdentity& identity, const magcal::TemperatureOptions& options = {});
    const magcal::TemperatureFit& fit() const { return fit_; }
    // c, µT/°C per axis (sensor frame); NaN×3 when not determined.
    magcal::Vec3 coefficients() const {
        return fit_.determined ? fit_.coefficient_uT_per_c : magcal::Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    }

private:
    double now_c_ = std::numeric_limits<double>::quiet_NaN();
    std::int64_t last_ns_ = 0;
    TemperatureMean sweep_;
    magcal::TemperatureFit fit_;
};

// The points of the fit: the calibrations of `file` (current first, then history) with a finite
// temperature, made for `identity`; bias σ per axis from the stored covariance (RMS_b/√3), 0 when absent.
std::vector<magcal::TemperaturePoint> temperature_points(const SensorFile& file, const SensorIdentity& identity);

// The hard-iron bias of `record` at temperature t_c with coefficients c: b_cal + c·(t_c − T_cal), T_cal the
// record's provenance temperature. Unchanged when either temperature is unknown or c is not finite.
magcal::Vec3 temperature_bias(const CalibrationRecord& record, const magcal::Vec3& coefficients, double t_c);

// The calibration learned in use while the temperature model is applied: the in-use monitor saw samples
// calibrated with b(T), so what it learned is on top of that (bias b(T) + drift), and the learned
// calibration is made at T (its provenance's temperature_c; NaN without a thermometer: then b + drift).
CalibrationRecord learned_record_at(const CalibrationRecord& in_force, const magcal::Vec3& coefficients, double t_c,
                                    const magcal::LearnedHardIron& learned);

}  // namespace magcald
