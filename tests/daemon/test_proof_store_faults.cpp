// Storage faults against core's Store, beyond test_store.cpp: SIGKILL of a child process at random
// points of Store::save() (the daemon's real path: load, rotate history, atomic write) for several
// sensors; a really full file system (a 64 KiB tmpfs, when the test runs as root and may mount); a
// read-only file system; files truncated at every kind of offset. Known answers: after every kill each
// sensor's file parses, and its current record and history form an unbroken chain of saves (current = k,
// history = k-1, k-2, ...), i.e. exactly the old or the new file; a failed write leaves every byte of the
// previous file and of the other sensors' files as it was; a corrupt file is never used and its bytes are
// kept in the moved-aside copy.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <random>
#include <thread>

#include "core/store.hpp"
#include "store_chain.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::read_file;
using magcald::test::TempDir;
using magcald::test::TmpfsMount;
using magcald::test::chain_of;
using magcald::test::count_files;

namespace {

CalibrationRecord record(int k, const std::string& sensor) { return test::chain_record(k, sensor, 55); }

}  // namespace

TEST(ProofStoreFaults, SigkillDuringSaveLeavesAnUnbrokenChainForEverySensor) {
    // 250 rounds; each round a child process saves sensors p0..p3 in turn, counting on from what is
    // stored, and is SIGKILLed after a random delay: 0..150 ms, or 0..8 saves when a save takes longer
    // (a save with its two fsyncs takes milliseconds here, 10-100× that under TSan on a busy machine;
    // a fixed window there left most rounds killed before their first save completed). History 40 makes
    // a file ~60 kB, so a save is several syscalls and many kills land inside a write (counted through
    // the temp files left behind).
    constexpr int kRounds = 250;
    const std::vector<std::string> sensors = {"p0", "p1", "p2", "p3"};
    TempDir d;
    Store store(d / "state", 40);
    ASSERT_TRUE(store.prepare());
    int window_us = 150000;
    {
        // How long one load + save of a full file takes on this machine and build, in a scratch store.
        Store scratch(d / "scratch", 40);
        ASSERT_TRUE(scratch.prepare());
        for (int k = 1; k <= 41; ++k) ASSERT_TRUE(scratch.save("x", record(k, "x")));
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 42; k <= 45; ++k) {
            ASSERT_TRUE(scratch.load("x"));
            ASSERT_TRUE(scratch.save("x", record(k, "x")));
        }
        const auto save_us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count() / 4;
        window_us = std::max<int>(window_us, static_cast<int>(8 * save_us));
        std::printf("[ proof ] one load + save of a full file: %lld us; kill window 0..%d us\n", static_cast<long long>(save_us), window_us);
    }
    std::mt19937 rng(20261212);
    std::map<std::string, int> last;   // k seen after the previous round
    int mid_write = 0, progressed_rounds = 0;
    // Up to kRounds more while no kill has landed mid-write yet (under TSan only ~1 % do).
    int rounds = 0;
    for (int round = 0; round < kRounds || (mid_write == 0 && round < 2 * kRounds); ++round) {
        rounds = round + 1;
        // The child says when it starts writing, so the random delay counts from there (not from the
        // fork, which under ASan on a busy machine can take longer than the delay itself).
        int ready[2];
        ASSERT_EQ(::pipe(ready), 0);
        pid_t pid = fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            ::close(ready[0]);
            const char go = 1;
            if (::write(ready[1], &go, 1) != 1) _exit(6);
            for (;;)
                for (const auto& s : sensors) {
                    auto f = store.load(s);
                    if (!f) _exit(3);
                    int k = chain_of(*f);
                    if (k < 0) _exit(4);
                    if (!store.save(s, record(k + 1, s))) _exit(5);
                }
        }
        ::close(ready[1]);
        char go = 0;
        ASSERT_EQ(::read(ready[0], &go, 1), 1);
        ::close(ready[0]);
        std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, window_us)(rng)));
        kill(pid, SIGKILL);
        int status = 0;
        waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFSIGNALED(status)) << "round " << round << ": the writer stopped by itself, status " << status;
        if (count_files(d / "state", ".tmp-") > 0) ++mid_write;
        bool progressed = false;
        for (const auto& s : sensors) {
            auto f = store.load(s);
            ASSERT_TRUE(f) << "round " << round << " " << s << ": " << f.error().message;
            int k = chain_of(*f);
            ASSERT_GE(k, 0) << "round " << round << " " << s << ": history is not the chain of saves";
            ASSERT_GE(k, last[s]) << "round " << round << " " << s << ": a saved calibration was lost";
            ASSERT_LE(k, last[s] + 1000000);
            progressed |= k > last[s];
            last[s] = k;
        }
        progressed_rounds += progressed;
        ASSERT_EQ(count_files(d / "state", ".corrupt"), 0) << "round " << round;
        ASSERT_TRUE(store.prepare());   // the daemon's start: removes temp files of the killed writer
        ASSERT_EQ(count_files(d / "state", ".tmp-"), 0);
    }
    std::printf("[ proof ] %d kills, %d landed while a temp file existed (mid-write), %d rounds saved something, "
                "final k: p0=%d p3=%d\n", rounds, mid_write, progressed_rounds, last["p0"], last["p3"]);
    // The kills hit the write itself, not only the gaps between writes (how often depends on the machine:
    // 32-113 of 250 in a plain build, 3-4 under ASan/TSan where loading and serializing dominate).
    EXPECT_GT(mid_write, 0);
    EXPECT_GT(progressed_rounds, rounds / 4);
}

TEST(ProofStoreFaults, FullFileSystemLosesNothing) {
    TempDir d;
    TmpfsMount fs(d / "state", "64k");
    if (!fs.ok()) GTEST_SKIP() << "cannot mount a tmpfs (needs root)";
    Store store(d / "state", 100);
    ASSERT_TRUE(store.save("q0", record(1, "q0")));
    ASSERT_TRUE(store.save("q1", record(1, "q1")));
    // Fill the file system with q1's history until a save fails with ENOSPC.
    std::string q0_before = read_file(d / "state/q0.json"), q1_before;
    magcal::Status s;
    int k = 2;
    for (; k < 1000; ++k) {
        q1_before = read_file(d / "state/q1.json");
        s = store.save("q1", record(k, "q1"));
        if (!s) break;
    }
    ASSERT_FALSE(s) << "64 KiB never filled";
    EXPECT_EQ(s.error().code, "storage_failed");
    EXPECT_NE(s.error().message.find("No space left on device"), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find("the previous file is unchanged"), std::string::npos) << s.error().message;
    EXPECT_EQ(read_file(d / "state/q1.json"), q1_before);
    EXPECT_EQ(read_file(d / "state/q0.json"), q0_before);
    EXPECT_EQ(count_files(d / "state", ".tmp-"), 0);   // the failed temp file is gone, space is back
    auto f = store.load("q1");
    ASSERT_TRUE(f);
    EXPECT_EQ(chain_of(*f), k - 1);
    // A small save still fits once space is back (q0 is small): the store is usable after ENOSPC.
    EXPECT_TRUE(store.save("q0", record(2, "q0")));
}

TEST(ProofStoreFaults, ReadOnlyFileSystemRefusesWritesAndKeepsReading) {
    TempDir d;
    TmpfsMount fs(d / "state", "1m");
    if (!fs.ok()) GTEST_SKIP() << "cannot mount a tmpfs (needs root)";
    Store store(d / "state");
    ASSERT_TRUE(store.save("r0", record(1, "r0")));
    d.write("state/r1.json", "{ this is not json");
    const std::string r0 = read_file(d / "state/r0.json");
    ASSERT_TRUE(fs.remount_read_only());
    magcal::Status s = store.save("r0", record(2, "r0"));
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, "storage_failed");
    EXPECT_NE(s.error().message.find("Read-only file system"), std::string::npos) << s.error().message;
    auto f = store.load("r0");
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(chain_of(*f), 1);
    // A corrupt file on a read-only file system: reported, not used, left in place (cannot be moved).
    auto c = store.load("r1");
    ASSERT_FALSE(c);
    EXPECT_EQ(c.error().code, "corrupt");
    EXPECT_NE(c.error().message.find("left in place"), std::string::npos) << c.error().message;
    EXPECT_FALSE(store.save("r1", record(1, "r1")));
    ASSERT_TRUE(fs.remount_read_write());
    EXPECT_EQ(read_file(d / "state/r0.json"), r0);
    EXPECT_EQ(read_file(d / "state/r1.json"), "{ this is not json");
}

TEST(ProofStoreFaults, TruncatedFilesAreNeverUsedAndTheirBytesAreKept) {
    // A file cut at 60 offsets across its length (what a non-atomic writer would leave): load() refuses
    // each one, and the moved-aside copy holds exactly the bytes that were there (nothing deleted), even
    // when several corrupt copies of one sensor appear within the same second.
    TempDir d;
    Store store(d / "state");
    ASSERT_TRUE(store.save("t0", record(1, "t0")));
    ASSERT_TRUE(store.save("t0", record(2, "t0")));
    const std::string good = read_file(d / "state/t0.json");
    int refused = 0;
    for (int i = 0; i < 60; ++i) {
        std::size_t cut = good.size() * static_cast<std::size_t>(i) / 60;
        d.write("state/t0.json", good.substr(0, cut));
        auto f = store.load("t0");
        if (cut == 0) {   // an empty file is corrupt too (a zero-length file is what a crash before write leaves)
            ASSERT_FALSE(f);
        }
        ASSERT_FALSE(f) << "cut at " << cut << " of " << good.size() << " was accepted";
        EXPECT_EQ(f.error().code, "corrupt");
        ++refused;
    }
    EXPECT_EQ(refused, 60);
    // Every cut is kept: 60 moved-aside files, each a prefix of the good text.
    int kept = 0;
    for (auto& e : std::filesystem::directory_iterator(d / "state")) {
        if (e.path().filename().string().find("t0.json.corrupt-") == std::string::npos) continue;
        std::string bytes = read_file(e.path());
        EXPECT_EQ(good.compare(0, bytes.size(), bytes), 0);
        ++kept;
    }
    EXPECT_EQ(kept, 60);
    EXPECT_FALSE(std::filesystem::exists(d / "state/t0.json"));
}
