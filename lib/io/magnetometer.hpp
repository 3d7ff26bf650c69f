#pragma once
// What the acquisition needs from any magnetometer, whatever the chip or the path to it (I2C register
// driver or the kernel's IIO sysfs files). One object per sensor, used by one thread at a time.
//
//     auto chip = io::make_magnetometer(*io::find_chip("qmc5883l"), bus, settings);   // chips.hpp
//     if (auto s = chip->init(); !s) ...          // probe (identity), configure, start measuring
//     auto sample = chip->read();                 // Result<MagSample>: µT and the sample's status
//     chip->check_and_repair();                   // every few seconds: registers still as configured?
//     chip->set_idle(); chip->set_continuous();   // nobody needs data / streaming again
//
// Error codes (Error::code): an I2cErrorKind name ("no_ack", "timeout", ...) for bus failures, and
// "wrong_id", "variant_mismatch", "invalid_config", "not_initialised", "unsupported" from the drivers.
#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "common/result.hpp"
#include "common/types.hpp"
#include "io/i2c_bus.hpp"

namespace magcal::io {

struct MagSample {
    Vec3 field_uT = Vec3::Zero();             // sensor frame X, Y, Z
    std::array<std::int32_t, 3> counts{};     // X, Y, Z as the chip reported them (IIO: the raw values)
    bool overflow = false;   // some axis beyond the chip's range: not a measurement
    bool settling = false;   // taken before a new configuration (gain, rate, mode) took effect
    bool stuck = false;      // identical to the last stuck_threshold−1 samples: chip not updating
    bool repeated = false;   // identical to the previous sample (read faster than the chip measures?)
    // The chip's die temperature, °C; NaN for chips without a thermometer (or none read yet). HMC5983:
    // absolute (datasheet scale and offset); QMC5883L: relative, see qmc5883l.hpp for its anchor.
    double temperature_c = std::numeric_limits<double>::quiet_NaN();
    bool usable() const { return !overflow && !settling && !stuck; }
};

struct MagCounters {
    std::array<std::uint64_t, kI2cErrorKindCount> bus_errors{};   // by I2cErrorKind
    std::uint64_t reads = 0;            // successful reads of a sample
    std::uint64_t usable = 0;
    std::uint64_t overflow = 0;
    std::uint64_t settling = 0;
    std::uint64_t stuck = 0;
    std::uint64_t repeated = 0;
    std::uint64_t wrong_id = 0;
    std::uint64_t config_repairs = 0;   // check_and_repair() found the registers changed and rewrote them
    std::uint64_t errors(I2cErrorKind k) const { return bus_errors[static_cast<std::size_t>(k)]; }
};

struct SelfTestResult {
    std::array<std::int16_t, 3> positive_counts{}, negative_counts{};
    Vec3 expected_gauss = Vec3::Zero();   // the chip's self-test field
    Vec3 measured_gauss = Vec3::Zero();   // (positive − negative) / 2
    Vec3 gain_ratio = Vec3::Zero();       // measured / expected, per axis
    bool pass = false;                    // every ratio within the chip's limits, nothing overflowed
};

class Magnetometer {
public:
    virtual ~Magnetometer() = default;
    virtual Status init() = 0;                    // probe the identity, configure, measure continuously
    virtual Result<MagSample> read() = 0;
    virtual Result<bool> check_and_repair() = 0;  // true when the configuration had to be rewritten
    virtual Status set_idle() = 0;
    virtual Status set_continuous() = 0;
    virtual bool has_self_test() const { return false; }
    virtual Result<SelfTestResult> self_test() { return Error{"unsupported", describe() + ": this chip has no self test"}; }
    virtual const MagCounters& counters() const = 0;
    virtual double output_rate_hz() const = 0;
    virtual std::string describe() const = 0;     // "qmc5883l@0x0d on /dev/i2c-1 mux 0x70 ch 2"
    // What the last successful init() chose that an operator should see once in the log ("" when nothing):
    // e.g. the IIO scale correction of a driver quirk.
    virtual std::string init_note() const { return {}; }
};

// Repeated/stuck bookkeeping shared by the drivers: a chip whose data registers stop changing is
// detected the same way whatever the chip.
class RepeatDetector {
public:
    explicit RepeatDetector(int stuck_threshold) : threshold_(stuck_threshold) {}
    void reset() { have_last_ = false; run_ = 0; }
    void apply(MagSample& s) {
        if (have_last_ && s.counts == last_) {
            s.repeated = true;
            ++run_;
        } else {
            run_ = 0;
        }
        s.stuck = run_ + 1 >= threshold_;
        last_ = s.counts;
        have_last_ = true;
    }

private:
    int threshold_;
    std::array<std::int32_t, 3> last_{};
    int run_ = 0;
    bool have_last_ = false;
};

// Adds one sample's flags to the counters.
inline void count_sample(MagCounters& c, const MagSample& s) {
    ++c.reads;
    c.overflow += s.overflow;
    c.settling += s.settling;
    c.stuck += s.stuck;
    c.repeated += s.repeated;
    c.usable += s.usable();
}

}  // namespace magcal::io
