#pragma once
// The calibration as used at this moment: the stored bias b0 with the terms that move with the platform's
// state: the load, b = b0 + k·load (Interference, store.hpp; model/interference.hpp), on top of the bias at
// the sensor's temperature now, b0 = b(T) (sensor_temperature.hpp; the service passes it in). Every
// calibrated sample goes through Service's bias_in_use(), which calls in_use_bias() here.
#include "common/types.hpp"
#include "model/interference.hpp"
#include "store.hpp"

namespace magcald {

// The platform's state the in-use terms depend on.
struct OperatingPoint {
    double load_a = 0.0;   // Manager1.SetLoad: the present current, A (0 until a client sets it)
};

// b0 (default: the stored bias) moved by the record's load term, if it has one.
inline magcal::Vec3 in_use_bias(const CalibrationRecord& record, const OperatingPoint& op, const magcal::Vec3& b0) {
    if (!record.interference) return b0;
    return magcal::bias_at_load(b0, record.interference->k_uT_per_A, op.load_a);
}
inline magcal::Vec3 in_use_bias(const CalibrationRecord& record, const OperatingPoint& op) {
    return in_use_bias(record, op, record.calibration.bias_uT);
}

// h = A⁻¹(raw − b), with b as in use now (sensor frame, µT).
inline magcal::Vec3 in_use_apply(const CalibrationRecord& record, const magcal::Vec3& raw_uT, const OperatingPoint& op) {
    return record.calibration.correction * (raw_uT - in_use_bias(record, op));
}

}  // namespace magcald
