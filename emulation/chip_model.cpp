#include "emulation/chip_model.hpp"

#include <cstring>

#include "emulation/hmc58xx_model.hpp"
#include "emulation/qmc5883l_model.hpp"
#include "emulation/simulator.hpp"

namespace magcal::emu {

bool ChipModel::disconnected(double t_s) const {
    if (!in_window(faults_.disconnect_after_s, t_s)) return false;
    return !(faults_.reconnect_after_s > 0 && t_s >= faults_.reconnect_after_s);
}

bool ChipModel::address(double t_s, std::uint64_t transaction) {
    ChipCommonState& c = block_->common;
    const double back = faults_.reconnect_after_s;
    if (faults_.disconnect_after_s > 0 && back > 0 && c.last_access_s < back && t_s >= back) {
        c = ChipCommonState{back, 0};
        power_on(back);
    }
    c.last_access_s = t_s;
    if (disconnected(t_s)) return false;
    if (transaction != last_transaction_) {
        last_transaction_ = transaction;
        nack_this_transaction_ = faults_.nack_probability > 0 &&
            uniform_from_key(seed_, mix_seed(stream_, 0x4e41434bULL), c.draws++) < faults_.nack_probability;
    }
    if (nack_this_transaction_) return false;
    advance(t_s);
    return true;
}

std::unique_ptr<ChipModel> make_chip_model(const io::ChipInfo& chip, ChipStateBlock* state, ChipModel::FieldFn field,
                                           SensorFaults faults, std::uint64_t seed, std::uint64_t stream, bool fresh, double t0_s) {
    std::unique_ptr<ChipModel> m;
    switch (chip.family) {
        case io::ChipFamily::hmc58xx:
            m = std::make_unique<Hmc58xxModel>(static_cast<io::HmcVariant>(chip.variant), state, std::move(field), faults, seed, stream);
            break;
        case io::ChipFamily::qmc5883l:
            m = std::make_unique<Qmc5883lModel>(state, std::move(field), faults, seed, stream);
            break;
    }
    if (m && fresh) {
        state->common = ChipCommonState{t0_s, 0};
        m->power_on(t0_s);
    }
    return m;
}

}  // namespace magcal::emu
