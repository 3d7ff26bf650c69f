// The store under hostile and careless use: the writer refuses what the reader would refuse (a file
// beyond the 4 MiB limit), a multi-sensor save is all-or-nothing on a full disk and across SIGKILLs,
// state files that are links, FIFOs, foreign-owned or writable by others are never read nor replaced,
// and Rollback far beyond the history says how many earlier calibrations there are.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <random>
#include <thread>

#include "core/limits.hpp"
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


std::vector<std::pair<std::string, CalibrationRecord>> next_of(const Store& store, const std::vector<std::string>& sensors) {
    std::vector<std::pair<std::string, CalibrationRecord>> out;
    for (const auto& s : sensors) out.emplace_back(s, test::chain_record(chain_of(*store.load(s)) + 1, s));
    return out;
}

// Fills the file system of `dir` and then frees `free_bytes` of the filler again.
void fill_leaving(const std::filesystem::path& dir, off_t free_bytes) {
    int fd = ::open((dir / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    std::vector<char> block(4096, 'x');
    off_t written = 0;
    for (ssize_t n; (n = ::write(fd, block.data(), block.size())) > 0;) written += n;
    ASSERT_GT(written, free_bytes);
    ASSERT_EQ(::ftruncate(fd, written - free_bytes), 0);
    ::close(fd);
}

}  // namespace

TEST(ProofStoreHostile, WriterRefusesAFileTheReaderWouldRefuse) {
    // Known answer: a record whose text alone is beyond the reader's 4 MiB limit is not written; the
    // file in force and its history stay, and the next save works.
    TempDir d;
    Store store(d / "state", 5);
    ASSERT_TRUE(store.save("p0", test::chain_record(1, "p0")));
    ASSERT_TRUE(store.save("p0", test::chain_record(2, "p0")));
    const std::string before = read_file(d / "state/p0.json");
    CalibrationRecord huge = test::chain_record(3, "p0");
    huge.provenance.origin = "import";
    huge.provenance.import_source = std::string(limits::kCalibrationFileBytes + 1, 'a');
    auto st = store.save("p0", huge);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, "storage_failed");
    EXPECT_NE(st.error().message.find(std::to_string(limits::kCalibrationFileBytes)), std::string::npos) << st.error().message;
    EXPECT_EQ(read_file(d / "state/p0.json"), before);
    ASSERT_TRUE(store.save("p0", test::chain_record(3, "p0")));
    auto f = store.load("p0");
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(chain_of(*f), 3);
    EXPECT_EQ(f->history.size(), 2u);
    EXPECT_EQ(count_files(d / "state", ".corrupt"), 0);
}

TEST(ProofStoreHostile, SaveAllOnAFullDiskChangesNothing) {
    TempDir d;
    TmpfsMount fs(d / "state", "256k");
    if (!fs.ok()) GTEST_SKIP() << "cannot mount a tmpfs (needs root)";
    const std::vector<std::string> sensors = {"p0", "p1", "p2"};
    Store store(d / "state", 20);
    for (int k = 1; k <= 8; ++k)
        for (const auto& s : sensors) ASSERT_TRUE(store.save(s, test::chain_record(k, s)));
    std::map<std::string, std::string> before;
    for (const auto& s : sensors) before[s] = read_file(d / "state" / (s + ".json"));
    // Room for about one new file (each is ~16 kB here), not for three.
    const auto one = static_cast<off_t>(before["p0"].size());
    fill_leaving(d / "state", one + one / 2);
    auto st = store.save_all(next_of(store, sensors));
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, "storage_failed");
    EXPECT_NE(st.error().message.find("nothing was stored"), std::string::npos) << st.error().message;
    EXPECT_NE(st.error().message.find("No space left on device"), std::string::npos) << st.error().message;
    for (const auto& s : sensors) EXPECT_EQ(read_file(d / "state" / (s + ".json")), before[s]) << s;
    EXPECT_EQ(count_files(d / "state", ".tmp-"), 0);
    EXPECT_EQ(count_files(d / "state", ".bak-"), 0);
    EXPECT_EQ(count_files(d / "state", ".transaction"), 0);
    std::filesystem::remove(d / "state/filler");
    ASSERT_TRUE(store.save_all(next_of(store, sensors)));
    for (const auto& s : sensors) EXPECT_EQ(chain_of(*store.load(s)), 9) << s;
    EXPECT_EQ(count_files(d / "state", ".bak-") + count_files(d / "state", ".transaction"), 0);
}

TEST(ProofStoreHostile, SaveAllKilledAnywhereIsAllOldOrAllNewAfterTheNextStart) {
    // 60 rounds: a child saves p0..p3 as one transaction again and again, killed after a random 0..100 ms;
    // prepare() (the daemon's start) then finds every sensor at the same save counter.
    constexpr int kRounds = 60;
    const std::vector<std::string> sensors = {"p0", "p1", "p2", "p3"};
    TempDir d;
    Store store(d / "state", 30);
    ASSERT_TRUE(store.prepare());
    std::mt19937 rng(20261217);
    int last = 0, mid_commit = 0;
    for (int round = 0; round < kRounds; ++round) {
        int ready[2];
        ASSERT_EQ(::pipe(ready), 0);
        pid_t pid = fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            ::close(ready[0]);
            const char go = 1;
            if (::write(ready[1], &go, 1) != 1) _exit(6);
            for (;;)
                if (!store.save_all(next_of(store, sensors))) _exit(5);
        }
        ::close(ready[1]);
        char go = 0;
        ASSERT_EQ(::read(ready[0], &go, 1), 1);
        ::close(ready[0]);
        std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 100000)(rng)));
        kill(pid, SIGKILL);
        int status = 0;
        waitpid(pid, &status, 0);
        ASSERT_TRUE(WIFSIGNALED(status)) << "round " << round << ": the writer stopped by itself, status " << status;
        if (count_files(d / "state", ".transaction") > 0) ++mid_commit;
        ASSERT_TRUE(store.prepare());
        int k = -2;
        for (const auto& s : sensors) {
            auto f = store.load(s);
            ASSERT_TRUE(f) << "round " << round << " " << s << ": " << f.error().message;
            const int ks = chain_of(*f);
            ASSERT_GE(ks, 0) << "round " << round << " " << s << ": history is not the chain of saves";
            if (k == -2) k = ks;
            ASSERT_EQ(ks, k) << "round " << round << ": " << s << " is at save " << ks << ", the others at " << k;
        }
        ASSERT_GE(k, last);
        last = k;
        ASSERT_EQ(count_files(d / "state", ".tmp-") + count_files(d / "state", ".bak-") + count_files(d / "state", ".transaction"), 0);
    }
    std::printf("[ proof ] %d kills, %d inside a commit (journal present), final save %d\n", kRounds, mid_commit, last);
    EXPECT_GT(last, 0);
}

TEST(ProofStoreHostile, UntrustedStateFilesAreNeitherReadNorReplaced) {
    TempDir d;
    Store store(d / "state", 5);
    ASSERT_TRUE(store.save("p9", test::chain_record(1, "p9")));
    const std::string valid = read_file(d / "state/p9.json");
    // A link to a file the daemon should never read through (as /etc/shadow would be).
    d.write("secret", "root:$6$...:19000:0:99999:7:::\n");
    std::filesystem::create_symlink(d / "secret", d / "state/p0.json");
    // World-writable and group-writable copies of a valid file.
    for (const char* n : {"p1", "p2"}) {
        d.write(std::string("state/") + n + ".json", std::string(valid).replace(valid.find("\"p9\""), 4, std::string("\"") + n + "\""));
    }
    ::chmod((d / "state/p1.json").c_str(), 0666);
    ::chmod((d / "state/p2.json").c_str(), 0664);
    ASSERT_EQ(::mkfifo((d / "state/p3.json").c_str(), 0600), 0);
    struct Case {
        const char* sensor;
        const char* why;
    };
    std::vector<Case> cases = {{"p0", "symbolic link"}, {"p1", "writable by every user"}, {"p2", "writable by its group"},
                               {"p3", "not a regular file"}};
    if (::geteuid() == 0) {
        d.write("state/p4.json", std::string(valid).replace(valid.find("\"p9\""), 4, "\"p4\""));
        ASSERT_EQ(::chown((d / "state/p4.json").c_str(), 65534, 65534), 0);
        cases.push_back({"p4", "owned by uid 65534"});
    }
    for (const Case& c : cases) {
        const auto path = d / "state" / (std::string(c.sensor) + ".json");
        const auto before = std::filesystem::symlink_status(path);
        auto f = store.load(c.sensor);   // a FIFO must not block: nothing is read from it
        ASSERT_FALSE(f) << c.sensor;
        EXPECT_EQ(f.error().code, "untrusted") << c.sensor;
        EXPECT_NE(f.error().message.find(c.why), std::string::npos) << c.sensor << ": " << f.error().message;
        EXPECT_NE(f.error().message.find(path.string()), std::string::npos) << f.error().message;
        auto st = store.save(c.sensor, test::chain_record(2, c.sensor));
        EXPECT_FALSE(st) << c.sensor << ": an untrusted file was replaced";
        EXPECT_EQ(std::filesystem::symlink_status(path).type(), before.type()) << c.sensor;
        EXPECT_EQ(std::filesystem::symlink_status(path).permissions(), before.permissions()) << c.sensor;
    }
    EXPECT_EQ(read_file(d / "secret"), "root:$6$...:19000:0:99999:7:::\n");
    EXPECT_EQ(count_files(d / "state", ".corrupt"), 0);
}

TEST(ProofStoreHostile, RollbackFarBeyondTheHistorySaysHowManyThereAre) {
    TempDir d;
    Store store(d / "state", 5);
    for (int k = 1; k <= 3; ++k) ASSERT_TRUE(store.save("p0", test::chain_record(k, "p0")));
    auto r = store.rollback("p0", std::int64_t{1} << 31);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, "invalid_argument");
    EXPECT_NE(r.error().message.find("has 2 earlier calibration(s); expected n from 1 to 2 (got 2147483648)"), std::string::npos)
        << r.error().message;
}
