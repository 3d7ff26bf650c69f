// Config parsing: good files give the expected structs; every kind of error names file:line: key and
// says what is expected (the known answers are the exact message texts).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <regex>
#include <fstream>

#include <sys/stat.h>
#include <sys/sysmacros.h>

#include "core/config.hpp"
#include "toml_reader.hpp"
#include "emulation/emulation_config.hpp"
#include "temp_dir.hpp"

using magcald::ConfigLoad;
using magcald::load_config;
using magcald::parse_config;
using magcald::test::TempDir;

namespace {

const char* kGlobal = R"(# magcald.conf
[location]
lat = 51.08
lon = -114.13
alt_m = 1100
[magnetic_model]
name = "wmm2025"
[dbus]
bus = "session"
[daemon]
state_dir = "/var/lib/magcald"
log_level = "debug"
control_group = "magcal"
[calibration]
auto_accept = true
timeout_s = 120
)";

std::string sensor_text(const std::string& name, int channel, int mux = 0x70, const std::string& extra = "") {
    return "name = \"" + name + "\"\n" + "device = \"/dev/i2c-1\"\n" + "mux = { address = " + std::to_string(mux) +
           ", channel = " + std::to_string(channel) + " }\n" + "chip = \"hmc5843\"\naddress = 0x1e\ngain = 1\nrate_hz = 50\n" + extra;
}

ConfigLoad one_sensor(const std::string& text, const std::string& global = kGlobal) {
    return parse_config(global, "magcald.conf", {{"sensors.d/s03.conf", text}});
}

std::vector<std::string> messages(const ConfigLoad& c) {
    std::vector<std::string> out;
    for (const auto& m : c.errors) out.push_back(m.to_string());
    return out;
}

bool has(const ConfigLoad& c, const std::string& msg) {
    auto m = messages(c);
    return std::find(m.begin(), m.end(), msg) != m.end();
}

std::string all(const ConfigLoad& c) { return c.summary(); }

}  // namespace

TEST(Config, GoodFilesGiveTheValues) {
    TempDir d;
    d.write("magcald.conf", kGlobal);
    for (int i = 0; i < 12; ++i) {
        char name[8];
        std::snprintf(name, sizeof name, "s%02d", i);
        d.write(std::string("sensors.d/") + name + ".conf", sensor_text(name, i % 6, i < 6 ? 0x70 : 0x71));
    }
    d.write("sensors.d/README", "not a sensor file: ignored");
    ConfigLoad c = load_config(d.path());
    ASSERT_TRUE(c.ok()) << all(c);
    ASSERT_EQ(c.config.sensors.size(), 12u);
    EXPECT_EQ(c.config.sensors[0].name, "s00");
    EXPECT_EQ(c.config.sensors[11].name, "s11");
    EXPECT_EQ(c.config.sensors[7].mux->address, 0x71);
    EXPECT_EQ(c.config.sensors[7].mux->channel, 1);
    EXPECT_EQ(c.config.sensors[7].source, "sensors.d/s07.conf");
    EXPECT_DOUBLE_EQ(c.config.sensors[0].rate_hz, 50.0);
    ASSERT_TRUE(c.config.location.has_value());
    EXPECT_DOUBLE_EQ(c.config.location->lat_deg, 51.08);
    EXPECT_DOUBLE_EQ(c.config.location->alt_m, 1100);
    EXPECT_EQ(c.config.dbus.bus, "session");
    EXPECT_EQ(c.config.daemon.log_level, "debug");
    EXPECT_TRUE(c.config.calibration.auto_accept);
    EXPECT_DOUBLE_EQ(c.config.calibration.timeout_s, 120);
    EXPECT_EQ(c.config.sensors[3].location(), "/dev/i2c-1 mux 0x70 ch 3 addr 0x1e");
    EXPECT_TRUE(magcald::check_config(d.path()).empty());
}

TEST(Config, ShippedExamplesAreValid) {
    // config/ in the source tree is what users copy: it must pass --check-config.
    auto msgs = magcald::check_config(std::filesystem::path(MAGCAL_SOURCE_DIR) / "config");
    std::string joined;
    for (auto& m : msgs) joined += m + "\n";
    EXPECT_TRUE(msgs.empty()) << joined;
    ConfigLoad c = load_config(std::filesystem::path(MAGCAL_SOURCE_DIR) / "config");
    EXPECT_EQ(c.config.sensors.size(), 12u);
}

TEST(Config, RateNotOfTheChip) {
    auto c = one_sensor("name = \"s03\"\ndevice = \"/dev/i2c-1\"\nmux = { address = 0x70, channel = 3 }\n"
                        "chip = \"hmc5843\"\naddress = 0x1e\ngain = 1\nrate_hz = 100\n");
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:7: rate_hz: expected one of 0.5, 1, 2, 5, 10, 20, 50 (got 100)")) << all(c);
    // The same rate is valid for nobody; 75 is an HMC5883L rate.
    auto l = one_sensor("device = \"/dev/i2c-1\"\nchip = \"hmc5883l\"\nrate_hz = 75\n");
    EXPECT_TRUE(l.ok()) << all(l);
}

TEST(Config, QmcKeysAreRangeAndOversamplingNotGain) {
    auto q = one_sensor("device = \"/dev/i2c-1\"\nmux = { address = 0x70, channel = 3 }\nchip = \"qmc5883l\"\n"
                        "range_gauss = 8\noversampling = 128\nrate_hz = 200\n");
    ASSERT_TRUE(q.ok()) << all(q);
    const auto& s = q.config.sensors.at(0);
    EXPECT_EQ(s.chip, "qmc5883l");
    EXPECT_EQ(s.address, 0x0d);   // the chip's own address when none is given
    EXPECT_EQ(s.range_gauss, 8);
    EXPECT_EQ(s.oversampling, 128);
    EXPECT_EQ(s.rate_hz, 200.0);
    auto d = one_sensor("device = \"/dev/i2c-1\"\nchip = \"qmc5883l\"\n");
    ASSERT_TRUE(d.ok()) << all(d);
    EXPECT_EQ(d.config.sensors.at(0).range_gauss, 2);     // power-on defaults: 2 G, OSR 512, 10 Hz
    EXPECT_EQ(d.config.sensors.at(0).oversampling, 512);
    EXPECT_EQ(d.config.sensors.at(0).rate_hz, 10.0);
    auto bad = one_sensor("device = \"/dev/i2c-1\"\nchip = \"qmc5883l\"\nrange_gauss = 4\noversampling = 100\ngain = 1\nrate_hz = 75\n");
    EXPECT_TRUE(has(bad, "sensors.d/s03.conf:3: range_gauss: expected 2 or 8 for the qmc5883l (got 4)")) << all(bad);
    EXPECT_TRUE(has(bad, "sensors.d/s03.conf:4: oversampling: expected 512, 256, 128 or 64 for the qmc5883l (got 100)")) << all(bad);
    EXPECT_TRUE(has(bad, "sensors.d/s03.conf:5: gain: the qmc5883l has no gain setting; it has range_gauss")) << all(bad);
    EXPECT_TRUE(has(bad, "sensors.d/s03.conf:6: rate_hz: expected one of 10, 50, 100, 200 (got 75)")) << all(bad);
    auto h = one_sensor("device = \"/dev/i2c-1\"\nchip = \"hmc5843\"\nrange_gauss = 2\n");
    EXPECT_TRUE(has(h, "sensors.d/s03.conf:3: range_gauss: the hmc5843 has no range_gauss setting; it has gain")) << all(h);
    auto u = one_sensor("device = \"/dev/i2c-1\"\nchip = \"qmc5983\"\n");
    EXPECT_TRUE(has(u, "sensors.d/s03.conf:2: chip: expected one of hmc5843, hmc5883l, hmc5983, qmc5883l (got \"qmc5983\")")) << all(u);
}

TEST(Config, ExtraExamplesAreValid) {
    // config/examples/: the QMC5883L and IIO sensor files users copy into sensors.d.
    for (const char* f : {"gy271-qmc5883l.conf", "iio-magnetometer.conf"}) {
        std::string why;
        auto text = magcald::read_text(std::filesystem::path(MAGCAL_SOURCE_DIR) / "config/examples" / f, why);
        ASSERT_TRUE(text) << why;
        auto c = parse_config(kGlobal, "magcald.conf", {{std::string("sensors.d/") + f, *text}});
        EXPECT_TRUE(c.ok()) << f << ": " << all(c);
    }
}

TEST(Config, IioBackendTakesTheDeviceDirectory) {
    auto c = one_sensor("backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device2\"\nrate_hz = 15\n");
    ASSERT_TRUE(c.ok()) << all(c);
    const auto& s = c.config.sensors.at(0);
    EXPECT_EQ(s.backend, magcald::SensorBackend::iio);
    EXPECT_EQ(s.iio_device, "/sys/bus/iio/devices/iio:device2");
    EXPECT_EQ(s.location(), "iio /sys/bus/iio/devices/iio:device2");
    EXPECT_EQ(s.rate_hz, 15.0);
    auto i2c = one_sensor(sensor_text("s03", 3));
    EXPECT_EQ(i2c.config.sensors.at(0).backend, magcald::SensorBackend::i2c);   // the default
    auto missing = one_sensor("backend = \"iio\"\n");
    EXPECT_TRUE(has(missing, "sensors.d/s03.conf:1: iio_device: missing; expected the IIO device directory, such as "
                             "\"/sys/bus/iio/devices/iio:device0\"")) << all(missing);
    auto mixed = one_sensor("backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device0\"\ndevice = \"/dev/i2c-1\"\ngain = 2\n");
    EXPECT_TRUE(has(mixed, "sensors.d/s03.conf:3: device: not used with backend = \"iio\" (the kernel's driver configures the chip); "
                           "remove it or use backend = \"i2c\"")) << all(mixed);
    EXPECT_TRUE(has(mixed, "sensors.d/s03.conf:4: gain: not used with backend = \"iio\" (the kernel's driver configures the chip); "
                           "remove it or use backend = \"i2c\"")) << all(mixed);
    auto rel = one_sensor("backend = \"iio\"\niio_device = \"iio:device0\"\n");
    EXPECT_TRUE(has(rel, "sensors.d/s03.conf:2: iio_device: expected an absolute directory path such as "
                         "\"/sys/bus/iio/devices/iio:device0\" (got \"iio:device0\")")) << all(rel);
    auto stray = one_sensor(sensor_text("s03", 3, 0x70, "iio_device = \"/sys/bus/iio/devices/iio:device0\"\n"));
    EXPECT_TRUE(has(stray, "sensors.d/s03.conf:8: iio_device: only with backend = \"iio\" (this sensor is read over I2C: "
                           "backend = \"i2c\", the default)")) << all(stray);
    auto bad = one_sensor("backend = \"spi\"\n");
    EXPECT_TRUE(has(bad, "sensors.d/s03.conf:1: backend: expected one of i2c, iio (got \"spi\")")) << all(bad);
    auto twice = parse_config(kGlobal, "magcald.conf",
                              {{"sensors.d/a.conf", "backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device0\"\n"},
                               {"sensors.d/b.conf", "backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device0\"\n"}});
    EXPECT_FALSE(twice.ok());   // one device directory, one sensor
}

TEST(Config, UnknownKeyIsAnError) {
    auto c = one_sensor(sensor_text("s03", 3, 0x70, "rate = 5\n"));
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:8: rate: unknown key; expected one of name, backend, device, mux, chip, address, gain, "
                       "range_gauss, oversampling, rate_hz, mounting, mounting_rpy_deg, enabled, always_on")) << all(c);
    auto g = one_sensor(sensor_text("s03", 3), std::string(kGlobal) + "colour = \"blue\"\n");
    EXPECT_TRUE(has(g, "magcald.conf:17: calibration.colour: unknown key; expected one of auto_accept, timeout_s, min_samples, "
                       "min_coverage, min_spacing_deg, max_samples, outlier_sigma, history, apply_alignment, learn")) << all(g);
    auto t = one_sensor(sensor_text("s03", 3), std::string("[sensor]\nx = 1\n") + kGlobal);
    EXPECT_TRUE(has(t, "magcald.conf:1: sensor: unknown key; expected one of location, field, magnetic_model, dbus, daemon, "
                       "calibration, acquisition")) << all(t);
}

TEST(Config, WrongTypesSayWhatIsExpected) {
    auto c = one_sensor("device = 1\ngain = \"high\"\nenabled = \"yes\"\nmux = 3\n");
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:1: device: expected the root bus device path, such as \"/dev/i2c-1\" (got an integer)")) << all(c);
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:2: gain: expected an integer from 0 to 7 (got a string)")) << all(c);
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:3: enabled: expected true or false (got a string)")) << all(c);
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:4: mux: expected a table { address = 0x70, channel = 0 } (got an integer)")) << all(c);
}

TEST(Config, OutOfRangeValues) {
    auto c = one_sensor("device = \"/dev/i2c-1\"\nmux = { address = 0x69, channel = 8 }\ngain = 9\naddress = 0x80\n");
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:2: mux.address: expected an integer from 0x70 to 0x77 (got 0x69)")) << all(c);
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:2: mux.channel: expected an integer from 0 to 7 (got 8)")) << all(c);
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:3: gain: expected an integer from 0 to 7 (got 9)")) << all(c);
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:4: address: expected an integer from 0x03 to 0x77 (got 0x80)")) << all(c);
    auto g = one_sensor(sensor_text("s03", 3), "[location]\nlat = 91\nlon = 0\n[calibration]\ntimeout_s = -1\n");
    EXPECT_TRUE(has(g, "magcald.conf:2: location.lat: expected a number from -90 to 90 (got 91)")) << all(g);
    EXPECT_TRUE(has(g, "magcald.conf:5: calibration.timeout_s: expected seconds from 1 to 86400 (got -1)")) << all(g);
    auto e = one_sensor(sensor_text("s03", 3), "[daemon]\nlog_level = \"loud\"\n[dbus]\nbus = \"mine\"\n");
    EXPECT_TRUE(has(e, "magcald.conf:2: daemon.log_level: expected one of trace, debug, info, warn, error, critical, off (got \"loud\")")) << all(e);
    EXPECT_TRUE(has(e, "magcald.conf:4: dbus.bus: expected \"system\", \"session\" or a D-Bus address such as \"unix:path=/run/bus\" (got \"mine\")")) << all(e);
}

// [calibration] learn: the three words, with the file and line of a wrong one; "suggest" when absent.
TEST(Config, LearnIsOffSuggestOrApply) {
    auto d = one_sensor(sensor_text("s03", 3));
    ASSERT_TRUE(d.ok()) << all(d);
    EXPECT_EQ(d.config.calibration.learn, "suggest");
    auto a = one_sensor(sensor_text("s03", 3), "[calibration]\nlearn = \"apply\"\n");
    ASSERT_TRUE(a.ok()) << all(a);
    EXPECT_EQ(a.config.calibration.learn, "apply");
    auto e = one_sensor(sensor_text("s03", 3), "[calibration]\n\nlearn = \"always\"\n");
    EXPECT_TRUE(has(e, "magcald.conf:3: calibration.learn: expected one of off, suggest, apply (got \"always\")")) << all(e);
}

TEST(Config, MissingRequiredKeys) {
    auto c = one_sensor("name = \"s03\"\n");
    EXPECT_TRUE(has(c, "sensors.d/s03.conf:1: device: missing; expected the root bus device path, such as \"/dev/i2c-1\"")) << all(c);
    auto m = one_sensor("device = \"/dev/i2c-1\"\nmux = { channel = 2 }\n");
    EXPECT_TRUE(has(m, "sensors.d/s03.conf:2: mux.address: missing; expected the TCA9548A address, 0x70 to 0x77")) << all(m);
    // A sensor file without name takes its file name.
    auto n = one_sensor("device = \"/dev/i2c-1\"\n");
    ASSERT_TRUE(n.ok()) << all(n);
    EXPECT_EQ(n.config.sensors[0].name, "s03");
}

TEST(Config, MountingMustBeARotation) {
    auto c = one_sensor("device = \"/dev/i2c-1\"\nmounting = [[1,0,0],[0,1,0],[0,0,2]]\n");
    ASSERT_EQ(c.errors.size(), 1u) << all(c);
    EXPECT_EQ(c.errors[0].file, "sensors.d/s03.conf");
    EXPECT_EQ(c.errors[0].line, 2);
    EXPECT_EQ(c.errors[0].key, "mounting");
    EXPECT_NE(c.errors[0].text.find("expected a rotation matrix"), std::string::npos);
    auto rows = one_sensor("device = \"/dev/i2c-1\"\nmounting = [[1,0,0],[0,1,0]]\n");
    EXPECT_TRUE(has(rows, "sensors.d/s03.conf:2: mounting: expected a 3x3 rotation matrix [[..],[..],[..]] (got 2 rows)")) << all(rows);
    auto both = one_sensor("device = \"/dev/i2c-1\"\nmounting = [[1,0,0],[0,1,0],[0,0,1]]\nmounting_rpy_deg = [0,0,90]\n");
    EXPECT_TRUE(has(both, "sensors.d/s03.conf:3: mounting_rpy_deg: give either mounting or mounting_rpy_deg, not both")) << all(both);
    // yaw 90°: sensor x -> platform y (ZYX convention), the known answer [[0,-1,0],[1,0,0],[0,0,1]].
    auto rpy = one_sensor("device = \"/dev/i2c-1\"\nmounting_rpy_deg = [0, 0, 90]\n");
    ASSERT_TRUE(rpy.ok()) << all(rpy);
    magcal::Mat3 expect;
    expect << 0, -1, 0, 1, 0, 0, 0, 0, 1;
    EXPECT_TRUE(rpy.config.sensors[0].mounting.isApprox(expect, 1e-12));
}

TEST(Config, SyntaxErrorsGiveTheLine) {
    auto c = one_sensor("device = \"/dev/i2c-1\"\nmounting = [[1,0,0],[0,1,0]\nenabled = true\n");
    ASSERT_FALSE(c.ok());
    EXPECT_EQ(c.errors[0].file, "sensors.d/s03.conf");
    EXPECT_GE(c.errors[0].line, 2);
    EXPECT_NE(c.errors[0].text.find("syntax error"), std::string::npos) << all(c);
    auto bin = one_sensor(std::string("device\0\x01\xff", 9));
    EXPECT_TRUE(has(bin, "sensors.d/s03.conf: not a text file (contains NUL bytes); expected TOML")) << all(bin);
    auto huge = one_sensor(std::string(2 << 20, '#'));
    ASSERT_EQ(huge.errors.size(), 1u);
    EXPECT_NE(huge.errors[0].text.find("file too large"), std::string::npos);
}

TEST(Config, TwoSensorsAtOneAddress) {
    auto c = parse_config(kGlobal, "magcald.conf",
                          {{"sensors.d/s03.conf", sensor_text("s03", 3)}, {"sensors.d/s04.conf", sensor_text("s04", 3)}});
    EXPECT_TRUE(has(c, "sensors.d/s04.conf:5: address: /dev/i2c-1 mux 0x70 ch 3 addr 0x1e is already used by s03 "
                       "(sensors.d/s03.conf); expected each sensor at its own bus/mux/channel/address")) << all(c);
    auto same_name = parse_config(kGlobal, "magcald.conf",
                                  {{"sensors.d/a.conf", sensor_text("s03", 3)}, {"sensors.d/b.conf", sensor_text("s03", 4)}});
    EXPECT_TRUE(has(same_name, "sensors.d/b.conf:1: name: \"s03\" is already the name of the sensor in sensors.d/a.conf; "
                               "expected a unique name")) << all(same_name);
    // A chip on the root segment collides with a muxed chip of the same address.
    auto direct = parse_config(kGlobal, "magcald.conf",
                               {{"sensors.d/s03.conf", sensor_text("s03", 3)},
                                {"sensors.d/d.conf", "name = \"d\"\ndevice = \"/dev/i2c-1\"\n"}});
    ASSERT_EQ(direct.errors.size(), 1u) << all(direct);
    EXPECT_EQ(direct.errors[0].file, "sensors.d/d.conf");
    EXPECT_EQ(direct.errors[0].key, "address");
    // Different buses do not collide.
    auto other_bus = parse_config(kGlobal, "magcald.conf",
                                  {{"sensors.d/s03.conf", sensor_text("s03", 3)},
                                   {"sensors.d/d.conf", "name = \"d\"\ndevice = \"/dev/i2c-2\"\n"}});
    EXPECT_TRUE(other_bus.ok()) << all(other_bus);
}

TEST(Config, MissingFilesAndDirectories) {
    TempDir d;
    auto none = load_config(d.path());
    auto msgs = messages(none);
    // No magcald.conf is no error (built-in defaults); no sensors.d is.
    ASSERT_EQ(msgs.size(), 1u) << all(none);
    EXPECT_TRUE(none.global_missing);
    EXPECT_EQ(msgs[0].rfind("sensors.d: missing directory", 0), 0u) << msgs[0];
    d.write("magcald.conf", kGlobal);
    std::filesystem::create_directories(d / "sensors.d");
    auto empty = load_config(d.path());
    EXPECT_TRUE(has(empty, "sensors.d: no sensor files; expected one *.conf file per sensor")) << all(empty);
}

TEST(Config, FieldNormInsteadOfLocation) {
    auto c = one_sensor(sensor_text("s03", 3), "[field]\nnorm_uT = 56.0\n");
    ASSERT_TRUE(c.ok()) << all(c);
    EXPECT_FALSE(c.config.location.has_value());
    EXPECT_DOUBLE_EQ(*c.config.field_norm_uT, 56.0);
    auto bad = one_sensor(sensor_text("s03", 3), "[field]\nnorm_uT = 0\n");
    EXPECT_TRUE(has(bad, "magcald.conf:2: field.norm_uT: expected the local field magnitude in µT, from 1 to 200 (got 0)")) << all(bad);
}

TEST(Config, DiffNamesWhatChanged) {
    auto a = parse_config(kGlobal, "magcald.conf", {{"sensors.d/s00.conf", sensor_text("s00", 0)}, {"sensors.d/s01.conf", sensor_text("s01", 1)}});
    // s01 changes its rate; s02 is new.
    auto b = parse_config(kGlobal, "magcald.conf",
                     {{"sensors.d/s00.conf", sensor_text("s00", 0)},
                      {"sensors.d/s01.conf", "name = \"s01\"\ndevice = \"/dev/i2c-1\"\nmux = { address = 0x70, channel = 1 }\nrate_hz = 20\n"},
                      {"sensors.d/s02.conf", sensor_text("s02", 2)}});
    ASSERT_TRUE(a.ok() && b.ok()) << all(a) << all(b);
    auto d = magcald::diff(a.config, b.config);
    EXPECT_EQ(d.added, std::vector<std::string>{"s02"});
    EXPECT_EQ(d.changed, std::vector<std::string>{"s01"});
    EXPECT_TRUE(d.removed.empty());
    EXPECT_FALSE(d.globals_changed);
    auto back = magcald::diff(b.config, a.config);
    EXPECT_EQ(back.removed, std::vector<std::string>{"s02"});
    EXPECT_TRUE(magcald::diff(a.config, a.config).empty());
}

TEST(Config, ShippedSensorsMatchThePaperPlatformEmulation) {
    // config/sensors.d describes the hardware of config/emulation/paper-platform.toml: same names, bus
    // positions and mountings (the known answer is the emulation file itself).
    const auto dir = std::filesystem::path(MAGCAL_SOURCE_DIR) / "config";
    ConfigLoad c = load_config(dir);
    ASSERT_TRUE(c.ok()) << all(c);
    auto emu = magcal::emu::parse_emulation(magcald::test::read_file(dir / "emulation/paper-platform.toml"), "paper-platform.toml");
    ASSERT_TRUE(emu) << emu.error().message;
    ASSERT_EQ(emu->buses.size(), 1u);
    const auto& es = emu->buses[0].sensors;
    ASSERT_EQ(es.size(), c.config.sensors.size());
    for (std::size_t i = 0; i < es.size(); ++i) {
        const magcald::SensorConfig* s = c.config.find(es[i].name);
        ASSERT_NE(s, nullptr) << es[i].name;
        EXPECT_EQ(s->device, "/dev/i2c-" + std::to_string(emu->buses[0].number));
        ASSERT_TRUE(s->mux && es[i].mux);
        EXPECT_EQ(s->mux->address, *es[i].mux) << s->name;
        EXPECT_EQ(s->mux->channel, es[i].channel) << s->name;
        EXPECT_EQ(s->address, es[i].address) << s->name;
        EXPECT_EQ(s->chip, es[i].chip) << s->name;
        EXPECT_TRUE(s->mounting.isApprox(es[i].mounting, 1e-12)) << s->name;
    }
}

TEST(Config, CheckConfigFindsAMissingMagneticModel) {
    TempDir d;
    d.write("magcald.conf", "[location]\nlat = 51\nlon = -114\n[magnetic_model]\nname = \"nosuchmodel\"\n");
    d.write("sensors.d/s00.conf", sensor_text("s00", 0));
    auto msgs = magcald::check_config(d.path());
    ASSERT_EQ(msgs.size(), 1u);
    EXPECT_EQ(msgs[0].rfind("magcald.conf: magnetic_model: the model \"nosuchmodel\" for [location] is not available", 0), 0u) << msgs[0];
    EXPECT_TRUE(load_config(d.path()).ok());   // the daemon itself still starts (without Hm and declination)
}

TEST(Config, IioScaleIsMicroteslaPerCountWithinPhysicalBounds) {
    // Known answers: 0.07692 µT per count (HMC5843 at 1300 counts/G) is taken; 0, −1, 1e308, a string and
    // the key on an I2C sensor are file:line:key errors.
    const auto has_prefix = [](const ConfigLoad& l, const std::string& prefix) {
        for (const std::string& m : messages(l))
            if (m.rfind(prefix, 0) == 0) return true;
        return false;
    };
    auto c = one_sensor("backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device2\"\niio_scale = 0.07692\n");
    ASSERT_TRUE(c.ok()) << all(c);
    EXPECT_EQ(c.config.sensors.at(0).iio_scale, 0.07692);
    auto unset = one_sensor("backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device2\"\n");
    EXPECT_FALSE(unset.config.sensors.at(0).iio_scale.has_value());
    for (const char* v : {"0", "-1", "1e308", "0.00001", "\"0.07\"", "nan", "inf"}) {
        auto bad = one_sensor(std::string("backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device2\"\niio_scale = ") + v + "\n");
        EXPECT_FALSE(bad.ok()) << v;
        EXPECT_TRUE(has_prefix(bad, "sensors.d/s03.conf:3: iio_scale: expected µT per count from 0.0001 to 1000")) << v << ": " << all(bad);
    }
    auto stray = one_sensor(sensor_text("s03", 3, 0x70, "iio_scale = 0.07\n"));
    EXPECT_TRUE(has(stray, "sensors.d/s03.conf:8: iio_scale: only with backend = \"iio\" (this sensor is read over I2C: "
                           "backend = \"i2c\", the default)")) << all(stray);
    // A changed iio_scale is a changed sensor for a reload.
    auto other = one_sensor("backend = \"iio\"\niio_device = \"/sys/bus/iio/devices/iio:device2\"\niio_scale = 0.1\n");
    EXPECT_EQ(magcald::diff(c.config, other.config).changed, (std::vector<std::string>{"s03"}));
}

namespace {

// The global tables and their keys as the parser itself lists them in its "unknown key" message.
std::vector<std::string> accepted_keys(const std::string& table) {
    const std::string probe = table.empty() ? "zz_probe = 1\n" : "[" + table + "]\nzz_probe = 1\n";
    ConfigLoad c = parse_config(probe, "magcald.conf", {{"sensors.d/s03.conf", sensor_text("s03", 3)}});
    for (const std::string& m : messages(c)) {
        auto at = m.find("unknown key; expected one of ");
        if (at == std::string::npos) continue;
        std::vector<std::string> keys;
        std::stringstream list(m.substr(at + 29));
        for (std::string k; std::getline(list, k, ',');) {
            while (!k.empty() && k.front() == ' ') k.erase(0, 1);
            keys.push_back(k);
        }
        return keys;
    }
    return {};
}

std::string read_file(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

const std::filesystem::path kShippedDefaults = std::filesystem::path(MAGCAL_SOURCE_DIR) / "config/etc/magcald.conf";

// The shipped file with its default lines ("#key = value", "#[table]": no space after '#') uncommented.
std::string uncommented_defaults() {
    std::stringstream in(read_file(kShippedDefaults)), out;
    const std::regex default_line(R"(^#(\[[a-z_]+\]|[a-z_]+ = .*)$)");
    for (std::string line; std::getline(in, line);) out << (std::regex_match(line, default_line) ? line.substr(1) : line) << '\n';
    return out.str();
}

}  // namespace

// Known answer: the built-in defaults (a default-constructed Config). The package's /etc/magcald/magcald.conf
// shows every key commented out with its default; uncommented, it must load to exactly those values, and
// every key the parser accepts must appear in it, so the file cannot drift from the code.
TEST(Config, ShippedCommentedDefaultsAreTheBuiltInDefaults) {
    const magcald::Config def;
    // As shipped (all commented) it loads to the defaults; uncommented, too.
    for (const std::string& text : {read_file(kShippedDefaults), uncommented_defaults()}) {
        ConfigLoad c = parse_config(text, "magcald.conf", {{"sensors.d/s03.conf", sensor_text("s03", 3)}});
        ASSERT_TRUE(c.ok()) << all(c) << text;
        const magcald::Config& got = c.config;
        EXPECT_FALSE(got.location.has_value());
        EXPECT_FALSE(got.field_norm_uT.has_value());
        EXPECT_EQ(got.magnetic_model.name, def.magnetic_model.name);
        EXPECT_EQ(got.magnetic_model.path, def.magnetic_model.path);
        EXPECT_EQ(got.dbus.bus, def.dbus.bus);
        EXPECT_EQ(got.daemon.state_dir, def.daemon.state_dir);
        EXPECT_EQ(got.daemon.log_level, def.daemon.log_level);
        EXPECT_EQ(got.daemon.control_group, def.daemon.control_group);
        const auto &a = got.calibration, &b = def.calibration;
        EXPECT_EQ(a.auto_accept, b.auto_accept);
        EXPECT_EQ(a.timeout_s, b.timeout_s);
        EXPECT_EQ(a.min_samples, b.min_samples);
        EXPECT_EQ(a.min_coverage, b.min_coverage);
        EXPECT_EQ(a.min_spacing_deg, b.min_spacing_deg);
        EXPECT_EQ(a.max_samples, b.max_samples);
        EXPECT_EQ(a.outlier_sigma, b.outlier_sigma);
        EXPECT_EQ(a.history, b.history);
        EXPECT_EQ(a.apply_alignment, b.apply_alignment);
        EXPECT_EQ(a.learn, b.learn);
        EXPECT_TRUE(got.acquisition == def.acquisition);
    }
    // Every table and key the parser accepts is in the file (a default line, or an example for the keys
    // without a default: [location], [field], magnetic_model.path).
    const std::string text = read_file(kShippedDefaults);
    std::vector<std::string> tables = accepted_keys("");
    ASSERT_EQ(tables.size(), 7u);
    for (const std::string& t : tables) {
        EXPECT_TRUE(std::regex_search(text, std::regex("(^|\n)# ?\\[" + t + "\\]"))) << "no [" << t << "] in the defaults file";
        std::vector<std::string> keys = accepted_keys(t);
        EXPECT_FALSE(keys.empty()) << t;
        for (const std::string& k : keys)
            EXPECT_TRUE(std::regex_search(text, std::regex("(^|\n)# ?" + k + " = "))) << t << "." << k << " is not in the defaults file";
    }
}

// The example the package puts in /etc/magcald/sensors.d is ignored there (not *.conf) and, copied to
// s00.conf as it says, is a valid sensor.
TEST(Config, ShippedSensorExampleIsIgnoredUntilCopied) {
    const std::string example = read_file(std::filesystem::path(MAGCAL_SOURCE_DIR) / "config/etc/sensors.d/00-example.conf.example");
    ASSERT_FALSE(example.empty());
    TempDir d;
    d.write("sensors.d/00-example.conf.example", example);
    EXPECT_TRUE(has(load_config(d.path()), "sensors.d: no sensor files; expected one *.conf file per sensor"));
    d.write("sensors.d/s00.conf", example);
    ConfigLoad c = load_config(d.path());
    ASSERT_TRUE(c.ok()) << all(c);
    ASSERT_EQ(c.config.sensors.size(), 1u);
    EXPECT_EQ(c.config.sensors[0].name, "s00");
    EXPECT_EQ(c.config.sensors[0].location(), "/dev/i2c-1 addr 0x1e");
}

// Known answer: no magcald.conf = the built-in defaults, not an error (the package once failed to start
// without one). $STATE_DIRECTORY (systemd's StateDirectory=) is the state directory unless the file sets one.
TEST(Config, NoGlobalFileRunsOnDefaultsAndStateDirectoryComesFromSystemd) {
    TempDir d;
    d.write("sensors.d/s03.conf", sensor_text("s03", 3));
    ConfigLoad c = load_config(d.path(), nullptr);
    ASSERT_TRUE(c.ok()) << all(c);
    EXPECT_TRUE(c.global_missing);
    EXPECT_EQ(c.config.daemon.state_dir, "/var/lib/magcald");
    EXPECT_EQ(c.config.dbus.bus, "system");
    EXPECT_EQ(load_config(d.path(), "/run/x/state").config.daemon.state_dir, "/run/x/state");
    EXPECT_EQ(load_config(d.path(), "/var/lib/magcald2:/var/lib/other").config.daemon.state_dir, "/var/lib/magcald2");
    EXPECT_EQ(load_config(d.path(), "relative").config.daemon.state_dir, "/var/lib/magcald");
    d.write("magcald.conf", "[daemon]\nstate_dir = \"/srv/magcald\"\n");
    ConfigLoad set = load_config(d.path(), "/run/x/state");
    ASSERT_TRUE(set.ok()) << all(set);
    EXPECT_FALSE(set.global_missing);
    EXPECT_EQ(set.config.daemon.state_dir, "/srv/magcald");   // the administrator's file wins
}

// Known answer: /dev/i2c-1, /dev/i2c/1, /dev//i2c-1 and /dev/./i2c-1 are one bus; two sensors that spell it
// differently are refused at the second one's device line, naming the first's file and line.
TEST(Config, OneBusTwoSpellingsIsRefused) {
    EXPECT_EQ(magcald::bus_path_key("/dev/i2c/1"), "/dev/i2c-1");
    EXPECT_EQ(magcald::bus_path_key("/dev//i2c-1"), "/dev/i2c-1");
    EXPECT_EQ(magcald::bus_path_key("/dev/./i2c-1"), "/dev/i2c-1");
    EXPECT_EQ(magcald::bus_path_key("/dev/i2c-10"), "/dev/i2c-10");
    EXPECT_EQ(magcald::bus_path_key("/dev/i2c/by-name"), "/dev/i2c/by-name");
    auto on = [](const std::string& name, const std::string& device, int channel) {
        std::string t = sensor_text(name, channel);
        return t.replace(t.find("/dev/i2c-1"), 10, device);
    };
    for (const std::string alias : {"/dev/i2c/1", "/dev//i2c-1", "/dev/./i2c-1"}) {
        ConfigLoad c = parse_config(kGlobal, "magcald.conf",
                                    {{"sensors.d/s00.conf", on("s00", "/dev/i2c-1", 0)}, {"sensors.d/s01.conf", on("s01", alias, 0)}});
        EXPECT_TRUE(has(c, "sensors.d/s01.conf:2: device: \"" + alias +
                               "\" is the same bus as \"/dev/i2c-1\" of s00 (sensors.d/s00.conf:2); expected one spelling per bus "
                               "(write \"/dev/i2c-1\" in both)"))
            << all(c);
    }
    // One spelling, or another bus: fine.
    EXPECT_TRUE(parse_config(kGlobal, "magcald.conf",
                             {{"sensors.d/s00.conf", on("s00", "/dev/i2c-1", 0)}, {"sensors.d/s01.conf", on("s01", "/dev/i2c-1", 1)}})
                    .ok());
    EXPECT_TRUE(parse_config(kGlobal, "magcald.conf",
                             {{"sensors.d/s00.conf", on("s00", "/dev/i2c-1", 0)}, {"sensors.d/s01.conf", on("s01", "/dev/i2c-11", 0)}})
                    .ok());
}

// Known answer: two nodes of one character device (same st_rdev, 89:7 = i2c-7) are one bus whatever their names.
TEST(Config, OneBusTwoNodesIsRefused) {
    TempDir d;
    const std::string a = (d / "bus-a").string(), b = (d / "bus-b").string(), c = (d / "bus-c").string();
    if (::mknod(a.c_str(), S_IFCHR | 0600, makedev(89, 7)) != 0 || ::mknod(b.c_str(), S_IFCHR | 0600, makedev(89, 7)) != 0 ||
        ::mknod(c.c_str(), S_IFCHR | 0600, makedev(89, 8)) != 0)
        GTEST_SKIP() << "mknod needs CAP_MKNOD";
    auto on = [](const std::string& name, const std::string& device) {
        std::string t = sensor_text(name, 0);
        return t.replace(t.find("/dev/i2c-1"), 10, device);
    };
    ConfigLoad same = parse_config(kGlobal, "magcald.conf", {{"sensors.d/s00.conf", on("s00", a)}, {"sensors.d/s01.conf", on("s01", b)}});
    EXPECT_TRUE(has(same, "sensors.d/s01.conf:2: device: \"" + b + "\" is the same bus as \"" + a +
                              "\" of s00 (sensors.d/s00.conf:2); expected one spelling per bus (write \"" + a + "\" in both)"))
        << all(same);
    EXPECT_TRUE(parse_config(kGlobal, "magcald.conf", {{"sensors.d/s00.conf", on("s00", a)}, {"sensors.d/s01.conf", on("s01", c)}}).ok());
}
