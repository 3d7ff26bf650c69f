#pragma once
// The one rule for "this calibration can be used", and the one rule for sensor names: the daemon's
// ImportCalibration, its store (every file it reads back) and magcalctl (import, its dry run, export)
// call these functions, so what one accepts the others accept. daemon/core/limits.hpp re-exports the
// constants into the daemon's limits table (RELIABILITY.md "Limits").
#include <cstddef>
#include <string>
#include <string_view>

#include "common/result.hpp"
#include "model/calibration.hpp"

namespace magcal {

// Sensor names: ASCII letters, digits and '_', 1..32 bytes (the configuration's rule; a name is also a
// file name in the state directory, a D-Bus object path element and a token in exported files).
inline constexpr std::size_t kSensorNameBytes = 32;
bool valid_sensor_name(std::string_view name);
// A name as it may be shown or written into another tool's file: every byte outside [A-Za-z0-9_.:/-]
// as \xHH (so no newline, quote, comment or separator can end a line or a token), at most 64 bytes of
// the name shown ("..." after). A valid name comes back unchanged.
std::string escaped_name(std::string_view name);

// Physical bounds, independent of the chip (force overrides a verdict, never these):
// - a bias component beyond 10^4 µT is an order of magnitude beyond any HMC58x3 range (±8.1 G = 810 µT);
inline constexpr double kBiasMaxUT = 1e4;
// - the correction A⁻¹ scales a field already in µT by about 1 (the fit rejects eigenvalues of A outside
//   0.5..2); an element beyond ±1000 or an eigenvalue below 10^-3 is units confused by three orders of
//   magnitude. Below 10^-3 A⁻¹ is singular for the measurement: 67 µT on that axis becomes < 0.067 µT,
//   under one count of the finest HMC58x3 gain (0.073 µT), so that axis is erased;
inline constexpr double kCorrectionElementMax = 1e3;
inline constexpr double kCorrectionEigenvalueMin = 1e-3;
// - A⁻¹ is symmetric (the symmetric root, calibration.hpp): an asymmetry of 10^-6 of its largest element
//   rotates a 67 µT field by 6.7·10^-5 µT, a thousandth of a count, so it is rounding (a hand-written or
//   float32 parameter file), not a different matrix; more is refused. Users of A⁻¹ symmetrise it.
inline constexpr double kCorrectionSymmetryTolerance = 1e-6;
// - the field magnitude Hm a calibration was scaled to (Earth's field is 22–67 µT; 1–200 leaves room for labs).
inline constexpr double kFieldNormMinUT = 1.0;
inline constexpr double kFieldNormMaxUT = 200.0;

// Whether c can be applied: every number finite; A⁻¹ symmetric, positive definite, within the bounds
// above; |b| components ≤ kBiasMaxUT; σ̂ ≥ 0; Hm ≥ 0. Error code = the reason: not_finite,
// not_symmetric, not_positive_definite, singular, correction_out_of_range, bias_out_of_range,
// negative_sigma, negative_field_norm; the message is a clause naming the field ("a bias component
// (bias_uT) exceeds ...") for the caller to prefix with whose calibration it is.
Status validate(const Calibration& c);

// validate() plus what a calibration handed in from outside (ImportCalibration, magcalctl import) must
// also meet: Hm 0 (= the daemon's own) or within kFieldNormMinUT..kFieldNormMaxUT (field_norm_out_of_range),
// and σ̂ ≤ Hm when Hm is given (sigma_above_field). Stored files keep the fit's estimated Hm, so the store
// uses validate() alone.
Status validate_import(const Calibration& c);

}  // namespace magcal
