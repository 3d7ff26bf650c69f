#pragma once
// Acquisition: one worker thread per root bus (/dev/i2c-N). Each worker reads every enabled sensor on
// its bus at the sensor's rate, on absolute CLOCK_MONOTONIC deadlines (t0 + k/rate, no drift; t0 is
// shared by all buses so sensors at equal rates are sampled in lockstep), and pushes timestamped events
// into a SampleQueue. A sensor that fails is faulted, re-initialised with exponential backoff and
// returns by itself; it never delays the other sensors' deadlines beyond its own bus transfers.
// When inactive (nobody streams, no sweep) the chips are put in idle mode unless always_on.
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "config.hpp"
#include "io/i2c_bus.hpp"
#include "sample_queue.hpp"

namespace magcald {

// Opens a root bus by device path. The default opens /dev/i2c-N with lib/io's LinuxI2cBus; tests
// inject emulated buses (lib/emu).
class BusFactory {
public:
    virtual ~BusFactory() = default;
    virtual magcal::Result<std::shared_ptr<magcal::io::I2cBus>> open(const std::string& device) = 0;
};
std::shared_ptr<BusFactory> make_linux_bus_factory();

// Counters of one sensor, monotonically increasing for the process lifetime of the sensor.
struct SensorCounters {
    std::uint64_t samples = 0;           // good samples delivered
    std::uint64_t errors = 0;            // failed transfers/reads, all kinds
    std::uint64_t no_ack = 0;            // of which: no acknowledge
    std::uint64_t timeouts = 0;          // of which: bus timeouts
    std::uint64_t other_errors = 0;      // of which: anything else (io, busy, arbitration, identity, config)
    std::uint64_t overflows = 0;         // samples with the overflow code (dropped)
    std::uint64_t not_ready = 0;         // deadline came but the chip had no new data
    std::uint64_t stuck = 0;             // times the data stopped changing
    std::uint64_t missed_deadlines = 0;  // a deadline passed before its read could start
    std::uint64_t faults = 0;            // transitions to faulted
    std::uint64_t recoveries = 0;        // transitions faulted -> ok
};

struct SensorHealth {
    bool faulted = false;
    bool measuring = false;              // chip in continuous mode (false: idle or not yet initialised)
    // The worker tried this chip at least once since it started: initialised, or faulted (its fault event
    // is queued before this turns true). What READY=1 waits for.
    bool probed = false;
    std::string last_error;              // "" when none
    SensorCounters counters;
};

struct AcquiredSensor {
    std::uint32_t id = 0;    // chosen by the caller, unique for the process lifetime
    SensorConfig config;
};

class Acquisition {
public:
    Acquisition(AcquisitionConfig config, std::shared_ptr<BusFactory> buses, SampleQueue& queue);
    ~Acquisition();   // stops every worker
    Acquisition(const Acquisition&) = delete;
    Acquisition& operator=(const Acquisition&) = delete;

    // Sets the enabled sensors to acquire. Workers of buses whose sensor set did not change keep
    // running untouched (their streams are not interrupted); others are stopped/started.
    void configure(const std::vector<AcquiredSensor>& sensors);
    // Active: chips measure. Inactive: chips idle, except always_on sensors.
    void set_active(bool active);
    bool active() const { return active_.load(); }
    void stop();

    std::optional<SensorHealth> health(std::uint32_t id) const;
    std::vector<std::string> devices() const;   // root buses with a running worker

    class Worker;   // one per root bus (acquisition.cpp)

private:
    AcquisitionConfig config_;
    std::shared_ptr<BusFactory> buses_;
    SampleQueue& queue_;
    std::atomic<bool> active_{false};
    std::int64_t t0_ns_;                       // common epoch of every deadline grid
    mutable std::mutex mu_;
    std::map<std::string, std::unique_ptr<Worker>> workers_;   // by device
};

}  // namespace magcald
