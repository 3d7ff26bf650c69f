// magcald-stub-feeder's core (emulation/stub_feeder.hpp) on a register memory that behaves as the
// kernel's i2c-stub does: 256 plain bytes per chip address, no side effects, every transfer counted.
#include <gtest/gtest.h>

#include <array>
#include <map>

#include "emulation/stub_feeder.hpp"

namespace magcal::emu {
namespace {

struct StubMemory final : StubRegisters {
    std::map<std::uint8_t, std::array<std::uint8_t, 256>> chips;
    std::vector<std::pair<std::uint8_t, std::size_t>> data_writes;   // (first register, length) of each write
    explicit StubMemory(std::initializer_list<std::uint8_t> addresses) {
        for (auto a : addresses) chips[a] = {};
    }
    bool read(std::uint8_t a, std::uint8_t reg, std::span<std::uint8_t> out) override {
        auto it = chips.find(a);
        if (it == chips.end()) return false;
        for (std::size_t i = 0; i < out.size(); ++i) out[i] = it->second[(reg + i) & 0xff];
        return true;
    }
    bool write(std::uint8_t a, std::uint8_t reg, std::span<const std::uint8_t> bytes) override {
        auto it = chips.find(a);
        if (it == chips.end()) return false;
        for (std::size_t i = 0; i < bytes.size(); ++i) it->second[(reg + i) & 0xff] = bytes[i];
        data_writes.emplace_back(reg, bytes.size());
        return true;
    }
    std::uint8_t& at(std::uint8_t a, std::uint8_t reg) { return chips.at(a)[reg]; }
    std::int16_t be(std::uint8_t a, std::uint8_t reg) { return static_cast<std::int16_t>((at(a, reg) << 8) | at(a, reg + 1)); }
    std::int16_t le(std::uint8_t a, std::uint8_t reg) { return static_cast<std::int16_t>(at(a, reg) | (at(a, reg + 1) << 8)); }
};

// A still, level platform in single.toml's field, with ideal sensors: the counts are known answers.
EmulationConfig still_config(std::vector<EmulatedSensor> sensors) {
    EmulationConfig c;
    c.source = "test.toml";
    c.field_ned_uT = Vec3(16.4, 4.1, 52.9);
    c.phases = {Phase{}};
    EmulatedBus b;
    b.number = 1;
    b.sensors = std::move(sensors);
    c.buses = {b};
    return c;
}

EmulatedSensor sensor(std::string name, std::string chip, std::uint8_t address) {
    EmulatedSensor s;
    s.name = std::move(name);
    s.chip = std::move(chip);
    s.address = address;
    return s;
}

// Power-on images: "H43" and RDY (what the kernel's hmc5843 driver needs before it binds), CRA 0x10,
// CRB 0x20, MR idle on the 5843; the QMC5883L's chip ID 0xFF. A chip already holding its ID is left as
// its user configured it.
TEST(StubFeeder, PowersOnBlankChipsOnly) {
    StubMemory stub{0x1e, 0x0d};
    auto f = StubFeeder::create(still_config({sensor("h", "hmc5843", 0x1e), sensor("q", "qmc5883l", 0x0d)}), stub).value();
    EXPECT_EQ(f->power_on_blank_chips(0.0), 2);
    EXPECT_EQ(stub.at(0x1e, 0x0a), 'H');
    EXPECT_EQ(stub.at(0x1e, 0x0b), '4');
    EXPECT_EQ(stub.at(0x1e, 0x0c), '3');
    EXPECT_EQ(stub.at(0x1e, 0x09) & 0x01, 0x01);
    EXPECT_EQ(stub.at(0x1e, 0x00), 0x10);
    EXPECT_EQ(stub.at(0x1e, 0x01), 0x20);
    EXPECT_EQ(stub.at(0x1e, 0x02), 0x02);
    EXPECT_EQ(stub.at(0x0d, 0x0d), 0xff);
    stub.at(0x1e, 0x01) = 0x40;   // the user's gain
    EXPECT_EQ(f->power_on_blank_chips(1.0), 0);
    EXPECT_EQ(stub.at(0x1e, 0x01), 0x40);
}

// The configuration written into the stub drives the model: continuous at 10 Hz (CRA 0x10, MR 0), gain 1
// gives X = round(16.4·13) = 213, Y = 53, Z = 688 after 2/fDO; each sample is one 7-byte write from 0x03
// (data and status: a reader never sees half of one), RDY and REN set. Gain 2 (970 counts/G) then gives
// 159, 40, 513 once the chip's one old-gain measurement has passed.
TEST(StubFeeder, FollowsTheStubsConfigurationAndWritesWholeSamples) {
    StubMemory stub{0x1e};
    auto f = StubFeeder::create(still_config({sensor("h", "hmc5843", 0x1e)}), stub).value();
    f->power_on_blank_chips(0.0);
    f->tick(0.05);
    EXPECT_EQ(stub.be(0x1e, 0x03), 0) << "idle: the model measures nothing";
    stub.at(0x1e, 0x02) = 0x00;   // the user selects continuous mode
    stub.data_writes.clear();
    for (double t = 0.1; t < 0.28; t += 0.01) f->tick(t);
    EXPECT_EQ(stub.be(0x1e, 0x03), 0) << "first data only 2/fDO after the mode write";
    for (double t = 0.30; t < 0.55; t += 0.01) f->tick(t);
    EXPECT_EQ(stub.be(0x1e, 0x03), 213);
    EXPECT_EQ(stub.be(0x1e, 0x05), 53);
    EXPECT_EQ(stub.be(0x1e, 0x07), 688);
    EXPECT_EQ(stub.at(0x1e, 0x09), 0x05);
    ASSERT_FALSE(stub.data_writes.empty());
    for (const auto& [reg, n] : stub.data_writes) {
        EXPECT_EQ(reg, 0x03);
        EXPECT_EQ(n, 7u);
    }
    EXPECT_EQ(stub.data_writes.size(), f->stats()[0].samples);
    EXPECT_GE(f->stats()[0].samples, 2u);   // 10 Hz from 0.3 s: 0.3, 0.4, 0.5
    EXPECT_LE(f->stats()[0].samples, 3u);

    stub.at(0x1e, 0x01) = 0x40;
    for (double t = 0.55; t < 1.2; t += 0.01) f->tick(t);
    EXPECT_EQ(stub.be(0x1e, 0x03), 159);
    EXPECT_EQ(stub.be(0x1e, 0x05), 40);
    EXPECT_EQ(stub.be(0x1e, 0x07), 513);
    EXPECT_EQ(f->stats()[0].config_changes, 3u);
}

// QMC5883L: little-endian data and status (DRDY) from 0x00 in one write; at ±2 G (12000 counts/G)
// X = round(16.4·120) = 1968, Y = 492, Z = 6348. The soft-reset bit magcald's init leaves in the stub's
// CTRL2 is not replayed into the model (it would reset CTRL1 to standby after every later change).
TEST(StubFeeder, FeedsAQmc5883lAndIgnoresAStaleSoftReset) {
    StubMemory stub{0x0d};
    auto f = StubFeeder::create(still_config({sensor("q", "qmc5883l", 0x0d)}), stub).value();
    f->power_on_blank_chips(0.0);
    stub.at(0x0d, 0x0a) = 0x80;
    stub.at(0x0d, 0x09) = 0x01;   // continuous, 10 Hz, 2 G, OSR 512
    for (double t = 0.0; t < 0.5; t += 0.01) f->tick(t);
    EXPECT_EQ(stub.le(0x0d, 0x00), 1968);
    EXPECT_EQ(stub.le(0x0d, 0x02), 492);
    EXPECT_EQ(stub.le(0x0d, 0x04), 6348);
    EXPECT_EQ(stub.at(0x0d, 0x06) & 0x01, 0x01);
    EXPECT_GE(f->stats()[0].samples, 3u);
}

// The stub has no mux: two chips at one address (behind different channels) cannot both be fed.
TEST(StubFeeder, RefusesTwoChipsAtOneAddress) {
    StubMemory stub{0x1e};
    auto a = sensor("a", "hmc5883l", 0x1e), b = sensor("b", "hmc5883l", 0x1e);
    a.mux = 0x70;
    b.mux = 0x70;
    b.channel = 1;
    auto cfg = still_config({a, b});
    cfg.buses[0].muxes = {0x70};
    auto f = StubFeeder::create(cfg, stub);
    ASSERT_FALSE(f.ok());
    EXPECT_NE(f.error().message.find("one chip per address"), std::string::npos) << f.error().message;
}

// The trajectory repeats: one level turn of 10 s at 36 °/s, so a sample 10 s later is the same sample
// (no noise), and one half a turn later is the field turned by 180° (X and Y negated, Z kept).
TEST(StubFeeder, TheTrajectoryRepeatsEveryCycle) {
    Phase turn;
    turn.kind = Phase::Kind::yaw;
    turn.seconds = 10;
    turn.rate_dps = 36;
    auto cfg = still_config({sensor("h", "hmc5843", 0x1e)});
    cfg.phases = {turn};
    EXPECT_EQ(StubFeeder::cycle_s(cfg), 10.0);
    StubMemory stub{0x1e};
    auto f = StubFeeder::create(cfg, stub).value();
    f->power_on_blank_chips(0.0);
    stub.at(0x1e, 0x02) = 0x00;
    auto counts_at = [&](double t_end, double t_from) {
        for (double t = t_from; t < t_end; t += 0.01) f->tick(t);
        return std::array<int, 3>{stub.be(0x1e, 0x03), stub.be(0x1e, 0x05), stub.be(0x1e, 0x07)};
    };
    const auto first = counts_at(1.0, 0.0);     // the measurement made at 0.9 s (origin 0 + (2 + 7)/10)
    const auto half = counts_at(5.95, 1.0);     // at 5.9 s: half a turn later
    const auto again = counts_at(10.95, 5.95);  // at 10.9 s = 0.9 s of the next cycle
    EXPECT_EQ(again, first);
    EXPECT_NEAR(half[0], -first[0], 1);
    EXPECT_NEAR(half[1], -first[1], 1);
    EXPECT_EQ(half[2], first[2]);

    cfg.phases.push_back(Phase{});   // a last phase without an end: no repetition
    EXPECT_EQ(StubFeeder::cycle_s(cfg), 0.0);
}

}  // namespace
}  // namespace magcal::emu
