#pragma once
// The sizes and ranges magcald accepts at each boundary (D-Bus arguments, configuration files,
// calibration files). One table for the whole daemon, documented in RELIABILITY.md ("Limits"); the
// CSV limits of magcalctl fit are lib/common/csv_samples.hpp's. What the daemon writes obeys the same
// limits as what it reads, so nothing it stores can be refused when it reads it back.
#include <cstddef>

namespace magcald::limits {

// Sensor names: the configuration's rule (letters, digits, '_'), at most this many bytes.
inline constexpr std::size_t kSensorNameBytes = 32;
// Sensors in one configuration, and names in one D-Bus sensor list (StartCalibration, Accept...).
inline constexpr std::size_t kSensors = 256;
// ImportCalibration's `source` (a file name or a short note), in bytes before escaping.
inline constexpr std::size_t kSourceBytes = 1024;
// One configuration file (magcald.conf, sensors.d/*.conf).
inline constexpr std::size_t kConfigFileBytes = 1 << 20;
// One calibration file, read and written: 100 history entries with covariance are ~300 kB.
inline constexpr std::size_t kCalibrationFileBytes = 4 << 20;
// Earlier calibrations kept per sensor ([calibration] history) and so the largest Rollback n.
inline constexpr int kHistory = 100;
// A sweep's timeout ([calibration] timeout_s, StartCalibrationWithOptions' timeout_s): a day at most.
// A sweep is minutes of turning; longer than a day is a typo (4294967295 s is 136 years) and would
// hold the chips measuring and the sweep's sensors locked against reloads for as long.
inline constexpr unsigned kCalibrationTimeoutMinS = 1;
inline constexpr unsigned kCalibrationTimeoutMaxS = 86400;

// Physical ranges, whatever `force` says (force overrides a verdict, never a range).
// Field magnitude Hm: the configuration's range (Earth's field is 22–67 µT; 1–200 leaves room for labs).
inline constexpr double kFieldNormMinUT = 1.0;
inline constexpr double kFieldNormMaxUT = 200.0;
// A bias component: beyond any HMC58x3 range (±8.1 G = 810 µT) by an order of magnitude; the
// calibration file reader's bound.
inline constexpr double kBiasMaxUT = 1e4;
// SetAttitude: the gravity vector's norm in the caller's units: 1e-3 (a reading in g is ~1, m/s² ~9.8,
// mg ~1000, 16-bit accelerometer counts at most ~57 000); outside, the reading is not gravity.
inline constexpr double kGravityNormMin = 1e-3;
inline constexpr double kGravityNormMax = 1e6;

}  // namespace magcald::limits
