// The emulated hardware's state shared across processes (a mapped file): what one process selects
// or writes, the next one sees; the epoch (platform clock) is the first process's; a process that
// dies holding the lock does not wedge the others; a changed emulation file starts a new world.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "emulation/hardware.hpp"
#include "io/emu_rig.hpp"

using namespace magcal;

namespace {

struct TempFile {
    std::string path;
    TempFile() {
        char tmpl[] = "/tmp/magcal-hw-state-XXXXXX";
        const int fd = mkstemp(tmpl);
        ::close(fd);
        ::unlink(tmpl);   // open_file creates it
        path = tmpl;
    }
    ~TempFile() { ::unlink(path.c_str()); }
};

std::unique_ptr<emu::Hardware> open_world(const std::string& path, std::uint64_t key) {
    const auto cfg = rig::rig_config();
    auto st = emu::SharedState::open_file(path, key, emu::Hardware::mux_count(cfg), emu::Hardware::chip_count(cfg));
    EXPECT_TRUE(st.ok()) << st.error().message;
    auto hw = emu::Hardware::create(cfg, [](std::size_t i, double, std::uint64_t n) { return rig::rig_field(i, n); },
                                    std::move(st.value()));
    EXPECT_TRUE(hw.ok());
    return std::move(hw.value());
}

// Runs fn in a child process; returns its exit code.
template <typename F>
int in_child(F fn) {
    const pid_t pid = fork();
    if (pid == 0) _exit(fn());
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 100;
}

}  // namespace

TEST(HwSharedState, MuxSelectionAndRegistersPersistAcrossProcesses) {
    TempFile f;
    // Process 1 selects 0x70 channel 6 and sets sensor s06's gain to 5, then exits.
    ASSERT_EQ(in_child([&] {
                  auto hw = open_world(f.path, 42);
                  const std::uint8_t sel = 0x40, gain[2] = {0x01, 0xa0};
                  if (hw->bus(1)->write(0x70, std::span(&sel, 1))) return 1;
                  if (hw->bus(1)->write(0x1e, gain)) return 2;
                  return hw->state().fresh() ? 0 : 3;   // it created the world
              }),
              0);
    // Process 2 (this one) reads through the selection it never made.
    auto hw = open_world(f.path, 42);
    EXPECT_FALSE(hw->state().fresh());
    const std::uint8_t reg = 0x01;
    std::uint8_t crb = 0;
    ASSERT_FALSE(hw->bus(1)->write_read(0x1e, std::span(&reg, 1), std::span(&crb, 1)));
    EXPECT_EQ(crb, 0xa0);
    EXPECT_EQ(hw->bus(1)->muxes()[0].control(), 0x40);
}

TEST(HwSharedState, EpochIsTheFirstProcesses) {
    TempFile f;
    auto first = open_world(f.path, 7);
    const auto epoch = first->state().epoch_ns();
    int pipefd[2];
    ASSERT_EQ(pipe(pipefd), 0);
    ASSERT_EQ(in_child([&] {
                  auto hw = open_world(f.path, 7);
                  const auto e = hw->state().epoch_ns();
                  return ::write(pipefd[1], &e, sizeof e) == sizeof e ? 0 : 1;
              }),
              0);
    std::int64_t child_epoch = 0;
    ASSERT_EQ(::read(pipefd[0], &child_epoch, sizeof child_epoch), static_cast<ssize_t>(sizeof child_epoch));
    EXPECT_EQ(child_epoch, epoch);
    ::close(pipefd[0]);
    ::close(pipefd[1]);
}

TEST(HwSharedState, ALockHolderThatDiesDoesNotWedgeOthers) {
    TempFile f;
    auto hw = open_world(f.path, 9);
    ASSERT_EQ(in_child([&] {
                  auto mine = open_world(f.path, 9);
                  mine->state().lock();
                  _exit(0);   // dies holding the adapter lock
                  return 0;
              }),
              0);
    // Robust mutex: the next transaction gets EOWNERDEAD, repairs the lock and proceeds.
    const std::uint8_t sel = 0x01;
    EXPECT_FALSE(hw->bus(1)->write(0x70, std::span(&sel, 1)));
    EXPECT_FALSE(hw->bus(1)->write(0x70, std::span(&sel, 1)));
}

TEST(HwSharedState, AChangedEmulationFileStartsANewWorld) {
    TempFile f;
    {
        auto hw = open_world(f.path, 1);
        const std::uint8_t sel = 0x02;
        ASSERT_FALSE(hw->bus(1)->write(0x70, std::span(&sel, 1)));
    }
    auto same = open_world(f.path, 1);
    EXPECT_FALSE(same->state().fresh());
    EXPECT_EQ(same->bus(1)->muxes()[0].control(), 0x02);
    auto changed = open_world(f.path, 2);   // other layout key: everything at power-on again
    EXPECT_TRUE(changed->state().fresh());
    EXPECT_EQ(changed->bus(1)->muxes()[0].control(), 0x00);
}

TEST(HwSharedState, DefaultPathIsPerUserAndFileUnlessOverridden) {
    const char* old = std::getenv("MAGCALD_EMULATION_STATE");
    std::string saved = old ? old : "";
    unsetenv("MAGCALD_EMULATION_STATE");
    const auto a = emu::SharedState::default_path_for("/a/paper.toml");
    const auto b = emu::SharedState::default_path_for("/b/paper.toml");
    EXPECT_NE(a, b);
    EXPECT_NE(a.find("magcald-emu-" + std::to_string(getuid()) + "-"), std::string::npos);
    setenv("MAGCALD_EMULATION_STATE", "/tmp/x-state", 1);
    EXPECT_EQ(emu::SharedState::default_path_for("/a/paper.toml"), "/tmp/x-state");
    if (old) setenv("MAGCALD_EMULATION_STATE", saved.c_str(), 1); else unsetenv("MAGCALD_EMULATION_STATE");
}

// read_epoch_ns (magcald-emu-clock): the epoch the world's creator wrote, read without joining the world;
// a file with no world yet (or none at all) is an error, not a zero epoch.
TEST(HwSharedState, EpochIsReadFromTheFileWithoutOpeningTheWorld) {
    TempFile f;
    EXPECT_FALSE(emu::SharedState::read_epoch_ns(f.path).ok());   // no file yet
    auto hw = open_world(f.path, 42);
    const auto epoch = emu::SharedState::read_epoch_ns(f.path);
    ASSERT_TRUE(epoch.ok()) << epoch.error().message;
    EXPECT_EQ(epoch.value(), hw->state().epoch_ns());
    EXPECT_GT(epoch.value(), 0);
    TempFile blank;
    { std::FILE* out = std::fopen(blank.path.c_str(), "w"); std::fputs("not a world", out); std::fclose(out); }
    const auto bad = emu::SharedState::read_epoch_ns(blank.path);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.error().message.find("not an initialised emulation state"), std::string::npos) << bad.error().message;
}
