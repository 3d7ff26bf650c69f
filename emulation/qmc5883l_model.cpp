#include "emulation/qmc5883l_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "io/hmc58xx_variant.hpp"   // kMicroteslaPerGauss
#include "io/qmc5883l.hpp"

namespace magcal::emu {
namespace r = io::qmc_reg;

Qmc5883lModel::Qmc5883lModel(ChipStateBlock* state, FieldFn field, SensorFaults faults, std::uint64_t seed, std::uint64_t stream)
    : ChipModel(state, std::move(field), faults, seed, stream), s_(model_state<QmcChipState>()) {}

void Qmc5883lModel::power_on(double t_s) {
    std::memset(s_, 0, sizeof *s_);
    s_->regs[r::chip_id] = r::chip_id_value;
    s_->measure_origin_s = t_s;
    s_->last_index = -1;
}

bool Qmc5883lModel::measuring() const { return (s_->regs[r::ctrl1] & 3) == r::mode_continuous; }

std::uint8_t Qmc5883lModel::next_pointer(std::uint8_t p) const {
    if ((s_->regs[r::ctrl2] & r::ctrl2_rol_pnt) && p == r::status) return r::data;
    return p >= r::last ? 0 : static_cast<std::uint8_t>(p + 1);
}

void Qmc5883lModel::write_register(std::uint8_t reg, std::uint8_t value, double t_s) {
    switch (reg) {
        case r::ctrl1:
            s_->regs[r::ctrl1] = value;
            s_->measure_origin_s = t_s;   // a new configuration or mode restarts the conversions
            s_->last_index = -1;
            break;
        case r::ctrl2:
            if (value & r::ctrl2_soft_rst) {
                power_on(t_s);             // soft reset: every register at its default; the bit reads back 0
                return;
            }
            s_->regs[r::ctrl2] = value & (r::ctrl2_int_enb | r::ctrl2_rol_pnt);
            break;
        case r::set_reset: s_->regs[r::set_reset] = value; break;
        default: break;   // read-only or reserved: ignored
    }
}

void Qmc5883lModel::write(std::span<const std::uint8_t> bytes, double t_s) {
    if (bytes.empty()) return;
    s_->pointer = bytes[0];
    for (std::size_t i = 1; i < bytes.size(); ++i) {
        const std::uint8_t reg = s_->pointer;
        write_register(reg, bytes[i], t_s);
        s_->pointer = static_cast<std::uint8_t>(reg >= r::last ? 0 : reg + 1);
    }
}

std::uint8_t Qmc5883lModel::read_register(std::uint8_t reg) {
    if (reg < r::status) {   // any data register read resets DRDY and DOR
        const std::uint8_t v = s_->regs[reg];
        s_->regs[r::status] &= static_cast<std::uint8_t>(~(r::status_drdy | r::status_dor));
        return v;
    }
    if (reg <= r::last) return s_->regs[reg];
    return 0;
}

void Qmc5883lModel::read(std::span<std::uint8_t> out, double t_s) {
    (void)t_s;
    for (auto& b : out) {
        b = read_register(s_->pointer);
        s_->pointer = s_->pointer <= r::last ? next_pointer(s_->pointer) : 0;
    }
}

void Qmc5883lModel::advance(double t_s) {
    if (!measuring()) return;
    const double f = io::kQmcRatesHz[(s_->regs[r::ctrl1] >> 2) & 3];
    const auto k = static_cast<std::int64_t>(std::floor((t_s - s_->measure_origin_s) * f)) - 1;
    if (k < 0 || k <= s_->last_index) return;
    // A new measurement over data nobody read (DRDY still set, or more than one measurement since the
    // last access: this lazy update makes only the latest): data were skipped (DOR).
    const bool skipped = (s_->regs[r::status] & r::status_drdy) != 0 || k > s_->last_index + 1;
    s_->last_index = k;
    measure(s_->measure_origin_s + static_cast<double>(k + 1) / f);
    if (skipped) s_->regs[r::status] |= r::status_dor;
}

void Qmc5883lModel::measure(double t_meas_s) {
    if (stuck_at(t_meas_s)) return;   // stuck: the data registers stop changing
    const int range = io::kQmcRangesGauss[(s_->regs[r::ctrl1] >> 4) & 1];
    const double cpg = io::qmc_counts_per_gauss(range);
    const Vec3 uT = field_at(t_meas_s, s_->samples);
    ++s_->samples;
    const bool fault = overflow_at(t_meas_s);   // every axis saturated
    bool ovl = fault;
    for (int i = 0; i < 3; ++i) {
        const double c = std::round(uT[i] / io::kMicroteslaPerGauss * cpg);
        const double sat = fault ? (c < 0 ? -32768.0 : 32767.0) : std::clamp(c, -32768.0, 32767.0);
        ovl = ovl || sat != c;
        const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(sat));
        s_->regs[2 * i] = static_cast<std::uint8_t>(u & 0xff);
        s_->regs[2 * i + 1] = static_cast<std::uint8_t>(u >> 8);
    }
    // Temperature: 100 LSB/°C; the real chip's offset is not calibrated (relative only): the model's is 0,
    // so TOUT = 100·T.
    const double t_counts = std::clamp(std::round(temperature_c() * 100.0), -32768.0, 32767.0);
    const auto tu = static_cast<std::uint16_t>(static_cast<std::int16_t>(t_counts));
    s_->regs[r::temperature] = static_cast<std::uint8_t>(tu & 0xff);
    s_->regs[r::temperature + 1] = static_cast<std::uint8_t>(tu >> 8);
    s_->regs[r::status] = static_cast<std::uint8_t>((s_->regs[r::status] & r::status_dor) | r::status_drdy | (ovl ? r::status_ovl : 0));
}

}  // namespace magcal::emu
