#pragma once
// Shared by the acquisition tests: sensor ids for a rig's sensors, a running Acquisition on a rig, and
// draining its queue for a while.
#include <poll.h>
#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "core/acquisition.hpp"

namespace magcald::test {

// Ids 100, 101, ... for the sensors, in order.
inline std::vector<AcquiredSensor> acquired(const std::vector<SensorConfig>& sensors) {
    std::vector<AcquiredSensor> out;
    for (std::size_t i = 0; i < sensors.size(); ++i) out.push_back({static_cast<std::uint32_t>(100 + i), sensors[i]});
    return out;
}

// An active Acquisition of `sensors` on `buses`, delivering into its own queue.
struct RunningAcquisition {
    RunningAcquisition(const AcquisitionConfig& config, std::shared_ptr<BusFactory> buses, const std::vector<SensorConfig>& sensors)
        : acq(config, std::move(buses), queue) {
        acq.set_active(true);
        acq.configure(acquired(sensors));
    }
    SampleQueue queue;
    Acquisition acq;
};

// Drains the queue into `events` until `done()` or until `limit_s` passed (a safety net against a hung
// test, not an assertion on speed).
inline void drain_until(SampleQueue& q, std::vector<AcqEvent>& events, const std::function<bool()>& done, double limit_s = 30) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
    while (!done() && std::chrono::steady_clock::now() < end) {
        pollfd p{q.fd(), POLLIN, 0};
        ::poll(&p, 1, 50);
        q.drain(events);
    }
}

// Whether a thread of this process may take the bus workers' default priority (SCHED_FIFO 10), tried
// on a throw-away thread: what Acquisition's `realtime` must then report.
inline bool realtime_permitted() {
    bool ok = false;
    std::thread([&] {
        sched_param p{};
        p.sched_priority = 10;
        ok = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    }).join();
    return ok;
}

inline void drain_for(SampleQueue& q, std::vector<AcqEvent>& events, double seconds) {
    drain_until(q, events, [] { return false; }, seconds);
}

}  // namespace magcald::test
