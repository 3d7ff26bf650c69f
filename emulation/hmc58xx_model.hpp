#pragma once
// Register-level model of an HMC5843 / HMC5883L (hardware.md §1): register pointer with the
// variant's auto-increment/wrap rule, CRA/CRB/MR with their writable bits, output rate in the
// platform's time (first data 2/fDO after a configuration or mode write, then every 1/fDO), the
// first measurement after a gain change still at the old gain, RDY/LOCK/REN, −4096 on overflow,
// the self-test bias field (±0.55 G on the 5843, ≈1.1 G on the 5883L), idle/single/continuous,
// and the faults of EmulatedSensor::faults.
//
// All mutable state is the plain struct HmcChipState, so it can live in memory shared by several
// processes (shared_state.hpp); the caller serialises access and passes the time of each access.
#include <cstdint>
#include <functional>
#include <span>

#include "common/types.hpp"
#include "emulation/emulation_config.hpp"
#include "io/hmc58xx_variant.hpp"

namespace magcal::emu {

struct HmcChipState {
    std::uint8_t regs[13];          // 0x00..0x0C; data registers in the variant's order
    std::uint8_t pointer;
    std::uint8_t data_read_mask;    // data registers (bit i = register 3+i) read since the last unlock
    std::uint8_t active_gain;       // the gain the next measurement is made with
    std::uint8_t rdy;
    std::uint8_t pad[4];
    double measure_origin_s;        // continuous: data at origin + (2 + k)/fDO
    double single_due_s;            // single measurement due (< 0: none)
    double last_access_s;           // for power-on reset after a reconnect
    std::int64_t last_index;        // last continuous measurement written (k), −1 none
    std::uint64_t samples;          // measurements made (the platform's noise index)
    std::uint64_t draws;            // random draws made (NACK faults)
};

class Hmc58xxModel {
public:
    // Raw field in the sensor frame (µT, distortion and noise included) at time t for noise index n.
    using FieldFn = std::function<Vec3(double t_s, std::uint64_t sample_index)>;

    Hmc58xxModel(io::HmcVariant variant, HmcChipState* state, FieldFn field, SensorFaults faults,
                 std::uint64_t seed, std::uint64_t stream);

    // Power-on reset: default registers (CRA 0x10, CRB 0x20, MR idle on the 5843 / single on the 5883L).
    static void power_on(HmcChipState& s, io::HmcVariant variant, double t_s);

    // Address phase of one message at time t, in transaction number `transaction` of this process's
    // bus: true = acknowledged. A random NACK fault is drawn once per transaction.
    bool address(double t_s, std::uint64_t transaction);
    void write(std::span<const std::uint8_t> bytes, double t_s);   // first byte = register pointer
    void read(std::span<std::uint8_t> out, double t_s);

    void set_faults(const SensorFaults& f) { faults_ = f; }
    const SensorFaults& faults() const { return faults_; }
    io::HmcVariant variant() const { return variant_; }
    const HmcChipState& state() const { return *s_; }

    static constexpr double kSingleMeasurementS = 0.006;   // HMC5883L datasheet: about 6 ms

private:
    void advance(double t_s);        // make the measurements due by t
    void measure(double t_meas_s);
    void restart(double t_s);        // a configuration or mode write
    void write_register(std::uint8_t reg, std::uint8_t value, double t_s);
    std::uint8_t read_register(std::uint8_t reg);
    std::uint8_t next_pointer(std::uint8_t p) const;
    bool disconnected(double t_s) const;
    bool in_window(double after_s, double t_s) const { return after_s > 0 && t_s >= after_s; }

    io::HmcVariant variant_;
    const io::HmcVariantInfo& info_;
    HmcChipState* s_;
    FieldFn field_;
    SensorFaults faults_;
    std::uint64_t seed_, stream_;
    std::uint64_t last_transaction_ = ~std::uint64_t{0};
    bool nack_this_transaction_ = false;
};

}  // namespace magcal::emu
