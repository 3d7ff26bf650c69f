// Error kinds: errno mapping, LinuxI2cBus opening failures, every kind through the driver and recovery.
#include <fcntl.h>
#include <gtest/gtest.h>

#include <cerrno>

#include "io/emu_rig.hpp"
#include "io/hmc58xx.hpp"
#include "io/linux_i2c_bus.hpp"

using namespace magcal;
using magcal::rig::Rig;

TEST(I2cErrors, ErrnoMapsToKind) {
    using K = io::I2cErrorKind;
    EXPECT_EQ(io::error_kind_from_errno(ENXIO), K::no_ack);
    EXPECT_EQ(io::error_kind_from_errno(EREMOTEIO), K::no_ack);   // bcm2835 / designware NACK
    EXPECT_EQ(io::error_kind_from_errno(ETIMEDOUT), K::timeout);
    EXPECT_EQ(io::error_kind_from_errno(EAGAIN), K::arbitration);
    EXPECT_EQ(io::error_kind_from_errno(EBUSY), K::busy);
    EXPECT_EQ(io::error_kind_from_errno(EIO), K::io);
    EXPECT_EQ(io::error_kind_from_errno(EPROTO), K::io);
    EXPECT_EQ(io::error_kind_from_errno(ENOENT), K::no_device);
    EXPECT_EQ(io::error_kind_from_errno(EACCES), K::permission);
    EXPECT_EQ(io::error_kind_from_errno(EOPNOTSUPP), K::invalid);
    EXPECT_EQ(io::error_kind_from_errno(0), K::none);
    EXPECT_STREQ(io::to_string(K::no_ack), "no_ack");
    EXPECT_STREQ(io::to_string(K::arbitration), "arbitration");
    EXPECT_EQ(io::describe(io::I2cError{K::no_ack, ENXIO, 0x70}).rfind("no_ack at mux 0x70 (ENXIO", 0), 0u);
}

TEST(I2cErrors, LinuxBusOpenFailuresKeepTheirKind) {
    auto missing = io::LinuxI2cBus::open("/nonexistent/i2c-9");
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, "no_device");
    auto not_i2c = io::LinuxI2cBus::open("/dev/null");   // opens, but I2C_FUNCS gives ENOTTY
    ASSERT_FALSE(not_i2c.ok());
    EXPECT_EQ(not_i2c.error().code, "invalid");
}

// Every adapter error kind reaches the driver's counters by kind, and the sensor recovers when the
// fault ends.
TEST(I2cErrors, EveryKindIsCountedAndRecovered) {
    struct Case {
        int err;
        io::I2cErrorKind kind;
    } cases[] = {{ETIMEDOUT, io::I2cErrorKind::timeout}, {EAGAIN, io::I2cErrorKind::arbitration},
                 {EBUSY, io::I2cErrorKind::busy},        {EIO, io::I2cErrorKind::io},
                 {EREMOTEIO, io::I2cErrorKind::no_ack},  {ENXIO, io::I2cErrorKind::no_ack}};
    for (const auto& c : cases) {
        Rig rig;
        io::HmcConfig hc;
        hc.rate_hz = 50;
        io::Hmc58xx chip(rig.sensor_bus(2), hc, rig.clock());
        ASSERT_TRUE(chip.init().ok());
        rig.t += 0.1;
        ASSERT_TRUE(chip.read().ok());
        rig.raw().set_fault(emu::BusFault{c.err, 1});
        auto bad = chip.read();
        ASSERT_FALSE(bad.ok());
        EXPECT_EQ(bad.error().code, io::to_string(c.kind)) << c.err;
        rig.raw().set_fault({});
        rig.t += 0.02;
        auto good = chip.read();
        ASSERT_TRUE(good.ok()) << good.error().message;
        EXPECT_TRUE(good->usable());
        EXPECT_EQ(chip.counters().errors(c.kind), 1u);
    }
}

TEST(I2cErrors, NackErrnoOfThePiAdapterIsNoAck) {
    Rig rig;
    rig.raw().set_nack_errno(EREMOTEIO);
    io::Hmc58xx nobody(rig.buses->bus_for("/dev/i2c-1", std::nullopt).value(), io::HmcConfig{}, rig.clock());
    auto s = nobody.identify();
    EXPECT_EQ(s.error().code, "no_ack");
    EXPECT_EQ(nobody.counters().errors(io::I2cErrorKind::no_ack), 1u);
}
