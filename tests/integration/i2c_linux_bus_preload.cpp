// LinuxI2cBus + the mux layer + the HMC driver through the real Linux code path (open, ioctl
// I2C_FUNCS/I2C_RDWR) with the emulated hardware of the LD_PRELOAD library. Run by ctest with
// LD_PRELOAD, MAGCALD_EMULATION and a fresh MAGCALD_EMULATION_STATE (i2c_tools.cmake).
//   Paper.*  : config/emulation/paper-platform.toml, all twelve sensors
//   Faults.* : tests/data/emulation/faults.toml (still, noise-free: exact counts; one fault per sensor)
#include <gtest/gtest.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <fstream>
#include <sstream>
#include <thread>

#include "emulation/platform.hpp"
#include "preload_emulation.hpp"
#include "io/bus_registry.hpp"
#include "io/chips.hpp"
#include "io/hmc58xx.hpp"
#include "io/linux_i2c_bus.hpp"

using namespace magcal;

namespace {

using Emulation = test::PreloadEmulation;

io::HmcConfig cfg5843() {
    io::HmcConfig c;
    c.rate_hz = 50;
    return c;
}

struct Sensor {
    std::string name;
    std::size_t index;
    std::unique_ptr<io::Hmc58xx> chip;
};

std::vector<Sensor> open_sensors(const emu::EmulationConfig& cfg, io::BusRegistry& buses) {
    std::vector<Sensor> out;
    std::size_t index = 0;
    for (const auto& b : cfg.buses)
        for (const auto& s : b.sensors) {
            std::optional<io::MuxChannel> mux;
            if (s.mux) mux = io::MuxChannel{*s.mux, s.channel};
            auto bus = buses.bus_for("/dev/i2c-" + std::to_string(b.number), mux);
            EXPECT_TRUE(bus.ok()) << bus.error().message;
            io::HmcConfig c = cfg5843();
            c.variant = static_cast<io::HmcVariant>(io::find_chip(s.chip)->variant);
            if (c.variant != io::HmcVariant::hmc5843) c.rate_hz = 75;
            // A noise-free emulated sensor repeats itself exactly: only noisy ones can be checked for "stuck".
            if (s.noise_uT == 0.0) c.stuck_threshold = 1 << 30;
            out.push_back(Sensor{s.name, index++, std::make_unique<io::Hmc58xx>(bus.value(), c)});
        }
    return out;
}

}  // namespace

TEST(Paper, LinuxI2cBusReadsAllTwelveSensors) {
    Emulation e;
    ASSERT_TRUE(e.platform);
    auto direct = io::LinuxI2cBus::open("/dev/i2c-1");
    ASSERT_TRUE(direct.ok()) << direct.error().message;
    EXPECT_NE(direct.value()->functionality() & 1ul, 0ul);   // I2C_FUNC_I2C
    io::BusRegistry buses;   // LinuxI2cBus on the (emulated) /dev/i2c-1
    auto sensors = open_sensors(e.cfg, buses);
    ASSERT_EQ(sensors.size(), 12u);
    for (auto& s : sensors) ASSERT_TRUE(s.chip->init().ok()) << s.name;
    std::this_thread::sleep_for(std::chrono::milliseconds(120));
    // Three cycles. Known answer: each reading within 4 µT of what the platform says that sensor
    // measures now (sweep at 60°/s: ≤ 30 ms old ≈ 1.7 µT; noise 0.39 µT; quantisation 0.04 µT).
    for (int cycle = 0; cycle < 3; ++cycle) {
        for (auto& s : sensors) {
            auto r = s.chip->read();
            const double t = e.t();
            ASSERT_TRUE(r.ok()) << s.name << ": " << r.error().message;
            EXPECT_TRUE(r->usable()) << s.name;
            const Vec3 truth = e.platform->raw_field_uT(s.index, t, 0) - e.platform->noise_uT(s.index, 0);
            EXPECT_LT((r->field_uT - truth).norm(), 4.0) << s.name << " cycle " << cycle;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (auto& s : sensors) EXPECT_EQ(s.chip->counters().errors(io::I2cErrorKind::no_ack), 0u) << s.name;
}

TEST(Paper, SelfTestThroughTheKernelInterface) {
    Emulation e;
    ASSERT_TRUE(e.platform);
    io::BusRegistry buses;
    auto sensors = open_sensors(e.cfg, buses);
    ASSERT_TRUE(sensors[6].chip->init().ok());
    auto r = sensors[6].chip->self_test();   // real sleeps: 3.5 + 2.5 periods at 50 Hz
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->positive_counts, (std::array<std::int16_t, 3>{715, 715, 715}));
    EXPECT_TRUE(r->pass);
}

TEST(Faults, ExactCountsAndEveryFaultByKind) {
    Emulation e;
    ASSERT_TRUE(e.platform);
    io::BusRegistry buses;
    auto sensors = open_sensors(e.cfg, buses);
    ASSERT_EQ(sensors.size(), 9u);
    for (auto& s : sensors) ASSERT_TRUE(s.chip->init().ok()) << s.name;
    std::this_thread::sleep_for(std::chrono::milliseconds(120));

    // Known answer on the healthy, noise-free, still sensors: counts = round((h + b)·13).
    for (std::size_t i = 0; i < 4; ++i) {
        auto r = sensors[i].chip->read();
        ASSERT_TRUE(r.ok());
        const Vec3 v = e.platform->raw_field_uT(i, 0.1, 0) * 13.0;
        EXPECT_EQ(r->counts, (std::array<std::int32_t, 3>{static_cast<std::int32_t>(std::lround(v.x())),
                                                          static_cast<std::int32_t>(std::lround(v.y())),
                                                          static_cast<std::int32_t>(std::lround(v.z()))}))
            << sensors[i].name;
    }

    // 3.2 s of 50 Hz cycles in real time; the faults are in platform time (faults.toml).
    struct Tally {
        int usable = 0, no_ack = 0, stuck = 0, overflow = 0, other = 0;
        int no_ack_before_1s = 0, usable_after_2_3s = 0, no_ack_in_window = 0;
    };
    std::vector<Tally> tally(sensors.size());
    while (e.t() < 3.2) {
        for (std::size_t i = 0; i < sensors.size(); ++i) {
            auto r = sensors[i].chip->read();
            const double t = e.t();
            Tally& k = tally[i];
            if (!r.ok()) {
                (r.error().code == "no_ack" ? k.no_ack : k.other)++;
                if (r.error().code == "no_ack" && t < 0.95) ++k.no_ack_before_1s;
                if (r.error().code == "no_ack" && t > 1.05 && t < 1.95) ++k.no_ack_in_window;
                continue;
            }
            k.usable += r->usable();
            k.stuck += r->stuck;
            k.overflow += r->overflow;
            if (r->usable() && t > 2.3) ++k.usable_after_2_3s;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    for (std::size_t i = 0; i < sensors.size(); ++i) {
        const Tally& k = tally[i];
        std::printf("%s usable %d no_ack %d stuck %d overflow %d other %d\n", sensors[i].name.c_str(), k.usable, k.no_ack,
                    k.stuck, k.overflow, k.other);
        EXPECT_EQ(k.other, 0) << sensors[i].name;
    }
    for (std::size_t i : {0u, 1u, 2u, 3u, 8u}) {   // healthy ones keep reading, without a single error
        EXPECT_EQ(tally[i].no_ack, 0) << sensors[i].name;
        EXPECT_GT(tally[i].usable, 100) << sensors[i].name;
    }
    EXPECT_GT(tally[4].no_ack, 10);      // s04: random NACKs (p = 0.3) ...
    EXPECT_GT(tally[4].usable, 40);      // ... between good samples
    EXPECT_EQ(tally[5].no_ack_before_1s, 0);   // s05: answers, goes away at 1 s, comes back at 2 s
    EXPECT_GT(tally[5].no_ack_in_window, 10);
    EXPECT_GT(tally[5].usable_after_2_3s, 10);
    EXPECT_GE(sensors[5].chip->counters().config_repairs, 1u);   // it came back power-cycled
    EXPECT_GT(tally[6].stuck, 10);       // s06: stuck from 0.5 s
    EXPECT_GT(tally[7].overflow, 10);    // s07: overflow from 0.5 s
    EXPECT_EQ(sensors[7].chip->counters().overflow, static_cast<std::uint64_t>(tally[7].overflow));
}

TEST(Faults, PlainReadWriteAndSmbusThroughLibi2c) {
    Emulation e;
    ASSERT_TRUE(e.platform);
    auto bus = io::LinuxI2cBus::open("/dev/i2c-3");   // d00 directly on bus 3
    ASSERT_TRUE(bus.ok()) << bus.error().message;
    EXPECT_FALSE(bus.value()->set_timeout_ms(100));
    EXPECT_FALSE(bus.value()->set_retries(2));
    std::uint8_t id = 0;
    EXPECT_FALSE(bus.value()->smbus_read_byte_data(0x1e, 0x0b, id));
    EXPECT_EQ(id, '4');
    auto missing = io::LinuxI2cBus::open("/dev/i2c-9");   // not in the emulation file
    EXPECT_EQ(missing.error().code, "no_device");
    std::uint8_t b = 0;
    auto nack = bus.value()->smbus_read_byte_data(0x2a, 0x00, b);
    EXPECT_EQ(nack.kind, io::I2cErrorKind::no_ack);
    // The kernel's limits on I2C_RDWR (hardware.md §3.2): at most 42 messages, then EINVAL; an
    // ioctl i2c-dev does not know: ENOTTY.
    std::vector<i2c_msg> msgs(43, i2c_msg{0x1e, I2C_M_RD, 1, &b});
    i2c_rdwr_ioctl_data too_many{msgs.data(), 43};
    errno = 0;
    EXPECT_EQ(::ioctl(bus.value()->fd(), I2C_RDWR, &too_many), -1);
    EXPECT_EQ(errno, EINVAL);
    i2c_rdwr_ioctl_data ok{msgs.data(), 42};
    EXPECT_EQ(::ioctl(bus.value()->fd(), I2C_RDWR, &ok), 42);   // d00 answers 42 one-byte reads
    EXPECT_EQ(::ioctl(bus.value()->fd(), 0x5401 /* TCGETS */, &b), -1);
    EXPECT_EQ(errno, ENOTTY);
}
