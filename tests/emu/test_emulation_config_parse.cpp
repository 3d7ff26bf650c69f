// parse_emulation(): the reference example file, locations, phases, and bad files with file:line: key messages.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "emulation/emulation_config.hpp"

namespace magcal::emu {
namespace {

// The reference example of an emulation file (config/emulation.md), verbatim.
const char* kIssueExample = R"(
[platform]
trajectory = "sweep"            # sweep | yaw | still, or [[platform.phase]] entries {trajectory, seconds, rate_dps, attitude_deg}
attitude_deg = [0, 0, 0]        # roll, pitch, yaw of the platform for `still` (0,0,0: level, x north; platform frame = NED)
rate_dps = 60
seed = 7
field_ned_uT = [16.5, 4.0, 52.9]  # or: location = { lat = 51.08, lon = -114.13, alt_m = 1100, date = "2026-12-12" }
truth_log = "/tmp/truth.csv"      # optional: time, platform attitude, true field per sensor
[[bus]]
number = 1                        # answers /dev/i2c-1
muxes = [0x70, 0x71]
[[bus.sensor]]
name = "s00"
chip = "hmc5843"                  # hmc5843 | hmc5883l
mux = 0x70                        # omit for a chip directly on the bus
channel = 0
mounting = [[1,0,0],[0,1,0],[0,0,1]]   # sensor → platform rotation
A = [[1.03,0.02,-0.024],[0.02,1.01,-0.008],[-0.024,-0.008,1.0]]
b_uT = [4.29, 44.15, -27.86]
noise_uT = 0.39
faults = { nack_probability = 0.0, disconnect_after_s = 0, reconnect_after_s = 0, stuck_after_s = 0, overflow_after_s = 0 }
)";

// Known answers: every value of the example, as written.
TEST(EmulationConfigParse, IssueExampleParses) {
    const auto r = parse_emulation(kIssueExample, "example.toml");
    ASSERT_TRUE(r.ok()) << r.error().message;
    const EmulationConfig& c = *r;
    EXPECT_EQ(c.source, "example.toml");
    ASSERT_EQ(c.phases.size(), 1u);
    EXPECT_EQ(c.phases[0].kind, Phase::Kind::sweep);
    EXPECT_EQ(c.phases[0].rate_dps, 60.0);
    EXPECT_EQ(c.phases[0].attitude_rpy_deg, Vec3::Zero());
    EXPECT_EQ(c.seed, 7u);
    EXPECT_EQ(c.field_ned_uT, Vec3(16.5, 4.0, 52.9));
    EXPECT_TRUE(c.field_ned_given);
    EXPECT_FALSE(c.location);
    EXPECT_EQ(c.truth_log, "/tmp/truth.csv");
    ASSERT_EQ(c.buses.size(), 1u);
    EXPECT_EQ(c.buses[0].number, 1);
    EXPECT_EQ(c.buses[0].muxes, (std::vector<std::uint8_t>{0x70, 0x71}));
    ASSERT_EQ(c.buses[0].sensors.size(), 1u);
    const EmulatedSensor& s = c.buses[0].sensors[0];
    EXPECT_EQ(s.name, "s00");
    EXPECT_EQ(s.chip, "hmc5843");
    EXPECT_EQ(s.mux, std::optional<std::uint8_t>(0x70));
    EXPECT_EQ(s.channel, 0);
    EXPECT_EQ(s.address, 0x1e);
    EXPECT_EQ(s.mounting, Mat3::Identity());
    EXPECT_DOUBLE_EQ(s.A(0, 2), -0.024);
    EXPECT_DOUBLE_EQ(s.A(2, 1), -0.008);
    EXPECT_EQ(s.b_uT, Vec3(4.29, 44.15, -27.86));
    EXPECT_DOUBLE_EQ(s.noise_uT, 0.39);
    EXPECT_EQ(s.faults.nack_probability, 0.0);
}

// Known answers: a location (string date or TOML date), phases inheriting the platform's rate and
// attitude, a chip directly on a bus with defaults, faults, mounting_rpy_deg as a rotation.
TEST(EmulationConfigParse, LocationPhasesDefaultsAndFaults) {
    const auto r = parse_emulation(R"(
[platform]
rate_dps = 45
attitude_deg = [0, 0, 30]
location = { lat = 51.08, lon = -114.13, alt_m = 1100, date = 2026-12-12 }
[[platform.phase]]
trajectory = "still"
seconds = 5
[[platform.phase]]
trajectory = "yaw"
seconds = 20
rate_dps = -10
[[platform.phase]]
trajectory = "sweep"
[[bus]]
number = 3
[[bus.sensor]]
chip = "hmc5883l"
mounting_rpy_deg = [0, 0, 90]
faults = { nack_probability = 0.25, disconnect_after_s = 10, reconnect_after_s = 15 }
)",
                                   "loc.toml");
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_TRUE(r->location);
    EXPECT_DOUBLE_EQ(r->location->lat_deg, 51.08);
    EXPECT_DOUBLE_EQ(r->location->lon_deg, -114.13);
    EXPECT_DOUBLE_EQ(r->location->alt_m, 1100);
    EXPECT_EQ(r->location->date, "2026-12-12");
    EXPECT_FALSE(r->field_ned_given);
    ASSERT_EQ(r->phases.size(), 3u);
    EXPECT_EQ(r->phases[0].kind, Phase::Kind::still);
    EXPECT_EQ(r->phases[0].seconds, 5.0);
    EXPECT_EQ(r->phases[0].attitude_rpy_deg, Vec3(0, 0, 30));
    EXPECT_EQ(r->phases[1].kind, Phase::Kind::yaw);
    EXPECT_EQ(r->phases[1].rate_dps, -10.0);
    EXPECT_EQ(r->phases[2].kind, Phase::Kind::sweep);
    EXPECT_EQ(r->phases[2].rate_dps, 45.0);
    EXPECT_EQ(r->phases[2].seconds, 0.0);
    const EmulatedSensor& s = r->buses.at(0).sensors.at(0);
    EXPECT_EQ(s.name, "s00");
    EXPECT_EQ(s.chip, "hmc5883l");
    EXPECT_FALSE(s.mux);
    EXPECT_EQ(s.address, 0x1e);
    EXPECT_NEAR((s.mounting * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-12);   // sensor x along platform y
    EXPECT_DOUBLE_EQ(s.faults.nack_probability, 0.25);
    EXPECT_DOUBLE_EQ(s.faults.reconnect_after_s, 15);
}

// A hand-typed rotation (0.7071) is accepted and made exactly orthonormal.
TEST(EmulationConfigParse, HandTypedMountingIsOrthonormalised) {
    const auto r = parse_emulation(R"(
[[bus]]
number = 1
[[bus.sensor]]
mounting = [[0.7071, -0.7071, 0], [0.7071, 0.7071, 0], [0, 0, 1]]
)",
                                   "m.toml");
    ASSERT_TRUE(r.ok()) << r.error().message;
    const Mat3& m = r->buses[0].sensors[0].mounting;
    EXPECT_NEAR((m.transpose() * m - Mat3::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(m(0, 0), std::sqrt(0.5), 1e-4);
}

struct BadCase {
    const char* what;
    std::string text;
    std::string expected;   // the exact start of the message (file:line: key: ...)
};

// A valid file with one line replaced or appended, so each case's line number is known.
std::string with_sensor_line(const std::string& line) {
    return "[platform]\n"            // 1
           "trajectory = \"still\"\n"  // 2
           "[[bus]]\n"               // 3
           "number = 1\n"            // 4
           "muxes = [0x70]\n"        // 5
           "[[bus.sensor]]\n"        // 6
           "mux = 0x70\n"            // 7
           "channel = 0\n"           // 8
           + line + "\n";            // 9
}

// Known answers: each bad file is rejected with code bad_emulation_file and a message naming the file,
// the line and the key, and what was expected.
// Known answers: bus.adapter defaults to "i2c" (plain I2C), "smbus" makes an SMBus-only adapter.
TEST(EmulationConfigParse, BusAdapterKind) {
    auto plain = parse_emulation("[[bus]]\nnumber = 1\n", "a.toml");
    ASSERT_TRUE(plain.ok()) << plain.error().message;
    EXPECT_FALSE(plain->buses[0].smbus_only);
    auto i2c = parse_emulation("[[bus]]\nnumber = 1\nadapter = \"i2c\"\n", "a.toml");
    ASSERT_TRUE(i2c.ok()) << i2c.error().message;
    EXPECT_FALSE(i2c->buses[0].smbus_only);
    auto smbus = parse_emulation("[[bus]]\nnumber = 1\nadapter = \"smbus\"\n", "a.toml");
    ASSERT_TRUE(smbus.ok()) << smbus.error().message;
    EXPECT_TRUE(smbus->buses[0].smbus_only);
}

TEST(EmulationConfigParse, BadFilesNameFileLineAndKey) {
    const std::string dup_sensor = with_sensor_line("name = \"a\"") + "[[bus.sensor]]\nmux = 0x70\nchannel = 0\n";
    const BadCase cases[] = {
        {"negative noise", with_sensor_line("noise_uT = -0.1"), "bad.toml:9: bus.sensor.noise_uT: expected a number >= 0"},
        {"noise as text", with_sensor_line("noise_uT = \"0.3\""), "bad.toml:9: bus.sensor.noise_uT: expected a number >= 0"},
        {"unknown sensor key", with_sensor_line("nosie_uT = 0.3"), "bad.toml:9: bus.sensor.nosie_uT: unknown key"},
        {"unknown platform key", "[platform]\ntrajectroy = \"sweep\"\n[[bus]]\nnumber = 1\n",
         "bad.toml:2: platform.trajectroy: unknown key"},
        {"unknown top-level key", "[[bus]]\nnumber = 1\n[daemon]\nx = 1\n", "bad.toml:3: daemon: unknown key"},
        {"bad trajectory", "[platform]\ntrajectory = \"spin\"\n[[bus]]\nnumber = 1\n",
         "bad.toml:2: platform.trajectory: expected \"sweep\", \"yaw\", \"still\" or \"drive\", got \"spin\""},
        {"channel out of range", with_sensor_line("address = 0x1e\n[[bus.sensor]]\nmux = 0x70\nchannel = 8"),
         "bad.toml:12: bus.sensor.channel: expected an integer in 0..7"},
        {"mux not on the bus", with_sensor_line("[[bus.sensor]]\nmux = 0x71\nchannel = 1"),
         "bad.toml:10: bus.sensor.mux: 0x71 is not in this bus's muxes"},
        {"duplicate slot", dup_sensor,
         "bad.toml:10: bus.sensor: duplicate bus/mux/channel/address: bus 1 mux 0x70 channel 0 address 0x1e is already used at line 6"},
        {"not orthonormal", with_sensor_line("mounting = [[1,0,0],[0,1.1,0],[0,0,1]]"),
         "bad.toml:9: bus.sensor.mounting: expected an orthonormal matrix"},
        {"reflection", with_sensor_line("mounting = [[1,0,0],[0,1,0],[0,0,-1]]"),
         "bad.toml:9: bus.sensor.mounting: expected a rotation (determinant +1)"},
        {"matrix shape", with_sensor_line("A = [[1,0],[0,1]]"), "bad.toml:9: bus.sensor.A: expected a 3×3 matrix"},
        {"singular A", with_sensor_line("A = [[1,0,0],[0,1,0],[0,0,0]]"), "bad.toml:9: bus.sensor.A: expected an invertible matrix"},
        {"b of two", with_sensor_line("b_uT = [1, 2]"), "bad.toml:9: bus.sensor.b_uT: expected an array of 3 numbers"},
        {"both mountings", with_sensor_line("mounting = [[1,0,0],[0,1,0],[0,0,1]]\nmounting_rpy_deg = [0,0,0]"),
         "bad.toml:10: bus.sensor.mounting_rpy_deg: give either mounting or mounting_rpy_deg, not both"},
        {"bad chip", with_sensor_line("chip = \"lis3mdl\""), "bad.toml:9: bus.sensor.chip: expected one of hmc5843, hmc5883l, hmc5983"},
        {"fault key", with_sensor_line("faults = { nack = 0.1 }"), "bad.toml:9: bus.sensor.faults.nack: unknown key"},
        {"probability", with_sensor_line("faults = { nack_probability = 1.5 }"),
         "bad.toml:9: bus.sensor.faults.nack_probability: expected a probability in [0, 1]"},
        {"reconnect first", with_sensor_line("faults = { disconnect_after_s = 10, reconnect_after_s = 5 }"),
         "bad.toml:9: bus.sensor.faults.reconnect_after_s: expected a time after disconnect_after_s"},
        {"channel without mux", "[[bus]]\nnumber = 1\n[[bus.sensor]]\nchannel = 2\n",
         "bad.toml:4: bus.sensor.channel: a channel needs a mux"},
        {"address is a mux", with_sensor_line("address = 0x70"), "bad.toml:9: bus.sensor.address: 0x70 is a mux address on this bus"},
        {"adapter unknown", "[[bus]]\nnumber = 1\nadapter = \"spi\"\n", "bad.toml:3: bus.adapter: expected \"i2c\" or \"smbus\" (got \"spi\")"},
        {"adapter not a string", "[[bus]]\nnumber = 1\nadapter = true\n", "bad.toml:3: bus.adapter: expected a string"},
        {"duplicate mux", "[[bus]]\nnumber = 1\nmuxes = [0x70, 0x70]\n", "bad.toml:3: bus.muxes: duplicate mux address 0x70"},
        {"mux range", "[[bus]]\nnumber = 1\nmuxes = [0x20]\n", "bad.toml:3: bus.muxes: expected TCA9548A addresses in 0x70..0x77"},
        {"duplicate bus", "[[bus]]\nnumber = 1\n[[bus]]\nnumber = 1\n", "bad.toml:3: bus.number: duplicate bus 1"},
        {"no bus", "[platform]\ntrajectory = \"sweep\"\n", "bad.toml:1: bus: expected at least one [[bus]] table"},
        {"bus as table", "[bus]\nnumber = 1\n", "bad.toml:1: bus: expected an array of tables ([[bus]])"},
        {"missing bus number", "[[bus]]\nmuxes = [0x70]\n", "bad.toml:1: bus.number: missing"},
        {"sweep at rate 0", "[platform]\ntrajectory = \"sweep\"\nrate_dps = 0\n[[bus]]\nnumber = 1\n",
         "bad.toml:3: platform.rate_dps: expected a number > 0 for a sweep"},
        {"both trajectory forms", "[platform]\ntrajectory = \"sweep\"\n[[platform.phase]]\ntrajectory = \"still\"\n[[bus]]\nnumber = 1\n",
         "bad.toml:3: platform.phase: give either platform.trajectory or [[platform.phase]], not both"},
        {"phase without seconds", "[[platform.phase]]\ntrajectory = \"still\"\n[[platform.phase]]\ntrajectory = \"sweep\"\n[[bus]]\nnumber = 1\n",
         "bad.toml:1: platform.phase.seconds: missing"},
        {"negative seed", "[platform]\nseed = -1\n[[bus]]\nnumber = 1\n", "bad.toml:2: platform.seed: expected an integer >= 0"},
        {"bad date", "[platform]\nlocation = { lat = 51, lon = -114, date = \"12/12/2026\" }\n[[bus]]\nnumber = 1\n",
         "bad.toml:2: platform.location.date: expected a date \"YYYY-MM-DD\""},
        {"latitude", "[platform]\nlocation = { lat = 91, lon = 0, date = \"2026-01-01\" }\n[[bus]]\nnumber = 1\n",
         "bad.toml:2: platform.location.lat: expected degrees in [-90, 90]"},
        {"field magnitude", "[platform]\nfield_ned_uT = [0, 0, 0]\n[[bus]]\nnumber = 1\n",
         "bad.toml:2: platform.field_ned_uT: expected a field of 1..1000 µT"},
        {"duplicate name", with_sensor_line("name = \"x\"\n[[bus.sensor]]\nname = \"x\"\nmux = 0x70\nchannel = 1"),
         "bad.toml:10: bus.sensor.name: duplicate sensor name \"x\""},
        {"syntax", "[platform]\nseed = [1, 2\n[[bus]]\n", "bad.toml:3: syntax: "},
    };
    for (const BadCase& c : cases) {
        const auto r = parse_emulation(c.text, "bad.toml");
        ASSERT_FALSE(r.ok()) << c.what;
        EXPECT_EQ(r.error().code, "bad_emulation_file") << c.what;
        EXPECT_EQ(r.error().message.substr(0, c.expected.size()), c.expected) << c.what << "\n  got: " << r.error().message;
    }
}

}  // namespace
}  // namespace magcal::emu
