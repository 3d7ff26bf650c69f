#pragma once
// Register-level model of a QST QMC5883L (docs/hardware/qmc5883l.md): the register pointer
// (auto-increment; with ROL_PNT it rolls over from 0x06 to 0x00), CTRL1 (mode, ODR, range,
// oversampling), CTRL2 (INT_ENB, ROL_PNT, SOFT_RST: every register back to its default), the
// SET/RESET period, chip ID 0xFF, little-endian X/Y/Z, status DRDY (set by a new measurement, reset by
// reading a data register), DOR (a measurement overwrote unread data) and OVL (an axis saturated at
// −32768/32767), and the faults of EmulatedSensor::faults. Continuous mode measures at origin +
// (1 + k)/ODR after a CTRL1 write. Oversampling changes only the noise on the real chip; the model
// leaves noise to the platform.
#include <cstdint>
#include <span>

#include "emulation/chip_model.hpp"

namespace magcal::emu {

struct QmcChipState {
    std::uint8_t regs[14];          // 0x00..0x0D; status at 0x06 is kept here
    std::uint8_t pointer;
    std::uint8_t pad[1];
    double measure_origin_s;        // continuous: data at origin + (1 + k)/ODR
    std::int64_t last_index;        // last measurement made (k), −1 none
    std::uint64_t samples;          // measurements made (the platform's noise index)
};

class Qmc5883lModel final : public ChipModel {
public:
    Qmc5883lModel(ChipStateBlock* state, FieldFn field, SensorFaults faults, std::uint64_t seed, std::uint64_t stream);

    void power_on(double t_s) override;   // every register 0 (standby, 10 Hz, 2 G, OSR 512), chip ID 0xFF
    void write(std::span<const std::uint8_t> bytes, double t_s) override;
    void read(std::span<std::uint8_t> out, double t_s) override;
    bool measuring() const override;
    const QmcChipState& state() const { return *s_; }

private:
    void advance(double t_s) override;
    void measure(double t_meas_s);
    void write_register(std::uint8_t reg, std::uint8_t value, double t_s);
    std::uint8_t read_register(std::uint8_t reg);
    std::uint8_t next_pointer(std::uint8_t p) const;

    QmcChipState* s_;
};

}  // namespace magcal::emu
