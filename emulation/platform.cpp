// The emulated platform (see platform.hpp).
#include "emulation/platform.hpp"

#include "emulation/simulator.hpp"

namespace magcal::emu {
namespace {
constexpr std::uint64_t kNoiseStream = 0x6e6f697365;   // "noise": keeps the platform's numbers apart
}

Platform::Platform(EmulationConfig config) : config_(std::move(config)) {
    for (const EmulatedBus& bus : config_.buses)
        for (const EmulatedSensor& s : bus.sensors) {
            sensors_.push_back(s);
            bus_of_.push_back(bus.number);
        }
    trajectory_ = make_phases(config_.phases, config_.seed, config_.field_ned_uT);
    events_.resize(sensors_.size());
    for (const DistortionEvent& e : config_.events)
        if (e.sensor < sensors_.size()) events_[e.sensor].push_back(e);   // config order is by at_s
    if (!config_.load_file.empty()) load_ = std::make_unique<InputFile>(config_.load_file, 0.0);
    if (!config_.temperature_file.empty()) temperature_ = std::make_unique<InputFile>(config_.temperature_file, 25.0);
}

bool Platform::moves() const {
    for (const Phase& p : config_.phases)
        if (p.kind == Phase::Kind::drive) return true;
    return false;
}

void Platform::set_input_refresh_interval_s(double s) {
    if (load_) load_->set_refresh_interval_s(s);
    if (temperature_) temperature_->set_refresh_interval_s(s);
}

// Events in time order: a step (no until_s) stays; a disturbance applies only inside [at_s, until_s),
// over whatever is in force then, so after it the previous distortion returns.
Platform::Distortion Platform::distortion(std::size_t i, double t_s) const {
    const EmulatedSensor& s = sensors_.at(i);
    Distortion d{s.A, s.b_uT};
    for (const DistortionEvent& e : events_[i]) {
        if (e.at_s > t_s) break;
        if (e.until_s && t_s >= *e.until_s) continue;
        if (e.A) d.A = *e.A;
        if (e.b_uT) d.b_uT = *e.b_uT;
    }
    return d;
}

std::optional<std::size_t> Platform::find_sensor(int bus, std::optional<std::uint8_t> mux, int channel,
                                                 std::uint8_t address) const {
    for (std::size_t i = 0; i < sensors_.size(); ++i) {
        const EmulatedSensor& s = sensors_[i];
        if (bus_of_[i] != bus || s.address != address || s.mux != mux) continue;
        if (mux && s.channel != channel) continue;
        return i;
    }
    return std::nullopt;
}

Vec3 Platform::true_field_platform_uT(double t_s) const {
    return attitude(t_s).toRotationMatrix().transpose() * config_.field_ned_uT;
}

Vec3 Platform::true_field_sensor_uT(std::size_t i, double t_s) const {
    return sensors_.at(i).mounting.transpose() * true_field_platform_uT(t_s);
}

Vec3 Platform::noise_uT(std::size_t i, std::uint64_t sample_index) const {
    const double sigma = sensors_.at(i).noise_uT;
    if (sigma <= 0) return Vec3::Zero();
    const std::uint64_t key = mix_seed(config_.seed, kNoiseStream + i);
    return sigma * Vec3(normal_from_key(key, 0, sample_index), normal_from_key(key, 1, sample_index),
                        normal_from_key(key, 2, sample_index));
}

Vec3 Platform::raw_field_uT(std::size_t i, double t_s, std::uint64_t sample_index) const {
    const EmulatedSensor& s = sensors_.at(i);
    Vec3 raw = noise_uT(i, sample_index);
    if (events_[i].empty()) raw += s.A * true_field_sensor_uT(i, t_s) + s.b_uT;
    else {
        const Distortion d = distortion(i, t_s);
        raw += d.A * true_field_sensor_uT(i, t_s) + d.b_uT;
    }
    if (load_ && !s.interference_uT_per_A.isZero()) raw += s.interference_uT_per_A * load_->value();
    if (temperature_ && !s.tempco_uT_per_C.isZero()) raw += s.tempco_uT_per_C * (temperature_->value() - s.t0_c);
    return raw;
}

}  // namespace magcal::emu
