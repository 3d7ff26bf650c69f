#pragma once
// What the bridge accepts from magcald's signals before it sends anything on. magcald itself never
// sends more or other (dbus/org.magcald.Manager1.xml); these hold even if what arrives is not magcald's.
#include <cmath>
#include <cstddef>

#include "core/limits.hpp"

namespace magcald::bridge {

// Per-sensor entries in one Samples batch: the daemon's own sensor limit. A larger batch is dropped whole.
inline constexpr std::size_t kMaxBatchSensors = magcald::limits::kSensors;
inline constexpr std::size_t kMaxSensorNameBytes = magcald::limits::kSensorNameBytes;

// A heading: unknown (NaN) or a finite angle in [0, 360].
inline bool valid_heading(double deg) { return std::isnan(deg) || (std::isfinite(deg) && deg >= 0.0 && deg <= 360.0); }
// A declination: unknown (NaN) or finite within ±180° (east positive).
inline bool valid_declination(double deg) { return std::isnan(deg) || (std::isfinite(deg) && std::fabs(deg) <= 180.0); }
// An accuracy (1σ, degrees): unknown (NaN) or finite and not negative.
inline bool valid_accuracy(double deg) { return std::isnan(deg) || (std::isfinite(deg) && deg >= 0.0); }

}  // namespace magcald::bridge
