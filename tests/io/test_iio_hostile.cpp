// The IIO reader against the files a hostile or broken sysfs tree holds (fake trees in a temp dir):
// the driver quirk table, strict parsing of raw counts and scales, bounded reads that never block.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "io/iio_magnetometer.hpp"
#include "io/iio_sensor.hpp"
#include "io/iio_values.hpp"
#include "io/sysfs_attribute.hpp"

namespace fs = std::filesystem;
using namespace magcal::io;

namespace {

struct Tree {
    fs::path root;
    Tree() {
        char tmpl[] = "/tmp/magcal-iio-hostile-XXXXXX";
        root = mkdtemp(tmpl);
    }
    ~Tree() { fs::remove_all(root); }
    void put(const std::string& rel, const std::string& text) {
        fs::create_directories((root / rel).parent_path());
        std::ofstream(root / rel) << text << '\n';
    }
    std::string path(const std::string& rel) const { return (root / rel).string(); }
    // A device that reads (1300, -650, 0) with the given scale.
    void device(const std::string& name, const std::string& scale) {
        put("iio:device0/name", name);
        put("iio:device0/in_magn_x_raw", "1300");
        put("iio:device0/in_magn_y_raw", "-650");
        put("iio:device0/in_magn_z_raw", "0");
        put("iio:device0/in_magn_scale", scale);
    }
};

}  // namespace

TEST(IioQuirks, TheHmc5843FamilyIsScaledByAHundredAndNothingElse) {
    for (const char* n : {"hmc5843", "hmc5883", "hmc5883l", "hmc5983"}) {
        const IioQuirk* q = find_iio_quirk(n);
        ASSERT_NE(q, nullptr) << n;
        EXPECT_EQ(q->scale_factor, 100.0) << n;
        EXPECT_EQ(q->raw_limit, 4096) << n;   // 12-bit ADC, −4096 its overflow code
        EXPECT_EQ(q->applies_below_gauss_per_count, 1e-4) << n;
    }
    for (const char* n : {"HMC5843", "hmc5843 ", "lsm303dlhc_magn", "ak8975", "qmc5883l", ""}) EXPECT_EQ(find_iio_quirk(n), nullptr) << n;
}

TEST(IioQuirks, TheKernelsHmc5843ScaleGivesTheChipsMicrotesla) {
    // Known answer: Debian 12's hmc5843 driver at the default gain says in_magn_scale 0.000007692 (10^7/1300
    // nano-units); the chip is 1300 counts per gauss. raw × 0.000007692 × 100 G × 100 µT/G must equal
    // raw / 1300 G × 100 µT/G: 1300 counts = 100 µT (99.996 with the kernel's rounding), −650 = −50 µT.
    Tree t;
    t.device("hmc5843", "0.000007692");
    auto m = IioMagnetometer::open(t.root.string(), "iio:device0");
    ASSERT_TRUE(m.ok()) << m.error().message;
    ASSERT_NE(m->quirk(), nullptr);
    auto v = m->read_uT();
    ASSERT_TRUE(v.ok()) << v.error().message;
    EXPECT_NEAR(v->x(), 1300 * 0.000007692 * 100 * 100, 1e-9);
    EXPECT_NEAR(v->x(), 1300.0 / 1300 * 100, 0.01);
    EXPECT_NEAR(v->y(), -650.0 / 1300 * 100, 0.01);
    EXPECT_NE(m->scale_source().find("× 100"), std::string::npos) << m->scale_source();
    // Without the quirk (any other name) the same files read 100× small: 0.99996 µT.
    t.put("iio:device0/name", "other_magn");
    auto plain = IioMagnetometer::open(t.root.string(), "iio:device0");
    EXPECT_NEAR(plain->read_uT()->x(), 0.99996, 1e-9);
}

TEST(IioQuirks, AKernelThatReportsGaussIsTakenAsItIs) {
    // 1/1300 G = 0.000769 G per count: at or above 1e-4 the scale is the ABI's and no ×100 applies.
    Tree t;
    t.device("hmc5883l", "0.000769");
    auto m = IioMagnetometer::open(t.root.string(), "iio:device0");
    EXPECT_NEAR(m->read_uT()->x(), 1300 * 0.000769 * 100, 1e-9);   // 99.97 µT
}

TEST(IioQuirks, AConfiguredScaleReplacesTheKernelsAndItsQuirk) {
    Tree t;
    t.device("hmc5843", "garbage, never read");
    auto m = IioMagnetometer::open(t.root.string(), "iio:device0", 0.07692);   // µT per count
    ASSERT_TRUE(m.ok());
    auto v = m->read_uT();
    ASSERT_TRUE(v.ok()) << v.error().message;
    EXPECT_NEAR(v->x(), 1300 * 0.07692, 1e-9);   // 99.996 µT
    EXPECT_NE(m->scale_source().find("configured"), std::string::npos);
    EXPECT_EQ(IioMagnetometer::open(t.root.string(), "iio:device0", 0.0).error().code, "invalid");
    EXPECT_EQ(IioMagnetometer::open(t.root.string(), "iio:device0", 1e308).error().code, "invalid");
    // Through the sensor, and its log note says where the scale came from.
    IioSensor s(t.path("iio:device0"), 10, 25, 0.07692);
    ASSERT_TRUE(s.init().ok());
    EXPECT_NE(s.init_note().find("iio_scale 0.07692"), std::string::npos) << s.init_note();
    EXPECT_NEAR(s.read()->field_uT.y(), -650 * 0.07692, 1e-9);
}

TEST(IioValues, RawCountsAreDecimalIntegersWithinTheChipsRange) {
    EXPECT_EQ(parse_iio_raw("123", 4096, "f").value(), 123);
    EXPECT_EQ(parse_iio_raw("-4096", 4096, "f").value(), -4096);
    EXPECT_EQ(parse_iio_raw("0", 4096, "f").value(), 0);
    EXPECT_EQ(parse_iio_raw("8388607", kDefaultIioRawLimit, "f").value(), 8388607);   // rm3100's 24-bit maximum
    for (const char* bad : {"nan", "inf", "-inf", "1e300", "0x1p8", "0x10", "1.5", "+5", "", "-", "12 34", "١٢", "2147483648",
                            "99999999999", "-2147483649"}) {
        auto r = parse_iio_raw(bad, kDefaultIioRawLimit, "/x/in_magn_x_raw");
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_EQ(r.error().code, "io");
        EXPECT_NE(r.error().message.find("/x/in_magn_x_raw"), std::string::npos) << r.error().message;
    }
    auto far = parse_iio_raw("4097", 4096, "/x/in_magn_y_raw");
    ASSERT_FALSE(far.ok());
    EXPECT_NE(far.error().message.find("4097"), std::string::npos) << far.error().message;
}

TEST(IioValues, ScalesArePositiveDecimalNumbers) {
    EXPECT_DOUBLE_EQ(parse_iio_scale("0.000007692", "f").value(), 0.000007692);
    EXPECT_DOUBLE_EQ(parse_iio_scale("1.000000", "f").value(), 1.0);
    EXPECT_DOUBLE_EQ(parse_iio_scale("2", "f").value(), 2.0);
    for (const char* bad : {"0", "0.000000000", "-0.001", "1e308", "1e-3", "nan", "inf", "0x1p8", ".5", "1.", "", "1,5", " 1"}) {
        auto r = parse_iio_scale(bad, "/x/in_magn_scale");
        ASSERT_FALSE(r.ok()) << bad;
        EXPECT_NE(r.error().message.find("/x/in_magn_scale"), std::string::npos) << r.error().message;
    }
}

TEST(IioValues, BadFilesFaultTheReadNamingTheFileAndTheValue) {
    // Known answer: each of these made the old reader return NaN, 1e299 µT or an int32 cast of NaN.
    struct Case {
        const char* file;
        const char* value;
    };
    for (const Case c : {Case{"in_magn_x_raw", "nan"}, Case{"in_magn_x_raw", "inf"}, Case{"in_magn_y_raw", "1e300"},
                         Case{"in_magn_z_raw", "0x1p8"}, Case{"in_magn_scale", "0"}, Case{"in_magn_scale", "-0.001"},
                         Case{"in_magn_scale", "1e308"}, Case{"in_magn_scale", "100000000"}}) {
        Tree t;
        t.device("hmc5843", "0.000007692");
        t.put(std::string("iio:device0/") + c.file, c.value);
        IioSensor s(t.path("iio:device0"), 10);
        ASSERT_TRUE(s.init().ok());
        auto r = s.read();
        ASSERT_FALSE(r.ok()) << c.file << " = " << c.value << " read as " << (r.ok() ? r->field_uT.x() : 0);
        EXPECT_EQ(r.error().code, "io");
        EXPECT_NE(r.error().message.find(c.file), std::string::npos) << r.error().message;
        EXPECT_NE(r.error().message.find(c.value), std::string::npos) << r.error().message;
    }
}

TEST(SysfsAttribute, AFifoIsRefusedWithoutBlocking) {
    Tree t;
    t.device("hmc5843", "0.000007692");
    const std::string fifo = t.path("iio:device0/in_magn_x_raw");
    fs::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
    std::atomic<bool> done{false};
    magcal::Result<std::string> r = std::string();
    std::thread reader([&] {
        r = read_sysfs_attribute(fifo);
        done = true;
    });
    for (int i = 0; i < 200 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (!done) {   // blocked in open(): release it so the test fails instead of hanging
        const int w = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        if (w >= 0) ::close(w);
    }
    reader.join();
    ASSERT_TRUE(done);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("FIFO"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(fifo), std::string::npos) << r.error().message;
}

TEST(SysfsAttribute, ReadsAreBoundedToOnePage) {
    Tree t;
    fs::create_directories(t.root / "d");
    // A 3 GB sparse `name` (truncate): refused after 4097 bytes, not read whole.
    const std::string huge = t.path("d/name");
    { std::ofstream(huge) << "hmc5843"; }
    ASSERT_EQ(::truncate(huge.c_str(), 3LL << 30), 0);
    const auto t0 = std::chrono::steady_clock::now();
    auto r = read_sysfs_attribute(huge);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("longer than 4096"), std::string::npos) << r.error().message;
    // Exactly one page is an attribute; one byte more is not.
    t.put("d/page", std::string(4095, 'a'));   // + '\n' = 4096
    EXPECT_EQ(read_sysfs_attribute(t.path("d/page")).value().size(), 4095u);
    t.put("d/more", std::string(4096, 'a'));
    EXPECT_FALSE(read_sysfs_attribute(t.path("d/more")).ok());
    // A symlink to /dev/zero (endless): refused, whether as the link or, followed, as a character device.
    fs::create_symlink("/dev/zero", t.root / "d/zero");
    auto z = read_sysfs_attribute(t.path("d/zero"));
    ASSERT_FALSE(z.ok());
    EXPECT_NE(z.error().message.find("symbolic link"), std::string::npos) << z.error().message;
    auto dev = read_sysfs_attribute("/dev/zero");
    ASSERT_FALSE(dev.ok());
    EXPECT_NE(dev.error().message.find("character device"), std::string::npos) << dev.error().message;
    EXPECT_EQ(read_sysfs_attribute(t.path("d/absent")).error().code, "no_device");
}

TEST(SysfsAttribute, TheDeviceDirectoryMayBeASymlinkAsInRealSysfs) {
    // /sys/bus/iio/devices/iio:device0 -> ../../devices/.../iio:device0: the directory link is followed.
    Tree t;
    t.device("hmc5843", "0.000007692");
    fs::create_directories(t.root / "bus");
    fs::create_directory_symlink(t.root / "iio:device0", t.root / "bus/iio:device0");
    IioSensor s(t.path("bus/iio:device0"), 10);
    ASSERT_TRUE(s.init().ok());
    auto r = s.read();
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_NEAR(r->field_uT.x(), 99.996, 1e-9);
}
