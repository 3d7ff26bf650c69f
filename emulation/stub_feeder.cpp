#include "emulation/stub_feeder.hpp"

#include <array>
#include <cmath>
#include <cstdio>

#include "emulation/hmc58xx_model.hpp"
#include "emulation/qmc5883l_model.hpp"
#include "io/chips.hpp"
#include "io/hmc58xx_variant.hpp"
#include "io/qmc5883l.hpp"

namespace magcal::emu {
namespace {

// Where each family keeps its configuration (three registers), data (six) and status (right after).
struct Layout {
    std::uint8_t config, data, status;
};
constexpr Layout kHmc{io::hmc_reg::cra, io::hmc_reg::data, io::hmc_reg::status};
constexpr Layout kQmc{io::qmc_reg::ctrl1, io::qmc_reg::data, io::qmc_reg::status};
static_assert(kHmc.status == kHmc.data + 6 && kQmc.status == kQmc.data + 6, "status follows the data registers");

}  // namespace

struct StubFeeder::Chip {
    StubChipStats stats;
    io::ChipFamily family;
    bool hmc5843 = false;
    std::unique_ptr<ChipModel> model;
    std::array<std::uint8_t, 3> mirrored{};
    bool have_mirror = false;

    const Layout& layout() const { return family == io::ChipFamily::hmc58xx ? kHmc : kQmc; }
};

StubFeeder::StubFeeder(StubRegisters& stub, const EmulationConfig& config)
    : stub_(stub), platform_(std::make_unique<Platform>(config)), cycle_s_(cycle_s(config)) {}

StubFeeder::~StubFeeder() = default;

double StubFeeder::cycle_s(const EmulationConfig& config) {
    double sum = 0;
    for (const Phase& p : config.phases) {
        if (!(p.seconds > 0)) return 0;
        sum += p.seconds;
    }
    return sum;
}

Result<std::unique_ptr<StubFeeder>> StubFeeder::create(const EmulationConfig& config, StubRegisters& stub) {
    std::unique_ptr<StubFeeder> f(new StubFeeder(stub, config));
    const std::size_t n = f->platform_->sensor_count();
    f->blocks_.resize(n);   // never resized again: the models keep pointers into it
    for (std::size_t i = 0; i < n; ++i) {
        const EmulatedSensor& s = f->platform_->sensor(i);
        const auto where = config.source + ": sensor \"" + s.name + "\": ";
        for (const Chip& c : f->chips_)
            if (c.stats.address == s.address) {
                char buf[128];
                std::snprintf(buf, sizeof buf, "address 0x%02x is already %s's: the stub has no mux, one chip per address",
                              s.address, c.stats.name.c_str());
                return Error{"emulation_config", where + buf};
            }
        const io::ChipInfo* info = io::find_chip(s.chip);
        if (!info) return Error{"emulation_config", where + "chip \"" + s.chip + "\" is not one of " + io::chip_names_text()};
        const Platform* platform = f->platform_.get();
        const double cycle = f->cycle_s_;
        auto field = [platform, i, cycle](double t, std::uint64_t k) {
            return platform->raw_field_uT(i, cycle > 0 ? std::fmod(t, cycle) : t, k);
        };
        Chip c;
        c.stats = StubChipStats{s.name, s.chip, s.address, 0, 0, 0};
        c.family = info->family;
        c.hmc5843 = info->family == io::ChipFamily::hmc58xx && static_cast<io::HmcVariant>(info->variant) == io::HmcVariant::hmc5843;
        c.model = make_chip_model(*info, &f->blocks_[i], field, s.faults, config.seed, i, true, 0.0);
        if (!c.model) return Error{"emulation_config", where + "chip \"" + s.chip + "\" has no emulation model"};
        f->chips_.push_back(std::move(c));
    }
    return f;
}

int StubFeeder::power_on_blank_chips(double t_s) {
    int powered = 0;
    for (Chip& c : chips_) {
        const std::uint8_t a = c.stats.address;
        if (c.family == io::ChipFamily::hmc58xx) {
            std::array<std::uint8_t, 3> id{};
            if (stub_.read(a, io::hmc_reg::ident, id) && id == std::array<std::uint8_t, 3>{'H', '4', '3'}) continue;
            auto* m = static_cast<Hmc58xxModel*>(c.model.get());
            m->power_on(t_s);
            std::array<std::uint8_t, 13> image{};
            for (std::size_t r = 0; r < image.size(); ++r) image[r] = m->state().regs[r];
            image[io::hmc_reg::status] = io::hmc_reg::status_rdy | (c.hmc5843 ? io::hmc_reg::status_ren : 0);
            if (!stub_.write(a, 0x00, image)) { ++c.stats.errors; continue; }
        } else {
            std::uint8_t id = 0;
            if (stub_.read(a, io::qmc_reg::chip_id, std::span(&id, 1)) && id == io::qmc_reg::chip_id_value) continue;
            auto* m = static_cast<Qmc5883lModel*>(c.model.get());
            m->power_on(t_s);
            std::array<std::uint8_t, 14> image{};
            for (std::size_t r = 0; r < image.size(); ++r) image[r] = m->state().regs[r];
            if (!stub_.write(a, 0x00, image)) { ++c.stats.errors; continue; }
        }
        c.have_mirror = false;
        ++powered;
    }
    return powered;
}

void StubFeeder::tick(double t_s) {
    for (Chip& c : chips_) {
        const Layout& L = c.layout();
        const std::uint8_t a = c.stats.address;
        std::array<std::uint8_t, 3> cfg{};
        if (!stub_.read(a, L.config, cfg)) {
            ++c.stats.errors;
            continue;
        }
        if (!c.have_mirror || cfg != c.mirrored) {
            // All three at once, as the drivers write them. A QMC5883L soft reset left in CTRL2 is not
            // replayed: the stub keeps the byte, and the model would reset after every later change.
            const std::uint8_t ctrl2 = c.family == io::ChipFamily::qmc5883l
                                           ? static_cast<std::uint8_t>(cfg[1] & ~io::qmc_reg::ctrl2_soft_rst)
                                           : cfg[1];
            const std::array<std::uint8_t, 4> w{L.config, cfg[0], ctrl2, cfg[2]};
            c.model->write(w, t_s);
            c.mirrored = cfg;
            c.have_mirror = true;
            ++c.stats.config_changes;
        }
        if (!c.model->address(t_s, ++transaction_)) continue;   // a fault of the emulation file: nothing new
        std::uint8_t status = 0;
        c.model->write(std::span(&L.status, 1), t_s);
        c.model->read(std::span(&status, 1), t_s);
        const bool ready = c.family == io::ChipFamily::hmc58xx ? (status & io::hmc_reg::status_rdy) != 0
                                                               : (status & io::qmc_reg::status_drdy) != 0;
        if (!ready) continue;
        std::array<std::uint8_t, 7> block{};
        c.model->write(std::span(&L.data, 1), t_s);
        c.model->read(std::span(block.data(), 6), t_s);   // the model's RDY/DRDY clears, as on the chip
        block[6] = c.family == io::ChipFamily::hmc58xx
                       ? static_cast<std::uint8_t>(io::hmc_reg::status_rdy | (c.hmc5843 ? io::hmc_reg::status_ren : 0))
                       : status;
        if (!stub_.write(a, L.data, block)) {
            ++c.stats.errors;
            continue;
        }
        ++c.stats.samples;
    }
}

std::vector<StubChipStats> StubFeeder::stats() const {
    std::vector<StubChipStats> out;
    for (const Chip& c : chips_) out.push_back(c.stats);
    return out;
}

}  // namespace magcal::emu
