#include "io/register_driver.hpp"

namespace magcal::io {

RegisterDriver::RegisterDriver(std::shared_ptr<I2cBus> bus, int stuck_threshold, DriverClock clock)
    : bus_(std::move(bus)), clock_(std::move(clock)), repeats_(stuck_threshold) {}

Status RegisterDriver::require_initialised() const {
    if (initialised_) return {};
    return Status::fail("not_initialised", describe() + ": init() has not succeeded");
}

Error RegisterDriver::bus_error(const I2cError& e, const char* what) {
    ++counters_.bus_errors[static_cast<std::size_t>(e.kind)];
    verify_pending_ = true;
    return Error{to_string(e.kind), describe() + ": " + what + " failed: " + io::describe(e)};
}

Status RegisterDriver::before_read() {
    if (Status s = require_initialised(); !s) return s;
    if (verify_pending_) {
        if (auto r = check_and_repair(); !r) return r.error();
    }
    return {};
}

MagSample RegisterDriver::finish_sample(MagSample s, double uT_per_count) {
    s.settling = clock_.now_s() < settle_until_s_;
    repeats_.apply(s);
    for (int i = 0; i < 3; ++i) s.field_uT[i] = s.counts[static_cast<std::size_t>(i)] * uT_per_count;
    count_sample(counters_, s);
    return s;
}

void RegisterDriver::settle(double periods) {
    settle_until_s_ = clock_.now_s() + periods / output_rate_hz();
    repeats_.reset();
}

void RegisterDriver::set_initialised(bool yes) {
    initialised_ = yes;
    if (yes) verify_pending_ = true;
}

}  // namespace magcal::io
