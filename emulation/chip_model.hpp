#pragma once
// What the emulated bus needs from a chip model: the address phase of a message (with the faults of
// EmulatedSensor::faults), register writes and reads. Each model keeps all of its mutable state in one
// ChipStateBlock (plain bytes, so it can live in memory shared by several processes, shared_state.hpp);
// the caller serialises access and passes the time of each access. The chip table (io/chips.hpp) says
// which model a chip name gets (make_chip_model()).
#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "common/types.hpp"
#include "emulation/emulation_config.hpp"
#include "io/chips.hpp"

namespace magcal::emu {

// State every model has (fault bookkeeping), then the model's own registers.
struct ChipCommonState {
    double last_access_s;           // for power-on reset after a reconnect
    std::uint64_t draws;            // random draws made (NACK faults)
};
struct ChipStateBlock {
    ChipCommonState common;
    alignas(8) std::uint8_t model[112];   // the model's state struct (static_assert in each model)
};

class ChipModel {
public:
    // Raw field in the sensor frame (µT, distortion and noise included) at time t for noise index n.
    using FieldFn = std::function<Vec3(double t_s, std::uint64_t sample_index)>;

    ChipModel(ChipStateBlock* state, FieldFn field, SensorFaults faults, std::uint64_t seed, std::uint64_t stream)
        : block_(state), field_(std::move(field)), faults_(faults), seed_(seed), stream_(stream) {}
    virtual ~ChipModel() = default;

    // Address phase of one message at time t, in transaction number `transaction` of this process's
    // bus: true = acknowledged. A random NACK fault is drawn once per transaction; coming back after
    // a disconnect is a power cycle.
    bool address(double t_s, std::uint64_t transaction);
    virtual void write(std::span<const std::uint8_t> bytes, double t_s) = 0;   // first byte = register pointer
    virtual void read(std::span<std::uint8_t> out, double t_s) = 0;
    virtual bool measuring() const = 0;        // continuous conversions (false: idle, standby, single)
    virtual void power_on(double t_s) = 0;     // registers at their power-on values

    void set_faults(const SensorFaults& f) { faults_ = f; }
    // The chip's die temperature (°C) for models with a thermometer (HMC5983, QMC5883L); none: 25 °C.
    using TemperatureFn = std::function<double()>;
    void set_temperature_source(TemperatureFn f) { temperature_ = std::move(f); }
    const SensorFaults& faults() const { return faults_; }

protected:
    virtual void advance(double t_s) = 0;      // make the measurements due by t
    bool in_window(double after_s, double t_s) const { return after_s > 0 && t_s >= after_s; }
    bool stuck_at(double t_s) const { return in_window(faults_.stuck_after_s, t_s); }
    bool overflow_at(double t_s) const { return in_window(faults_.overflow_after_s, t_s); }
    Vec3 field_at(double t_s, std::uint64_t n) const { return field_ ? field_(t_s, n) : Vec3::Zero().eval(); }
    double temperature_c() const { return temperature_ ? temperature_() : 25.0; }
    template <class T>
    T* model_state() {
        static_assert(sizeof(T) <= sizeof(ChipStateBlock::model), "model state larger than ChipStateBlock::model");
        return reinterpret_cast<T*>(block_->model);
    }
    template <class T>
    const T* model_state() const {
        return reinterpret_cast<const T*>(block_->model);
    }

private:
    bool disconnected(double t_s) const;

    ChipStateBlock* block_;
    FieldFn field_;
    TemperatureFn temperature_;
    SensorFaults faults_;
    std::uint64_t seed_, stream_;
    std::uint64_t last_transaction_ = ~std::uint64_t{0};
    bool nack_this_transaction_ = false;
};

// The model of `chip`'s family. fresh: the state block is new, power the chip on at t0.
std::unique_ptr<ChipModel> make_chip_model(const io::ChipInfo& chip, ChipStateBlock* state, ChipModel::FieldFn field,
                                           SensorFaults faults, std::uint64_t seed, std::uint64_t stream, bool fresh, double t0_s);

}  // namespace magcal::emu
