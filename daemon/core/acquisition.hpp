#pragma once
// Acquisition: one worker thread per root bus (/dev/i2c-N). Each worker reads every enabled sensor on
// its bus at the sensor's rate, on absolute CLOCK_MONOTONIC deadlines (t0 + k/rate, no drift; t0 is
// shared by all buses so sensors at equal rates are sampled in lockstep), and pushes timestamped events
// into a SampleQueue. A sensor that fails is faulted, re-initialised with exponential backoff and
// returns by itself; it never delays the other sensors' deadlines beyond its own bus transfers.
// Workers run with a real-time priority when allowed (config acquisition.realtime_priority) and share
// only priority-inheriting locks with the loop. After each pass a worker queues a watermark: every
// event of its bus stamped before it is queued, so the loop can publish a cycle as soon as it is whole.
// When inactive (nobody streams, no sweep) the chips are put in idle mode unless always_on.
#include <atomic>
#include <chrono>
#include <compare>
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
#include "pi_mutex.hpp"
#include "io/i2c_bus.hpp"
#include "sample_queue.hpp"
#include "sensor_counters.hpp"

namespace magcald {

// Opens a root bus by device path. The default opens /dev/i2c-N with lib/io's LinuxI2cBus; tests
// inject emulated buses (emulation).
class BusFactory {
public:
    virtual ~BusFactory() = default;
    virtual magcal::Result<std::shared_ptr<magcal::io::I2cBus>> open(const std::string& device) = 0;
};
std::shared_ptr<BusFactory> make_linux_bus_factory();

struct SensorHealth {
    bool faulted = false;
    bool measuring = false;              // chip in continuous mode (false: idle or not yet initialised)
    // The worker tried this chip at least once since it started: initialised, or faulted (its fault event
    // is queued before this turns true). What READY=1 waits for.
    bool probed = false;
    bool realtime = false;               // its bus worker runs with a real-time priority (SCHED_FIFO)
    std::string last_error;              // "" when none
    SensorCounters counters;
};

// What one worker drives: a root I2C bus (device "/dev/i2c-1"), or backend iio's sensors of one device
// entry, whose chips the kernel's driver owns (no bus of ours to open). The backend is the config's,
// carried as it is; the "iio " of label() is only for the log and devices().
struct RootBusKey {
    SensorBackend backend = SensorBackend::i2c;
    std::string device;
    auto operator<=>(const RootBusKey&) const = default;
    std::string label() const { return backend == SensorBackend::iio ? "iio " + device : device; }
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
    bool active() const { return active_->load(); }
    // Stops every worker, waiting at most kStopWait for all of them: a worker still blocked in a device's
    // system call then is abandoned (logged; it queues nothing more), so shutdown never hangs on one.
    void stop();
    // How long stop() and configure() wait for the workers they stop: a healthy pass takes milliseconds,
    // and an I2C transfer the kernel times out returns within its adapter's timeout (1 s for i2c-dev's
    // usual adapters); 2 s keeps a reload or SIGTERM prompt while letting such a transfer finish.
    static constexpr std::chrono::milliseconds kStopWait{2000};

    std::optional<SensorHealth> health(std::uint32_t id) const;
    std::vector<std::string> devices() const;   // root buses with a running worker (their labels)
    // The ids of the running bus workers: the sensor_id of their AcqEventKind::watermark events.
    void bus_ids(std::vector<std::uint32_t>& out) const;

    class Worker;   // one per root bus (acquisition.cpp)

private:
    AcquisitionConfig config_;
    std::shared_ptr<BusFactory> buses_;
    SampleQueue& queue_;
    // Shared with the workers: one that was abandoned may outlive this object.
    std::shared_ptr<std::atomic<bool>> active_ = std::make_shared<std::atomic<bool>>(false);
    std::int64_t t0_ns_;                       // common epoch of every deadline grid
    static std::atomic<std::uint32_t> next_bus_id_;
    mutable std::mutex mu_;
    std::map<RootBusKey, std::shared_ptr<Worker>> workers_;
    void stop_workers(std::vector<std::shared_ptr<Worker>>& workers);
};

}  // namespace magcald
