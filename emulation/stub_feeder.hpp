#pragma once
// Plays the emulated chips into the register memory of the kernel's i2c-stub: its /dev/i2c-N is real
// (the kernel's I2C core, i2c-dev, its locking, the hmc5843 IIO driver on top), but its chips are plain
// registers that never convert anything. A StubFeeder keeps one chip model (hmc58xx_model,
// qmc5883l_model) per sensor of an emulation file on the platform's trajectory, and on every tick
//   1. copies the configuration the chip's user (magcald, the kernel driver) wrote into the stub over to
//      the model (gain, rate and mode then act as on the chip), and
//   2. writes each new measurement of the model into the stub in ONE I2C-block write of the data and
//      status registers, so a reader (which takes the adapter lock for its whole transfer) never sees
//      half a sample.
// The stub cannot clear RDY/DRDY when the data is read: they stay set (the hmc5843 driver waits for
// RDY before every read). It has no mux either: a sensor behind a TCA9548A is fed at its address, and
// two sensors at one address are refused. The trajectory repeats every cycle_s (the sum of the phase
// lengths when every phase has one), so a VM that runs long sees the sweep again.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/result.hpp"
#include "emulation/chip_model.hpp"
#include "emulation/emulation_config.hpp"
#include "emulation/platform.hpp"

namespace magcal::emu {

// The stub's register memory: I2C-block transfers at a 7-bit address. false = the transfer failed.
class StubRegisters {
public:
    virtual ~StubRegisters() = default;
    virtual bool read(std::uint8_t address, std::uint8_t reg, std::span<std::uint8_t> out) = 0;
    virtual bool write(std::uint8_t address, std::uint8_t reg, std::span<const std::uint8_t> bytes) = 0;
};

struct StubChipStats {
    std::string name;
    std::string chip;
    std::uint8_t address = 0;
    std::uint64_t samples = 0;          // measurements written into the stub
    std::uint64_t config_changes = 0;   // configurations copied from the stub into the model
    std::uint64_t errors = 0;           // failed stub transfers
};

class StubFeeder {
public:
    // The platform's field must be resolved already (resolve_field). Errors: "emulation_config".
    static Result<std::unique_ptr<StubFeeder>> create(const EmulationConfig& config, StubRegisters& stub);
    // Sum of the phase lengths when every phase has seconds > 0, else 0 (the last phase runs forever).
    static double cycle_s(const EmulationConfig& config);

    // Writes the power-on register image of every chip whose identification the stub does not hold yet
    // (a freshly loaded stub is all zeros; a chip already in use keeps the configuration its user wrote).
    // Returns how many chips were powered on.
    int power_on_blank_chips(double t_s);
    // One pass over every chip at platform time t_s (seconds since the feeder started).
    void tick(double t_s);

    double cycle_length_s() const { return cycle_s_; }
    std::vector<StubChipStats> stats() const;

    ~StubFeeder();

private:
    struct Chip;
    StubFeeder(StubRegisters& stub, const EmulationConfig& config);
    StubRegisters& stub_;
    std::unique_ptr<Platform> platform_;
    double cycle_s_ = 0;
    std::vector<ChipStateBlock> blocks_;
    std::vector<Chip> chips_;
    std::uint64_t transaction_ = 0;
};

}  // namespace magcal::emu
