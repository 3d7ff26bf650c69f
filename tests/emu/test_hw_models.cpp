// Register-level behaviour of the HMC5843/HMC5883L and TCA9548A models, byte by byte.
#include <gtest/gtest.h>

#include "io/emu_rig.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

// A fixed field: sensor i sees (10 + i, 20, −30) µT.
void fix_field(Rig& rig) {
    rig.field = [](std::size_t i, double, std::uint64_t) { return Vec3(10.0 + static_cast<double>(i), 20.0, -30.0); };
}

struct Raw {
    emu::EmulatedRootBus& bus;
    std::uint8_t addr = 0x1e;
    void w(std::initializer_list<std::uint8_t> bytes) {
        std::vector<std::uint8_t> v(bytes);
        ASSERT_FALSE(bus.write(addr, v));
    }
    std::vector<std::uint8_t> r(std::size_t n) {
        std::vector<std::uint8_t> v(n);
        EXPECT_FALSE(bus.read(addr, v));
        return v;
    }
    std::vector<std::uint8_t> wr(std::uint8_t reg, std::size_t n) {
        std::vector<std::uint8_t> v(n);
        EXPECT_FALSE(bus.write_read(addr, std::span(&reg, 1), v));
        return v;
    }
};

void select(emu::EmulatedRootBus& bus, std::uint8_t mux, std::uint8_t value) {
    ASSERT_FALSE(bus.write(mux, std::span(&value, 1)));
}

}  // namespace

TEST(HwModels, PowerOnRegistersAndIdent) {
    Rig rig;
    fix_field(rig);
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    // CRA 0x10 (10 Hz), CRB 0x20 (gain 1), MR 0x02 (idle, the 5843 default assumed in hardware.md §5.1).
    EXPECT_EQ(chip.wr(0x00, 3), (std::vector<std::uint8_t>{0x10, 0x20, 0x02}));
    // Reading from 0x0A: "H43", then the pointer wraps from 0x0C to 0x00 (CRA).
    EXPECT_EQ(chip.wr(0x0a, 4), (std::vector<std::uint8_t>{'H', '4', '3', 0x10}));
}

TEST(HwModels, Hmc5843PointerWrapsFromStatusToData) {
    Rig rig;
    fix_field(rig);
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    chip.w({0x00, 0x18, 0x20, 0x00});   // 50 Hz, gain 1, continuous
    rig.t += 0.05;                       // first data after 2/fDO = 40 ms
    auto d = chip.wr(0x03, 8);
    // X = 10 µT = 130 = 0x0082, Y = 20 µT = 260 = 0x0104, Z = −30 µT = −390 = 0xfe7a; status RDY|REN
    // was read after the six bytes (RDY already cleared) = REN 0x04; then 0x09 -> 0x03: X MSB again.
    EXPECT_EQ(d, (std::vector<std::uint8_t>{0x00, 0x82, 0x01, 0x04, 0xfe, 0x7a, 0x04, 0x00}));
}

TEST(HwModels, Hmc5883lPointerReturnsToDataAfterSixBytes) {
    Rig rig;
    fix_field(rig);
    Raw chip{*rig.hw->bus(2)};
    chip.w({0x00, 0x18, 0x20, 0x00});   // 75 Hz, gain 1 (1090 LSB/G), continuous
    rig.t += 0.05;
    auto d = chip.wr(0x03, 7);
    // d00 is sensor 12: X = 22 µT = 240 = 0x00f0, Z = −30 µT = −327 = 0xfeb9, Y = 20 µT = 218 = 0x00da;
    // after the 6th byte the pointer is back at 0x03.
    EXPECT_EQ(d, (std::vector<std::uint8_t>{0x00, 0xf0, 0xfe, 0xb9, 0x00, 0xda, 0x00}));
}

TEST(HwModels, DataReadyAndLock) {
    Rig rig;
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    chip.w({0x00, 0x18, 0x20, 0x00});
    EXPECT_EQ(chip.wr(0x09, 1)[0], 0x04);   // no data yet: REN only
    rig.t += 0.041;
    EXPECT_EQ(chip.wr(0x09, 1)[0], 0x05);   // RDY | REN
    auto x1 = chip.wr(0x03, 2);             // part of the data: locked
    EXPECT_EQ(chip.wr(0x09, 1)[0], 0x07);   // RDY | LOCK | REN
    rig.t += 0.1;                           // five measurement periods pass while locked
    auto x2 = chip.wr(0x03, 2);             // still the held data set
    EXPECT_EQ(x1, x2);
    chip.wr(0x05, 4);                       // read the rest: unlocked, RDY cleared
    EXPECT_EQ(chip.wr(0x09, 1)[0], 0x04);
    rig.t += 0.02;
    EXPECT_EQ(chip.wr(0x09, 1)[0], 0x05);   // the next measurement sets RDY again
}

TEST(HwModels, OutputRateIsInPlatformTime) {
    Rig rig;
    std::vector<double> seen;
    rig.field = [&](std::size_t, double t, std::uint64_t) {
        seen.push_back(t);
        return Vec3(1, 2, 3);
    };
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    const double t0 = rig.t;
    chip.w({0x00, 0x10, 0x20, 0x00});   // 10 Hz, continuous
    rig.t = t0 + 0.19;
    chip.wr(0x03, 6);
    EXPECT_TRUE(seen.empty());          // first data at 2/fDO = 0.2 s
    rig.t = t0 + 0.35;
    chip.wr(0x03, 6);
    rig.t = t0 + 0.41;
    chip.wr(0x03, 6);
    ASSERT_EQ(seen.size(), 2u);
    EXPECT_NEAR(seen[0], t0 + 0.3, 1e-12);   // the latest due measurement: 0.2 + k·0.1
    EXPECT_NEAR(seen[1], t0 + 0.4, 1e-12);
}

TEST(HwModels, SingleMeasurementReturnsToIdle) {
    Rig rig;
    fix_field(rig);
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    chip.w({0x02, 0x01});               // single
    rig.t += 0.01;
    EXPECT_EQ(chip.wr(0x02, 1)[0], 0x02);   // back to idle by itself
    auto d = chip.wr(0x03, 2);
    EXPECT_EQ(d, (std::vector<std::uint8_t>{0x00, 0x82}));   // X = 130 counts
}

TEST(HwModels, WritableBitsAndIgnoredRegisters) {
    Rig rig;
    fix_field(rig);
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    chip.w({0x00, 0xff, 0xff, 0xff});   // 5843: CRA bits 7:5 and CRB bits 4:0 do not exist; MR bits 1:0
    EXPECT_EQ(chip.wr(0x00, 3), (std::vector<std::uint8_t>{0x1f, 0xe0, 0x03}));
    chip.w({0x0a, 0x00});               // ID registers are read-only
    EXPECT_EQ(chip.wr(0x0a, 1)[0], 'H');
}

TEST(HwModels, MuxAnswersOnlyItsSelectedChannels) {
    Rig rig;
    fix_field(rig);
    std::uint8_t id[3];
    const std::uint8_t reg = 0x0a;
    EXPECT_EQ(rig.raw().write_read(0x1e, std::span(&reg, 1), id).kind, io::I2cErrorKind::no_ack);   // nothing selected
    select(rig.raw(), 0x71, 0x08);   // 0x71 channel 3 = s11
    EXPECT_FALSE(rig.raw().write_read(0x1e, std::span(&reg, 1), id));
    Raw mux{rig.raw(), 0x71};
    EXPECT_EQ(mux.r(1)[0], 0x08);    // control register reads back
    select(rig.raw(), 0x71, 0x00);
    EXPECT_EQ(rig.raw().write_read(0x1e, std::span(&reg, 1), id).kind, io::I2cErrorKind::no_ack);
    EXPECT_EQ(rig.raw().write(0x55, {}).kind, io::I2cErrorKind::no_ack);   // empty address
}

TEST(HwModels, MuxKeepsTheLastOfSeveralBytes) {
    Rig rig;
    const std::uint8_t bytes[3] = {0x01, 0x02, 0x40};
    ASSERT_FALSE(rig.raw().write(0x70, bytes));
    Raw mux{rig.raw(), 0x70};
    EXPECT_EQ(mux.r(2), (std::vector<std::uint8_t>{0x40, 0x40}));
}

TEST(HwModels, OverflowBeyondTheAdcRange) {
    Rig rig;
    rig.field = [](std::size_t, double, std::uint64_t) { return Vec3(157.5, -157.6, 0); };   // ±2047.5, ±2048.8 counts
    select(rig.raw(), 0x70, 0x01);
    Raw chip{rig.raw()};
    chip.w({0x00, 0x18, 0x20, 0x00});
    rig.t += 0.05;
    auto d = chip.wr(0x03, 6);
    // X: round(2047.5) = 2048 > 2047 -> −4096 (0xf000); Y: −2049 < −2048 -> −4096.
    EXPECT_EQ(d, (std::vector<std::uint8_t>{0xf0, 0x00, 0xf0, 0x00, 0x00, 0x00}));
}

TEST(HwModels, ConfigBuildErrorsNameTheSensor) {
    auto cfg = rig::rig_config();
    cfg.buses[0].sensors[3].chip = "hmc9999";
    auto hw = emu::Hardware::create(cfg, nullptr);
    ASSERT_FALSE(hw.ok());
    EXPECT_NE(hw.error().message.find("sensor \"s03\""), std::string::npos);
    cfg = rig::rig_config();
    cfg.buses[0].sensors[0].mux = 0x72;
    EXPECT_EQ(emu::Hardware::create(cfg, nullptr).error().code, "emulation_config");
    EXPECT_EQ(emu::Hardware::bus_number_from_path("/dev/i2c/12"), 12);
    EXPECT_EQ(emu::Hardware::bus_number_from_path("/dev/i2c-3x"), std::nullopt);
}
