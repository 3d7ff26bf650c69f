#pragma once
// Sensor1.Health: whether a sensor that reads can be trusted at run time, beside its State (which says
// whether it reads and is calibrated). Two monitors judge it:
//   - the run-time consistency across the array (lib/heading/consistency.hpp): `inconsistent` while the
//     sensor disagrees with the others' consensus; it is then left out of the array heading;
//   - the in-use monitor of the calibration (another part, not wired yet): `drifting` when the sensor's
//     calibration no longer fits its own samples. Its hook is HealthInputs::drifting.
// `unknown` when nobody can judge: disabled, faulted (the fault takes precedence: State says why),
// uncalibrated, or the consistency check has not judged it yet (fewer than 3 calibrated sensors read).
// Spelled on D-Bus by dbus::health_name (wire_names.hpp).
#include <cstdint>

#include "heading/consistency.hpp"

namespace magcald {

enum class HealthState : std::uint8_t { unknown, ok, drifting, inconsistent };

struct HealthInputs {
    bool reads_calibrated = false;   // enabled, not faulted, with a calibration in force
    magcal::ConsistencyState consistency = magcal::ConsistencyState::unknown;
    bool drifting = false;           // the in-use monitor's verdict (false until it is wired)
};

// The order of precedence: cannot judge > drifting > inconsistent > ok. A moved hard iron makes the sensor
// disagree with the others too (a 10-µT step trips the consistency check within 1 s, long before the
// monitor's persistence): `drifting` names the cause and its remedy (LearnedBias, AcceptLearned), where
// `inconsistent` would hide it for good. While the check finds it inconsistent the sensor stays out of the
// array heading either way (that follows the check's own state, not Health). A drifting sensor that the
// consistency check has not judged is still drifting (its own samples say so).
inline HealthState health_state(const HealthInputs& in) {
    if (!in.reads_calibrated) return HealthState::unknown;
    if (in.drifting) return HealthState::drifting;
    if (in.consistency == magcal::ConsistencyState::inconsistent) return HealthState::inconsistent;
    return in.consistency == magcal::ConsistencyState::ok ? HealthState::ok : HealthState::unknown;
}

}  // namespace magcald
