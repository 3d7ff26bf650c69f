#include "io/qmc5883l.hpp"

#include <cmath>
#include <cstdio>

#include "io/hmc58xx_variant.hpp"   // kMicroteslaPerGauss

namespace magcal::io {
namespace {

std::int16_t le16(const std::uint8_t* p) { return static_cast<std::int16_t>(p[0] | (p[1] << 8)); }

template <class Table, class V>
std::optional<int> index_of(const Table& t, V v) {
    for (std::size_t i = 0; i < t.size(); ++i)
        if (t[i] == v) return static_cast<int>(i);
    return std::nullopt;
}

}  // namespace

std::optional<int> qmc_rate_code(double rate_hz) {
    for (std::size_t i = 0; i < kQmcRatesHz.size(); ++i)
        if (std::abs(kQmcRatesHz[i] - rate_hz) < 1e-9) return static_cast<int>(i);
    return std::nullopt;
}
std::optional<int> qmc_range_code(int range_gauss) { return index_of(kQmcRangesGauss, range_gauss); }
std::optional<int> qmc_oversampling_code(int oversampling) { return index_of(kQmcOversampling, oversampling); }
double qmc_counts_per_gauss(int range_gauss) { return range_gauss == 8 ? kQmcCountsPerGauss8G : kQmcCountsPerGauss2G; }

std::uint8_t qmc_ctrl1(int oversampling_code, int range_code, int rate_code, std::uint8_t mode) {
    return static_cast<std::uint8_t>(((oversampling_code & 3) << 6) | ((range_code & 3) << 4) | ((rate_code & 3) << 2) | (mode & 3));
}

Qmc5883l::Qmc5883l(std::shared_ptr<I2cBus> bus, QmcConfig config, DriverClock clock)
    : RegisterDriver(std::move(bus), config.stuck_threshold, std::move(clock)), config_(config) {}

double Qmc5883l::output_rate_hz() const {
    auto code = qmc_rate_code(config_.rate_hz);
    return kQmcRatesHz[static_cast<std::size_t>(code.value_or(0))];
}

std::string Qmc5883l::describe() const {
    char buf[48];
    std::snprintf(buf, sizeof buf, "qmc5883l@0x%02x on ", config_.address);
    return buf + bus_->describe();
}

Status Qmc5883l::check_config() const {
    if (!qmc_range_code(config_.range_gauss)) return Status::fail("invalid_config", "range_gauss must be 2 or 8");
    if (!qmc_oversampling_code(config_.oversampling))
        return Status::fail("invalid_config", "oversampling must be 512, 256, 128 or 64");
    if (!qmc_rate_code(config_.rate_hz)) return Status::fail("invalid_config", "rate_hz must be 10, 50, 100 or 200");
    if (config_.address > 0x7f) return Status::fail("invalid_config", "address must be 7-bit");
    return {};
}

std::array<std::uint8_t, 3> Qmc5883l::wanted_registers(bool idle) const {
    const std::uint8_t ctrl1 = qmc_ctrl1(*qmc_oversampling_code(config_.oversampling), *qmc_range_code(config_.range_gauss),
                                         *qmc_rate_code(config_.rate_hz), idle ? qmc_reg::mode_standby : qmc_reg::mode_continuous);
    // INT_ENB = 1 disables the DRDY pin (we poll); no pointer roll-over: a burst from 0x00 runs on to the status.
    return {ctrl1, qmc_reg::ctrl2_int_enb, qmc_reg::set_reset_recommended};
}

Status Qmc5883l::write_register(std::uint8_t reg, std::uint8_t value, const char* what) {
    const std::array<std::uint8_t, 2> w{reg, value};
    if (I2cError e = bus_->write(config_.address, w)) return bus_error(e, what);
    return {};
}

Status Qmc5883l::identify() {
    const std::uint8_t reg = qmc_reg::chip_id;
    std::uint8_t id = 0;
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), std::span(&id, 1))) return bus_error(e, "chip ID read");
    if (id != qmc_reg::chip_id_value) {
        ++counters_.wrong_id;
        char buf[80];
        std::snprintf(buf, sizeof buf, ": chip ID register 0x0d reads %02x, expected ff", id);
        return Status::fail("wrong_id", describe() + buf);
    }
    return {};
}

Status Qmc5883l::init() {
    set_initialised(false);
    if (Status s = check_config(); !s) return s;
    if (Status s = identify(); !s) return s;
    // Soft reset first: every register at its default whatever a previous user left (the datasheet
    // asks for the SET/RESET period before continuous mode).
    if (Status s = write_register(qmc_reg::ctrl2, qmc_reg::ctrl2_soft_rst, "soft reset"); !s) return s;
    clock_.sleep_s(0.001);   // power-on time after a reset: about 350 µs
    idle_ = false;
    const auto want = wanted_registers(false);
    if (Status s = write_register(qmc_reg::set_reset, want[2], "SET/RESET period write"); !s) return s;
    if (Status s = write_register(qmc_reg::ctrl2, want[1], "control 2 write"); !s) return s;
    if (Status s = write_register(qmc_reg::ctrl1, want[0], "control 1 write"); !s) return s;
    settle(2.5);   // a CTRL1 write restarts the conversions: data before the first new one is the old setting's
    set_initialised(true);   // the first read() confirms the registers took
    return {};
}

Result<bool> Qmc5883l::check_and_repair() {
    if (Status s = require_initialised(); !s) return s.error();
    const std::uint8_t reg = qmc_reg::ctrl1;
    std::array<std::uint8_t, 3> now{};
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), now)) return bus_error(e, "configuration read");
    const auto want = wanted_registers(idle_);
    verify_pending_ = false;
    now[1] &= qmc_reg::ctrl2_int_enb | qmc_reg::ctrl2_rol_pnt;   // SOFT_RST reads back 0
    if (now == want) return false;
    if (Status s = write_register(qmc_reg::set_reset, want[2], "SET/RESET period write"); !s) return s.error();
    if (Status s = write_register(qmc_reg::ctrl2, want[1], "control 2 write"); !s) return s.error();
    if (Status s = write_register(qmc_reg::ctrl1, want[0], "control 1 write"); !s) return s.error();
    ++counters_.config_repairs;
    settle(2.5);
    return true;
}

Result<MagSample> Qmc5883l::read() {
    if (Status s = before_read(); !s) return s.error();
    const std::uint8_t reg = qmc_reg::data;
    std::array<std::uint8_t, 9> d{};
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), d)) return bus_error(e, "data read");

    MagSample s;
    for (std::size_t i = 0; i < 3; ++i) s.counts[i] = le16(&d[2 * i]);
    // OVL belongs to the data just read (it is cleared by the next in-range measurement, not by reads).
    s.overflow = (d[6] & qmc_reg::status_ovl) != 0;
    s.temperature_c = le16(&d[7]) / 100.0;   // offset taken as 0 (qmc5883l.hpp)
    return finish_sample(s, kMicroteslaPerGauss / counts_per_gauss());
}

Status Qmc5883l::set_idle() {
    if (Status s = require_initialised(); !s) return s;
    if (Status s = write_register(qmc_reg::ctrl1, wanted_registers(true)[0], "mode write"); !s) return s;
    idle_ = true;
    return {};
}

Status Qmc5883l::set_continuous() {
    if (Status s = require_initialised(); !s) return s;
    if (Status s = write_register(qmc_reg::ctrl1, wanted_registers(false)[0], "mode write"); !s) return s;
    idle_ = false;
    settle(2.5);
    return {};
}

namespace {

double qmc_lsb(const ChipInfo&, const ChipSettings& s) { return kMicroteslaPerGauss / qmc_counts_per_gauss(s.range_gauss); }
double qmc_full_scale(const ChipInfo&, const ChipSettings& s) {
    return kQmcMaxCount * kMicroteslaPerGauss / qmc_counts_per_gauss(s.range_gauss);
}
std::unique_ptr<Magnetometer> make_qmc(const ChipInfo&, std::shared_ptr<I2cBus> bus, const ChipSettings& s, DriverClock clock) {
    QmcConfig c;
    c.address = s.address;
    c.range_gauss = s.range_gauss;
    c.oversampling = s.oversampling;
    c.rate_hz = s.rate_hz;
    c.stuck_threshold = s.stuck_threshold;
    return std::make_unique<Qmc5883l>(std::move(bus), c, std::move(clock));
}

}  // namespace

ChipInfo qmc5883l_chip_info() {
    ChipInfo c{};
    c.name = "qmc5883l";
    c.family = ChipFamily::qmc5883l;
    c.variant = 0;
    c.default_address = 0x0d;
    c.rates_hz.assign(kQmcRatesHz.begin(), kQmcRatesHz.end());
    c.default_rate_hz = kQmcRatesHz[0];   // CTRL1 power-on value 0x00: 10 Hz, 2 G, OSR 512
    c.default_gain = 0;
    c.ranges_gauss.assign(kQmcRangesGauss.begin(), kQmcRangesGauss.end());
    c.default_range_gauss = 2;
    c.oversampling.assign(kQmcOversampling.begin(), kQmcOversampling.end());
    c.default_oversampling = 512;
    c.lsb_uT = qmc_lsb;
    c.full_scale_uT = qmc_full_scale;
    c.make = make_qmc;
    return c;
}

}  // namespace magcal::io
