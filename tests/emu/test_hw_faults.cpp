// Emulated faults (EmulatedSensor::faults) seen through the driver: reported by kind, recovered when
// the fault ends, and the other sensors keep reading. Platform time is manual: one cycle = 20 ms.
#include <gtest/gtest.h>

#include "io/emu_rig.hpp"
#include "io/hmc58xx.hpp"

using namespace magcal;
using magcal::rig::Rig;

namespace {

struct Array {
    Rig& rig;
    std::vector<std::unique_ptr<io::Hmc58xx>> chips;
    explicit Array(Rig& r) : rig(r) {
        io::HmcConfig c;
        c.rate_hz = 50;
        for (int i = 0; i < 12; ++i) chips.push_back(std::make_unique<io::Hmc58xx>(rig.sensor_bus(i), c, rig.clock()));
        for (auto& chip : chips) EXPECT_TRUE(chip->init().ok());
        rig.t += 0.1;
    }
    // One acquisition cycle; returns, per sensor, the error code ("" = usable sample, "unusable" otherwise).
    std::vector<std::string> cycle() {
        std::vector<std::string> out;
        for (auto& chip : chips) {
            auto s = chip->read();
            out.push_back(!s.ok() ? s.error().code : s->usable() ? "" : "unusable");
        }
        rig.t += 0.02;
        return out;
    }
    // Runs n cycles; counts usable samples of every sensor.
    std::vector<int> run(int n) {
        std::vector<int> usable(12, 0);
        for (int k = 0; k < n; ++k) {
            auto r = cycle();
            for (std::size_t i = 0; i < 12; ++i) usable[i] += r[i].empty();
        }
        return usable;
    }
};

}  // namespace

TEST(HwFaults, DisconnectedSensorIsNoAckThenComesBackByItself) {
    Rig rig;
    Array a(rig);
    emu::SensorFaults f;
    f.disconnect_after_s = rig.t + 0.5;
    f.reconnect_after_s = rig.t + 1.5;
    rig.hw->chip("s03")->set_faults(f);
    a.run(30);   // to start + 0.6 s
    EXPECT_EQ(a.cycle()[3], "no_ack");   // gone
    auto during = a.run(40);   // start + 0.62 .. 1.42 s
    EXPECT_EQ(during[3], 0);
    for (int i = 0; i < 12; ++i)
        if (i != 3) {
            EXPECT_EQ(during[static_cast<std::size_t>(i)], 40) << i;   // others unaffected
        }
    // Back at 1.5 s as a power-cycled chip (registers at defaults): the driver notices, rewrites its
    // configuration, waits out the settling time, and delivers usable samples again.
    auto after = a.run(50);   // to start + 2.42 s: ≥ 0.8 s of good samples again
    EXPECT_GE(after[3], 40);
    EXPECT_GE(a.chips[3]->counters().config_repairs, 1u);
    EXPECT_GE(a.chips[3]->counters().errors(io::I2cErrorKind::no_ack), 40u);
    EXPECT_EQ(a.chips[4]->counters().errors(io::I2cErrorKind::no_ack), 0u);
}

TEST(HwFaults, StuckSensorIsFlaggedAndRecovers) {
    Rig rig;
    Array a(rig);
    const double start = rig.t;
    emu::SensorFaults f;
    f.stuck_after_s = start + 0.2;
    rig.hw->chip("s07")->set_faults(f);
    a.run(50);   // 0.8 s stuck = 40 identical samples
    EXPECT_GT(a.chips[7]->counters().stuck, 10u);
    EXPECT_EQ(a.cycle()[7], "unusable");
    EXPECT_EQ(a.chips[6]->counters().stuck, 0u);
    rig.hw->chip("s07")->set_faults({});   // the fault ends
    auto after = a.run(25);
    EXPECT_GE(after[7], 24);    // fresh again (the first may repeat the held data)
    EXPECT_EQ(a.cycle()[7], "");
}

TEST(HwFaults, OverflowIsFlaggedAndRecovers) {
    Rig rig;
    Array a(rig);
    const double start = rig.t;
    emu::SensorFaults f;
    f.overflow_after_s = start + 0.2;
    rig.hw->chip("s10")->set_faults(f);
    auto during = a.run(50);
    EXPECT_LE(during[10], 11);   // only the first 0.2 s (+1 period) were good
    EXPECT_GE(a.chips[10]->counters().overflow, 38u);
    EXPECT_EQ(during[9], 50);
    rig.hw->chip("s10")->set_faults({});
    auto after = a.run(25);
    EXPECT_GE(after[10], 24);
}

TEST(HwFaults, RandomNacksAreCountedAndOthersKeepReading) {
    Rig rig;
    Array a(rig);
    emu::SensorFaults f;
    f.nack_probability = 0.3;
    rig.hw->chip("s01")->set_faults(f);
    auto during = a.run(200);
    const auto nacks = a.chips[1]->counters().errors(io::I2cErrorKind::no_ack);
    // Each cycle is 1 or 2 transactions with the chip (2 after an error: config check + data), each
    // NACKing with p = 0.3: expect roughly 60..130 errors; far from 0 and from 200.
    EXPECT_GT(nacks, 40u);
    EXPECT_LT(nacks, 160u);
    EXPECT_GT(during[1], 60);
    for (int i = 0; i < 12; ++i) {
        if (i != 1) {
            EXPECT_EQ(during[static_cast<std::size_t>(i)], 200) << i;
            EXPECT_EQ(a.chips[static_cast<std::size_t>(i)]->counters().errors(io::I2cErrorKind::no_ack), 0u);
        }
    }
    rig.hw->chip("s01")->set_faults({});
    const auto before = a.chips[1]->counters().errors(io::I2cErrorKind::no_ack);
    auto after = a.run(50);
    EXPECT_EQ(a.chips[1]->counters().errors(io::I2cErrorKind::no_ack), before);
    EXPECT_GE(after[1], 49);
}

TEST(HwFaults, WholeBusFailureHitsOnlyThatBus) {
    Rig rig;
    Array a(rig);
    io::HmcConfig c;
    c.variant = io::HmcVariant::hmc5883l;
    c.rate_hz = 75;
    io::Hmc58xx other(rig.buses->bus_for("/dev/i2c-2", std::nullopt).value(), c, rig.clock());
    ASSERT_TRUE(other.init().ok());
    rig.raw(1).set_fault(emu::BusFault{ETIMEDOUT, 1});
    rig.t += 0.1;
    auto r = a.cycle();
    for (const auto& e : r) EXPECT_EQ(e, "timeout");
    auto s = other.read();
    ASSERT_TRUE(s.ok());
    rig.raw(1).set_fault({});
    a.run(10);
    r = a.cycle();
    for (const auto& e : r) EXPECT_EQ(e, "");
}
