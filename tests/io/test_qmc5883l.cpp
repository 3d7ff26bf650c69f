// QMC5883L driver against the register model (emulated bus, manual clock: every field known).
#include <gtest/gtest.h>

#include "io/chips.hpp"
#include "io/emu_rig.hpp"
#include "io/hmc58xx.hpp"
#include "io/qmc5883l.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

// Bus 1: mux 0x70 with an HMC5843 on channel 0 (s00) and a QMC5883L on channel 1 (q01); bus 2: a
// QMC5883L directly on the bus (q02). Fields: rig_field(i, n), i = position in this list.
emu::EmulationConfig qmc_config() {
    emu::EmulationConfig cfg;
    cfg.source = "qmc rig";
    emu::EmulatedBus b1;
    b1.number = 1;
    b1.muxes = {0x70};
    emu::EmulatedSensor h;
    h.name = "s00";
    h.mux = 0x70;
    h.channel = 0;
    emu::EmulatedSensor q = h;
    q.name = "q01";
    q.chip = "qmc5883l";
    q.address = 0x0d;
    q.channel = 1;
    b1.sensors = {h, q};
    emu::EmulatedBus b2;
    b2.number = 2;
    emu::EmulatedSensor d;
    d.name = "q02";
    d.chip = "qmc5883l";
    d.address = 0x0d;
    b2.sensors = {d};
    cfg.buses = {b1, b2};
    return cfg;
}

io::QmcConfig cfg(int range = 2, int osr = 512, double rate = 50) {
    io::QmcConfig c;
    c.range_gauss = range;
    c.oversampling = osr;
    c.rate_hz = rate;
    return c;
}

std::array<std::uint8_t, 3> raw_control(io::I2cBus& bus) {   // CTRL1, CTRL2, SET/RESET
    const std::uint8_t reg = 0x09;
    std::array<std::uint8_t, 3> r{};
    EXPECT_FALSE(bus.write_read(0x0d, std::span(&reg, 1), r));
    return r;
}

}  // namespace

TEST(Qmc5883l, IdentifiesByChipIdFf) {
    Rig rig(qmc_config());
    io::Qmc5883l chip(rig.channel(0x70, 1), cfg(), rig.clock());
    EXPECT_TRUE(chip.identify().ok());   // register 0x0d reads 0xff
}

TEST(Qmc5883l, AnHmcAtTheAddressIsTheWrongChip) {
    Rig rig(qmc_config());
    io::QmcConfig c = cfg();
    c.address = 0x1e;   // the HMC5843 on channel 0: its register 0x0d reads 0
    io::Qmc5883l chip(rig.channel(0x70, 0), c, rig.clock());
    auto s = chip.init();
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.error().code, "wrong_id");
    EXPECT_EQ(chip.counters().wrong_id, 1u);
}

TEST(Qmc5883l, InitWritesControlRegistersAsTheDatasheetCodesThem) {
    Rig rig(qmc_config());
    auto bus = rig.channel(0x70, 1);
    io::Qmc5883l chip(bus, cfg(8, 256, 50), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    // CTRL1 = OSR 256 (01) << 6 | RNG 8 G (01) << 4 | ODR 50 Hz (01) << 2 | continuous (01) = 0x55;
    // CTRL2 = INT_ENB (interrupt pin off); SET/RESET period = the recommended 0x01.
    EXPECT_EQ(raw_control(*bus), (std::array<std::uint8_t, 3>{0x55, 0x01, 0x01}));
    EXPECT_EQ(io::qmc_ctrl1(3, 0, 3, 1), 0xcd);   // OSR 64, 2 G, 200 Hz, continuous
    EXPECT_TRUE(rig.hw->chip("q01")->measuring());
}

TEST(Qmc5883l, ReadsLittleEndianCountsAtBothRanges) {
    for (int range : {2, 8}) {
        Rig rig(qmc_config());
        rig.field = [](std::size_t, double, std::uint64_t) { return Vec3(20.0, -10.0, 40.0); };
        io::Qmc5883l chip(rig.channel(0x70, 1), cfg(range), rig.clock());
        ASSERT_TRUE(chip.init().ok());
        rig.t += 0.1;   // past the settling periods at 50 Hz
        auto s = chip.read();
        ASSERT_TRUE(s.ok()) << s.error().message;
        // 2 G: 12000 counts/G -> 0.2 G = 2400; 8 G: 3000 counts/G -> 600.
        const int k = range == 2 ? 120 : 30;   // counts per µT
        EXPECT_EQ(s->counts, (std::array<std::int32_t, 3>{20 * k, -10 * k, 40 * k})) << range;
        EXPECT_NEAR(s->field_uT.x(), 20.0, 1e-9);
        EXPECT_NEAR(s->field_uT.y(), -10.0, 1e-9);
        EXPECT_NEAR(s->field_uT.z(), 40.0, 1e-9);
        EXPECT_TRUE(s->usable());
    }
}

TEST(Qmc5883l, FirstSamplesAfterInitAreSettling) {
    Rig rig(qmc_config());
    io::Qmc5883l chip(rig.channel(0x70, 1), cfg(), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    rig.t += 0.02;   // one period at 50 Hz: still inside the 2.5 periods
    auto first = chip.read();
    ASSERT_TRUE(first.ok());
    EXPECT_TRUE(first->settling);
    rig.t += 0.1;
    auto later = chip.read();
    ASSERT_TRUE(later.ok());
    EXPECT_FALSE(later->settling);
}

TEST(Qmc5883l, SaturationSetsOvlAndTheSampleIsOverflow) {
    Rig rig(qmc_config());
    rig.field = [](std::size_t, double, std::uint64_t) { return Vec3(300.0, 0, 0); };   // 3 G on X
    io::Qmc5883l at2(rig.channel(0x70, 1), cfg(2), rig.clock());
    ASSERT_TRUE(at2.init().ok());
    rig.t += 0.1;
    auto s = at2.read();
    ASSERT_TRUE(s.ok());
    EXPECT_TRUE(s->overflow);              // 36000 counts > 32767
    EXPECT_EQ(s->counts[0], 32767);
    EXPECT_EQ(at2.counters().overflow, 1u);
    io::Qmc5883l at8(rig.channel(0x70, 1), cfg(8), rig.clock());   // same chip at 8 G: 9000 counts
    ASSERT_TRUE(at8.init().ok());
    rig.t += 0.1;
    auto t = at8.read();
    ASSERT_TRUE(t.ok());
    EXPECT_FALSE(t->overflow);
    EXPECT_EQ(t->counts[0], 9000);
}

TEST(Qmc5883l, IdleIsStandbyAndContinuousResumes) {
    Rig rig(qmc_config());
    auto bus = rig.channel(0x70, 1);
    io::Qmc5883l chip(bus, cfg(2, 512, 10), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    ASSERT_TRUE(chip.set_idle().ok());
    EXPECT_EQ(raw_control(*bus)[0] & 3, 0);   // mode 00: standby
    EXPECT_FALSE(rig.hw->chip("q01")->measuring());
    EXPECT_EQ(chip.check_and_repair().value(), false);   // idle is the wanted state now
    ASSERT_TRUE(chip.set_continuous().ok());
    EXPECT_EQ(raw_control(*bus)[0], 0x01);   // OSR 512, 2 G, 10 Hz, continuous
}

TEST(Qmc5883l, RepairsRegistersAfterASoftResetBySomeoneElse) {
    Rig rig(qmc_config());
    auto bus = rig.channel(0x70, 1);
    io::Qmc5883l chip(bus, cfg(8, 128, 100), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    const std::array<std::uint8_t, 2> reset{0x0a, 0x80};
    ASSERT_FALSE(bus->write(0x0d, reset));
    EXPECT_EQ(raw_control(*bus), (std::array<std::uint8_t, 3>{0, 0, 0}));   // every register at its default
    auto r = chip.check_and_repair();
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(*r);
    EXPECT_EQ(raw_control(*bus), (std::array<std::uint8_t, 3>{0x99, 0x01, 0x01}));   // 128: 10, 8 G: 01, 100 Hz: 10, cont
    EXPECT_EQ(chip.counters().config_repairs, 1u);
}

TEST(Qmc5883l, ABusErrorIsCountedAndTheChipComesBack) {
    Rig rig(qmc_config());
    auto bus = rig.buses->bus_for("/dev/i2c-2", std::nullopt).value();
    io::Qmc5883l chip(bus, cfg(), rig.clock());
    ASSERT_TRUE(chip.init().ok());
    emu::SensorFaults f;
    f.disconnect_after_s = rig.t + 0.05;
    f.reconnect_after_s = rig.t + 1.0;
    rig.hw->chip("q02")->set_faults(f);
    rig.t += 0.1;
    auto gone = chip.read();
    ASSERT_FALSE(gone.ok());
    EXPECT_EQ(gone.error().code, "no_ack");
    EXPECT_EQ(chip.counters().errors(io::I2cErrorKind::no_ack), 1u);
    rig.t += 1.0;   // reconnected: a power cycle, registers at their defaults
    auto back = chip.read();   // the pending verification rewrites the configuration first
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(chip.counters().config_repairs, 1u);
}

TEST(Qmc5883l, InvalidSettingsAreRefusedBeforeAnyTransfer) {
    Rig rig(qmc_config());
    io::Qmc5883l bad_range(rig.channel(0x70, 1), cfg(4), rig.clock());
    EXPECT_EQ(bad_range.init().error().code, "invalid_config");
    io::Qmc5883l bad_rate(rig.channel(0x70, 1), cfg(2, 512, 75), rig.clock());
    EXPECT_EQ(bad_rate.init().error().code, "invalid_config");
    io::Qmc5883l bad_osr(rig.channel(0x70, 1), cfg(2, 100), rig.clock());
    EXPECT_EQ(bad_osr.init().error().code, "invalid_config");
}

TEST(ChipTable, QmcEntryBuildsItsDriverAndNamesItsSettings) {
    const io::ChipInfo* c = io::find_chip("qmc5883l");
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->default_address, 0x0d);
    EXPECT_EQ(c->rates_hz, (std::vector<double>{10, 50, 100, 200}));
    EXPECT_EQ(c->ranges_gauss, (std::vector<int>{2, 8}));
    EXPECT_EQ(c->oversampling, (std::vector<int>{512, 256, 128, 64}));
    EXPECT_TRUE(c->gains.empty());
    io::ChipSettings s;
    s.address = 0x0d;
    s.range_gauss = 8;
    EXPECT_NEAR(c->lsb_uT(*c, s), 100.0 / 3000.0, 1e-12);
    s.range_gauss = 2;
    EXPECT_NEAR(c->full_scale_uT(*c, s), 32767 * 100.0 / 12000.0, 1e-9);

    Rig rig(qmc_config());
    s.rate_hz = 50;
    auto chip = io::make_magnetometer(*c, rig.channel(0x70, 1), s, rig.clock());
    ASSERT_TRUE(chip->init().ok());
    EXPECT_FALSE(chip->has_self_test());
    EXPECT_EQ(chip->self_test().error().code, "unsupported");
    EXPECT_EQ(chip->output_rate_hz(), 50.0);
    EXPECT_NE(chip->describe().find("qmc5883l@0x0d"), std::string::npos);
}

TEST(ChipTable, EveryChipHasOneEntryAndTheHmcEntriesKeepTheirRates) {
    EXPECT_EQ(io::chip_names_text(), "hmc5843, hmc5883l, hmc5983, qmc5883l");
    const io::ChipInfo* h = io::find_chip("hmc5843");
    ASSERT_NE(h, nullptr);
    EXPECT_EQ(h->rates_hz, (std::vector<double>{0.5, 1, 2, 5, 10, 20, 50}));
    EXPECT_EQ(h->default_rate_hz, 10.0);
    EXPECT_EQ(io::find_chip("hmc5883l")->default_rate_hz, 15.0);
    EXPECT_EQ(io::find_chip("hmc5983")->rates_hz.back(), 220.0);
    EXPECT_EQ(io::find_chip("lis3mdl"), nullptr);
}
