#include "sweep_types.hpp"

#include "io/chips.hpp"

namespace magcald {

void copy_report(const magcal::CalibrationReport& rep, SweepResult& out) {
    out.fitted = rep.fitted;
    out.verdict = rep.verdict;
    for (const magcal::Reason& reason : rep.reasons) {
        out.reasons.emplace_back(reason.code);
        out.explanations.push_back(reason.sentence);
    }
    out.used_samples = static_cast<int>(rep.used_samples);
    out.sigma_uT = rep.sigma_uT;
    out.residual_rms_uT = rep.residual_rms_uT;
    out.coverage = rep.coverage;
    out.conditioning = rep.conditioning;
    out.field_norm_source = rep.field_norm_source;
    if (rep.fitted) out.calibration = rep.calibration();
}

void set_chip_limits(SweepSensor& sensor, const std::string& chip, const magcal::io::ChipSettings& settings) {
    const magcal::io::ChipInfo* c = magcal::io::find_chip(chip);
    if (!c) return;
    sensor.range_uT = c->full_scale_uT(*c, settings);
    sensor.lsb_uT = c->lsb_uT(*c, settings);
}

void set_chip_limits(SweepSensor& sensor, const std::string& chip, int gain) {
    magcal::io::ChipSettings settings;
    settings.gain = gain;
    set_chip_limits(sensor, chip, settings);
}

void set_chip_limits(SweepSensor& sensor, const SensorConfig& config) {
    set_chip_limits(sensor, config.chip, config.chip_settings());
}

}  // namespace magcald
