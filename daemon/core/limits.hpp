#pragma once
// The sizes and ranges magcald accepts at each boundary (D-Bus arguments, configuration files,
// calibration files). One table for the whole daemon, documented in RELIABILITY.md ("Limits"); the
// CSV limits of magcalctl fit are lib/common/csv_samples.hpp's. What the daemon writes obeys the same
// limits as what it reads, so nothing it stores can be refused when it reads it back.
#include <cstddef>

#include "model/validate.hpp"

namespace magcald::limits {

// Sensor names: the configuration's rule (letters, digits, '_'), at most this many bytes
// (magcal::valid_sensor_name, lib/model/validate.hpp: the daemon, its store and magcalctl share it).
inline constexpr std::size_t kSensorNameBytes = magcal::kSensorNameBytes;
// Sensors in one configuration, and names in one D-Bus sensor list (StartCalibration, Accept...).
inline constexpr std::size_t kSensors = 256;
// ImportCalibration's `source` (a file name or a short note), in bytes before escaping.
inline constexpr std::size_t kSourceBytes = 1024;
// One configuration file (magcald.conf, sensors.d/*.conf, bridge.conf): kConfigFileMaxBytes (1 MiB) of
// daemon/config_text/config_message.hpp, the library both magcald and magcald-bridge read them with.
// One calibration file, read and written: 100 history entries with covariance are ~300 kB.
inline constexpr std::size_t kCalibrationFileBytes = 4 << 20;
// magcalctl's calibration files (import, export --from, report --calibration): the same 4 MiB, and before
// a JSON text is parsed (magcal::scan_json; the store's own files too), at most this nesting (the deepest magcald file, a store file's deviation card,
// has 6 levels) and this many values (numbers, strings, literals, arrays, objects: a store file with 100
// history entries and covariances holds ~30 000). A DOM value costs nlohmann ~16 bytes plus its
// containers, so a file at both limits stays within tens of MB instead of the ~40 bytes per input byte
// that 4 MiB of "[[[[…" or "[0,0,0,…" would cost.
inline constexpr std::size_t kCalibrationJsonDepth = 16;
inline constexpr std::size_t kCalibrationJsonValues = std::size_t{1} << 18;
// Earlier calibrations kept per sensor ([calibration] history) and so the largest Rollback n.
inline constexpr int kHistory = 100;
// A sweep's timeout ([calibration] timeout_s, StartCalibrationWithOptions' timeout_s): a day at most.
// A sweep is minutes of turning; longer than a day is a typo (4294967295 s is 136 years) and would
// hold the chips measuring and the sweep's sensors locked against reloads for as long.
inline constexpr unsigned kCalibrationTimeoutMinS = 1;
inline constexpr unsigned kCalibrationTimeoutMaxS = 86400;

// Physical ranges, whatever `force` says (force overrides a verdict, never a range).
// Field magnitude Hm: the configuration's range (Earth's field is 22–67 µT; 1–200 leaves room for labs).
// These and the correction's bounds are magcal::validate()'s (lib/model/validate.hpp), one rule for
// ImportCalibration, the store and magcalctl.
inline constexpr double kFieldNormMinUT = magcal::kFieldNormMinUT;
inline constexpr double kFieldNormMaxUT = magcal::kFieldNormMaxUT;
// A bias component: beyond any HMC58x3 range (±8.1 G = 810 µT) by an order of magnitude; the
// calibration file reader's bound.
inline constexpr double kBiasMaxUT = magcal::kBiasMaxUT;
// SetAttitude: the gravity vector's norm in the caller's units: 1e-3 (a reading in g is ~1, m/s² ~9.8,
// mg ~1000, 16-bit accelerometer counts at most ~57 000); outside, the reading is not gravity.
inline constexpr double kGravityNormMin = 1e-3;
inline constexpr double kGravityNormMax = 1e6;
// SetLoad: the present current in amperes, 0 to this. A drone's or an electric boat's drive draws up to a
// few hundred A; 5000 A is beyond any platform a compass sits on, and 20 A sent as 20000 mA is refused.
inline constexpr double kLoadMaxA = 5000.0;
// An interference coefficient component (µT/A): a wire 1 cm from the chip gives 20 µT/A (µ0/2πr); 100 is a
// wire 2 mm away. Beyond it the file is refused on reading (and a fit is rejected).
inline constexpr double kInterferenceMaxUTPerA = 100.0;

}  // namespace magcald::limits
