// LinuxI2cBus on an SMBus-only adapter (tests/data/emulation/smbus.toml, bus.adapter = "smbus": the
// preload answers I2C_FUNCS as the kernel's i2c-stub does and refuses I2C_RDWR), through libi2c and the
// real ioctl path. This executable interposes ioctl() itself (found before the preload library, which it
// calls next) to record the transfers the bus issues: a sample must be ONE I2C block read, never pieces.
#include <gtest/gtest.h>
#include <dlfcn.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "emulation/platform.hpp"
#include "preload_emulation.hpp"
#include "io/bus_registry.hpp"
#include "io/hmc58xx.hpp"
#include "io/linux_i2c_bus.hpp"
#include "io/qmc5883l.hpp"

using namespace magcal;

namespace {

struct Call {
    unsigned long request;
    std::uint8_t read_write = 0, command = 0;
    std::uint32_t size = 0;
    std::uint8_t length = 0;   // I2C block transfers: block[0]
};
std::mutex g_calls_mutex;
std::vector<Call> g_calls;

std::vector<Call> take_calls() {
    std::lock_guard lock(g_calls_mutex);
    return std::exchange(g_calls, {});
}

}  // namespace

// Every ioctl of this process (libi2c's included) passes here first, then goes to the preload's.
extern "C" int ioctl(int fd, unsigned long request, ...) {
    va_list ap;
    va_start(ap, request);
    void* arg = va_arg(ap, void*);
    va_end(ap);
    using ioctl_fn = int (*)(int, unsigned long, ...);
    static const auto next = reinterpret_cast<ioctl_fn>(dlsym(RTLD_NEXT, "ioctl"));
    if (request == I2C_SMBUS || request == I2C_RDWR) {
        Call c{request};
        if (request == I2C_SMBUS && arg) {
            const auto* d = static_cast<const i2c_smbus_ioctl_data*>(arg);
            c.read_write = d->read_write;
            c.command = d->command;
            c.size = d->size;
            if (d->data && (d->size == I2C_SMBUS_I2C_BLOCK_DATA || d->size == I2C_SMBUS_I2C_BLOCK_BROKEN)) c.length = d->data->block[0];
        }
        std::lock_guard lock(g_calls_mutex);
        g_calls.push_back(c);
    }
    return next(fd, request, arg);
}

namespace {

using Emulation = test::PreloadEmulation;

std::array<std::int32_t, 3> expected_counts(const Emulation& e, std::size_t sensor, double counts_per_uT) {
    const Vec3 v = e.platform->raw_field_uT(sensor, 0.1, 0) * counts_per_uT;
    return {static_cast<std::int32_t>(std::lround(v.x())), static_cast<std::int32_t>(std::lround(v.y())),
            static_cast<std::int32_t>(std::lround(v.z()))};
}

}  // namespace

// Known answers: I2C_FUNCS lacks I2C_FUNC_I2C and I2C_RDWR gives EOPNOTSUPP (as on i2c-stub); the bus opens
// anyway and reads through SMBus.
TEST(Smbus, AdapterWithoutI2cOpensOnTheSmbusPath) {
    Emulation e;
    ASSERT_TRUE(e.platform);
    auto bus = io::LinuxI2cBus::open("/dev/i2c-2");
    ASSERT_TRUE(bus.ok()) << bus.error().message;
    EXPECT_TRUE(bus.value()->smbus_only());
    EXPECT_EQ(bus.value()->functionality() & I2C_FUNC_I2C, 0ul);
    EXPECT_NE(bus.value()->functionality() & I2C_FUNC_SMBUS_READ_I2C_BLOCK, 0ul);
    std::uint8_t b = 0;
    i2c_msg m{0x0d, I2C_M_RD, 1, &b};
    i2c_rdwr_ioctl_data d{&m, 1};
    errno = 0;
    EXPECT_EQ(::ioctl(bus.value()->fd(), I2C_RDWR, &d), -1);
    EXPECT_EQ(errno, EOPNOTSUPP);
    // The QMC5883L's chip ID register 0x0d reads 0xff: a one-byte register read.
    const std::uint8_t reg = 0x0d;
    std::uint8_t id = 0;
    EXPECT_FALSE(bus.value()->write_read(0x0d, std::span(&reg, 1), std::span(&id, 1)));
    EXPECT_EQ(id, 0xff);
    // A transfer SMBus cannot express is refused as invalid, not sent in pieces.
    const std::uint8_t two[2] = {0x00, 0x01};
    std::uint8_t out[2];
    EXPECT_EQ(bus.value()->write_read(0x0d, two, out).kind, io::I2cErrorKind::invalid);
}

// Known answers: exact counts of the still, noise-free chips (smbus.toml), the HMC5843 behind mux 0x70
// channel 3 and the QMC5883L on the bus; each sample is one I2C block read (6 bytes from 0x03 for the
// HMC5843, 9 from 0x00 for the QMC5883L: data, status and TOUT), the mux select one send-byte, and no I2C_RDWR.
TEST(Smbus, HmcBehindAMuxAndQmcReadExactlyOneBlockPerSample) {
    Emulation e;
    ASSERT_TRUE(e.platform);
    io::BusRegistry buses;   // LinuxI2cBus on the emulated /dev/i2c-2
    auto hbus = buses.bus_for("/dev/i2c-2", io::MuxChannel{0x70, 3});
    auto qbus = buses.bus_for("/dev/i2c-2", std::nullopt);
    ASSERT_TRUE(hbus.ok()) << hbus.error().message;
    ASSERT_TRUE(qbus.ok()) << qbus.error().message;
    io::HmcConfig hc;
    hc.rate_hz = 50;
    hc.stuck_threshold = 1 << 30;   // noise-free: identical samples are expected
    io::QmcConfig qc;
    qc.rate_hz = 50;
    qc.stuck_threshold = 1 << 30;
    io::Hmc58xx hmc(hbus.value(), hc);
    io::Qmc5883l qmc(qbus.value(), qc);
    ASSERT_TRUE(hmc.init().ok());
    ASSERT_TRUE(qmc.init().ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(120));
    // The first read after init() also reads the configuration back (3 bytes from 0x00) to confirm it took.
    ASSERT_TRUE(hmc.read().ok());
    ASSERT_TRUE(qmc.read().ok());

    const auto want_h = expected_counts(e, 0, 13.0);    // 1300 counts/G at gain 1
    const auto want_q = expected_counts(e, 1, 120.0);   // 12000 counts/G at ±2 G
    for (int i = 0; i < 5; ++i) {
        take_calls();
        auto h = hmc.read();
        auto hcalls = take_calls();
        auto q = qmc.read();
        auto qcalls = take_calls();
        ASSERT_TRUE(h.ok()) << h.error().message;
        ASSERT_TRUE(q.ok()) << q.error().message;
        EXPECT_EQ(h->counts, want_h);
        EXPECT_EQ(q->counts, want_q);
        EXPECT_TRUE(h->usable());
        EXPECT_TRUE(q->usable());

        auto block_reads = [](const std::vector<Call>& calls, std::uint8_t reg, std::uint8_t len) {
            int n = 0;
            for (const Call& c : calls) {
                EXPECT_EQ(c.request, static_cast<unsigned long>(I2C_SMBUS)) << "an I2C_RDWR on an SMBus-only adapter";
                if (c.size == I2C_SMBUS_I2C_BLOCK_DATA && c.read_write == I2C_SMBUS_READ && c.command == reg && c.length == len) ++n;
            }
            return n;
        };
        // HMC: [mux select (send byte 0x08)] + one 6-byte block read from 0x03; nothing else reads data.
        EXPECT_EQ(block_reads(hcalls, 0x03, 6), 1);
        int hmc_reads = 0;
        for (const Call& c : hcalls) hmc_reads += c.read_write == I2C_SMBUS_READ;
        EXPECT_EQ(hmc_reads, 1) << "the sample was not read as one block";
        for (const Call& c : hcalls) {
            if (c.read_write == I2C_SMBUS_WRITE) {
                EXPECT_EQ(c.size, static_cast<std::uint32_t>(I2C_SMBUS_BYTE)) << "only the mux select writes";
            }
        }
        EXPECT_EQ(block_reads(qcalls, 0x00, 9), 1);
        int qmc_reads = 0;
        for (const Call& c : qcalls) qmc_reads += c.read_write == I2C_SMBUS_READ;
        EXPECT_EQ(qmc_reads, 1) << "the sample was not read as one block";
        std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    EXPECT_EQ(hmc.counters().errors(io::I2cErrorKind::invalid), 0u);
    EXPECT_EQ(qmc.counters().errors(io::I2cErrorKind::invalid), 0u);
}
