#include "emulation/hardware.hpp"

#include "emulation/field_resolution.hpp"

#include <charconv>
#include <cstdio>

namespace magcal::emu {

std::size_t Hardware::mux_count(const EmulationConfig& cfg) {
    std::size_t n = 0;
    for (const auto& b : cfg.buses) n += b.muxes.size();
    return n;
}

std::size_t Hardware::chip_count(const EmulationConfig& cfg) {
    std::size_t n = 0;
    for (const auto& b : cfg.buses) n += b.sensors.size();
    return n;
}

std::optional<int> Hardware::bus_number_from_path(std::string_view path) {
    std::string_view rest;
    if (path.starts_with("/dev/i2c-")) rest = path.substr(9);
    else if (path.starts_with("/dev/i2c/")) rest = path.substr(9);
    else return std::nullopt;
    int n = -1;
    auto [p, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), n);
    if (ec != std::errc() || p != rest.data() + rest.size() || n < 0) return std::nullopt;
    return n;
}

Result<std::unique_ptr<Hardware>> Hardware::create(const EmulationConfig& cfg, RawFieldFn field,
                                                   std::unique_ptr<SharedState> state) {
    const std::size_t n_mux = mux_count(cfg), n_chips = chip_count(cfg);
    if (!state) state = SharedState::create_private(n_mux, n_chips);
    if (state->mux_count() != n_mux || state->chip_count() != n_chips)
        return Error{"emulation_config", "the emulation state block does not match " + cfg.source};

    std::unique_ptr<Hardware> hw(new Hardware());
    hw->field_ = std::move(field);
    SharedState* st = state.get();
    const bool fresh = st->fresh();
    const double t0 = fresh ? st->now_s() : 0.0;
    std::size_t mux_i = 0, chip_i = 0;
    for (const auto& b : cfg.buses) {
        auto bus = std::make_shared<EmulatedRootBus>(
            b.number, EmulatedRootBus::Hooks{[st] { st->lock(); }, [st] { st->unlock(); }, [st] { return st->now_s(); }});
        bus->set_smbus_only(b.smbus_only);
        for (std::uint8_t m : b.muxes) {
            if (m < 0x70 || m > 0x77) {
                char buf[96];
                std::snprintf(buf, sizeof buf, "%s: bus %d: mux address 0x%02x is not a TCA9548A address (0x70..0x77)",
                              cfg.source.c_str(), b.number, m);
                return Error{"emulation_config", buf};
            }
            if (fresh) Tca9548aModel::power_on(*st->mux(mux_i));
            bus->add_mux(Tca9548aModel(m, st->mux(mux_i)));
            ++mux_i;
        }
        for (const auto& s : b.sensors) {
            const auto where = cfg.source + ": sensor \"" + s.name + "\": ";
            const io::ChipInfo* chip = io::find_chip(s.chip);
            if (!chip) return Error{"emulation_config", where + "chip \"" + s.chip + "\" is not one of " + io::chip_names_text()};
            if (s.mux) {
                bool found = false;
                for (std::uint8_t m : b.muxes) found = found || m == *s.mux;
                if (!found) return Error{"emulation_config", where + "its mux is not in the bus's muxes list"};
                if (s.channel < 0 || s.channel > 7) return Error{"emulation_config", where + "channel must be 0..7"};
            }
            if (s.address > 0x7f) return Error{"emulation_config", where + "address must be 7-bit"};
            Hardware* self = hw.get();
            const std::size_t index = chip_i;
            auto fn = [self, index](double t, std::uint64_t n) { return self->field_ ? self->field_(index, t, n) : Vec3::Zero().eval(); };
            auto model = make_chip_model(*chip, st->chip(chip_i), fn, s.faults, cfg.seed, index, fresh, t0);
            if (!model) return Error{"emulation_config", where + "chip \"" + s.chip + "\" has no emulation model"};
            hw->chips_.push_back(std::move(model));
            hw->names_.push_back(s.name);
            bus->add_chip(hw->chips_.back().get(), s.address, s.mux, s.channel);
            ++chip_i;
        }
        hw->buses_.push_back(std::move(bus));
    }
    st->publish();
    hw->state_ = std::move(state);
    return hw;
}

void Hardware::set_temperature_source(const std::function<double()>& fn) {
    for (auto& c : chips_) c->set_temperature_source(fn);
}

EmulatedRootBus* Hardware::bus(int number) { return shared_bus(number).get(); }

std::shared_ptr<EmulatedRootBus> Hardware::shared_bus(int number) {
    for (auto& b : buses_)
        if (b->number() == number) return b;
    return nullptr;
}

ChipModel* Hardware::chip(std::string_view sensor_name) {
    for (std::size_t i = 0; i < names_.size(); ++i)
        if (names_[i] == sensor_name) return chips_[i].get();
    return nullptr;
}

ChipModel* Hardware::chip(std::size_t sensor_index) {
    return sensor_index < chips_.size() ? chips_[sensor_index].get() : nullptr;
}

io::BusRegistry::Opener Hardware::opener() {
    return [this](const std::string& path) -> Result<std::shared_ptr<io::I2cBus>> {
        auto n = bus_number_from_path(path);
        auto bus = n ? shared_bus(*n) : nullptr;
        if (!bus) return Error{"no_device", path + " is not an emulated bus"};
        return std::shared_ptr<io::I2cBus>(bus);
    };
}

Result<EmulatedWorld> build_emulated_world(const std::string& toml_text, const std::string& source_name,
                                           const std::string& state_path) {
    auto cfg = parse_emulation(toml_text, source_name);
    if (!cfg) return cfg.error();
    if (Status st = resolve_field(cfg.value()); !st) return st.error();
    EmulatedWorld w;
    w.platform = std::make_unique<Platform>(cfg.value());
    std::unique_ptr<SharedState> state;
    if (!state_path.empty()) {
        auto st = SharedState::open_file(state_path, SharedState::hash_text(toml_text), Hardware::mux_count(cfg.value()),
                                         Hardware::chip_count(cfg.value()));
        if (!st) return st.error();
        state = std::move(st.value());
    }
    const Platform* platform = w.platform.get();
    auto hw = Hardware::create(
        cfg.value(), [platform](std::size_t i, double t, std::uint64_t n) { return platform->raw_field_uT(i, t, n); },
        std::move(state));
    if (!hw) return hw.error();
    w.hardware = std::move(hw.value());
    w.hardware->set_temperature_source([platform] { return platform->temperature_c(); });
    return w;
}

}  // namespace magcal::emu
