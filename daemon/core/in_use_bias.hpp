#pragma once
// The calibration as used at this moment: the stored bias b0 with the terms that move with the platform's
// state. Today the load: b = b0 + k·load (Interference, store.hpp; model/interference.hpp). Every calibrated
// sample goes through in_use_apply(), so a further term (a temperature's c·(T − T0)) joins in_use_bias()
// and OperatingPoint, nowhere else.
#include "common/types.hpp"
#include "model/interference.hpp"
#include "store.hpp"

namespace magcald {

// The platform's state the in-use terms depend on.
struct OperatingPoint {
    double load_a = 0.0;   // Manager1.SetLoad: the present current, A (0 until a client sets it)
};

inline magcal::Vec3 in_use_bias(const CalibrationRecord& record, const OperatingPoint& op) {
    magcal::Vec3 b = record.calibration.bias_uT;
    if (record.interference) b = magcal::bias_at_load(b, record.interference->k_uT_per_A, op.load_a);
    return b;
}

// h = A⁻¹(raw − b), with b as in use now (sensor frame, µT).
inline magcal::Vec3 in_use_apply(const CalibrationRecord& record, const magcal::Vec3& raw_uT, const OperatingPoint& op) {
    return record.calibration.correction * (raw_uT - in_use_bias(record, op));
}

}  // namespace magcald
