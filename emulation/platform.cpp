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
    return s.A * true_field_sensor_uT(i, t_s) + s.b_uT + noise_uT(i, sample_index);
}

}  // namespace magcal::emu
