#include "io/chips.hpp"

#include "io/hmc58xx.hpp"
#include "io/qmc5883l.hpp"

namespace magcal::io {

const std::vector<ChipInfo>& chip_table() {
    static const std::vector<ChipInfo> table{
        hmc58xx_chip_info(HmcVariant::hmc5843),
        hmc58xx_chip_info(HmcVariant::hmc5883l),
        hmc58xx_chip_info(HmcVariant::hmc5983),
        qmc5883l_chip_info(),
    };
    return table;
}

const ChipInfo* find_chip(std::string_view name) {
    for (const ChipInfo& c : chip_table())
        if (c.name == name) return &c;
    return nullptr;
}

std::vector<std::string_view> chip_names() {
    std::vector<std::string_view> out;
    for (const ChipInfo& c : chip_table()) out.push_back(c.name);
    return out;
}

std::string chip_names_text() {
    std::string out;
    for (const ChipInfo& c : chip_table()) out += (out.empty() ? "" : ", ") + std::string(c.name);
    return out;
}

std::unique_ptr<Magnetometer> make_magnetometer(const ChipInfo& chip, std::shared_ptr<I2cBus> bus,
                                                const ChipSettings& settings, DriverClock clock) {
    return chip.make(chip, std::move(bus), settings, std::move(clock));
}

}  // namespace magcal::io
