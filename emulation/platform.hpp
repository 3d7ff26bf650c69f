#pragma once
// The emulated rigid platform: sensors with their mountings and error models (raw = A·h + b + ε,
// paper eq. 8) turning along the emulation file's trajectory in a uniform Earth field. A pure function
// of time: the real-time clock (the epoch) lives in the shared emulation state, not here. Every member
// is const and thread-safe, and the noise is counter-based, so every process computes the same sample.
// The exceptions are the load current and the temperature: numbers that files hold ([platform.load],
// [platform.temperature]), read when a sample is made (input_file.hpp: cached, re-checked every 100 ms).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "common/types.hpp"
#include "emulation/emulation_config.hpp"
#include "emulation/input_file.hpp"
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
    // With [[platform.event]], [platform.load] and [platform.temperature]:
    //   A(t)·h + b(t) + k·I + c·(T − t0) + ε.
    Vec3 raw_field_uT(std::size_t i, double t_s, std::uint64_t sample_index) const;
    Vec3 noise_uT(std::size_t i, std::uint64_t sample_index) const;
    // Sensor i's distortion in force at t_s (its A and b_uT, changed by the events).
    struct Distortion {
        Mat3 A;
        Vec3 b_uT;
    };
    Distortion distortion(std::size_t i, double t_s) const;
    // Where the platform is and how it moves (trajectory "drive"; else at rest at its start).
    Motion motion(double t_s) const { return trajectory_->motion(t_s); }
    bool moves() const;   // some phase is a "drive"
    // The current (A) and the temperature (°C) now: the files' numbers, 0 A and 25 °C without them.
    double load_a() const { return load_ ? load_->value() : 0.0; }
    double temperature_c() const { return temperature_ ? temperature_->value() : 25.0; }
    // Tests: how often the load and temperature files are looked at again (default 0.1 s).
    void set_input_refresh_interval_s(double s);

private:
    EmulationConfig config_;
    std::vector<EmulatedSensor> sensors_;
    std::vector<int> bus_of_;
    std::unique_ptr<Trajectory> trajectory_;
    std::vector<std::vector<DistortionEvent>> events_;   // per sensor, by at_s
    std::unique_ptr<InputFile> load_, temperature_;
};

}  // namespace magcal::emu
