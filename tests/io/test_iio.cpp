// The optional IIO sysfs reader against a fake sysfs tree in a temp dir (hardware.md §4 formats).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>

#include "io/iio_magnetometer.hpp"
#include "io/iio_sensor.hpp"

namespace fs = std::filesystem;
using magcal::io::IioMagnetometer;

namespace {

struct FakeSysfs {
    fs::path root;
    FakeSysfs() {
        char tmpl[] = "/tmp/magcal-iio-XXXXXX";
        root = mkdtemp(tmpl);
    }
    ~FakeSysfs() { fs::remove_all(root); }
    void put(const std::string& rel, const std::string& text) {
        fs::create_directories((root / rel).parent_path());
        std::ofstream(root / rel) << text << '\n';
    }
    std::string get(const std::string& rel) {
        std::ifstream in(root / rel);
        std::string s;
        std::getline(in, s);
        return s;
    }
};

}  // namespace

TEST(Iio, ReadsRawTimesSharedScale) {
    FakeSysfs sys;
    sys.put("iio:device0/name", "hmc5843");
    sys.put("iio:device0/in_magn_x_raw", "1300");
    sys.put("iio:device0/in_magn_y_raw", "-650");
    sys.put("iio:device0/in_magn_z_raw", "0");
    sys.put("iio:device0/in_magn_scale", "0.000007692");   // the kernel's 10^7/1300 nano-units
    // hmc5843's scale is 100× below the ABI's Gauss: the quirk table's ×100 gives 1300 counts ≈ 1 G = 100 µT.
    auto m = IioMagnetometer::open(sys.root.string(), "iio:device0");
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(m->name(), "hmc5843");
    auto v = m->read_uT();
    ASSERT_TRUE(v.ok());
    EXPECT_NEAR(v->x(), 1300 * 0.000007692 * 1e4, 1e-9);   // 99.996 µT
    EXPECT_NEAR(v->y(), -650 * 0.000007692 * 1e4, 1e-9);
    EXPECT_DOUBLE_EQ(v->z(), 0.0);
}

TEST(Iio, PerAxisScaleWinsAndDevicesAreFoundByName) {
    FakeSysfs sys;
    sys.put("iio:device0/name", "bmp280");
    sys.put("iio:device3/name", "lsm303dlhc_magn");
    for (const char* a : {"x", "y", "z"}) sys.put(std::string("iio:device3/in_magn_") + a + "_raw", "100");
    sys.put("iio:device3/in_magn_scale", "0.001");
    sys.put("iio:device3/in_magn_z_scale", "0.002");
    auto dev = IioMagnetometer::find_by_name(sys.root.string(), "lsm303dlhc_magn");
    ASSERT_TRUE(dev.ok());
    EXPECT_EQ(dev.value(), "iio:device3");
    auto m = IioMagnetometer::open(sys.root.string(), dev.value());
    auto v = m->read_uT();
    ASSERT_TRUE(v.ok());
    EXPECT_NEAR(v->x(), 10.0, 1e-12);   // 100 × 0.001 G = 0.1 G = 10 µT
    EXPECT_NEAR(v->z(), 20.0, 1e-12);
    EXPECT_EQ(IioMagnetometer::open(sys.root.string(), "iio:device0").error().code, "invalid");   // not a magnetometer
    EXPECT_EQ(IioMagnetometer::find_by_name(sys.root.string(), "hmc5843").error().code, "no_device");
}

TEST(Iio, SamplingFrequencyMustBeOffered) {
    FakeSysfs sys;
    sys.put("iio:device0/name", "hmc5843");
    sys.put("iio:device0/in_magn_x_raw", "1");
    sys.put("iio:device0/sampling_frequency_available", "0.500000 1.0 2.0 5.0 10.0 20.0 50.0");
    sys.put("iio:device0/in_magn_sampling_frequency", "10.0");
    auto m = IioMagnetometer::open(sys.root.string(), "iio:device0");
    ASSERT_TRUE(m.ok());
    EXPECT_TRUE(m->set_sampling_frequency(50).ok());
    EXPECT_EQ(sys.get("iio:device0/in_magn_sampling_frequency"), "50.0");
    EXPECT_EQ(m->set_sampling_frequency(75).error().code, "invalid");
}

TEST(Iio, BadContentIsAnError) {
    FakeSysfs sys;
    sys.put("iio:device0/name", "hmc5843");
    sys.put("iio:device0/in_magn_x_raw", "garbage");
    sys.put("iio:device0/in_magn_scale", "1");
    auto m = IioMagnetometer::open(sys.root.string(), "iio:device0");
    ASSERT_TRUE(m.ok());
    EXPECT_EQ(m->read_uT().error().code, "io");
}

TEST(IioSensor, ReadsMicroteslaWritesTheRateAndSurvivesTheDeviceGoingAway) {
    FakeSysfs sys;
    sys.put("iio:device1/name", "qmc5883l");
    sys.put("iio:device1/in_magn_x_raw", "200");
    sys.put("iio:device1/in_magn_y_raw", "-100");
    sys.put("iio:device1/in_magn_z_raw", "400");
    sys.put("iio:device1/in_magn_scale", "0.001");   // gauss per count (the ABI's unit)
    sys.put("iio:device1/in_magn_sampling_frequency", "200");
    magcal::io::IioSensor s((sys.root / "iio:device1").string(), 50.0);
    ASSERT_TRUE(s.init().ok());
    EXPECT_TRUE(s.rate_written());
    EXPECT_EQ(sys.get("iio:device1/in_magn_sampling_frequency"), "50");
    auto a = s.read();
    ASSERT_TRUE(a.ok()) << a.error().message;
    // 200 × 0.001 G = 0.2 G = 20 µT; −10 µT; 40 µT.
    EXPECT_NEAR(a->field_uT.x(), 20.0, 1e-12);
    EXPECT_NEAR(a->field_uT.y(), -10.0, 1e-12);
    EXPECT_NEAR(a->field_uT.z(), 40.0, 1e-12);
    EXPECT_EQ(a->counts, (std::array<std::int32_t, 3>{200, -100, 400}));
    auto b = s.read();
    ASSERT_TRUE(b.ok());
    EXPECT_TRUE(b->repeated);   // same raw values: repeated (and after 25 of them, stuck)
    EXPECT_EQ(s.check_and_repair().value(), false);

    fs::rename(sys.root / "iio:device1", sys.root / "gone");
    auto gone = s.read();
    ASSERT_FALSE(gone.ok());
    EXPECT_EQ(gone.error().code, "no_device");
    EXPECT_EQ(s.counters().errors(magcal::io::I2cErrorKind::no_device), 1u);
    EXPECT_EQ(s.init().error().code, "no_device");
    fs::rename(sys.root / "gone", sys.root / "iio:device1");
    ASSERT_TRUE(s.init().ok());
    EXPECT_TRUE(s.read().ok());
}

TEST(IioSensor, ADriverWithoutARateFileKeepsItsOwnRate) {
    FakeSysfs sys;
    sys.put("iio:device0/name", "hmc5843");
    for (const char* a : {"x", "y", "z"}) sys.put(std::string("iio:device0/in_magn_") + a + "_raw", "1");
    sys.put("iio:device0/in_magn_scale", "0.001");
    magcal::io::IioSensor s((sys.root / "iio:device0").string(), 10.0);
    ASSERT_TRUE(s.init().ok());
    EXPECT_FALSE(s.rate_written());            // nothing to write to: not an error
    EXPECT_FALSE(fs::exists(sys.root / "iio:device0/in_magn_sampling_frequency"));
    EXPECT_NEAR(s.read().value().field_uT.x(), 0.1, 1e-12);   // 1 × 0.001 G
}
