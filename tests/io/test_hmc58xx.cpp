// HMC5843 / HMC5883L driver against the register models (tests/io/emu_rig.hpp: every field known).
#include <gtest/gtest.h>

#include "io/emu_rig.hpp"
#include "io/hmc58xx.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

constexpr double kCount1300 = 100.0 / 1300.0;   // µT per count at HMC5843 gain 1

io::HmcConfig cfg5843(int gain = 1) {
    io::HmcConfig c;
    c.variant = io::HmcVariant::hmc5843;
    c.gain = gain;
    c.rate_hz = 50;
    return c;
}

std::array<std::uint8_t, 3> raw_config(io::I2cBus& bus) {
    const std::uint8_t reg = 0x00;
    std::array<std::uint8_t, 3> r{};
    EXPECT_FALSE(bus.write_read(0x1e, std::span(&reg, 1), r));
    return r;
}

}  // namespace

TEST(Hmc58xx, IdentifiesH43BehindTheSelectedChannel) {
    Rig rig;
    io::Hmc58xx chip(rig.sensor_bus(3), cfg5843(), rig.clock());
    EXPECT_TRUE(chip.identify().ok());                       // known answer: "H43"
}

TEST(Hmc58xx, InitWritesRateGainAndContinuousMode) {
    Rig rig;
    auto bus = rig.sensor_bus(0);
    io::Hmc58xx chip(bus, cfg5843(2), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    // CRA: DO = 6 (50 Hz) << 2 = 0x18; CRB: gain 2 << 5 = 0x40; MR: continuous = 0.
    EXPECT_EQ(raw_config(*bus), (std::array<std::uint8_t, 3>{0x18, 0x40, 0x00}));
    EXPECT_DOUBLE_EQ(chip.output_rate_hz(), 50.0);
}

TEST(Hmc58xx, RateIsTheSmallestTableRateAtLeastTheRequest) {
    Rig rig;
    auto bus = rig.sensor_bus(0);
    io::HmcConfig c = cfg5843();
    c.rate_hz = 12;   // 5843 table: ... 10, 20 ... -> DO = 5 (20 Hz), CRA = 0x14
    io::Hmc58xx chip(bus, c, rig.clock());
    ASSERT_TRUE(chip.init().ok());
    EXPECT_EQ(raw_config(*bus)[0], 0x14);
    c.rate_hz = 60;   // faster than the 5843's 50 Hz
    io::Hmc58xx too_fast(bus, c, rig.clock());
    EXPECT_EQ(too_fast.init().error().code, "invalid_config");
}

TEST(Hmc58xx, BurstReadGivesTheFieldInMicrotesla) {
    Rig rig;
    io::Hmc58xx chip(rig.sensor_bus(5), cfg5843(), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    rig.t += 0.1;   // past the settling time (3.5 / 50 Hz)
    auto s = chip.read();
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_TRUE(s->usable());
    // Sensor 5 sees (25 + w, −15, 42.5 − w) µT with w in 0..0.8; quantisation ±0.5 count.
    EXPECT_NEAR(s->field_uT.y(), -15.0, 0.5 * kCount1300);
    EXPECT_NEAR(s->field_uT.x() + s->field_uT.z(), 67.5, kCount1300);
    EXPECT_GE(s->field_uT.x(), 25.0 - kCount1300);
    EXPECT_LE(s->field_uT.x(), 25.8 + kCount1300);
    EXPECT_EQ(s->counts[1], -195);   // −15 µT × 13 counts/µT
}

TEST(Hmc58xx, OneAcquisitionIsOneTransferAndOneSelectWhenSwitching) {
    Rig rig;
    io::Hmc58xx a(rig.sensor_bus(1), cfg5843(), rig.clock());
    io::Hmc58xx b(rig.sensor_bus(2), cfg5843(), rig.clock());
    io::Hmc58xx c(rig.sensor_bus(9), cfg5843(), rig.clock());   // behind the other mux
    ASSERT_TRUE(a.init().ok() && b.init().ok() && c.init().ok());
    rig.t += 0.1;
    ASSERT_TRUE(a.read().ok() && b.read().ok() && c.read().ok());   // first reads verify the config
    ASSERT_TRUE(a.read().ok());
    auto& raw = rig.raw();
    std::uint64_t before = raw.transactions();
    ASSERT_TRUE(a.read().ok());   // same channel as last time: no select
    EXPECT_EQ(raw.transactions() - before, 1u);
    before = raw.transactions();
    ASSERT_TRUE(b.read().ok());   // other channel, same mux: select + read
    EXPECT_EQ(raw.transactions() - before, 2u);
    before = raw.transactions();
    ASSERT_TRUE(c.read().ok());   // other mux: deselect 0x70, select 0x71, read
    EXPECT_EQ(raw.transactions() - before, 3u);
}

TEST(Hmc58xx, Hmc5883lDataOrderIsXZY) {
    Rig rig;
    rig.field = [](std::size_t, double, std::uint64_t) { return Vec3(10.0, 20.0, 30.0); };
    auto bus = rig.buses->bus_for("/dev/i2c-2", std::nullopt).value();
    io::HmcConfig c;
    c.variant = io::HmcVariant::hmc5883l;
    c.rate_hz = 75;
    c.stuck_threshold = 1000;
    io::Hmc58xx chip(bus, c, rig.clock());
    ASSERT_TRUE(chip.init().ok());
    rig.t += 0.1;
    auto s = chip.read();
    ASSERT_TRUE(s.ok());
    // gain 1: 1090 LSB/G -> 10 µT = 109 counts, 20 µT = 218, 30 µT = 327.
    EXPECT_EQ(s->counts, (std::array<std::int32_t, 3>{109, 218, 327}));
    // On the wire: X (109 = 0x006d), then Z (327 = 0x0147), then Y (218 = 0x00da).
    const std::uint8_t reg = 0x03;
    std::array<std::uint8_t, 6> d{};
    ASSERT_FALSE(bus->write_read(0x1e, std::span(&reg, 1), d));
    EXPECT_EQ(d, (std::array<std::uint8_t, 6>{0x00, 0x6d, 0x01, 0x47, 0x00, 0xda}));
}

TEST(Hmc58xx, VariantFromConfigIsChecked) {
    Rig rig;
    io::HmcConfig c = cfg5843();
    c.variant = io::HmcVariant::hmc5883l;   // but s00 is an HMC5843 (CRA averaging bits read 0)
    c.rate_hz = 50;
    io::Hmc58xx wrong(rig.sensor_bus(0), c, rig.clock());
    EXPECT_EQ(wrong.init().error().code, "variant_mismatch");
    io::HmcConfig d = cfg5843();            // and the 5883L on bus 2 configured as a 5843
    io::Hmc58xx wrong2(rig.buses->bus_for("/dev/i2c-2", std::nullopt).value(), d, rig.clock());
    EXPECT_EQ(wrong2.init().error().code, "variant_mismatch");
}

TEST(Hmc58xx, OverflowIsFlaggedAndNotUsable) {
    Rig rig;
    // 200 µT = 2600 counts at gain 1: beyond +2047, the chip reads −4096 on X.
    rig.field = [](std::size_t, double, std::uint64_t n) { return Vec3(200.0, 0.1 * static_cast<double>(n % 3), 0.0); };
    io::Hmc58xx chip(rig.sensor_bus(0), cfg5843(1), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    rig.t += 0.1;
    auto s = chip.read();
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->counts[0], -4096);
    EXPECT_TRUE(s->overflow);
    EXPECT_FALSE(s->usable());
    EXPECT_EQ(chip.counters().overflow, 1u);
    // At gain 7 (280 counts/G, ±731 µT) the same field is 560 counts: no overflow.
    ASSERT_TRUE(chip.set_gain(7).ok());
    rig.t += 0.1;
    s = chip.read();
    ASSERT_TRUE(s.ok());
    EXPECT_FALSE(s->overflow);
    EXPECT_EQ(s->counts[0], 560);
    EXPECT_NEAR(s->field_uT.x(), 200.0, 0.5 * 100.0 / 280.0);
}

TEST(Hmc58xx, FirstSampleAfterGainChangeIsDropped) {
    Rig rig;
    rig.field = [](std::size_t, double, std::uint64_t n) { return Vec3(50.0, -20.0, 10.0 + 0.1 * static_cast<double>(n % 4)); };
    auto bus = rig.sensor_bus(4);
    io::Hmc58xx chip(bus, cfg5843(1), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    rig.t += 0.1;
    ASSERT_TRUE(chip.read()->usable());
    ASSERT_TRUE(chip.set_gain(4).ok());   // 1300 -> 530 counts/G
    // Read right at the first measurement after the change (2/fDO = 40 ms): the model made it with
    // the OLD gain (50 µT -> 650 counts, not 265); the driver marks it settling.
    rig.t += 0.041;
    auto first = chip.read();
    ASSERT_TRUE(first.ok());
    EXPECT_EQ(first->counts[0], 650);
    EXPECT_TRUE(first->settling);
    EXPECT_FALSE(first->usable());
    rig.t += 0.04;   // the next measurement uses gain 4
    auto later = chip.read();
    ASSERT_TRUE(later.ok());
    EXPECT_TRUE(later->usable());
    EXPECT_EQ(later->counts[0], 265);   // 50 µT × 5.3 counts/µT
    EXPECT_NEAR(later->field_uT.x(), 50.0, 0.5 * 100.0 / 530.0);
}

TEST(Hmc58xx, SelfTestReportsGainAgainstTheBiasField) {
    Rig rig;
    auto bus = rig.sensor_bus(0);
    io::Hmc58xx chip(bus, cfg5843(3), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    auto r = chip.self_test();
    ASSERT_TRUE(r.ok()) << r.error().message;
    // HMC5843: ±0.55 G at 1300 counts/G = ±715 counts on every axis, ratio 1.
    EXPECT_EQ(r->positive_counts, (std::array<std::int16_t, 3>{715, 715, 715}));
    EXPECT_EQ(r->negative_counts, (std::array<std::int16_t, 3>{-715, -715, -715}));
    for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(r->measured_gauss[i], 0.55, 1e-9);
        EXPECT_NEAR(r->gain_ratio[i], 1.0, 1e-9);
    }
    EXPECT_TRUE(r->pass);
    // The configuration is restored (gain 3 = 0x60, normal measurement, continuous).
    EXPECT_EQ(raw_config(*bus), (std::array<std::uint8_t, 3>{0x18, 0x60, 0x00}));
}

TEST(Hmc58xx, SelfTestOnHmc5883lExpectsAboutOnePointOneGauss) {
    Rig rig;
    io::HmcConfig c;
    c.variant = io::HmcVariant::hmc5883l;
    c.rate_hz = 15;
    io::Hmc58xx chip(rig.buses->bus_for("/dev/i2c-2", std::nullopt).value(), c, rig.clock());
    ASSERT_TRUE(chip.init().ok());
    auto r = chip.self_test();
    ASSERT_TRUE(r.ok()) << r.error().message;
    // Gain 5 (390 LSB/G): 1.16 G -> 452 counts (X, Y), 1.08 G -> 421 (Z), the datasheet's values.
    EXPECT_EQ(r->positive_counts, (std::array<std::int16_t, 3>{452, 452, 421}));
    EXPECT_TRUE(r->pass);
    EXPECT_NEAR(r->gain_ratio[2], 421.0 / 390.0 / 1.08, 1e-9);
}

TEST(Hmc58xx, CheckAndRepairRestoresChangedRegisters) {
    Rig rig;
    auto bus = rig.sensor_bus(6);
    io::Hmc58xx chip(bus, cfg5843(1), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    EXPECT_FALSE(chip.check_and_repair().value());      // as configured: nothing to do
    const std::uint8_t glitch[2] = {0x01, 0xe0};         // someone set gain 7
    ASSERT_FALSE(bus->write(0x1e, glitch));
    EXPECT_TRUE(chip.check_and_repair().value());
    EXPECT_EQ(raw_config(*bus), (std::array<std::uint8_t, 3>{0x18, 0x20, 0x00}));
    EXPECT_EQ(chip.counters().config_repairs, 1u);
}

TEST(Hmc58xx, IdleModeStopsMeasurements) {
    Rig rig;
    auto bus = rig.sensor_bus(7);
    io::Hmc58xx chip(bus, cfg5843(), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    rig.t += 0.1;
    ASSERT_TRUE(chip.read().ok());
    ASSERT_TRUE(chip.set_idle().ok());
    EXPECT_EQ(raw_config(*bus)[2], 0x02);   // MR idle
    rig.t += 0.5;
    auto a = chip.read();
    rig.t += 0.5;
    auto b = chip.read();
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_TRUE(b->repeated);   // no new data while idle
    EXPECT_FALSE(chip.check_and_repair().value());   // idle is what the driver wants now
    ASSERT_TRUE(chip.set_continuous().ok());
    rig.t += 0.1;
    auto c = chip.read();
    ASSERT_TRUE(c.ok());
    EXPECT_TRUE(c->usable());
}

TEST(Hmc58xx, WrongIdentificationIsReported) {
    Rig rig;
    // A TCA9548A at 0x70 answers every read with its control byte, not "H43".
    io::HmcConfig c = cfg5843();
    c.address = 0x70;
    io::Hmc58xx chip(rig.buses->bus_for("/dev/i2c-1", std::nullopt).value(), c, rig.clock());
    EXPECT_EQ(chip.init().error().code, "wrong_id");
    EXPECT_EQ(chip.counters().wrong_id, 1u);
}

TEST(Hmc58xx, ReadBeforeInitIsAnError) {
    Rig rig;
    io::Hmc58xx chip(rig.sensor_bus(0), cfg5843(), rig.clock());
    EXPECT_EQ(chip.read().error().code, "not_initialised");
}
