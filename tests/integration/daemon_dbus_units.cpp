// Unit tests of the daemon's D-Bus glue that need no bus: the authorization decision, the
// PropertiesChanged change tracker, argument checks and the errc -> D-Bus error name mapping.
#include <gtest/gtest.h>

#include <grp.h>

#include <cmath>
#include <limits>

#include <sdbus-c++/Error.h>

#include "authorization.hpp"
#include "fingerprint.hpp"
#include "manager_object.hpp"
#include "names.hpp"

namespace magcald::dbus {
namespace {

// Known answer: gid 100 is "users" on Debian (base-passwd); the tests look it up rather than assume.
std::string group_name_of(gid_t gid) {
    const group* g = getgrgid(gid);
    return g ? g->gr_name : "";
}

TEST(Authorization, RootMayAlwaysControl) {
    CallerCredentials root{0, 0, {}, true};
    EXPECT_TRUE(may_control(root, "no-such-group-xyz"));
    EXPECT_TRUE(may_control(root, ""));
}

TEST(Authorization, MemberByPrimaryOrSupplementaryGroup) {
    std::string users = group_name_of(100);
    if (users.empty()) GTEST_SKIP() << "no group with gid 100 on this machine";
    EXPECT_TRUE(may_control(CallerCredentials{65534, 100, {}, true}, users));         // primary group
    EXPECT_TRUE(may_control(CallerCredentials{65534, 65534, {5, 100}, true}, users));  // supplementary
}

TEST(Authorization, OthersAreDenied) {
    std::string users = group_name_of(100);
    if (users.empty()) GTEST_SKIP() << "no group with gid 100 on this machine";
    EXPECT_FALSE(may_control(CallerCredentials{65534, 65534, {}, true}, users));
    EXPECT_FALSE(may_control(CallerCredentials{1000, 1000, {4, 24}, true}, users));
    // An unknown control group admits only root.
    EXPECT_FALSE(may_control(CallerCredentials{65534, 100, {100}, true}, "no-such-group-xyz"));
    EXPECT_FALSE(may_control(CallerCredentials{65534, 100, {100}, true}, ""));
}

TEST(ChangeTracker, FirstSnapshotIsTheBaseline) {
    ChangeTracker t;
    EXPECT_TRUE(t.changed({{"A", "1"}, {"B", "x"}}).empty());
}

TEST(ChangeTracker, ReportsExactlyTheChangedProperties) {
    ChangeTracker t;
    t.changed({{"A", fp(1.0)}, {"B", fp(std::string("x"))}, {"C", fp(true)}});
    auto c = t.changed({{"A", fp(2.0)}, {"B", fp(std::string("x"))}, {"C", fp(false)}});
    EXPECT_EQ(c, (std::vector<std::string>{"A", "C"}));
    EXPECT_TRUE(t.changed({{"A", fp(2.0)}, {"B", fp(std::string("x"))}, {"C", fp(false)}}).empty());
}

TEST(ChangeTracker, NaNEqualsNaNSoUnknownValuesDoNotFlood) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    ChangeTracker t;
    t.changed({{"Heading", fp(nan)}, {"Field", fp(magcal::Vec3(nan, nan, nan))}});
    EXPECT_TRUE(t.changed({{"Heading", fp(nan)}, {"Field", fp(magcal::Vec3(nan, nan, nan))}}).empty());
    EXPECT_EQ(t.changed({{"Heading", fp(12.5)}, {"Field", fp(magcal::Vec3(nan, nan, nan))}}),
              (std::vector<std::string>{"Heading"}));
}

TEST(SensorList, EmptyAndDuplicateNamesAreInvalidArguments) {
    EXPECT_NO_THROW(check_sensor_list({}, "M"));
    EXPECT_NO_THROW(check_sensor_list({"s00", "s01"}, "M"));
    try {
        check_sensor_list({"s00", "s00"}, "StartCalibration");
        FAIL() << "duplicate accepted";
    } catch (const sdbus::Error& e) {
        EXPECT_EQ(e.getName(), error::kInvalidArgument);
        EXPECT_NE(e.getMessage().find("s00"), std::string::npos);
    }
    EXPECT_THROW(check_sensor_list({"s00", ""}, "M"), sdbus::Error);
}

TEST(ErrorNames, EveryServiceCodeMapsToItsDbusName) {
    EXPECT_STREQ(error_name_for("unknown_sensor"), "org.magcald.Error.UnknownSensor");
    EXPECT_STREQ(error_name_for("already_running"), "org.magcald.Error.AlreadyRunning");
    EXPECT_STREQ(error_name_for("not_running"), "org.magcald.Error.NotRunning");
    EXPECT_STREQ(error_name_for("invalid_argument"), "org.magcald.Error.InvalidArgument");
    EXPECT_STREQ(error_name_for("not_allowed"), "org.magcald.Error.NotAllowed");
    EXPECT_STREQ(error_name_for("storage_failed"), "org.magcald.Error.StorageFailed");
    EXPECT_STREQ(error_name_for("something_else"), "org.magcald.Error.Failed");
}

}  // namespace
}  // namespace magcald::dbus
