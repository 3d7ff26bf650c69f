// Known answers: the documented search order (model_locator.hpp) on directories made for the test.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <cstdlib>
#include <unistd.h>

#include "geo/model_locator.hpp"

namespace fs = std::filesystem;
using magcal::geo::ModelSearch;

namespace {

class LocatorTest : public ::testing::Test {
protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() / ("magcal_locator_" + std::to_string(::getpid()));
        fs::create_directories(root_);
        for (const char* d : {"a", "b", "c", "half"}) fs::create_directories(root_ / d);
        touch("b/wmm2025.wmm");
        touch("b/wmm2025.wmm.cof");
        touch("c/wmm2025.wmm");
        touch("c/wmm2025.wmm.cof");
        touch("half/wmm2025.wmm");   // no .cof: not a usable model
    }
    void TearDown() override { fs::remove_all(root_); }
    void touch(const std::string& rel) { std::ofstream(root_ / rel) << "x"; }
    std::string dir(const char* d) const { return (root_ / d).string(); }
    fs::path root_;
};

}  // namespace

TEST_F(LocatorTest, BuiltInDirectoriesInOrderFirstCompleteWins) {
    ModelSearch s;
    s.built_in_dirs = {dir("a"), dir("half"), dir("c"), dir("b")};
    EXPECT_EQ(magcal::geo::locate_model_dir("wmm2025", s).value(), dir("c"));
}

TEST_F(LocatorTest, EnvironmentBeatsBuiltIns) {
    ModelSearch s;
    s.env_dir = dir("b");
    s.built_in_dirs = {dir("c")};
    EXPECT_EQ(magcal::geo::locate_model_dir("wmm2025", s).value(), dir("b"));
}

TEST_F(LocatorTest, EnvironmentWithoutTheModelFallsThrough) {
    // $GEOGRAPHICLIB_MAGNETIC_PATH is shared with other GeographicLib programs (model_locator.hpp).
    ModelSearch s;
    s.env_dir = dir("a");
    s.built_in_dirs = {dir("c")};
    EXPECT_EQ(magcal::geo::locate_model_dir("wmm2025", s).value(), dir("c"));
}

TEST_F(LocatorTest, DefaultSearchReadsTheEnvironment) {
    ::setenv("GEOGRAPHICLIB_MAGNETIC_PATH", dir("b").c_str(), 1);
    const ModelSearch s = magcal::geo::default_model_search();
    ::unsetenv("GEOGRAPHICLIB_MAGNETIC_PATH");
    ASSERT_TRUE(s.env_dir.has_value());
    EXPECT_EQ(*s.env_dir, dir("b"));
    EXPECT_EQ(magcal::geo::candidate_dirs(s).front(), dir("b"));
    EXPECT_FALSE(magcal::geo::default_model_search().env_dir.has_value());
}

TEST_F(LocatorTest, ExplicitDirectoryIsTheOnlyCandidate) {
    ModelSearch s;
    s.explicit_dir = dir("a");      // empty directory
    s.env_dir = dir("b");
    s.built_in_dirs = {dir("c")};
    auto r = magcal::geo::locate_model_dir("wmm2025", s);
    ASSERT_FALSE(r.ok());           // a wrong explicit path is an error, never a silent fallback
    EXPECT_EQ(r.error().code, "model_not_found");
    EXPECT_NE(r.error().message.find(dir("a")), std::string::npos);
    EXPECT_EQ(r.error().message.find(dir("b")), std::string::npos);
}

TEST_F(LocatorTest, NotFoundListsEveryDirectoryTried) {
    ModelSearch s;
    s.env_dir = dir("a");
    s.built_in_dirs = {dir("half")};
    auto r = magcal::geo::locate_model_dir("igrf14", s);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, "model_not_found");
    EXPECT_NE(r.error().message.find(dir("a")), std::string::npos);
    EXPECT_NE(r.error().message.find(dir("half")), std::string::npos);
}

TEST_F(LocatorTest, NamesWithPathSeparatorsAreRejected) {
    ModelSearch s;
    s.built_in_dirs = {dir("b")};
    for (const char* bad : {"", "../b/wmm2025", "b/wmm2025", ".."})
        EXPECT_EQ(magcal::geo::locate_model_dir(bad, s).error().code, "bad_model_name") << bad;
}

TEST(ModelLocatorDefaults, BuiltInCandidatesAreInstalledThenBuildThenSource) {
    const ModelSearch s = magcal::geo::default_model_search();
    ASSERT_EQ(s.built_in_dirs.size(), 3u);
    EXPECT_NE(s.built_in_dirs[0].find("magcald/magnetic"), std::string::npos);   // ${datadir}/magcald/magnetic
    EXPECT_EQ(s.built_in_dirs[1], std::string(MAGCAL_BINARY_DIR) + "/data/magnetic");
    EXPECT_EQ(s.built_in_dirs[2], std::string(MAGCAL_SOURCE_DIR) + "/data/magnetic");
}
