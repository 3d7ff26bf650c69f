// `magcalctl field` (daemon/magcalctl/cmd_field.cpp), driven through CLI11 exactly as magcalctl's main
// does. Known answers: the Zurich point (toolchain.md §3) and the documented JSON keys.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <iostream>
#include <sstream>

#include "cmd_field.hpp"   // the real subcommand, from magcalctl_commands
#include "geo/decimal_year.hpp"
#include "geo_test_paths.hpp"

namespace {

struct Run {
    int rc = 0;
    std::string out, err;
};

Run run(std::vector<std::string> args) {
    CLI::App app{"magcalctl"};
    app.require_subcommand(1);
    register_field_command(app);
    args.insert(args.begin(), "magcalctl");
    std::vector<const char*> argv;
    for (auto& a : args) argv.push_back(a.c_str());
    std::ostringstream out, err;
    auto* old_out = std::cout.rdbuf(out.rdbuf());
    auto* old_err = std::cerr.rdbuf(err.rdbuf());
    Run r;
    try {
        app.parse(static_cast<int>(argv.size()), argv.data());
    } catch (const CLI::ParseError& e) {
        r.rc = app.exit(e, out, err);
    }
    std::cout.rdbuf(old_out);
    std::cerr.rdbuf(old_err);
    r.out = out.str();
    r.err = err.str();
    return r;
}

}  // namespace

TEST(FieldCommand, JsonHasTheIssueKeysAndZurichValues) {
    auto r = run({"field", "--lat", "47.3769", "--lon", "8.5417", "--alt", "400", "--date", "2025-07-01", "--json",
                  "--model-dir", shipped_model_dir()});
    ASSERT_EQ(r.rc, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* k : {"total_nT", "horizontal_nT", "north_nT", "east_nT", "down_nT", "declination_deg",
                          "inclination_deg", "model", "valid"})
        EXPECT_TRUE(j.contains(k)) << k;
    EXPECT_FALSE(j.contains("warning"));   // only when not valid
    EXPECT_NEAR(j["total_nT"].get<double>(), 48336.4, 0.05);
    EXPECT_NEAR(j["horizontal_nT"].get<double>(), 21573.9, 0.05);
    EXPECT_NEAR(j["north_nT"].get<double>(), 21534.0, 0.05);
    EXPECT_NEAR(j["east_nT"].get<double>(), 1310.5, 0.05);
    EXPECT_NEAR(j["down_nT"].get<double>(), 43254.8, 0.05);
    EXPECT_NEAR(j["declination_deg"].get<double>(), 3.48, 0.005);
    EXPECT_NEAR(j["inclination_deg"].get<double>(), 63.49, 0.005);
    EXPECT_EQ(j["model"], "wmm2025");
    EXPECT_EQ(j["valid"], true);
}

TEST(FieldCommand, OutOfWindowSaysSoInJsonAndText) {
    auto j = run({"field", "--lat", "51.08", "--lon", "-114.13", "--date", "2031.0", "--json", "--model-dir",
                  shipped_model_dir()});
    ASSERT_EQ(j.rc, 0);
    const auto o = nlohmann::json::parse(j.out);
    EXPECT_EQ(o["valid"], false);
    EXPECT_NE(o["warning"].get<std::string>().find("validity window"), std::string::npos);

    auto t = run({"field", "--lat", "51.08", "--lon", "-114.13", "--date", "2031.0", "--model-dir", shipped_model_dir()});
    ASSERT_EQ(t.rc, 0);
    EXPECT_NE(t.out.find("valid         NO:"), std::string::npos) << t.out;
    EXPECT_NE(t.err.find("warning"), std::string::npos);
}

TEST(FieldCommand, Igrf14ByName) {
    auto r = run({"field", "--lat", "80", "--lon", "0", "--date", "2025.0", "--model", "igrf14", "--json",
                  "--model-dir", shipped_model_dir()});
    ASSERT_EQ(r.rc, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["model"], "igrf14");
    EXPECT_NEAR(j["total_nT"].get<double>(), 55170.2, 0.05);
}

TEST(FieldCommand, ErrorsAreOneLineAndExitCodeOne) {
    auto bad_date = run({"field", "--lat", "0", "--lon", "0", "--date", "2025-02-30", "--model-dir", shipped_model_dir()});
    EXPECT_EQ(bad_date.rc, 1);
    EXPECT_TRUE(bad_date.out.empty());
    EXPECT_NE(bad_date.err.find("2025-02-30"), std::string::npos);
    EXPECT_EQ(std::count(bad_date.err.begin(), bad_date.err.end(), '\n'), 1);

    auto no_model = run({"field", "--lat", "0", "--lon", "0", "--date", "2026.0", "--model", "wmm1999", "--model-dir",
                         shipped_model_dir()});
    EXPECT_EQ(no_model.rc, 1);
    EXPECT_NE(no_model.err.find("not found"), std::string::npos);

    auto lat = run({"field", "--lat", "95", "--lon", "0"});
    EXPECT_NE(lat.rc, 0);                  // CLI11's range check
    auto missing = run({"field", "--lon", "0"});
    EXPECT_NE(missing.rc, 0);              // --lat is required
}

TEST(FieldCommand, TodayIsAnIsoDate) {
    const std::string d = magcald::today_utc();
    ASSERT_EQ(d.size(), 10u);
    EXPECT_TRUE(magcal::geo::parse_date(d).ok());
}
