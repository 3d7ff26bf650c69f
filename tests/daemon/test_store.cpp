// Calibration storage: round trip, history and rollback, corrupt files moved aside (never used, never
// deleted), a full disk and an unusable directory leave the old file intact, and SIGKILL at random points
// of a write leaves the old or the new file, never a mix.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <random>
#include <thread>

#include "core/limits.hpp"
#include "core/store.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::read_file;
using magcald::test::TempDir;

namespace {

CalibrationRecord record(double bias_x, const std::string& time = "2026-12-12T12:00:00Z") {
    CalibrationRecord r;
    r.calibration.bias_uT = magcal::Vec3(bias_x, 44.15, -27.86);
    r.calibration.correction << 1.02, 0.01, -0.02, 0.01, 0.99, 0.005, -0.02, 0.005, 1.01;
    r.calibration.field_norm_uT = 56.3;
    r.calibration.sigma_uT = 0.39;
    Provenance& p = r.provenance;
    p.time_utc = time;
    p.time_unix_s = 1796990400;
    p.lat_deg = 51.08;
    p.lon_deg = -114.13;
    p.alt_m = 1100;
    p.model = "wmm2025";
    p.field_norm_source = magcal::FieldNormSource::model;
    p.field_norm_uT = 56.3;
    p.declination_deg = 13.2;
    p.samples = 1200;
    p.used_samples = 1190;
    p.verdict = magcal::Verdict::good;
    p.sigma_uT = 0.39;
    p.residual_rms_uT = 0.41;
    p.coverage = 0.93;
    p.conditioning = 0.08;
    p.software_version = "0.1.0";
    p.sensor = {"s00", "/dev/i2c-1", "hmc5843", 0x70, 0, 0x1e, 1};
    Alignment a;
    a.rotation = Eigen::AngleAxisd(0.02, magcal::Vec3::UnitZ()).toRotationMatrix();
    a.angle_deg = 0.02 * 180 / M_PI;
    a.applied = true;
    r.alignment = a;
    return r;
}

}  // namespace

TEST(Store, SerializeThenParseGivesTheSameNumbers) {
    SensorFile f;
    f.sensor = "s00";
    f.current = record(4.29);
    f.history = {record(4.0), record(3.5)};
    auto back = parse_calibration_file(serialize_calibration_file(f));
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_TRUE(back->current);
    EXPECT_EQ(back->sensor, "s00");
    EXPECT_EQ(back->current->calibration.bias_uT, f.current->calibration.bias_uT);   // exact: JSON keeps 17 digits
    EXPECT_EQ(back->current->calibration.correction, f.current->calibration.correction);
    EXPECT_EQ(back->current->provenance.sensor.mux_address, 0x70);
    EXPECT_EQ(*back->current->provenance.lat_deg, 51.08);
    ASSERT_TRUE(back->current->alignment);
    EXPECT_TRUE(back->current->alignment->rotation.isApprox(f.current->alignment->rotation, 1e-15));
    ASSERT_EQ(back->history.size(), 2u);
    EXPECT_EQ(back->history[1].calibration.bias_uT.x(), 3.5);
    EXPECT_EQ(back->current->provenance.sensor.range_gauss, 0);   // an HMC5843: no range key written
    EXPECT_EQ(serialize_calibration_file(f).find("range_gauss"), std::string::npos);
    EXPECT_EQ(back->current->provenance.mode, magcal::CalibrationMode::sphere);
    EXPECT_EQ(back->current->provenance.field_norm_source, magcal::FieldNormSource::model);
}

// A QMC5883L's range is part of what the calibration was made for: written and read back.
TEST(Store, AQmcRangeSurvivesTheRoundTrip) {
    SensorFile f;
    f.sensor = "s00";
    f.current = record(4.29);
    f.current->provenance.sensor.chip = "qmc5883l";
    f.current->provenance.sensor.range_gauss = 8;
    auto back = parse_calibration_file(serialize_calibration_file(f));
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->current->provenance.sensor.range_gauss, 8);
}

TEST(Store, SaveKeepsTheLastFiveForRollback) {
    TempDir d;
    Store store(d.path(), 5);
    for (int i = 1; i <= 7; ++i) ASSERT_TRUE(store.save("s00", record(i)));
    auto f = store.load("s00");
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->current->calibration.bias_uT.x(), 7);
    ASSERT_EQ(f->history.size(), 5u);   // 6, 5, 4, 3, 2: the oldest (1) fell off
    EXPECT_EQ(f->history.front().calibration.bias_uT.x(), 6);
    EXPECT_EQ(f->history.back().calibration.bias_uT.x(), 2);

    // Rollback 1: the previous one comes back; the replaced one heads the history, so rolling back
    // again undoes the rollback.
    auto r = store.rollback("s00", 1);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(r->calibration.bias_uT.x(), 6);
    EXPECT_EQ(store.load("s00")->history.front().calibration.bias_uT.x(), 7);
    EXPECT_EQ(store.rollback("s00", 1)->calibration.bias_uT.x(), 7);
    EXPECT_EQ(store.rollback("s00", 3)->calibration.bias_uT.x(), 4);
    auto bad = store.rollback("s00", 9);
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().code, "invalid_argument");
}

TEST(Store, ResetKeepsTheOldCalibrationInHistory) {
    TempDir d;
    Store store(d.path());
    ASSERT_TRUE(store.save("s01", record(1)));
    ASSERT_TRUE(store.reset("s01"));
    auto f = store.load("s01");
    ASSERT_TRUE(f);
    EXPECT_FALSE(f->current);
    ASSERT_EQ(f->history.size(), 1u);
    EXPECT_EQ(f->history[0].calibration.bias_uT.x(), 1);
    EXPECT_EQ(store.rollback("s01", 1)->calibration.bias_uT.x(), 1);
    // No file at all is an empty sensor file, not an error.
    auto none = store.load("s02");
    ASSERT_TRUE(none);
    EXPECT_FALSE(none->current);
    EXPECT_TRUE(store.reset("s02"));
}

TEST(Store, CorruptFileIsMovedAsideNotUsedNotDeleted) {
    TempDir d;
    Store store(d.path());
    const std::string garbage = "{\"format\": \"magcald-calibration\", \"version\": 1, \"sensor\": \"s03\", \"current\": {\"bias_uT\": [1,";
    d.write("s03.json", garbage);
    auto f = store.load("s03");
    ASSERT_FALSE(f);
    EXPECT_EQ(f.error().code, "corrupt");
    EXPECT_NE(f.error().message.find("moved to"), std::string::npos) << f.error().message;
    EXPECT_FALSE(std::filesystem::exists(d / "s03.json"));
    int moved = 0;
    for (auto& e : std::filesystem::directory_iterator(d.path()))
        if (e.path().filename().string().rfind("s03.json.corrupt-", 0) == 0) {
            ++moved;
            EXPECT_EQ(read_file(e.path()), garbage);   // byte for byte: nothing lost
        }
    EXPECT_EQ(moved, 1);
    // A new calibration can then be saved; the moved file stays.
    ASSERT_TRUE(store.save("s03", record(2)));
    EXPECT_EQ(store.load("s03")->current->calibration.bias_uT.x(), 2);
    int files = 0;
    for (auto& e : std::filesystem::directory_iterator(d.path())) (void)e, ++files;
    EXPECT_EQ(files, 2);
}

TEST(Store, GarbageNeverParses) {
    SensorFile good;
    good.sensor = "s00";
    good.current = record(1);
    std::string ok = serialize_calibration_file(good);
    auto replace = [&](const std::string& from, const std::string& to) {
        std::string s = ok;
        auto at = s.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        return s.replace(at, from.size(), to);
    };
    std::vector<std::string> bad = {
        "", "{", "null", "[]", "\"text\"", std::string("\0\xff\xfe", 3), std::string(100000, '['),
        replace("\"magcald-calibration\"", "\"other\""),
        replace("\"version\": 1", "\"version\": 2"),
        replace("\"sensor\": \"s00\"", "\"sensor\": \"../etc\""),
        replace("\"field_norm_uT\": 56.3", "\"field_norm_uT\": -1"),
        replace("\"sigma_uT\": 0.39", "\"sigma_uT\": \"low\""),
        replace("\"verdict\": \"good\"", "\"verdict\": \"great\""),
        replace("1.02", "-1.02"),      // not positive definite
        replace("-0.02", "-0.5"),      // not symmetric (entry 0,2 only)
        replace("\"history\": []", "\"history\": {}"),
        replace("44.15", "1e999"),     // overflows to inf
    };
    for (const std::string& text : bad) {
        auto r = parse_calibration_file(text);
        EXPECT_FALSE(r) << text.substr(0, 80);
        if (!r) {
            EXPECT_EQ(r.error().code, "corrupt");
        }
    }
    EXPECT_TRUE(parse_calibration_file(ok));
}

TEST(Store, FullDiskLeavesTheOldFileIntact) {
    TempDir d;
    Store store(d.path());
    ASSERT_TRUE(store.save("s04", record(1)));
    const std::string before = read_file(d / "s04.json");
    // A file size limit makes write() fail with EFBIG like a full disk fails with ENOSPC.
    struct rlimit old {};
    getrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, SIG_IGN);
    struct rlimit tiny = old;
    tiny.rlim_cur = 100;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &tiny), 0);
    magcal::Status s = store.save("s04", record(2));
    setrlimit(RLIMIT_FSIZE, &old);
    signal(SIGXFSZ, SIG_DFL);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, "storage_failed");
    EXPECT_NE(s.error().message.find("the previous file is unchanged"), std::string::npos) << s.error().message;
    EXPECT_EQ(read_file(d / "s04.json"), before);
    int files = 0;
    for (auto& e : std::filesystem::directory_iterator(d.path())) (void)e, ++files;
    EXPECT_EQ(files, 1);   // no temporary file left behind
}

TEST(Store, UnusableStateDirectoryIsAnError) {
    TempDir d;
    d.write("not-a-dir", "x");
    Store store(d / "not-a-dir/state");
    magcal::Status s = store.save("s00", record(1));
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, "storage_failed");
    EXPECT_FALSE(store.prepare());
}

TEST(Store, ReadOnlyDirectoryLeavesTheOldFileIntact) {
    if (magcald::test::running_as_root()) GTEST_SKIP() << "root ignores directory permissions";
    TempDir d;
    Store store(d / "state");
    ASSERT_TRUE(store.save("s05", record(1)));
    const std::string before = read_file(d / "state/s05.json");
    std::filesystem::permissions(d / "state", std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
    magcal::Status s = store.save("s05", record(2));
    std::filesystem::permissions(d / "state", std::filesystem::perms::owner_all);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, "storage_failed");
    EXPECT_EQ(read_file(d / "state/s05.json"), before);
}

TEST(Store, KillDuringWritesLeavesOldOrNew) {
    // 100 times: a child process rewrites the file alternately with B and A (each many kB) and is
    // SIGKILLed at a random moment within a couple of write durations after its first complete write.
    // Afterwards the file must parse and be exactly A or B.
    TempDir d;
    Store store(d.path(), 100);
    SensorFile a, b;
    a.sensor = b.sensor = "s06";
    a.current = record(1);
    b.current = record(2);
    for (int i = 0; i < 60; ++i) a.history.push_back(record(100 + i)), b.history.push_back(record(200 + i));
    ASSERT_TRUE(store.write(a));
    const std::string ta = serialize_calibration_file(a), tb = serialize_calibration_file(b);
    // How long one write takes here (fsync dominates), to aim the kills inside writes.
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(store.write(a));
    const auto write_us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count() / 5;
    std::mt19937 rng(5);
    int saw_a = 0, saw_b = 0;
    for (int round = 0; round < 100; ++round) {
        int fds[2];
        ASSERT_EQ(pipe(fds), 0);
        pid_t pid = fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            close(fds[0]);
            for (int i = 0;; ++i) {
                store.write(i % 2 ? a : b);
                if (i == 0) (void)!::write(fds[1], "x", 1);
            }
        }
        close(fds[1]);
        char c;
        (void)!::read(fds[0], &c, 1);   // the first write (B) is complete
        close(fds[0]);
        std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<long>(0, 2 * write_us + 100)(rng)));
        kill(pid, SIGKILL);
        int status = 0;
        waitpid(pid, &status, 0);
        const std::string now = read_file(d / "s06.json");
        ASSERT_TRUE(now == ta || now == tb) << "round " << round << ": a mix of old and new (" << now.size() << " bytes)";
        ASSERT_TRUE(store.load("s06")) << "round " << round;
        (now == ta ? saw_a : saw_b)++;
    }
    std::printf("one write takes %ld µs here; after 100 kills: %d times A, %d times B, never anything else\n",
                static_cast<long>(write_us), saw_a, saw_b);
    // Both outcomes occur, so the kills did land at different points of the write cycle.
    EXPECT_GT(saw_a, 0);
    EXPECT_GT(saw_b, 0);
    ASSERT_TRUE(store.prepare());   // removes the temporary files the kills left
    int files = 0;
    for (auto& e : std::filesystem::directory_iterator(d.path())) (void)e, ++files;
    EXPECT_EQ(files, 1);
}

// Known answer: a state file is bounded like magcalctl's calibration files before a DOM is built
// (common/json_scan.hpp): 4 MiB of '[' is refused at level 17 ("line 1: nested deeper than 16 levels",
// ~10 MB), not parsed into ~320 MB first; a file at the value limit is refused by its count.
TEST(Store, ADeeplyNestedOrHugeFileIsRefusedBeforeItIsParsed) {
    auto r = parse_calibration_file(std::string(limits::kCalibrationFileBytes - 1, '['));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, "corrupt");
    EXPECT_EQ(r.error().message, "line 1: nested deeper than 16 levels");
    std::string flat = "[";
    for (std::size_t i = 0; i < limits::kCalibrationJsonValues; ++i) flat += "0,";
    flat += "0]";
    r = parse_calibration_file(flat);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().message, "line 1: more than 262144 JSON values");
}
