#include "sensor_temperature.hpp"

#include <cmath>

#include "calibration_controller.hpp"   // same_identity
#include "learned_calibration.hpp"

namespace magcald {

void SensorTemperature::add(double t_c, std::int64_t t_ns) {
    if (!std::isfinite(t_c)) return;
    const std::int64_t dt_ns = t_ns - last_ns_;
    if (!std::isfinite(now_c_) || last_ns_ == 0 || dt_ns > kRestartAfterNs || dt_ns < 0) {
        now_c_ = t_c;
    } else {
        const double a = 1.0 - std::exp(-static_cast<double>(dt_ns) * 1e-9 / kSmoothingS);
        now_c_ += a * (t_c - now_c_);
    }
    last_ns_ = t_ns;
}

std::vector<magcal::TemperaturePoint> temperature_points(const SensorFile& file, const SensorIdentity& identity) {
    std::vector<magcal::TemperaturePoint> out;
    auto take = [&](const CalibrationRecord& r) {
        if (!std::isfinite(r.provenance.temperature_c) || !same_identity(r.provenance.sensor, identity)) return;
        magcal::TemperaturePoint p;
        p.temperature_c = r.provenance.temperature_c;
        p.bias_uT = r.calibration.bias_uT;
        if (r.covariance) p.bias_sigma_uT = std::sqrt(r.covariance->bottomRightCorner<3, 3>().trace() / 3.0);
        out.push_back(p);
    };
    if (file.current) take(*file.current);
    for (const CalibrationRecord& r : file.history) take(r);
    return out;
}

void SensorTemperature::refit(const SensorFile& file, const SensorIdentity& identity, const magcal::TemperatureOptions& options) {
    fit_ = {};
    if (!file.current) return;
    // b(T) is anchored at the calibration in force: one without a temperature (an import, a chip without a
    // thermometer) cannot be moved, so no coefficient is shown as if it were applied.
    if (!std::isfinite(file.current->provenance.temperature_c)) {
        fit_.message = "the calibration in force has no temperature";
        return;
    }
    const std::vector<magcal::TemperaturePoint> points = temperature_points(file, identity);
    fit_ = magcal::fit_temperature_coefficients(points, options);
}

magcal::Vec3 temperature_bias(const CalibrationRecord& record, const magcal::Vec3& c, double t_c) {
    const double t_cal = record.provenance.temperature_c;
    if (!std::isfinite(t_c) || !std::isfinite(t_cal) || !c.allFinite()) return record.calibration.bias_uT;
    return record.calibration.bias_uT + c * (t_c - t_cal);
}

CalibrationRecord learned_record_at(const CalibrationRecord& in_force, const magcal::Vec3& c, double t_c,
                                    const magcal::LearnedHardIron& learned) {
    CalibrationRecord base = in_force;
    base.calibration.bias_uT = temperature_bias(in_force, c, t_c);
    CalibrationRecord rec = learned_record(base, learned);
    rec.provenance.temperature_c = t_c;
    return rec;
}

}  // namespace magcald
