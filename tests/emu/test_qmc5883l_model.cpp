// Register-level behaviour of the QMC5883L model, byte by byte (datasheet facts: docs/hardware/qmc5883l.md).
#include <gtest/gtest.h>

#include "emulation/qmc5883l_model.hpp"
#include "io/emu_rig.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

// One QMC5883L directly on bus 3 (q00), seeing a fixed (20, −10, 40) µT.
emu::EmulationConfig one_qmc() {
    emu::EmulationConfig cfg;
    cfg.source = "qmc";
    emu::EmulatedBus b;
    b.number = 3;
    emu::EmulatedSensor q;
    q.name = "q00";
    q.chip = "qmc5883l";
    q.address = 0x0d;
    b.sensors = {q};
    cfg.buses = {b};
    return cfg;
}

struct Qmc {
    Rig rig{one_qmc()};
    Qmc() {
        rig.field = [](std::size_t, double, std::uint64_t) { return Vec3(20.0, -10.0, 40.0); };
    }
    void w(std::initializer_list<std::uint8_t> bytes) {
        std::vector<std::uint8_t> v(bytes);
        ASSERT_FALSE(rig.raw(3).write(0x0d, v));
    }
    std::vector<std::uint8_t> wr(std::uint8_t reg, std::size_t n) {
        std::vector<std::uint8_t> v(n);
        EXPECT_FALSE(rig.raw(3).write_read(0x0d, std::span(&reg, 1), v));
        return v;
    }
};

}  // namespace

TEST(QmcModel, PowerOnIsStandbyAndChipIdReadsFf) {
    Qmc q;
    EXPECT_EQ(q.wr(0x09, 3), (std::vector<std::uint8_t>{0x00, 0x00, 0x00}));   // CTRL1, CTRL2, SET/RESET
    EXPECT_EQ(q.wr(0x0d, 1), (std::vector<std::uint8_t>{0xff}));
    EXPECT_FALSE(q.rig.hw->chip("q00")->measuring());
    EXPECT_EQ(q.wr(0x20, 1), (std::vector<std::uint8_t>{0x00}));                // beyond the map: 0
}

TEST(QmcModel, ContinuousModeMeasuresLittleEndianAndSetsDrdy) {
    Qmc q;
    q.w({0x0b, 0x01});
    q.w({0x09, 0x05});   // OSR 512, 2 G, 50 Hz, continuous
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x01, 0);   // nothing measured yet
    q.rig.t += 0.021;                         // the first conversion ends 1/ODR after the write
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x01, 1);   // DRDY
    // 0.2 G × 12000 = 2400 = 0x0960; −1200 = 0xFB50; 4800 = 0x12C0; LSB first.
    EXPECT_EQ(q.wr(0x00, 6), (std::vector<std::uint8_t>{0x60, 0x09, 0x50, 0xfb, 0xc0, 0x12}));
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x01, 0);   // reading the data reset DRDY
}

TEST(QmcModel, UnreadDataOverwrittenSetsDorAndReadingClearsIt) {
    Qmc q;
    q.w({0x09, 0x0d});   // 200 Hz, continuous
    q.rig.t += 0.006;     // first conversion
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x05, 0x01);   // DRDY only
    q.rig.t += 0.005;     // a second one over the unread first
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x05, 0x05);   // DRDY and DOR
    q.wr(0x00, 6);
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x05, 0x00);
}

TEST(QmcModel, RangeEightGaussScalesByThreeThousand) {
    Qmc q;
    q.w({0x09, 0x15});   // 8 G, 50 Hz, continuous
    q.rig.t += 0.021;
    // 0.2 G × 3000 = 600 = 0x0258.
    EXPECT_EQ(q.wr(0x00, 2), (std::vector<std::uint8_t>{0x58, 0x02}));
}

TEST(QmcModel, BurstRunsIntoStatusAndRollsOverWithRolPnt) {
    Qmc q;
    q.w({0x09, 0x05});
    q.rig.t += 0.021;
    auto plain = q.wr(0x00, 8);   // data, status, temperature LSB
    EXPECT_EQ(plain[6] & 0x02, 0);   // no OVL
    q.w({0x0a, 0x40});              // ROL_PNT
    q.rig.t += 0.02;
    auto rolled = q.wr(0x00, 9);    // after the status the pointer is back at 0x00
    EXPECT_EQ(rolled[7], rolled[0]);
    EXPECT_EQ(rolled[8], rolled[1]);
}

TEST(QmcModel, SaturatedAxisSetsOvl) {
    Qmc q;
    q.rig.field = [](std::size_t, double, std::uint64_t) { return Vec3(-300.0, 0, 0); };   // −3 G
    q.w({0x09, 0x05});
    q.rig.t += 0.021;
    auto d = q.wr(0x00, 7);
    EXPECT_EQ(d[0], 0x00);   // −32768 = 0x8000
    EXPECT_EQ(d[1], 0x80);
    EXPECT_EQ(d[6] & 0x02, 0x02);
}

TEST(QmcModel, SoftResetRestoresDefaultsAndReadsBackZero) {
    Qmc q;
    q.w({0x0b, 0x01});
    q.w({0x0a, 0x41});
    q.w({0x09, 0x1d});
    q.w({0x0a, 0x80});
    EXPECT_EQ(q.wr(0x09, 3), (std::vector<std::uint8_t>{0x00, 0x00, 0x00}));
    EXPECT_EQ(q.wr(0x0d, 1)[0], 0xff);
}

TEST(QmcModel, ConversionsNobodyReadSetDorEvenWhenMadeLazily) {
    Qmc q;
    q.w({0x09, 0x05});   // 50 Hz
    q.rig.t += 0.1;      // five conversions, none read, no access in between
    EXPECT_EQ(q.wr(0x06, 1)[0] & 0x05, 0x05);
}

TEST(QmcModel, OverflowFaultSaturatesEveryAxisOnlyWhileItLasts) {
    Qmc q;
    emu::SensorFaults f;
    f.overflow_after_s = q.rig.t + 0.05;
    q.rig.hw->chip("q00")->set_faults(f);
    q.w({0x09, 0x05});
    q.rig.t += 0.021;
    EXPECT_EQ(q.wr(0x00, 7)[6] & 0x02, 0);                     // in range: no OVL, only Y negative
    q.rig.t += 0.1;
    auto d = q.wr(0x00, 7);
    EXPECT_EQ(d, (std::vector<std::uint8_t>{0xff, 0x7f, 0x00, 0x80, 0xff, 0x7f, 0x02}));   // +32767, −32768, +32767; OVL
}
