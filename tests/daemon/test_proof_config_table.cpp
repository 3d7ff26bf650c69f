// A table of broken configuration directories, each loaded with core's load_config() exactly as
// `magcald --check-config` does. Known answer per row: the configuration is refused, and one message
// names the expected file, line and key and contains the fragment that says what is expected. Rows
// cover wrong types, out-of-range values, duplicate sensors, missing files and directories, binary
// garbage, huge files, deep nesting and unreadable entries. Nothing may crash (the test binary runs
// under ASan/UBSan in scripts/sanitizers.sh).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <functional>
#include <random>
#include <string>
#include <vector>

#include "core/config.hpp"
#include "temp_dir.hpp"

using magcald::ConfigLoad;
using magcald::load_config;
using magcald::test::TempDir;

namespace {

const std::string kGlobal = "[field]\nnorm_uT = 56.0\n[daemon]\nstate_dir = \"/var/lib/magcald\"\n";

std::string sensor(const std::string& name, int channel, const std::string& extra = "") {
    return "name = \"" + name + "\"\ndevice = \"/dev/i2c-1\"\nmux = { address = 0x70, channel = " + std::to_string(channel) +
           " }\nchip = \"hmc5843\"\naddress = 0x1e\ngain = 1\nrate_hz = 50\n" + extra;
}

struct Row {
    const char* what;
    std::function<void(TempDir&)> setup;   // writes the directory (magcald.conf, sensors.d/...)
    std::string file;                      // expected ConfigMessage::file
    int line;                              // expected line (0 = the file itself)
    std::string key;                       // expected dotted key ("" = none)
    std::string fragment;                  // part of the text that says what is expected
};

// A valid directory with two sensors; rows override one piece.
void base(TempDir& d, const std::string& global = kGlobal, const std::string& s01 = sensor("s01", 1)) {
    d.write("magcald.conf", global);
    d.write("sensors.d/s00.conf", sensor("s00", 0));
    d.write("sensors.d/s01.conf", s01);
}

std::string garbage(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::string s(n, '\0');
    for (auto& c : s) c = static_cast<char>(rng() & 0xff);
    return s;
}

std::vector<Row> rows() {
    return {
        // ---- wrong types ----
        {"rate as a string", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "").replace(sensor("s01", 1).find("rate_hz = 50"), 12, "rate_hz = \"50\"")); },
         "sensors.d/s01.conf", 7, "rate_hz", "expected one of 0.5, 1, 2, 5, 10, 20, 50"},
        {"gain as a float", [](TempDir& d) { base(d, kGlobal, "name = \"s01\"\ndevice = \"/dev/i2c-1\"\naddress = 0x1f\ngain = 1.5\n"); },
         "sensors.d/s01.conf", 4, "gain", "expected an integer from 0 to 7"},
        {"enabled as an integer", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "enabled = 1\n")); },
         "sensors.d/s01.conf", 8, "enabled", "expected true or false (got an integer)"},
        {"timeout as a string", [](TempDir& d) { base(d, kGlobal + "[calibration]\ntimeout_s = \"soon\"\n"); },
         "magcald.conf", 6, "calibration.timeout_s", "(got a string)"},
        {"daemon as a value", [](TempDir& d) { base(d, "daemon = 3\n[field]\nnorm_uT = 56.0\n"); },
         "magcald.conf", 1, "daemon", "expected a table"},
        {"mux as a number", [](TempDir& d) { base(d, kGlobal, "name = \"s01\"\ndevice = \"/dev/i2c-1\"\nmux = 112\n"); },
         "sensors.d/s01.conf", 3, "mux", "expected a table { address = 0x70, channel = 0 }"},
        {"mounting of 2 rows", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "mounting = [[1,0,0],[0,1,0]]\n")); },
         "sensors.d/s01.conf", 8, "mounting", "expected a 3x3 rotation matrix"},
        {"device as an array", [](TempDir& d) { base(d, kGlobal, "name = \"s01\"\ndevice = [\"/dev/i2c-1\"]\n"); },
         "sensors.d/s01.conf", 2, "device", "(got an array)"},
        // ---- out of range ----
        {"gain 9", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "").replace(sensor("s01", 1).find("gain = 1"), 8, "gain = 9")); },
         "sensors.d/s01.conf", 6, "gain", "expected an integer from 0 to 7 (got 9)"},
        {"mux channel 8", [](TempDir& d) { base(d, kGlobal, sensor("s01", 8)); },
         "sensors.d/s01.conf", 3, "mux.channel", "expected an integer from 0 to 7 (got 8)"},
        {"mux address 0x69", [](TempDir& d) { base(d, kGlobal, "name = \"s01\"\ndevice = \"/dev/i2c-1\"\nmux = { address = 0x69, channel = 1 }\n"); },
         "sensors.d/s01.conf", 3, "mux.address", "expected an integer from 0x70 to 0x77 (got 0x69)"},
        {"latitude 91", [](TempDir& d) { base(d, "[location]\nlat = 91\nlon = 0\n"); },
         "magcald.conf", 2, "location.lat", "(got 91)"},
        {"negative timeout", [](TempDir& d) { base(d, kGlobal + "[calibration]\ntimeout_s = -1\n"); },
         "magcald.conf", 6, "calibration.timeout_s", "(got -1)"},
        {"real-time priority 100", [](TempDir& d) { base(d, kGlobal + "[acquisition]\nrealtime_priority = 100\n"); },
         "magcald.conf", 6, "acquisition.realtime_priority", "(got 100)"},
        {"coverage above 1", [](TempDir& d) { base(d, kGlobal + "[calibration]\nmin_coverage = 1.5\n"); },
         "magcald.conf", 6, "calibration.min_coverage", "(got 1.5)"},
        {"nan field norm", [](TempDir& d) { base(d, "[field]\nnorm_uT = nan\n"); },
         "magcald.conf", 2, "field.norm_uT", "(got nan)"},
        {"inf field norm", [](TempDir& d) { base(d, "[field]\nnorm_uT = inf\n"); },
         "magcald.conf", 2, "field.norm_uT", "(got inf)"},
        {"rate 100 Hz", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "").replace(sensor("s01", 1).find("rate_hz = 50"), 12, "rate_hz = 100")); },
         "sensors.d/s01.conf", 7, "rate_hz", "(got 100)"},
        {"integer beyond int64", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "").replace(sensor("s01", 1).find("gain = 1"), 8, "gain = 99999999999999999999")); },
         "sensors.d/s01.conf", 6, "", ""},
        {"mounting not a rotation", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "mounting = [[2,0,0],[0,1,0],[0,0,1]]\n")); },
         "sensors.d/s01.conf", 8, "mounting", "expected a rotation matrix"},
        {"log level unknown", [](TempDir& d) { base(d, kGlobal + "log_level = \"verbose\"\n"); },
         "magcald.conf", 5, "daemon.log_level", "expected one of"},
        {"relative state dir", [](TempDir& d) { base(d, "[field]\nnorm_uT = 56.0\n[daemon]\nstate_dir = \"var/lib\"\n"); },
         "magcald.conf", 4, "daemon.state_dir", "expected an absolute directory path"},
        {"sensor name with a slash", [](TempDir& d) { base(d, kGlobal, sensor("s/1", 1)); },
         "sensors.d/s01.conf", 1, "name", "expected a sensor name of letters, digits and _"},
        {"unknown key", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "colour = \"red\"\n")); },
         "sensors.d/s01.conf", 8, "colour", "unknown key; expected one of"},
        {"unknown table", [](TempDir& d) { base(d, kGlobal + "[sensors]\nx = 1\n"); },
         "magcald.conf", 5, "sensors", "unknown key"},
        // ---- duplicates ----
        {"two sensors, one name", [](TempDir& d) { base(d, kGlobal, sensor("s00", 1)); },
         "sensors.d/s01.conf", 1, "name", "s00"},
        {"two sensors, one address", [](TempDir& d) { base(d, kGlobal, sensor("s01", 0)); },
         "sensors.d/s01.conf", 5, "address", "is already used by s00 (sensors.d/s00.conf)"},
        {"duplicate key in a file", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "gain = 2\n")); },
         "sensors.d/s01.conf", 8, "", ""},
        // ---- missing ----
        // (no magcald.conf at all is valid: built-in defaults, ConfigLoad::global_missing; test_config.cpp)
        {"magcald.conf a dangling symlink", [](TempDir& d) { d.write("sensors.d/s00.conf", sensor("s00", 0));
                                                             EXPECT_EQ(::symlink("/nonexistent/magcald.conf", (d / "magcald.conf").c_str()), 0); },
         "magcald.conf", 0, "", "No such file or directory"},
        {"no sensors.d", [](TempDir& d) { d.write("magcald.conf", kGlobal); },
         "sensors.d", 0, "", "missing directory"},
        {"empty sensors.d", [](TempDir& d) { d.write("magcald.conf", kGlobal); std::filesystem::create_directories(d / "sensors.d"); },
         "sensors.d", 0, "", "no sensor files"},
        {"sensor file missing its device", [](TempDir& d) { base(d, kGlobal, "name = \"s01\"\n"); },
         "sensors.d/s01.conf", 1, "device", "missing; expected the root bus device path"},
        {"dangling symlink", [](TempDir& d) { base(d); EXPECT_EQ(::symlink("/nonexistent/s02.conf", (d / "sensors.d/s02.conf").c_str()), 0); },
         "sensors.d/s02.conf", 0, "", "No such file or directory"},
        {"symlink loop", [](TempDir& d) { base(d); EXPECT_EQ(::symlink("s03.conf", (d / "sensors.d/s03.conf").c_str()), 0); },
         "sensors.d/s03.conf", 0, "", "symbolic links"},
        {"a directory named .conf", [](TempDir& d) { base(d); std::filesystem::create_directories(d / "sensors.d/s04.conf"); },
         "sensors.d/s04.conf", 0, "", "is a directory; expected a regular TOML file"},
        {"a FIFO in sensors.d", [](TempDir& d) { base(d); ::mkfifo((d / "sensors.d/s05.conf").c_str(), 0644); },
         "sensors.d/s05.conf", 0, "", "is a FIFO (named pipe); expected a regular TOML file"},
        // ---- garbage and size ----
        {"binary garbage global", [](TempDir& d) { base(d, garbage(4096, 1)); },
         "magcald.conf", 0, "", "not a text file"},
        {"binary garbage without NUL", [](TempDir& d) { std::string g = garbage(4096, 2); for (auto& c : g) if (!c) c = '\x80'; base(d, kGlobal, g); },
         "sensors.d/s01.conf", -1, "", ""},
        {"invalid UTF-8 in a string", [](TempDir& d) { base(d, kGlobal, "name = \"s\xff\xfe\"\ndevice = \"/dev/i2c-1\"\n"); },
         "sensors.d/s01.conf", 1, "", ""},
        {"huge sensor file (2 MiB)", [](TempDir& d) { base(d, kGlobal, sensor("s01", 1, "# " + std::string(2 << 20, 'x') + "\n")); },
         "sensors.d/s01.conf", 0, "", "file too large"},
        {"1 MiB of nested arrays", [](TempDir& d) { base(d, kGlobal, "a = " + std::string((1 << 20) - 16, '[') + "\n"); },
         "sensors.d/s01.conf", -1, "", ""},
        {"100k nested inline tables", [](TempDir& d) { std::string s = "a = "; for (int i = 0; i < 100000; ++i) s += "{b="; base(d, kGlobal, s); },
         "sensors.d/s01.conf", -1, "", ""},
        {"unterminated string", [](TempDir& d) { base(d, kGlobal, "name = \"s01\ndevice = \"/dev/i2c-1\"\n"); },
         "sensors.d/s01.conf", 1, "", ""},
    };
}

}  // namespace

TEST(ProofConfigTable, EveryBrokenDirectoryIsRefusedWithAClearMessage) {
    int checked = 0;
    for (const Row& row : rows()) {
        SCOPED_TRACE(row.what);
        TempDir d;
        row.setup(d);
        ConfigLoad c = load_config(d.path());
        ASSERT_FALSE(c.ok()) << row.what << ": accepted";
        bool found = false;
        for (const auto& m : c.errors) {
            // Every message is "file[:line]: [key: ]text" with some text.
            EXPECT_FALSE(m.text.empty());
            EXPECT_EQ(m.to_string().rfind(m.file + (m.line > 0 ? ":" + std::to_string(m.line) : std::string()) + ": ", 0), 0u);
            if (m.file != row.file) continue;
            if (row.line >= 0 && m.line != row.line) continue;
            if (!row.key.empty() && m.key != row.key) continue;
            if (m.text.find(row.fragment) == std::string::npos) continue;
            found = true;
        }
        EXPECT_TRUE(found) << row.what << ": expected " << row.file << ":" << row.line << ": " << row.key << ": ..."
                           << row.fragment << "...; got\n" << c.summary();
        ++checked;
    }
    EXPECT_EQ(checked, 43);
}

// The same texts through parse_config (what the fuzz target drives) agree with load_config for rows
// whose content is plain text: the file layer adds nothing but file problems.
TEST(ProofConfigTable, ParseConfigAgreesWithLoadConfig) {
    TempDir d;
    base(d, kGlobal + "[calibration]\nmin_coverage = 1.5\n", sensor("s00", 1));
    ConfigLoad from_files = load_config(d.path());
    ConfigLoad from_text = magcald::parse_config(kGlobal + "[calibration]\nmin_coverage = 1.5\n", "magcald.conf",
                                                 {{"sensors.d/s00.conf", sensor("s00", 0)}, {"sensors.d/s01.conf", sensor("s00", 1)}});
    EXPECT_EQ(from_files.summary(), from_text.summary());
    EXPECT_EQ(from_files.errors.size(), 2u) << from_files.summary();   // coverage + duplicate name
}

// A valid directory next to the table: the test would not catch a loader that refuses everything.
TEST(ProofConfigTable, TheBaseDirectoryIsValid) {
    TempDir d;
    base(d);
    ConfigLoad c = load_config(d.path());
    ASSERT_TRUE(c.ok()) << c.summary();
    EXPECT_EQ(c.config.sensors.size(), 2u);
}
