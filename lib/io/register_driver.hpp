#pragma once
// What every register-level I2C magnetometer driver does the same way, whatever its registers: the bus,
// the settle window after a configuration write, "verify the registers before trusting data" after any
// bus failure, repeat/stuck detection and the counters. A chip's driver (hmc58xx, qmc5883l) derives
// from it and adds its register map: identify, configure, check_and_repair, decode.
//
//     Result<MagSample> MyChip::read() {
//         if (Status s = before_read(); !s) return s.error();   // initialised, registers verified
//         ... one burst read; bus failures through bus_error() ...
//         return finish_sample(s, uT_per_count);                 // settling, repeats, µT, counters
//     }
#include <memory>
#include <string>

#include "common/result.hpp"
#include "io/clock.hpp"
#include "io/i2c_bus.hpp"
#include "io/magnetometer.hpp"

namespace magcal::io {

class RegisterDriver : public Magnetometer {
public:
    const MagCounters& counters() const override { return counters_; }
    bool idle() const { return idle_; }

protected:
    RegisterDriver(std::shared_ptr<I2cBus> bus, int stuck_threshold, DriverClock clock);

    // "not_initialised" unless init() has succeeded since the last failure of it.
    Status require_initialised() const;
    // A failed transfer: counted by kind, and the registers are checked before data is trusted again
    // (a glitch or brown-out may have reverted them).
    Error bus_error(const I2cError& e, const char* what);
    // The head of read(): initialised, and check_and_repair() first when a failure asked for it.
    Status before_read();
    // The tail of read(): settling and repeat flags, the field in µT from the counts, the counters.
    MagSample finish_sample(MagSample s, double uT_per_count);
    // A configuration or mode write restarts the chip's measurements: samples of the next `periods`
    // output periods were (partly) measured with the old setting.
    void settle(double periods);
    // init() done (or undone); a fresh init() verifies its registers on the first read().
    void set_initialised(bool yes);

    std::shared_ptr<I2cBus> bus_;
    DriverClock clock_;
    bool idle_ = false;
    bool verify_pending_ = false;
    MagCounters counters_;

private:
    bool initialised_ = false;
    double settle_until_s_ = 0;
    RepeatDetector repeats_;
};

}  // namespace magcal::io
