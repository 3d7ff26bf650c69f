#include "emulation/hmc58xx_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "emulation/simulator.hpp"

namespace magcal::emu {
namespace r = io::hmc_reg;

Hmc58xxModel::Hmc58xxModel(io::HmcVariant variant, ChipStateBlock* state, FieldFn field, SensorFaults faults,
                           std::uint64_t seed, std::uint64_t stream)
    : ChipModel(state, std::move(field), faults, seed, stream), variant_(variant), info_(io::hmc_variant_info(variant)),
      s_(model_state<HmcChipState>()) {}

void Hmc58xxModel::power_on(double t_s) {
    HmcChipState& s = *s_;
    std::memset(&s, 0, sizeof s);
    s.regs[r::cra] = 0x10;    // DO = 4, normal measurement
    s.regs[r::crb] = 0x20;    // gain 1
    s.regs[r::mode] = variant_ == io::HmcVariant::hmc5843 ? r::mode_idle : r::mode_single;
    s.regs[0x0a] = 'H';
    s.regs[0x0b] = '4';
    s.regs[0x0c] = '3';
    s.active_gain = 1;
    s.measure_origin_s = t_s;
    s.single_due_s = variant_ == io::HmcVariant::hmc5843 ? -1.0 : t_s + kSingleMeasurementS;
    s.last_index = -1;
}

std::uint8_t Hmc58xxModel::next_pointer(std::uint8_t p) const {
    // 5843: after the status register back to the first data register; 5883L: after the six data
    // bytes (hardware.md §1.4, the two datasheets differ). Both: after the last ID byte to 0.
    const std::uint8_t wrap_at = variant_ == io::HmcVariant::hmc5843 ? 0x09 : 0x08;
    if (p == wrap_at) return 0x03;
    if (p >= 0x0c) return 0x00;
    return static_cast<std::uint8_t>(p + 1);
}

void Hmc58xxModel::restart(double t_s) {
    s_->measure_origin_s = t_s;
    s_->last_index = -1;
    s_->data_read_mask = 0;   // a configuration or mode change releases the lock
}

void Hmc58xxModel::write_register(std::uint8_t reg, std::uint8_t value, double t_s) {
    switch (reg) {
        case r::cra:
            s_->regs[r::cra] = value & info_.cra_writable_mask;
            restart(t_s);
            break;
        case r::crb:
            s_->regs[r::crb] = value & 0xe0;   // bits 4:0 must be 0; active_gain changes after one measurement
            restart(t_s);
            break;
        case r::mode: {
            const std::uint8_t md = value & 0x03;
            s_->regs[r::mode] = md;
            restart(t_s);
            s_->single_due_s = md == r::mode_single ? t_s + kSingleMeasurementS : -1.0;
            break;
        }
        default: break;   // read-only or invalid: ignored
    }
}

void Hmc58xxModel::write(std::span<const std::uint8_t> bytes, double t_s) {
    if (bytes.empty()) return;
    s_->pointer = bytes[0];
    for (std::size_t i = 1; i < bytes.size(); ++i) {
        write_register(s_->pointer, bytes[i], t_s);
        s_->pointer = static_cast<std::uint8_t>(s_->pointer >= 0x0c ? 0 : s_->pointer + 1);
    }
}

std::uint8_t Hmc58xxModel::read_register(std::uint8_t reg) {
    if (reg >= 0x03 && reg <= 0x08) {
        s_->data_read_mask |= static_cast<std::uint8_t>(1u << (reg - 3));
        const std::uint8_t v = s_->regs[reg];
        if (s_->data_read_mask == 0x3f) {   // all six read: lock released, RDY cleared
            s_->data_read_mask = 0;
            s_->rdy = 0;
        }
        return v;
    }
    if (reg == r::status) {
        std::uint8_t v = s_->rdy ? r::status_rdy : 0;
        if (s_->data_read_mask != 0) v |= r::status_lock;
        if (variant_ == io::HmcVariant::hmc5843) v |= r::status_ren;
        return v;
    }
    if (reg <= 0x0c) return s_->regs[reg];
    if (variant_ == io::HmcVariant::hmc5983 && (reg == kTempMsb || reg == kTempLsb)) return s_->temp_out[reg - kTempMsb];
    return 0;   // invalid addresses read as 0
}

void Hmc58xxModel::read(std::span<std::uint8_t> out, double t_s) {
    (void)t_s;
    for (auto& b : out) {
        b = read_register(s_->pointer);
        s_->pointer = s_->pointer == kTempMsb ? kTempLsb : s_->pointer <= 0x0c ? next_pointer(s_->pointer) : 0;
    }
}

void Hmc58xxModel::advance(double t_s) {
    const std::uint8_t md = s_->regs[r::mode] & 3;
    if (md == r::mode_continuous) {
        const double f = info_.rates_hz[(s_->regs[r::cra] >> 2) & 7];
        if (!(f > 0)) return;   // DO = 7 "not used" on the 5843/5883L: no measurements
        const double first = s_->measure_origin_s + 2.0 / f;
        if (t_s < first) return;
        const auto k = static_cast<std::int64_t>(std::floor((t_s - first) * f));
        if (k <= s_->last_index) return;
        // Measurements nobody saw (skipped by this lazy update, or made while the data was locked)
        // still happened: the first one after a gain change completed the change.
        const bool unseen = k > s_->last_index + 1 || s_->data_read_mask != 0;
        if (unseen) s_->active_gain = static_cast<std::uint8_t>(s_->regs[r::crb] >> 5);
        s_->last_index = k;
        if (s_->data_read_mask != 0) return;   // locked: no new data until all six are read
        measure(first + static_cast<double>(k) / f);
    } else if (md == r::mode_single && s_->single_due_s >= 0 && t_s >= s_->single_due_s) {
        const double due = s_->single_due_s;
        s_->single_due_s = -1.0;
        s_->regs[r::mode] = r::mode_idle;   // single mode returns to idle by itself
        if (s_->data_read_mask == 0) measure(due);
    }
}

void Hmc58xxModel::measure(double t_meas_s) {
    if (stuck_at(t_meas_s)) return;   // stuck: the data registers stop changing
    const std::uint8_t gain = s_->active_gain & 7;
    s_->active_gain = static_cast<std::uint8_t>(s_->regs[r::crb] >> 5);   // a new gain applies from the next one
    const double cpg = info_.counts_per_gauss[gain];
    const std::uint8_t ms = s_->regs[r::cra] & 3;
    std::int16_t c[3];
    Vec3 uT = Vec3::Zero();
    if (ms == r::ms_normal) {
        uT = field_at(t_meas_s, s_->samples);
    } else if (ms == r::ms_positive_bias || ms == r::ms_negative_bias) {
        // Bias mode: the chip outputs (field + bias) − field, i.e. the strap's field alone.
        const double sign = ms == r::ms_positive_bias ? 1.0 : -1.0;
        for (int i = 0; i < 3; ++i) uT[i] = sign * info_.self_test_gauss[static_cast<std::size_t>(i)] * io::kMicroteslaPerGauss;
    }
    ++s_->samples;
    const bool overflow_fault = overflow_at(t_meas_s);
    for (int i = 0; i < 3; ++i) {
        const int n = to_counts(uT[i], cpg);
        c[i] = (overflow_fault || n < kMinCount || n > kMaxCount || ms == 3) ? static_cast<std::int16_t>(kOverflowCode)
                                                                               : static_cast<std::int16_t>(n);
    }
    // Register order: X, Y, Z on the 5843; X, Z, Y on the 5883L/5983.
    const std::int16_t order[3] = {c[0], info_.xzy_order ? c[2] : c[1], info_.xzy_order ? c[1] : c[2]};
    for (int i = 0; i < 3; ++i) {
        const auto u = static_cast<std::uint16_t>(order[i]);
        s_->regs[3 + 2 * i] = static_cast<std::uint8_t>(u >> 8);
        s_->regs[4 + 2 * i] = static_cast<std::uint8_t>(u & 0xff);
    }
    if (variant_ == io::HmcVariant::hmc5983 && (s_->regs[r::cra] & kCraTs)) {
        const double counts = std::clamp(std::round((temperature_c() - 25.0) * 128.0), -32768.0, 32767.0);
        const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(counts));
        s_->temp_out[0] = static_cast<std::uint8_t>(u >> 8);
        s_->temp_out[1] = static_cast<std::uint8_t>(u & 0xff);
    }
    s_->rdy = 1;
}

}  // namespace magcal::emu
