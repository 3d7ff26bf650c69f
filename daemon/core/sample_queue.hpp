#pragma once
// Hand-over from the acquisition threads to the loop thread: a bounded ring of events behind a mutex,
// plus an eventfd that becomes readable when something is queued. A bus worker hands over a whole pass
// (its samples and its watermark) with one push_all(): one lock and at most one wake-up of the loop per
// acquisition cycle. While nobody needs every cycle at once (no stream, no sweep: set_prompt(false)),
// samples may wait up to kLazyWakeNs before they wake the loop (the values they update go stale only
// after a second); any other event (fault, recovery) wakes it at once. When the loop falls behind, the
// oldest events are overwritten and counted (acquisition never blocks on the loop).
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "common/types.hpp"
#include "pi_mutex.hpp"

namespace magcald {

enum class AcqEventKind : std::uint8_t {
    sample,     // a new measurement
    faulted,    // the sensor stopped answering (or answers garbage); `error` says why
    recovered,  // re-initialised and reading again
    overflow,   // a sample with the -4096 overflow code on some axis (not used)
    watermark,  // from bus worker `sensor_id`: all its events stamped before t_ns are queued
};

struct AcqEvent {
    AcqEventKind kind = AcqEventKind::sample;
    std::uint32_t sensor_id = 0;      // Acquisition's id of the sensor (stable for a process lifetime)
    std::int64_t t_ns = 0;            // the acquisition cycle (deadline grid point), CLOCK_MONOTONIC ns: equal across sensors of one cycle
    std::int64_t read_ns = 0;         // when the read completed
    magcal::Vec3 raw_uT = magcal::Vec3::Zero();  // sensor frame
    // The chip's die temperature with this sample, °C (MagSample::temperature_c); NaN: no thermometer.
    double temperature_c = std::numeric_limits<double>::quiet_NaN();
    char error[48] = {};              // short reason for faulted (no allocation in the hot path)
};

class SampleQueue {
public:
    explicit SampleQueue(std::size_t capacity = 8192);
    ~SampleQueue();
    SampleQueue(const SampleQueue&) = delete;
    SampleQueue& operator=(const SampleQueue&) = delete;

    // Readable (EFD_NONBLOCK eventfd) while events are queued. Owned by the queue.
    int fd() const { return efd_; }

    void push(const AcqEvent& event);          // any thread; never blocks for long
    void push_all(std::span<const AcqEvent> events);   // in order, under one lock, one wake-up at most
    // Moves everything queued into `out` (appended) and clears the eventfd. Loop thread.
    void drain(std::vector<AcqEvent>& out);
    std::uint64_t dropped() const;             // events overwritten because the loop fell behind
    std::uint64_t wakeups() const;             // eventfd writes so far: how often the loop was woken
    void set_prompt(bool prompt) { prompt_.store(prompt, std::memory_order_relaxed); }
    static constexpr std::int64_t kLazyWakeNs = 100'000'000;

private:
    mutable PiMutex mu_;   // shared with real-time acquisition workers
    std::vector<AcqEvent> ring_;
    std::size_t head_ = 0, size_ = 0;
    std::uint64_t dropped_ = 0;
    std::uint64_t wakeups_ = 0;
    bool signalled_ = false;          // the eventfd was written since the last drain
    std::int64_t first_ns_ = 0;       // stamp of the oldest event not drained
    std::atomic<bool> prompt_{true};
    int efd_ = -1;
};

}  // namespace magcald
