// The Service under hostile and careless calls (RELIABILITY.md, "Hostile and careless use"): imports with
// an over-long source or absurd numbers (refused whatever force says), a source that would forge a log
// line (stored escaped), gravity vectors that are no gravity, and accepting a sweep: as one store
// transaction on a full disk, once only, and only under the configuration it was measured with.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>

#include "core/limits.hpp"
#include "core/service.hpp"
#include "core/store.hpp"
#include "emulated_platform.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;
using magcald::test::plausible_calibration;
using magcald::test::rig_options;
using magcald::test::run_service_until;
using magcald::test::status_code;
using magcald::test::sweep_config;
using magcal::Vec3;

namespace {

using magcald::test::kHm;

std::string message(const magcal::Status& st) { return st ? std::string() : st.error().message; }

}  // namespace

TEST(ProofServiceHostile, ImportRefusesAnOverLongSourceAndAbsurdNumbersWhateverForce) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig, false));
    s.start();
    ASSERT_EQ(status_code(s.import_calibration("s01", plausible_calibration(kHm), "first.json")), "ok");
    const std::string before = magcald::test::read_file(d / "state/s01.json");
    // A 10 MB source: refused with the limit, nothing written.
    auto st = s.import_calibration("s01", plausible_calibration(kHm), std::string(10'000'000, 'x'), true);
    EXPECT_EQ(status_code(st), "invalid_argument");
    EXPECT_NE(message(st).find(std::to_string(limits::kSourceBytes)), std::string::npos) << message(st);
    EXPECT_EQ(status_code(s.import_calibration("s01", plausible_calibration(kHm), std::string(limits::kSourceBytes, 'y'), false)), "ok");   // the limit itself
    ASSERT_EQ(status_code(s.rollback_calibration("s01", 1)), "ok");
    // Physically absurd numbers: invalid_argument even with force.
    for (double hm : {1e308, 1e6, 0.5, -1.0}) {
        magcal::Calibration c = plausible_calibration(kHm);
        c.field_norm_uT = hm;
        EXPECT_EQ(status_code(s.import_calibration("s01", c, "x", true)), "invalid_argument") << "field norm " << hm;
    }
    magcal::Calibration c = plausible_calibration(kHm);
    c.sigma_uT = 1e300;
    EXPECT_EQ(status_code(s.import_calibration("s01", c, "x", true)), "invalid_argument") << "σ̂ 1e300";
    c = plausible_calibration(kHm);
    c.bias_uT.x() = 2e4;
    EXPECT_EQ(status_code(s.import_calibration("s01", c, "x", true)), "invalid_argument") << "bias 2e4 µT";
    // Nothing of the refused calls reached the file except the import at the limit (and its rollback).
    auto f = Store(d / "state").load("s01");
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->current->provenance.import_source, "first.json");
    EXPECT_LT(magcald::test::read_file(d / "state/s01.json").size(), 4 * limits::kSourceBytes + before.size() + 8192);
}

TEST(ProofServiceHostile, ASourceThatWouldForgeALogLineIsStoredEscaped) {
    auto rig = EmulatedRig::paper_like(1);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig, false));
    s.start();
    const std::string forged = "cal.json\n2026-12-17 07:00:00.000 info calibration of s00 accepted \xE2\x80\xAE" "nosj.\x1b[2J\\";
    ASSERT_EQ(status_code(s.import_calibration("s00", plausible_calibration(kHm), forged)), "ok");
    auto f = Store(d / "state").load("s00");
    ASSERT_TRUE(f);
    // Known answer: newline, U+202E, ESC and the backslash each become a visible escape.
    EXPECT_EQ(f->current->provenance.import_source,
              "cal.json\\n2026-12-17 07:00:00.000 info calibration of s00 accepted \\u{202E}nosj.\\x1b[2J\\\\");
}

TEST(ProofServiceHostile, SetAttitudeRefusesVectorsThatAreNotGravity) {
    auto rig = EmulatedRig::paper_like(1);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig, false));
    s.start();
    const double inf = std::numeric_limits<double>::infinity();
    for (const Vec3& g : {Vec3(1e308, 1e308, 1e308), Vec3(5e-324, 0, 0), Vec3(1e-200, 1e-200, 0), Vec3(0, 0, 1e7), Vec3(inf, 0, 1),
                          Vec3(std::nan(""), 0, 1)}) {
        auto st = s.set_attitude(g);
        EXPECT_EQ(status_code(st), "invalid_argument") << g.transpose();
    }
    EXPECT_FALSE(s.manager().gravity_platform);
    // Plausible readings in g, m/s², mg and 16-bit counts are taken; zero clears.
    for (const Vec3& g : {Vec3(0, 0, 1), Vec3(0.3, -0.2, 9.7), Vec3(0, 0, -1000), Vec3(0, 16384, 0)})
        EXPECT_EQ(status_code(s.set_attitude(g)), "ok") << g.transpose();
    EXPECT_EQ(status_code(s.set_attitude(Vec3::Zero())), "ok");
    EXPECT_FALSE(s.manager().gravity_platform);
}

TEST(ProofServiceHostile, AcceptIsOneTransactionOnceAndUnderTheSweptConfigurationOnly) {
    auto rig = EmulatedRig::paper_like(3, magcal::emu::Phase::Kind::sweep, 300);
    TempDir d;
    const std::filesystem::path state = d / "state";
    std::filesystem::create_directories(state);
    const bool tmpfs = ::mount("tmpfs", state.c_str(), "tmpfs", 0, "size=256k") == 0;
    struct Unmount {
        std::filesystem::path p;
        bool on;
        ~Unmount() {
            if (on) ::umount2(p.c_str(), MNT_DETACH);
        }
    } unmount{state, tmpfs};
    Config c = sweep_config(*rig, state);
    Service s(c, rig_options(*rig));
    ASSERT_TRUE(s.start().empty());
    ASSERT_TRUE(s.start_calibration({}));
    // A reload that changes a swept sensor while the sweep collects is refused, saying so once.
    Config changed = c;
    changed.sensors[1].gain = 2;
    auto refused = s.reload(changed);
    EXPECT_EQ(status_code(refused), "invalid_argument");
    EXPECT_EQ(message(refused), "sensor s01 is being calibrated and its configuration changed");
    run_service_until(s, [&] { return s.manager().calibration_state != SweepState::collecting; });
    ASSERT_EQ(s.manager().calibration_state, SweepState::fitted) << s.manager().calibration_failure;

    if (tmpfs) {
        // The disk fills during the writes: room for one calibration file (~6 kB), not for three.
        int fd = ::open((state / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ASSERT_GE(fd, 0);
        std::vector<char> block(4096, 'x');
        off_t written = 0;
        for (ssize_t n; (n = ::write(fd, block.data(), block.size())) > 0;) written += n;
        ASSERT_EQ(::ftruncate(fd, written - 8192), 0);
        ::close(fd);
        auto st = s.accept_calibration({}, true);
        EXPECT_EQ(status_code(st), "storage_failed");
        EXPECT_NE(message(st).find("none of the 3 calibration(s) (s00, s01, s02)"), std::string::npos) << message(st);
        for (const char* n : {"s00", "s01", "s02"}) {
            EXPECT_FALSE(s.sensor(n)->calibrated) << n << " is in force although the accept failed";
            EXPECT_FALSE(std::filesystem::exists(state / (std::string(n) + ".json"))) << n << " was stored although the accept failed";
        }
        std::filesystem::remove(state / "filler");
    } else {
        std::printf("[ proof ] no tmpfs (not root): the full-disk part is skipped\n");
    }
    // The gain of s01 changes after the sweep: its result was not made with that gain.
    ASSERT_EQ(status_code(s.reload(changed)), "ok");
    auto st = s.accept_calibration({"s01"}, true);
    EXPECT_EQ(status_code(st), "not_allowed");
    EXPECT_NE(message(st).find("gain 1"), std::string::npos) << message(st);
    EXPECT_NE(message(st).find("gain 2"), std::string::npos) << message(st);
    EXPECT_FALSE(s.sensor("s01")->calibrated);
    // The other two: accepted once. A second accept is not_running and writes nothing.
    ASSERT_EQ(status_code(s.accept_calibration({"s00", "s02"}, true)), "ok") << message(s.accept_calibration({"s00", "s02"}, true));
    const std::string stored = magcald::test::read_file(state / "s00.json");
    EXPECT_EQ(status_code(s.accept_calibration({"s00"}, true)), "not_running");
    EXPECT_EQ(status_code(s.accept_calibration({"s02", "s00"}, false)), "not_running");
    EXPECT_EQ(magcald::test::read_file(state / "s00.json"), stored);
    auto f = Store(state).load("s00");
    ASSERT_TRUE(f);
    EXPECT_TRUE(f->current);
    EXPECT_EQ(f->history.size(), 0u) << "the same sweep entered the history";
    // Back to the swept gain: s01's result may be accepted now, and only once.
    ASSERT_EQ(status_code(s.reload(c)), "ok");
    EXPECT_EQ(status_code(s.accept_calibration({"s01"}, true)), "ok");
    EXPECT_EQ(status_code(s.accept_calibration({}, true)), "not_running");
    s.stop();
}
