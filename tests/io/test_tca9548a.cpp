// The TCA9548A channel layer (RootBus) against the emulated muxes: selection rules and the cache.
#include <gtest/gtest.h>

#include <bit>

#include "io/emu_rig.hpp"
#include "io/hmc58xx.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

int enabled_channels(const emu::EmulatedRootBus& raw) {
    int n = 0;
    for (const auto& m : raw.muxes()) n += std::popcount(m.control());
    return n;
}

std::uint8_t control_of(const emu::EmulatedRootBus& raw, std::uint8_t addr) {
    for (const auto& m : raw.muxes())
        if (m.address() == addr) return m.control();
    return 0xff;
}

io::HmcConfig hmc_cfg() {
    io::HmcConfig c;
    c.rate_hz = 50;
    return c;
}

}  // namespace

TEST(Tca9548a, NeverMoreThanOneChannelEnabledAcrossMuxes) {
    Rig rig;
    std::vector<std::unique_ptr<io::Hmc58xx>> chips;
    for (int i = 0; i < 12; ++i) chips.push_back(std::make_unique<io::Hmc58xx>(rig.sensor_bus(i), hmc_cfg(), rig.clock()));
    for (auto& c : chips) ASSERT_TRUE(c->init().ok());
    rig.t += 0.1;
    // Two full cycles in a scrambled order; after every access at most one channel of both muxes is on.
    const int order[] = {0, 9, 3, 11, 8, 1, 7, 10, 2, 6, 4, 5};
    for (int round = 0; round < 2; ++round) {
        for (int i : order) {
            ASSERT_TRUE(chips[static_cast<std::size_t>(i)]->read().ok());
            EXPECT_EQ(enabled_channels(rig.raw()), 1) << "after sensor " << i;
        }
    }
}

TEST(Tca9548a, SelectsOneChannelAndDeselectsTheOtherMux) {
    Rig rig;
    io::Hmc58xx a(rig.sensor_bus(3), hmc_cfg(), rig.clock());    // 0x70 ch 3
    io::Hmc58xx b(rig.sensor_bus(10), hmc_cfg(), rig.clock());   // 0x71 ch 2
    ASSERT_TRUE(a.identify().ok());
    EXPECT_EQ(control_of(rig.raw(), 0x70), 0x08);
    EXPECT_EQ(control_of(rig.raw(), 0x71), 0x00);
    ASSERT_TRUE(b.identify().ok());
    EXPECT_EQ(control_of(rig.raw(), 0x70), 0x00);
    EXPECT_EQ(control_of(rig.raw(), 0x71), 0x04);
}

TEST(Tca9548a, DirectAccessDeselectsEveryMux) {
    Rig rig;
    auto root = rig.buses->root("/dev/i2c-1").value();
    io::Hmc58xx a(rig.sensor_bus(2), hmc_cfg(), rig.clock());
    ASSERT_TRUE(a.identify().ok());
    // Nothing sits at 0x1e on bus 1's root segment, so with the muxes off nobody answers.
    io::Hmc58xx direct(root->direct(), hmc_cfg(), rig.clock());
    auto s = direct.identify();
    EXPECT_EQ(s.error().code, "no_ack");
    EXPECT_EQ(enabled_channels(rig.raw()), 0);
}

TEST(Tca9548a, TwoEnabledChipsCorruptEachOtherAsWiredAnd) {
    Rig rig;
    rig.field = [](std::size_t i, double, std::uint64_t) {
        return i == 0 ? Vec3(21.0, 0, 0) : Vec3(22.0, 0, 0);   // 273 and 286 counts
    };
    io::Hmc58xx s0(rig.sensor_bus(0), hmc_cfg(), rig.clock());
    io::Hmc58xx s1(rig.sensor_bus(1), hmc_cfg(), rig.clock());
    ASSERT_TRUE(s0.init().ok() && s1.init().ok());
    rig.t += 0.1;
    // Bypass the layer: enable channels 0 and 1 together (what the layer never does).
    const std::uint8_t both = 0x03;
    ASSERT_FALSE(rig.raw().write(0x70, std::span(&both, 1)));
    const std::uint8_t reg = 0x03;
    std::array<std::uint8_t, 6> d{};
    ASSERT_FALSE(rig.raw().write_read(0x1e, std::span(&reg, 1), d));   // no NACK: both answer
    const int x = static_cast<std::int16_t>((d[0] << 8) | d[1]);
    EXPECT_EQ(x, 273 & 286);   // 272: neither sensor's value
}

TEST(Tca9548a, SelectionTakesEffectAtStop) {
    Rig rig;
    // One combined transfer "select channel 0, then talk to 0x1e": the chip is not connected yet.
    std::uint8_t sel = 0x01, reg = 0x0a, id[3] = {};
    emu::I2cMessage m[3] = {{0x70, false, &sel, 1}, {0x1e, false, &reg, 1}, {0x1e, true, id, 3}};
    auto e = rig.raw().transfer(m);
    EXPECT_EQ(e.kind, io::I2cErrorKind::no_ack);
    // ... but after that STOP it is.
    emu::I2cMessage again[2] = {{0x1e, false, &reg, 1}, {0x1e, true, id, 3}};
    EXPECT_FALSE(rig.raw().transfer(again));
    EXPECT_EQ(id[0], 'H');
}

TEST(Tca9548a, ReselectsAfterAnyError) {
    Rig rig;
    auto root = rig.buses->root("/dev/i2c-1").value();
    io::Hmc58xx a(rig.sensor_bus(4), hmc_cfg(), rig.clock());
    ASSERT_TRUE(a.init().ok());
    rig.t += 0.1;
    ASSERT_TRUE(a.read().ok());
    ASSERT_TRUE(a.read().ok());
    const auto before = root->stats();
    // Someone switches the mux behind the layer's back and the bus glitches once (EIO).
    const std::uint8_t other = 0x01;
    ASSERT_FALSE(rig.raw().write(0x70, std::span(&other, 1)));
    rig.raw().set_fault(emu::BusFault{EIO, rig.raw().transactions() + 1});
    auto failed = a.read();
    ASSERT_FALSE(failed.ok());
    EXPECT_EQ(failed.error().code, "io");
    rig.raw().set_fault({});
    // The cache was dropped: the next access writes the select again and reads sensor 4 itself.
    auto ok = a.read();
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    const auto after = root->stats();
    EXPECT_EQ(after.select_writes - before.select_writes, 1u);
    EXPECT_EQ(after.cache_invalidations - before.cache_invalidations, 1u);
    EXPECT_EQ(control_of(rig.raw(), 0x70), 0x10);
    EXPECT_EQ(ok->counts[1], -14 * 13);   // sensor 4's Y: −14 µT
}

TEST(Tca9548a, MuxSelectErrorIsAttributedToTheMux) {
    Rig rig;
    rig.raw().set_fault(emu::BusFault{ETIMEDOUT, 1});   // every transaction times out
    io::Hmc58xx a(rig.sensor_bus(0), hmc_cfg(), rig.clock());
    auto s = a.identify();
    EXPECT_EQ(s.error().code, "timeout");
    EXPECT_NE(s.error().message.find("at mux 0x7"), std::string::npos) << s.error().message;
}

TEST(Tca9548a, ChannelViewsDescribeThemselves) {
    Rig rig;
    EXPECT_EQ(rig.channel(0x71, 3)->describe(), "/dev/i2c-1 (emulated) mux 0x71 ch 3");
    EXPECT_EQ(rig.buses->bus_for("/dev/i2c-1", io::MuxChannel{0x69, 0}).error().code, "invalid");
    EXPECT_EQ(rig.buses->bus_for("/dev/i2c-7", std::nullopt).error().code, "no_device");
}
