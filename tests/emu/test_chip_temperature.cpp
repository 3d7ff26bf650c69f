// The chip models' thermometers: HMC5983 TEMP_OUT (0x31 MSB, 0x32 LSB, updated while CRA's TS bit 7 is
// set; T = TEMP_OUT/128 + 25 °C) and QMC5883L TOUT (0x07 LSB, 0x08 MSB, 100 LSB/°C, model offset 0).
#include <gtest/gtest.h>

#include <unistd.h>

#include "emulation/qmc5883l_model.hpp"
#include "io/emu_rig.hpp"

using namespace magcal;

namespace {

// rig::ThermoRig: bus 2 an HMC5983 (h), bus 3 a QMC5883L (q), bus 4 an HMC5883L (l), all directly on their bus.
struct Thermo : rig::ThermoRig {
    void w(int bus, std::uint8_t addr, std::initializer_list<std::uint8_t> bytes) {
        std::vector<std::uint8_t> v(bytes);
        ASSERT_FALSE(rig.raw(bus).write(addr, v));
    }
    std::vector<std::uint8_t> wr(int bus, std::uint8_t addr, std::uint8_t reg, std::size_t n) {
        std::vector<std::uint8_t> v(n);
        EXPECT_FALSE(rig.raw(bus).write_read(addr, std::span(&reg, 1), v));
        return v;
    }
};

}  // namespace

// Known answers: 30.5 °C -> (30.5 − 25)·128 = 704 = 0x02C0; 10 °C -> −1920 = 0xF880; read as one
// 2-byte burst from 0x31.
TEST(ChipTemperature, Hmc5983TempOutWithTsBit) {
    Thermo th;
    th.celsius = 30.5;
    th.w(2, 0x1e, {0x00, 0x90 | 0x08, 0x20, 0x00});   // CRA: TS | DO 2 (3 Hz)... continuous
    th.rig.t += 1.0;
    EXPECT_EQ(th.wr(2, 0x1e, 0x31, 2), (std::vector<std::uint8_t>{0x02, 0xc0}));
    th.celsius = 10.0;
    th.rig.t += 1.0;
    EXPECT_EQ(th.wr(2, 0x1e, 0x31, 2), (std::vector<std::uint8_t>{0xf8, 0x80}));
    EXPECT_EQ(th.wr(2, 0x1e, 0x32, 1), (std::vector<std::uint8_t>{0x80}));
}

// Known answers: without TS the output is not updated (power-on 0); an HMC5883L has no 0x31 (reads 0).
TEST(ChipTemperature, NoTsNoUpdateAndNoThermometerOn5883l) {
    Thermo th;
    th.celsius = 40.0;
    th.w(2, 0x1e, {0x00, 0x10, 0x20, 0x00});   // TS clear, continuous
    th.rig.t += 1.0;
    EXPECT_EQ(th.wr(2, 0x1e, 0x31, 2), (std::vector<std::uint8_t>{0x00, 0x00}));
    th.w(4, 0x1e, {0x00, 0x90, 0x20, 0x00});   // TS bit on an HMC5883L: no thermometer
    th.rig.t += 1.0;
    EXPECT_EQ(th.wr(4, 0x1e, 0x31, 2), (std::vector<std::uint8_t>{0x00, 0x00}));
}

// Known answers: 31.25 °C -> TOUT 3125 = 0x0C35 (LSB first); −5 °C -> −500 = 0xFE0C.
TEST(ChipTemperature, Qmc5883lTout) {
    Thermo th;
    th.celsius = 31.25;
    th.w(3, 0x0d, {0x09, 0x05});   // continuous, 50 Hz
    th.rig.t += 0.05;
    EXPECT_EQ(th.wr(3, 0x0d, 0x07, 2), (std::vector<std::uint8_t>{0x35, 0x0c}));
    th.celsius = -5.0;
    th.rig.t += 0.05;
    EXPECT_EQ(th.wr(3, 0x0d, 0x07, 2), (std::vector<std::uint8_t>{0x0c, 0xfe}));
}

// Known answer: built from an emulation file, the chips read [platform.temperature]'s file (none: 25 °C
// -> QMC TOUT 2500).
TEST(ChipTemperature, WorldWiresThePlatformTemperature) {
    auto w = emu::build_emulated_world("[[bus]]\nnumber = 3\n[[bus.sensor]]\nchip = \"qmc5883l\"\n", "w.toml", "");
    ASSERT_TRUE(w.ok()) << w.error().message;
    auto& bus = *w->hardware->bus(3);
    const std::uint8_t ctrl[2] = {0x09, 0x0d};   // continuous, 200 Hz
    ASSERT_FALSE(bus.write(0x0d, ctrl));
    std::vector<std::uint8_t> v(2);
    for (int i = 0; i < 200 && v[1] == 0; ++i) {   // the first conversion comes 5 ms after the write (real time)
        const std::uint8_t reg = 0x07;
        ASSERT_FALSE(bus.write_read(0x0d, std::span(&reg, 1), v));
        usleep(1000);
    }
    EXPECT_EQ(v, (std::vector<std::uint8_t>{2500 & 0xff, 2500 >> 8}));
}
