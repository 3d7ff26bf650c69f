#pragma once
// A calibration learned in use (lib/fit/inuse_monitor.hpp) as a normal stored one: the calibration in
// force with its hard iron moved by the monitor's drift, the soft iron and Hm kept. Its own file so the
// sweep/accept code (calibration_controller, service.cpp's calibration functions) can change beside it.
#include <cstdint>

#include "fit/inuse_monitor.hpp"
#include "store.hpp"

namespace magcald {

// The monitor's view of a calibration in force: A⁻¹, Hm, σ̂ and the bias block of the fit's Cramér–Rao
// covariance (zero when the record has none: imported, or an older file).
magcal::MonitorCalibration monitor_calibration(const CalibrationRecord& record);

// `in_force` with bias b + learned.drift_uT, provenance origin "learned" (time, place, sensor identity and
// software version are the caller's to stamp); the bias block of the covariance is the learned one's.
CalibrationRecord learned_record(const CalibrationRecord& in_force, const magcal::LearnedHardIron& learned);

}  // namespace magcald
