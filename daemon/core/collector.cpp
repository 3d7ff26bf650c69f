// The modes' collectors: the one table from CalibrationMode to a collector, and what they share.
#include "collector.hpp"

namespace magcald {

// One line per mode, defined in <mode>_collector.cpp.
std::unique_ptr<Collector> make_sphere_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options);
std::unique_ptr<Collector> make_level_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options);
std::unique_ptr<Collector> make_heading_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options);
std::unique_ptr<Collector> make_interference_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options);

std::unique_ptr<Collector> make_collector(const std::vector<SweepSensor>& sensors, const SweepOptions& options) {
    switch (options.mode) {
        case CalibrationMode::sphere: return make_sphere_collector(sensors, options);
        case CalibrationMode::level: return make_level_collector(sensors, options);
        case CalibrationMode::heading: return make_heading_collector(sensors, options);
        case CalibrationMode::interference: return make_interference_collector(sensors, options);
    }
    return make_sphere_collector(sensors, options);
}

magcal::Vec3 sensor_gravity(const SweepSensor& sensor, const std::optional<magcal::Vec3>& gravity_platform) {
    return sensor.mounting.transpose() * (gravity_platform ? gravity_platform->normalized() : magcal::Vec3::UnitZ());
}

magcal::Status refuse_heading_hold(CalibrationMode mode) {
    return fail(Errc::not_allowed, "NextHeading belongs to mode heading; this calibration is mode " + std::string(to_string(mode)));
}

}  // namespace magcald
