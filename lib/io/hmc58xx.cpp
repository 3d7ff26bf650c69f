#include "io/hmc58xx.hpp"

#include <cmath>
#include <cstdio>

namespace magcal::io {
namespace {

constexpr std::uint8_t kCraTs = 0x80, kTempOutMsb = 0x31;   // HMC5983 (hardware.md §1.9)
constexpr double kTemperaturePeriodS = 1.0;

std::int16_t be16(const std::uint8_t* p) { return static_cast<std::int16_t>((p[0] << 8) | p[1]); }

// Data registers to X, Y, Z counts (5883L/5983 store X, Z, Y).
std::array<std::int16_t, 3> decode(const std::array<std::uint8_t, 6>& d, bool xzy) {
    const std::int16_t a = be16(&d[0]), b = be16(&d[2]), c = be16(&d[4]);
    return xzy ? std::array<std::int16_t, 3>{a, c, b} : std::array<std::int16_t, 3>{a, b, c};
}

bool any_overflow(const std::array<std::int16_t, 3>& c) {
    return c[0] == hmc_reg::overflow_code || c[1] == hmc_reg::overflow_code || c[2] == hmc_reg::overflow_code;
}

}  // namespace

Hmc58xx::Hmc58xx(std::shared_ptr<I2cBus> bus, HmcConfig config, DriverClock clock)
    : RegisterDriver(std::move(bus), config.stuck_threshold, std::move(clock)), config_(config) {
    if (auto code = hmc_rate_code_for(config_.variant, config_.rate_hz)) rate_code_ = *code;
}

double Hmc58xx::counts_per_gauss() const {
    return hmc_variant_info(config_.variant).counts_per_gauss[static_cast<std::size_t>(config_.gain & 7)];
}

double Hmc58xx::output_rate_hz() const {
    return hmc_variant_info(config_.variant).rates_hz[static_cast<std::size_t>(rate_code_)];
}

std::string Hmc58xx::describe() const {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s@0x%02x on ", std::string(hmc_variant_info(config_.variant).name).c_str(),
                  config_.address);
    return buf + bus_->describe();
}

Status Hmc58xx::check_config() const {
    const auto& info = hmc_variant_info(config_.variant);
    if (config_.gain < 0 || config_.gain > 7) return Status::fail("invalid_config", "gain must be 0..7");
    if (!hmc_rate_code_for(config_.variant, config_.rate_hz)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "rate_hz %.3g is above the %s's fastest output rate", config_.rate_hz,
                      std::string(info.name).c_str());
        return Status::fail("invalid_config", buf);
    }
    if (config_.averaging_log2 < 0 || config_.averaging_log2 > 3)
        return Status::fail("invalid_config", "averaging_log2 must be 0..3");
    if (config_.address > 0x7f) return Status::fail("invalid_config", "address must be 7-bit");
    return {};
}

std::array<std::uint8_t, 3> Hmc58xx::wanted_registers(std::uint8_t ms, int gain, bool idle) const {
    const auto& info = hmc_variant_info(config_.variant);
    // HMC5983: TS (bit 7) on, the temperature sensor and the chip's temperature compensation.
    const std::uint8_t ts = config_.variant == HmcVariant::hmc5983 ? kCraTs : 0;
    const std::uint8_t cra = static_cast<std::uint8_t>(
        (ts | ((config_.averaging_log2 & 3) << 5) | (rate_code_ << 2) | (ms & 3)) & info.cra_writable_mask);
    const std::uint8_t crb = static_cast<std::uint8_t>((gain & 7) << 5);
    const std::uint8_t mr = idle ? hmc_reg::mode_idle : hmc_reg::mode_continuous;
    return {cra, crb, mr};
}

Status Hmc58xx::write_registers(const std::array<std::uint8_t, 3>& regs) {
    // One write: pointer 0x00 then CRA, CRB, MR (the pointer auto-increments on writes). It restarts the
    // measurements: the first data set comes after 2/fDO, and after a gain change that first one still
    // uses the old gain (hardware.md §1.7, §1.8): hence settle(3.5) after it.
    const std::array<std::uint8_t, 4> w{hmc_reg::cra, regs[0], regs[1], regs[2]};
    if (I2cError e = bus_->write(config_.address, w)) return bus_error(e, "configuration write");
    return {};
}

Status Hmc58xx::identify() {
    const std::uint8_t reg = hmc_reg::ident;
    std::array<std::uint8_t, 3> id{};
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), id)) return bus_error(e, "identification read");
    if (id[0] != 'H' || id[1] != '4' || id[2] != '3') {
        ++counters_.wrong_id;
        char buf[96];
        std::snprintf(buf, sizeof buf, ": identification reads %02x %02x %02x, expected 48 34 33 (\"H43\")", id[0], id[1], id[2]);
        return Status::fail("wrong_id", describe() + buf);
    }
    return {};
}

Status Hmc58xx::init() {
    set_initialised(false);
    if (Status s = check_config(); !s) return s;
    if (Status s = identify(); !s) return s;

    // Variant check: the 5883 family keeps CRA's averaging bits 6:5, the HMC5843 reads them as 0.
    const std::array<std::uint8_t, 2> probe{hmc_reg::cra, static_cast<std::uint8_t>(0x60 | (rate_code_ << 2))};
    if (I2cError e = bus_->write(config_.address, probe)) return bus_error(e, "variant probe write");
    const std::uint8_t reg = hmc_reg::cra;
    std::uint8_t cra = 0;
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), std::span(&cra, 1)))
        return bus_error(e, "variant probe read");
    const bool is_5883_family = (cra & 0x60) == 0x60;
    const bool want_5883_family = config_.variant != HmcVariant::hmc5843;
    if (is_5883_family != want_5883_family)
        return Status::fail("variant_mismatch",
                            describe() + ": the chip behaves as " + (is_5883_family ? "an HMC5883L/HMC5983" : "an HMC5843") +
                                " (CRA averaging bits " + (is_5883_family ? "kept" : "not kept") + ") but the config says " +
                                std::string(hmc_variant_info(config_.variant).name));

    idle_ = false;
    if (Status s = write_registers(wanted_registers(hmc_reg::ms_normal, config_.gain, false)); !s) return s;
    settle(3.5);
    set_initialised(true);   // the first read() confirms the registers took
    return {};
}

Result<bool> Hmc58xx::check_and_repair() {
    if (Status s = require_initialised(); !s) return s.error();
    const std::uint8_t reg = hmc_reg::cra;
    std::array<std::uint8_t, 3> now{};
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), now)) return bus_error(e, "configuration read");
    const auto want = wanted_registers(hmc_reg::ms_normal, config_.gain, idle_);
    verify_pending_ = false;
    if (now == want) return false;
    if (Status s = write_registers(want); !s) return s.error();
    ++counters_.config_repairs;
    settle(3.5);
    return true;
}

Result<MagSample> Hmc58xx::read() {
    if (Status s = before_read(); !s) return s.error();
    const std::uint8_t reg = hmc_reg::data;
    std::array<std::uint8_t, 6> d{};
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), d)) return bus_error(e, "data read");

    MagSample s;
    const auto counts = decode(d, hmc_variant_info(config_.variant).xzy_order);
    for (std::size_t i = 0; i < 3; ++i) s.counts[i] = counts[i];
    s.overflow = any_overflow(counts);
    s = finish_sample(s, kMicroteslaPerGauss / counts_per_gauss());
    if (config_.variant == HmcVariant::hmc5983) read_temperature(s);
    return s;
}

void Hmc58xx::read_temperature(MagSample& s) {
    const double now = clock_.now_s();
    // Not while settling: TEMP_OUT is updated with a measurement made with TS set.
    if (!s.settling && now - temperature_read_s_ >= kTemperaturePeriodS) {
        const std::uint8_t reg = kTempOutMsb;
        std::array<std::uint8_t, 2> t{};
        // A failed read keeps the last value and is tried again with the next sample; the sample itself is good.
        if (!bus_->write_read(config_.address, std::span(&reg, 1), t)) {
            temperature_c_ = be16(t.data()) / 128.0 + 25.0;   // 2^4·8 counts per °C, 0 = 25 °C
            temperature_read_s_ = now;
        }
    }
    s.temperature_c = temperature_c_;
}

Status Hmc58xx::set_gain(int gain) {
    if (gain < 0 || gain > 7) return Status::fail("invalid_config", "gain must be 0..7");
    if (Status s = require_initialised(); !s) return s;
    const std::uint8_t w[2] = {hmc_reg::crb, static_cast<std::uint8_t>(gain << 5)};
    if (I2cError e = bus_->write(config_.address, w)) return bus_error(e, "gain write");
    config_.gain = gain;
    settle(3.5);   // drop the first sample after the change: it was measured with the old gain
    return {};
}

Status Hmc58xx::set_idle() {
    if (Status s = require_initialised(); !s) return s;
    const std::uint8_t w[2] = {hmc_reg::mode, hmc_reg::mode_idle};
    if (I2cError e = bus_->write(config_.address, w)) return bus_error(e, "mode write");
    idle_ = true;
    return {};
}

Status Hmc58xx::set_continuous() {
    if (Status s = require_initialised(); !s) return s;
    const std::uint8_t w[2] = {hmc_reg::mode, hmc_reg::mode_continuous};
    if (I2cError e = bus_->write(config_.address, w)) return bus_error(e, "mode write");
    idle_ = false;
    settle(2.5);
    return {};
}

Result<SelfTestResult> Hmc58xx::self_test() {
    if (Status s = require_initialised(); !s) return s.error();
    const auto& info = hmc_variant_info(config_.variant);
    const double period = 1.0 / output_rate_hz();
    const std::uint8_t reg = hmc_reg::data;
    std::array<std::uint8_t, 6> d{};
    SelfTestResult r;
    bool overflowed = false;

    // Positive bias at the self-test gain: the first data set after the gain change still has the
    // old gain, so wait for the second one (3/fDO, plus margin).
    if (Status s = write_registers(wanted_registers(hmc_reg::ms_positive_bias, info.self_test_gain, false)); !s)
        return s.error();
    clock_.sleep_s(3.5 * period);
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), d)) return bus_error(e, "self-test read");
    r.positive_counts = decode(d, info.xzy_order);
    overflowed |= any_overflow(r.positive_counts);

    const std::uint8_t neg[2] = {hmc_reg::cra, wanted_registers(hmc_reg::ms_negative_bias, info.self_test_gain, false)[0]};
    if (I2cError e = bus_->write(config_.address, neg)) return bus_error(e, "self-test write");
    clock_.sleep_s(2.5 * period);
    if (I2cError e = bus_->write_read(config_.address, std::span(&reg, 1), d)) return bus_error(e, "self-test read");
    r.negative_counts = decode(d, info.xzy_order);
    overflowed |= any_overflow(r.negative_counts);

    idle_ = false;
    if (Status s = write_registers(wanted_registers(hmc_reg::ms_normal, config_.gain, false)); !s) return s.error();
    settle(3.5);

    const double cpg = info.counts_per_gauss[static_cast<std::size_t>(info.self_test_gain)];
    r.pass = !overflowed;
    for (int i = 0; i < 3; ++i) {
        const auto k = static_cast<std::size_t>(i);
        r.expected_gauss[i] = info.self_test_gauss[k];
        r.measured_gauss[i] = (r.positive_counts[k] - r.negative_counts[k]) / 2.0 / cpg;
        r.gain_ratio[i] = r.measured_gauss[i] / r.expected_gauss[i];
        r.pass = r.pass && r.gain_ratio[i] >= info.self_test_min_ratio && r.gain_ratio[i] <= info.self_test_max_ratio;
    }
    return r;
}

namespace {

double hmc_lsb(const ChipInfo& c, const ChipSettings& s) { return hmc_lsb_uT(static_cast<HmcVariant>(c.variant), s.gain); }
double hmc_full_scale(const ChipInfo& c, const ChipSettings& s) {
    return hmc_full_scale_uT(static_cast<HmcVariant>(c.variant), s.gain);
}
std::unique_ptr<Magnetometer> make_hmc(const ChipInfo& c, std::shared_ptr<I2cBus> bus, const ChipSettings& s, DriverClock clock) {
    HmcConfig hc;
    hc.variant = static_cast<HmcVariant>(c.variant);
    hc.address = s.address;
    hc.gain = s.gain;
    hc.rate_hz = s.rate_hz;
    hc.stuck_threshold = s.stuck_threshold;
    return std::make_unique<Hmc58xx>(std::move(bus), hc, std::move(clock));
}

}  // namespace

ChipInfo hmc58xx_chip_info(HmcVariant v) {
    const HmcVariantInfo& info = hmc_variant_info(v);
    ChipInfo c{};
    c.name = info.name;
    c.family = ChipFamily::hmc58xx;
    c.variant = static_cast<int>(v);
    c.default_address = 0x1e;
    for (double r : info.rates_hz)
        if (r > 0) c.rates_hz.push_back(r);
    c.default_rate_hz = info.rates_hz[4];   // CRA power-on value 0x10: DO = 4
    c.gains = {0, 1, 2, 3, 4, 5, 6, 7};
    c.default_gain = 1;                     // CRB power-on value 0x20
    c.lsb_uT = hmc_lsb;
    c.full_scale_uT = hmc_full_scale;
    c.make = make_hmc;
    return c;
}

}  // namespace magcal::io
