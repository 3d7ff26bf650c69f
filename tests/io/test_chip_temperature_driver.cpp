// The drivers' temperature (MagSample::temperature_c) against the emulated thermometers: HMC5983
// (TS bit set by init, TEMP_OUT read at most once a second), QMC5883L (TOUT in every burst, offset 0),
// NaN for chips without a thermometer.
#include <gtest/gtest.h>

#include <cmath>

#include "io/emu_rig.hpp"
#include "io/hmc58xx.hpp"
#include "io/qmc5883l.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

// rig::ThermoRig without its HMC5883L: bus 2 an HMC5983 (0x1e), bus 3 a QMC5883L (0x0d); bus 1 of the usual
// rig is not needed.
struct DriverThermo : rig::ThermoRig {
    DriverThermo() : ThermoRig(false) {}
    std::shared_ptr<io::I2cBus> bus(int n) { return rig.buses->bus_for("/dev/i2c-" + std::to_string(n), std::nullopt).value(); }
};

}  // namespace

// Known answers: init writes CRA = TS | DO 6 (75 Hz) = 0x98; 30.5 °C reads 30.5 (1/128 °C steps);
// a change to 18.25 °C shows only after a second, with exactly one extra transfer in that second.
TEST(ChipTemperatureDriver, Hmc5983ReadsTempOutOncePerSecond) {
    DriverThermo th;
    th.celsius = 30.5;
    io::HmcConfig c;
    c.variant = io::HmcVariant::hmc5983;
    c.rate_hz = 50;
    auto bus = th.bus(2);
    io::Hmc58xx chip(bus, c, th.rig.clock());
    ASSERT_TRUE(chip.init().ok());
    const std::uint8_t reg = 0x00;
    std::uint8_t cra = 0;
    ASSERT_FALSE(bus->write_read(0x1e, std::span(&reg, 1), std::span(&cra, 1)));
    EXPECT_EQ(cra, 0x98);
    th.rig.t += 0.1;
    auto s = chip.read();
    ASSERT_TRUE(s.ok()) << s.error().message;
    ASSERT_FALSE(s->settling);
    EXPECT_EQ(s->temperature_c, 30.5);
    th.celsius = 18.25;
    const std::uint64_t before = th.rig.raw(2).transactions();
    int reads = 0;
    for (double waited = 0; waited < 0.97; waited += 0.02, ++reads) {
        th.rig.t += 0.02;
        auto r = chip.read();
        ASSERT_TRUE(r.ok());
        EXPECT_EQ(r->temperature_c, 30.5);   // the last value, not read again within the second
    }
    EXPECT_EQ(th.rig.raw(2).transactions() - before, static_cast<std::uint64_t>(reads));   // one transfer per sample
    th.rig.t += 0.05;
    auto later = chip.read();
    ASSERT_TRUE(later.ok());
    EXPECT_EQ(later->temperature_c, 18.25);
    EXPECT_EQ(th.rig.raw(2).transactions() - before, static_cast<std::uint64_t>(reads) + 2);   // sample + TEMP_OUT
}

// Known answers: TOUT/100 with the offset taken as 0: 31.25 °C and then −5 °C on the next sample.
TEST(ChipTemperatureDriver, Qmc5883lTemperatureInEverySample) {
    DriverThermo th;
    th.celsius = 31.25;
    io::QmcConfig c;
    c.rate_hz = 50;
    io::Qmc5883l chip(th.bus(3), c, th.rig.clock());
    ASSERT_TRUE(chip.init().ok());
    th.rig.t += 0.2;
    auto s = chip.read();
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_DOUBLE_EQ(s->temperature_c, 31.25);
    th.celsius = -5.0;
    th.rig.t += 0.02;
    auto t = chip.read();
    ASSERT_TRUE(t.ok());
    EXPECT_DOUBLE_EQ(t->temperature_c, -5.0);
}

// Known answer: an HMC5843 and an HMC5883L have no thermometer: NaN.
TEST(ChipTemperatureDriver, ChipsWithoutThermometerGiveNaN) {
    Rig rig;
    io::HmcConfig c;
    c.rate_hz = 50;
    io::Hmc58xx h5843(rig.sensor_bus(0), c, rig.clock());
    c.variant = io::HmcVariant::hmc5883l;
    io::Hmc58xx h5883(rig.buses->bus_for("/dev/i2c-2", std::nullopt).value(), c, rig.clock());
    ASSERT_TRUE(h5843.init().ok() && h5883.init().ok());
    rig.t += 0.2;
    auto a = h5843.read(), b = h5883.read();
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_TRUE(std::isnan(a->temperature_c));
    EXPECT_TRUE(std::isnan(b->temperature_c));
}
