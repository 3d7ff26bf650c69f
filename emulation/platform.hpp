#pragma once
// The emulated rigid platform: sensors with their mountings and error models (raw = A·h + b + ε,
// paper eq. 8) turning along the emulation file's trajectory in a uniform Earth field. A pure function
// of time: the real-time clock (the epoch) lives in the shared emulation state, not here. Every member
// is const and thread-safe, and the noise is counter-based, so every process computes the same sample.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/types.hpp"
#include "emulation/emulation_config.hpp"
#include "emulation/trajectory.hpp"

namespace magcal::emu {

class Platform {
public:
    // The field is config.field_ned_uT; a location in the file is resolved (WMM) by the caller first.
    explicit Platform(EmulationConfig config);

    const EmulationConfig& config() const { return config_; }
    std::size_t sensor_count() const { return sensors_.size(); }
    // Sensors are numbered in file order over all buses.
    const EmulatedSensor& sensor(std::size_t i) const { return sensors_.at(i); }
    int sensor_bus(std::size_t i) const { return bus_of_.at(i); }
    // The sensor at (bus, mux or none, channel, address); channel is ignored for a chip directly on the bus.
    std::optional<std::size_t> find_sensor(int bus, std::optional<std::uint8_t> mux, int channel,
                                           std::uint8_t address = 0x1e) const;

    const Vec3& field_ned_uT() const { return config_.field_ned_uT; }
    // Rotation platform -> NED at t_s (seconds since the emulation epoch).
    Quat attitude(double t_s) const { return trajectory_->attitude(t_s); }
    // The Earth field in the platform frame: R(t)ᵀ·field_ned.
    Vec3 true_field_platform_uT(double t_s) const;
    // The Earth field in sensor i's frame: mountingᵀ·R(t)ᵀ·field_ned.
    Vec3 true_field_sensor_uT(std::size_t i, double t_s) const;
    // What sensor i measures (before the chip's quantisation): A·h + b + ε, with ε ~ N(0, σ²) per axis
    // drawn from (seed, i, sample_index), so the same sample index gives the same noise everywhere.
    Vec3 raw_field_uT(std::size_t i, double t_s, std::uint64_t sample_index) const;
    Vec3 noise_uT(std::size_t i, std::uint64_t sample_index) const;

private:
    EmulationConfig config_;
    std::vector<EmulatedSensor> sensors_;
    std::vector<int> bus_of_;
    std::unique_ptr<Trajectory> trajectory_;
};

}  // namespace magcal::emu
