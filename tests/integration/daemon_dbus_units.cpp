// Unit tests of the daemon's D-Bus glue that need no bus: the authorization decision, the
// PropertiesChanged change tracker and its property lists against the XML, argument checks and the errc -> D-Bus error name mapping.
#include <gtest/gtest.h>

#include <grp.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <sstream>

#include <sdbus-c++/Error.h>

#include "authorization.hpp"
#include "emitting-properties.h"
#include "fingerprint.hpp"
#include "manager_object.hpp"
#include "names.hpp"
#include "sensor_object.hpp"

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

// GetConnectionCredentials answers a{sv}; the decision uses UnixUserID and UnixGroupIDs only.
TEST(Authorization, CredentialsFromTheBusReply) {
    std::map<std::string, sdbus::Variant> reply{{"UnixUserID", sdbus::Variant(std::uint32_t{65534})},
                                                {"UnixGroupIDs", sdbus::Variant(std::vector<std::uint32_t>{100, 5})},
                                                {"ProcessID", sdbus::Variant(std::uint32_t{4242})}};
    CallerCredentials c = credentials_from_bus(reply);
    EXPECT_EQ(c.uid, 65534u);
    EXPECT_EQ(c.groups, (std::vector<std::uint32_t>{100, 5}));
    EXPECT_TRUE(c.groups_known);
    EXPECT_FALSE(c.gid.has_value());   // the bus does not say which group is primary
    std::string users = group_name_of(100);
    if (!users.empty()) {
        EXPECT_TRUE(may_control(c, users));
    }

    // Root by uid, whatever the groups.
    EXPECT_TRUE(may_control(credentials_from_bus({{"UnixUserID", sdbus::Variant(std::uint32_t{0})},
                                                  {"UnixGroupIDs", sdbus::Variant(std::vector<std::uint32_t>{})}}),
                            "no-such-group-xyz"));
    // An empty group list is known and empty: uid 65534 without groups is no member of gid 0's group.
    CallerCredentials none = credentials_from_bus({{"UnixUserID", sdbus::Variant(std::uint32_t{65534})},
                                                   {"UnixGroupIDs", sdbus::Variant(std::vector<std::uint32_t>{})}});
    EXPECT_TRUE(none.groups_known);
    EXPECT_TRUE(none.groups.empty());
    const group* g0 = getgrgid(0);
    if (g0) {
        EXPECT_FALSE(may_control(none, g0->gr_name));   // no default gid 0 sneaks in
    }
}

TEST(Authorization, NoGroupsFromTheBusFallsBackToTheUserDatabase) {
    // Known answer: root's database groups (getgrouplist("root", 0)) hold gid 0.
    CallerCredentials c = credentials_from_bus({{"UnixUserID", sdbus::Variant(std::uint32_t{0})}});
    EXPECT_FALSE(c.groups_known);
    EXPECT_NE(std::find(c.groups.begin(), c.groups.end(), 0u), c.groups.end());
}

TEST(Authorization, ReplyWithoutOrWithAWrongUidIsDenied) {
    auto denied = [](const std::map<std::string, sdbus::Variant>& reply) {
        try {
            credentials_from_bus(reply);
        } catch (const sdbus::Error& e) {
            return e.getName() == std::string(error::kAccessDenied);
        }
        return false;
    };
    EXPECT_TRUE(denied({}));
    EXPECT_TRUE(denied({{"UnixGroupIDs", sdbus::Variant(std::vector<std::uint32_t>{0})}}));
    EXPECT_TRUE(denied({{"UnixUserID", sdbus::Variant(std::string("0"))}}));   // wrong type
    EXPECT_TRUE(denied({{"UnixUserID", sdbus::Variant(std::int32_t{0})}}));     // 'i', not 'u'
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

// Fingerprints are a double's bytes: one ulp apart and -0.0/0.0 differ (as %a printed them), every
// NaN is one value (a NaN with another payload or sign does not announce a change).
TEST(ChangeTracker, FingerprintsOfDoubles) {
    EXPECT_NE(fp(1.0), fp(std::nextafter(1.0, 2.0)));
    EXPECT_NE(fp(-0.0), fp(0.0));
    EXPECT_EQ(fp(std::numeric_limits<double>::quiet_NaN()), fp(-std::numeric_limits<double>::quiet_NaN()));
    EXPECT_EQ(fp(std::numeric_limits<double>::quiet_NaN()), fp(std::nan("7")));
    EXPECT_EQ(fp(magcal::Vec3(1, 2, 3)).size(), 3 * sizeof(double));
    EXPECT_NE(fp(magcal::Vec3(1, 2, 3)), fp(magcal::Vec3(1, 2, 3.0000000001)));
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

// The XML read here independently of the build's generator: every <property> whose EmitsChangedSignal
// annotation is "true" (or absent: the D-Bus default).
std::set<std::string> emitting_in_xml(const char* file) {
    std::ifstream in(std::string(MAGCAL_SOURCE_DIR) + "/dbus/" + file);
    std::stringstream text;
    text << in.rdbuf();
    const std::string xml = text.str();
    std::set<std::string> out;
    const std::regex property(R"re(<property\s+name="(\w+)"[^>]*?(/?)>)re");
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), property); it != std::sregex_iterator(); ++it) {
        std::string body;
        if ((*it)[2].str().empty()) {
            const auto from = static_cast<std::size_t>(it->position() + it->length());
            body = xml.substr(from, xml.find("</property>", from) - from);
        }
        std::smatch m;
        const bool annotated = std::regex_search(body, m, std::regex(R"re(EmitsChangedSignal"\s+value="(\w+)")re"));
        if (!annotated || m[1] == "true") out.insert((*it)[1].str());
    }
    return out;
}

template <std::size_t N>
std::set<std::string> as_set(const std::array<std::string_view, N>& list) {
    return {list.begin(), list.end()};
}

TEST(EmittingProperties, TheGeneratedListsAreTheXmls) {
    EXPECT_EQ(as_set(xml::kManagerEmitting), emitting_in_xml("org.magcald.Manager1.xml"));
    EXPECT_EQ(as_set(xml::kSensorEmitting), emitting_in_xml("org.magcald.Sensor1.xml"));
    // Known answers: Version and Name are const, HeadingAccuracy and ErrorCounts change.
    EXPECT_EQ(as_set(xml::kManagerEmitting).count("Version"), 0u);
    EXPECT_EQ(as_set(xml::kManagerEmitting).count("HeadingAccuracy"), 1u);
    EXPECT_EQ(as_set(xml::kSensorEmitting).count("Name"), 0u);
    EXPECT_EQ(as_set(xml::kSensorEmitting).count("ErrorCounts"), 1u);
    EXPECT_EQ(as_set(xml::kSensorEmitting).count("Interference"), 1u);   // announced when a calibration brings one
    EXPECT_EQ(as_set(xml::kManagerEmitting).count("Load"), 0u);          // read with Get: it changes with every SetLoad
}

TEST(EmittingProperties, EachAdaptorTracksExactlyTheXmlsList) {
    EXPECT_EQ(ChangeTracker::mismatch(SensorObject::properties(SensorView{}, nullptr), xml::kSensorEmitting), "");
    EXPECT_EQ(ChangeTracker::mismatch(ManagerObject::properties(ManagerView{}, Config{}, "none", 0), xml::kManagerEmitting), "");
}

TEST(EmittingProperties, AMountingSuspectNamedOrGoneIsAnnouncedAlone) {
    // Known answer: a view that gains a mounting suspect changes exactly MountingSuspect; losing it again
    // (a reload with the named mounting) announces it once more; the same suspect again announces nothing.
    ChangeTracker tracker{xml::kSensorEmitting};
    SensorView v;
    tracker.changed(SensorObject::properties(v, nullptr));
    v.mounting_suspect = magcal::Mat3{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}};
    EXPECT_EQ(tracker.changed(SensorObject::properties(v, nullptr)), std::vector<std::string>{"MountingSuspect"});
    EXPECT_TRUE(tracker.changed(SensorObject::properties(v, nullptr)).empty());
    v.mounting_suspect.reset();
    EXPECT_EQ(tracker.changed(SensorObject::properties(v, nullptr)), std::vector<std::string>{"MountingSuspect"});
}

TEST(EmittingProperties, AForgottenPropertyStopsTheTracker) {
    ChangeTracker::Snapshot snapshot = SensorObject::properties(SensorView{}, nullptr);
    std::erase_if(snapshot, [](const auto& p) { return std::string_view(p.first) == "Coverage"; });
    ChangeTracker tracker{xml::kSensorEmitting};
    try {
        tracker.changed(snapshot);
        ADD_FAILURE() << "a snapshot without Coverage was accepted";
    } catch (const std::logic_error& e) {
        EXPECT_NE(std::string(e.what()).find("Coverage"), std::string::npos) << e.what();
    }
    snapshot.emplace_back("Name", "s00");   // const in the XML: never announced
    EXPECT_NE(ChangeTracker::mismatch(snapshot, xml::kSensorEmitting).find("do not emit: Name"), std::string::npos);
}

// The documented FieldNormSource names: "config" for a norm given in the configuration.
TEST(FieldNormSourceName, TheDocumentedNames) {
    EXPECT_STREQ(field_norm_source_name(FieldNormSource::given), "config");
    EXPECT_STREQ(field_norm_source_name(FieldNormSource::model), "model");
    EXPECT_STREQ(field_norm_source_name(FieldNormSource::estimated), "estimated");
    ManagerView m;
    m.field_norm_source = FieldNormSource::model;
    const auto snapshot = ManagerObject::properties(m, Config{}, "none", 0);
    for (const auto& [name, value] : snapshot) {
        if (std::string_view(name) == "FieldNormSource") {
            EXPECT_EQ(value, "model");
        }
    }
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
