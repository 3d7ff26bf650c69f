// [[platform.event]] (distortion steps and local disturbances), [platform.load] and
// [platform.temperature]: parsed strictly, and the platform's raw field follows them exactly.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "emulation/emulation_config.hpp"
#include "emulation/platform.hpp"

namespace magcal::emu {
namespace {

const Vec3 kEventField(16.5, 4.0, 52.9);   // level, still, ideal sensors: raw = field + the changes

std::string events_temp_path(const std::string& name) {
    return ::testing::TempDir() + "/emu-events-" + std::to_string(::getpid()) + "-" + name;
}

void events_write_file(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
}

Platform events_platform_of(const std::string& toml) {
    auto c = parse_emulation(toml, "ev.toml");
    EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().message);
    return Platform(c.value());
}

const char* kEventSensors = R"(
[[bus]]
number = 1
[[bus.sensor]]
name = "a"
address = 0x1e
[[bus.sensor]]
name = "b"
address = 0x1f
)";

// Known answers: a step of b at 10 s stays; a disturbance [20, 32) of the other sensor comes and goes.
TEST(PlatformEvents, BiasStepAndLocalDisturbance) {
    const Platform p = events_platform_of(std::string(R"(
[platform]
[[platform.event]]
at_s = 10
sensor = "a"
b_uT = [10, 0, 0]
[[platform.event]]
at_s = 20
until_s = 32
sensor = "b"
b_uT = [0, 25, 0]
)") + kEventSensors);
    ASSERT_EQ(p.config().events.size(), 2u);
    EXPECT_EQ(p.config().events[1].sensor, 1u);
    EXPECT_EQ(p.raw_field_uT(0, 9.99, 0), kEventField);
    EXPECT_EQ(p.raw_field_uT(0, 10.0, 0), kEventField + Vec3(10, 0, 0));
    EXPECT_EQ(p.raw_field_uT(0, 1e5, 0), kEventField + Vec3(10, 0, 0));
    EXPECT_EQ(p.raw_field_uT(1, 19.99, 0), kEventField);
    EXPECT_EQ(p.raw_field_uT(1, 20.0, 0), kEventField + Vec3(0, 25, 0));
    EXPECT_EQ(p.raw_field_uT(1, 31.99, 0), kEventField + Vec3(0, 25, 0));
    EXPECT_EQ(p.raw_field_uT(1, 32.0, 0), kEventField);   // 12 s later the previous distortion is back
    EXPECT_EQ(p.raw_field_uT(0, 25.0, 0), kEventField + Vec3(10, 0, 0));   // the other sensor untouched
}

// Known answers: A = diag(2, 1, 0.5) from 5 s doubles x and halves z; a disturbance over a step gives
// the step back when it ends (not the original), and a later step inside the window waits for its end.
TEST(PlatformEvents, MatrixStepAndDisturbanceOverAStep) {
    const Platform p = events_platform_of(std::string(R"(
[platform]
[[platform.event]]
at_s = 5
sensor = "a"
A = [[2, 0, 0], [0, 1, 0], [0, 0, 0.5]]
[[platform.event]]
at_s = 20
until_s = 30
sensor = "a"
b_uT = [0, 0, 7]
[[platform.event]]
at_s = 0
sensor = "a"
b_uT = [1, 2, 3]
)") + kEventSensors);
    EXPECT_EQ(p.raw_field_uT(0, 1.0, 0), kEventField + Vec3(1, 2, 3));
    const Vec3 scaled(2 * 16.5, 4.0, 0.5 * 52.9);
    EXPECT_EQ(p.raw_field_uT(0, 5.0, 0), scaled + Vec3(1, 2, 3));
    EXPECT_EQ(p.raw_field_uT(0, 25.0, 0), scaled + Vec3(0, 0, 7));
    EXPECT_EQ(p.raw_field_uT(0, 30.0, 0), scaled + Vec3(1, 2, 3));
    const auto d = p.distortion(0, 25.0);
    EXPECT_EQ(d.A(0, 0), 2.0);
    EXPECT_EQ(d.b_uT, Vec3(0, 0, 7));
}

// Known answers: 0.6 µT/A at 20 A adds 12 µT on x; 0.1 µT/°C at 10 °C (t0 = 25) adds −1.5 µT on y;
// without the files: 0 A and 25 °C, nothing added; a rewritten file is seen.
TEST(PlatformEvents, LoadAndTemperatureFiles) {
    const std::string load = events_temp_path("load"), temp = events_temp_path("temp");
    std::remove(load.c_str());
    std::remove(temp.c_str());
    const Platform p = events_platform_of(R"(
[platform.load]
file = ")" + load + R"("
[platform.temperature]
file = ")" + temp + R"("
[[bus]]
number = 1
[[bus.sensor]]
name = "a"
interference_uT_per_A = [0.6, 0, 0]
tempco_uT_per_C = [0, 0.1, 0]
t0_c = 25
)");
    const_cast<Platform&>(p).set_input_refresh_interval_s(0);
    EXPECT_EQ(p.load_a(), 0.0);
    EXPECT_EQ(p.temperature_c(), 25.0);
    EXPECT_EQ(p.raw_field_uT(0, 1.0, 0), kEventField);
    events_write_file(load, "20\n");
    events_write_file(temp, "10.0\n");
    EXPECT_EQ(p.load_a(), 20.0);
    EXPECT_EQ(p.temperature_c(), 10.0);
    const Vec3 r = p.raw_field_uT(0, 1.0, 0);
    EXPECT_NEAR(r.x(), 16.5 + 12.0, 1e-12);
    EXPECT_NEAR(r.y(), 4.0 - 1.5, 1e-12);
    EXPECT_NEAR(r.z(), 52.9, 1e-12);
    events_write_file(load, "-5.5");   // a different size: re-read
    EXPECT_EQ(p.load_a(), -5.5);
    events_write_file(load, "garbage");
    EXPECT_EQ(p.load_a(), 0.0);   // not a number: the default
    std::remove(load.c_str());
    std::remove(temp.c_str());
    EXPECT_EQ(p.load_a(), 0.0);
    EXPECT_EQ(p.temperature_c(), 25.0);
}

// Known answer: with the default 100 ms refresh a change is not seen at once but within ~0.1 s.
TEST(PlatformEvents, InputFileIsReadAtMostEvery100ms) {
    const std::string load = events_temp_path("rate");
    events_write_file(load, "1");
    InputFile f(load, 0.0);
    EXPECT_EQ(f.value(), 1.0);
    events_write_file(load, "22");
    EXPECT_EQ(f.value(), 1.0);   // cached
    ::usleep(120'000);
    EXPECT_EQ(f.value(), 22.0);
    std::remove(load.c_str());
}

struct EventBadCase {
    const char* what;
    std::string toml;
    std::string message;   // expected prefix
};

TEST(PlatformEvents, BadKeysNameFileLineAndKey) {
    const EventBadCase cases[] = {
        {"unknown event key", std::string("[[platform.event]]\nat_s = 1\nsensor = \"a\"\nbb_uT = [1, 2, 3]\n") + kEventSensors,
         "ev.toml:4: platform.event.bb_uT: unknown key (expected one of: at_s, until_s, sensor, b_uT, A)"},
        {"no such sensor", std::string("[[platform.event]]\nat_s = 1\nsensor = \"z\"\nb_uT = [1, 2, 3]\n") + kEventSensors,
         "ev.toml:3: platform.event.sensor: no sensor named \"z\""},
        {"until before at", std::string("[[platform.event]]\nat_s = 5\nuntil_s = 5\nsensor = \"a\"\nb_uT = [1, 2, 3]\n") + kEventSensors,
         "ev.toml:3: platform.event.until_s: expected a time after at_s"},
        {"nothing changes", std::string("[[platform.event]]\nat_s = 5\nsensor = \"a\"\n") + kEventSensors,
         "ev.toml:1: platform.event: expected b_uT and/or A"},
        {"no at_s", std::string("[[platform.event]]\nsensor = \"a\"\nb_uT = [1, 2, 3]\n") + kEventSensors,
         "ev.toml:1: platform.event.at_s: missing"},
        {"singular A", std::string("[[platform.event]]\nat_s = 1\nsensor = \"a\"\nA = [[1,0,0],[0,1,0],[0,0,0]]\n") + kEventSensors,
         "ev.toml:4: platform.event.A: expected an invertible matrix"},
        {"load key", std::string("[platform.load]\npath = \"/x\"\n") + kEventSensors,
         "ev.toml:2: platform.load.path: unknown key (expected one of: file)"},
        {"temperature without file", std::string("[platform.temperature]\n") + kEventSensors,
         "ev.toml:1: platform.temperature.file: missing"},
        {"tempco shape", std::string(kEventSensors) + "tempco_uT_per_C = [0.1, 0.1]\n",
         "ev.toml:10: bus.sensor.tempco_uT_per_C: expected an array of 3 numbers"},
        {"interference type", std::string(kEventSensors) + "interference_uT_per_A = \"0.6\"\n",
         "ev.toml:10: bus.sensor.interference_uT_per_A: expected an array of 3 numbers"},
        {"t0 type", std::string(kEventSensors) + "t0_c = \"25\"\n", "ev.toml:10: bus.sensor.t0_c: expected a number"},
    };
    for (const EventBadCase& c : cases) {
        const auto r = parse_emulation(c.toml, "ev.toml");
        ASSERT_FALSE(r.ok()) << c.what;
        EXPECT_EQ(r.error().code, "bad_emulation_file") << c.what;
        EXPECT_EQ(r.error().message.substr(0, c.message.size()), c.message) << c.what << ": " << r.error().message;
    }
}

}  // namespace
}  // namespace magcal::emu
