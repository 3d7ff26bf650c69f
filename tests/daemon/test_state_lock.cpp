// One magcald per state directory (core/state_lock.hpp). flock(2) locks belong to an open file
// description, so a second acquire in this same process meets the first as another instance would.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include "core/state_lock.hpp"
#include "temp_dir.hpp"

using magcald::StateLock;
using magcald::test::TempDir;

namespace {
std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}
}  // namespace

// Known answers: the holder's pid is in the file; the second attempt fails with code "locked", names the
// lock file and that pid, and leaves the file as it was; once the holder is gone the lock is free.
TEST(StateLock, SecondHolderIsRefusedAndToldWhoHoldsIt) {
    TempDir d;
    const auto dir = d / "state";   // created by acquire, as Store::prepare would
    const std::string me = std::to_string(::getpid());
    {
        auto first = StateLock::acquire(dir);
        ASSERT_TRUE(first) << first.error().message;
        EXPECT_EQ(first->path(), dir / "magcald.lock");
        EXPECT_EQ(slurp(dir / "magcald.lock"), me + "\n");

        auto second = StateLock::acquire(dir);
        ASSERT_FALSE(second);
        EXPECT_EQ(second.error().code, "locked");
        EXPECT_NE(second.error().message.find((dir / "magcald.lock").string()), std::string::npos) << second.error().message;
        EXPECT_NE(second.error().message.find("locked by pid " + me), std::string::npos) << second.error().message;
        EXPECT_EQ(slurp(dir / "magcald.lock"), me + "\n");   // the loser wrote nothing
    }
    auto again = StateLock::acquire(dir);
    EXPECT_TRUE(again) << again.error().message;
}

// A symlink planted as the lock file is not followed (so nothing outside the directory is truncated).
TEST(StateLock, SymlinkIsNotFollowed) {
    TempDir d;
    d.write("victim", "keep me\n");
    std::filesystem::create_directories(d / "state");
    std::filesystem::create_symlink(d / "victim", d / "state/magcald.lock");
    auto lock = StateLock::acquire(d / "state");
    ASSERT_FALSE(lock);
    EXPECT_EQ(lock.error().code, "storage_failed");
    EXPECT_EQ(slurp(d / "victim"), "keep me\n");
}
