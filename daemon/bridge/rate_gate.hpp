#pragma once
// When to send: on a grid of 1/rate_hz. A batch that arrives within the current slot (from a quarter
// period before it is due) goes out at once, so the latency is the batch's own; when no new batch came
// by half a period after the slot was due (magcald reads slower than rate_hz), the latest heading is
// repeated if it is still fresh. Falling behind by more than a period restarts the grid.
#include <cstdint>

namespace magcald::bridge {

class RateGate {
public:
    explicit RateGate(double rate_hz) : period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)) {}

    // A new batch arrived at now: true when it is to be sent.
    bool on_batch(std::int64_t now_ns) {
        if (now_ns + period_ns_ / 4 < due_ns_) return false;
        advance(now_ns);
        return true;
    }
    // No batch in this slot: true when the latest is to be repeated now.
    bool on_timer(std::int64_t now_ns) {
        if (now_ns < repeat_at()) return false;
        advance(now_ns);
        return true;
    }
    std::int64_t repeat_at() const { return due_ns_ + period_ns_ / 2; }
    std::int64_t period_ns() const { return period_ns_; }

private:
    void advance(std::int64_t now_ns) {
        due_ns_ += period_ns_;
        if (due_ns_ + period_ns_ / 4 <= now_ns) due_ns_ = now_ns + period_ns_;
    }
    std::int64_t period_ns_;
    std::int64_t due_ns_ = 0;
};

}  // namespace magcald::bridge
