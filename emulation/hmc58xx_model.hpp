#pragma once
// Register-level model of an HMC5843 / HMC5883L (hardware.md §1): register pointer with the
// variant's auto-increment/wrap rule, CRA/CRB/MR with their writable bits, output rate in the
// platform's time (first data 2/fDO after a configuration or mode write, then every 1/fDO), the
// first measurement after a gain change still at the old gain, RDY/LOCK/REN, −4096 on overflow,
// the self-test bias field (±0.55 G on the 5843, ≈1.1 G on the 5883L), idle/single/continuous,
// the HMC5983's temperature output (TEMP_OUT at 0x31/0x32, updated with each measurement while CRA's TS
// bit 7 is set: T = TEMP_OUT/(2^4·8) + 25 °C, i.e. 128 counts per °C in the 16-bit word),
// and the faults of EmulatedSensor::faults.
//
// All mutable state is the plain struct HmcChipState inside a ChipStateBlock (chip_model.hpp).
#include <cstdint>
#include <span>

#include "emulation/chip_model.hpp"
#include "io/hmc58xx_variant.hpp"

namespace magcal::emu {

struct HmcChipState {
    std::uint8_t regs[13];          // 0x00..0x0C; data registers in the variant's order
    std::uint8_t pointer;
    std::uint8_t data_read_mask;    // data registers (bit i = register 3+i) read since the last unlock
    std::uint8_t active_gain;       // the gain the next measurement is made with
    std::uint8_t rdy;
    std::uint8_t temp_out[2];       // HMC5983 TEMP_OUT at 0x31 (MSB), 0x32 (LSB)
    std::uint8_t pad[2];
    double measure_origin_s;        // continuous: data at origin + (2 + k)/fDO
    double single_due_s;            // single measurement due (< 0: none)
    std::int64_t last_index;        // last continuous measurement written (k), −1 none
    std::uint64_t samples;          // measurements made (the platform's noise index)
};

class Hmc58xxModel final : public ChipModel {
public:
    Hmc58xxModel(io::HmcVariant variant, ChipStateBlock* state, FieldFn field, SensorFaults faults,
                 std::uint64_t seed, std::uint64_t stream);

    // Power-on reset: default registers (CRA 0x10, CRB 0x20, MR idle on the 5843 / single on the 5883L).
    void power_on(double t_s) override;
    void write(std::span<const std::uint8_t> bytes, double t_s) override;   // first byte = register pointer
    void read(std::span<std::uint8_t> out, double t_s) override;
    bool measuring() const override { return (s_->regs[2] & 3) == io::hmc_reg::mode_continuous; }

    io::HmcVariant variant() const { return variant_; }
    const HmcChipState& state() const { return *s_; }

    static constexpr double kSingleMeasurementS = 0.006;   // HMC5883L datasheet: about 6 ms
    static constexpr std::uint8_t kTempMsb = 0x31, kTempLsb = 0x32, kCraTs = 0x80;   // HMC5983

private:
    void advance(double t_s) override;
    void measure(double t_meas_s);
    void restart(double t_s);        // a configuration or mode write
    void write_register(std::uint8_t reg, std::uint8_t value, double t_s);
    std::uint8_t read_register(std::uint8_t reg);
    std::uint8_t next_pointer(std::uint8_t p) const;

    io::HmcVariant variant_;
    const io::HmcVariantInfo& info_;
    HmcChipState* s_;
};

}  // namespace magcal::emu
