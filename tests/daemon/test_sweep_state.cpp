// The sweep's transition table (daemon/core/sweep_state.hpp) and the name tables of the command error
// codes and the daemon's own reasons. Known answers: the transitions dbus/org.magcald.Manager1.xml
// documents (a start is refused only while collecting, an accept only of a finished sweep, a cancel only
// of a collecting or fitted one), and the wire names exactly as D-Bus clients and stored files see them.
#include <gtest/gtest.h>

#include "core/calibration_session.hpp"
#include "core/collector.hpp"
#include "core/errc.hpp"
#include "core/sweep_reasons.hpp"
#include "core/sweep_state.hpp"

using namespace magcald;

namespace {

constexpr SweepState kAllStates[] = {SweepState::idle,   SweepState::collecting, SweepState::fitted,
                                     SweepState::accepted, SweepState::failed,   SweepState::cancelled};

}  // namespace

TEST(SweepState, StartIsRefusedOnlyWhileCollecting) {
    for (SweepState s : kAllStates) {
        const auto to = next_state(s, SweepEvent::start);
        if (s == SweepState::collecting) EXPECT_FALSE(to) << to_string(s);
        else EXPECT_EQ(to, SweepState::collecting) << to_string(s);
    }
}

TEST(SweepState, OnlyACollectingSweepEndsOrTakesInputs) {
    for (SweepState s : kAllStates) {
        const bool collecting = s == SweepState::collecting;
        EXPECT_EQ(next_state(s, SweepEvent::record).has_value(), collecting) << to_string(s);
        EXPECT_EQ(next_state(s, SweepEvent::complete).has_value(), collecting) << to_string(s);
        EXPECT_EQ(next_state(s, SweepEvent::fail).has_value(), collecting) << to_string(s);
    }
    EXPECT_EQ(next_state(SweepState::collecting, SweepEvent::complete), SweepState::fitted);
    EXPECT_EQ(next_state(SweepState::collecting, SweepEvent::fail), SweepState::failed);
}

TEST(SweepState, CancelAndAcceptBelongToTheirStates) {
    for (SweepState s : kAllStates) {
        const auto cancel = next_state(s, SweepEvent::cancel);
        const auto accept = next_state(s, SweepEvent::accept);
        if (s == SweepState::collecting || s == SweepState::fitted) EXPECT_EQ(cancel, SweepState::cancelled) << to_string(s);
        else EXPECT_FALSE(cancel) << to_string(s);
        if (s == SweepState::fitted || s == SweepState::accepted) EXPECT_EQ(accept, SweepState::accepted) << to_string(s);
        else EXPECT_FALSE(accept) << to_string(s);
    }
}

// A sweep refuses through the table: cancelled, it takes no hold (not_running) and accepts nothing.
TEST(SweepState, ACancelledSweepStaysCancelled) {
    SweepOptions o;
    o.mode = CalibrationMode::heading;
    Sweep s({{"s00"}}, o, 0);
    ASSERT_EQ(s.state(), SweepState::collecting);
    s.cancel();
    EXPECT_EQ(s.state(), SweepState::cancelled);
    const magcal::Status st = s.next_heading(90);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, "not_running");
    s.mark_accepted({"s00"});
    EXPECT_EQ(s.state(), SweepState::cancelled);
    EXPECT_FALSE(s.accepted("s00"));
    s.finish();
    EXPECT_EQ(s.state(), SweepState::cancelled);
    EXPECT_TRUE(s.results().empty());
}

TEST(Errc, EachCodeHasItsWireNameAndBack) {
    const std::pair<Errc, const char*> expected[] = {
        {Errc::unknown_sensor, "unknown_sensor"},   {Errc::already_running, "already_running"},
        {Errc::not_running, "not_running"},         {Errc::invalid_argument, "invalid_argument"},
        {Errc::not_allowed, "not_allowed"},         {Errc::storage_failed, "storage_failed"},
    };
    for (const auto& [code, name] : expected) {
        EXPECT_STREQ(errc_name(code), name);
        EXPECT_EQ(parse_errc(name), code) << name;
    }
    EXPECT_FALSE(parse_errc("corrupt"));   // the store's own code, not a command error
    EXPECT_STREQ(errc_name(Errc::not_allowed), "not_allowed");
    EXPECT_EQ(fail(Errc::not_running, "why").error().code, "not_running");
}

TEST(SweepReason, TheDaemonsReasonKeepsItsStoredName) {
    EXPECT_STREQ(reason_name(SweepReason::kept_sphere_terms), "kept_sphere_terms");
    EXPECT_TRUE(has_reason(reason_codes({"tilt_unknown", "kept_sphere_terms"}), SweepReason::kept_sphere_terms));
    EXPECT_FALSE(has_reason(reason_codes({"tilt_unknown"}), SweepReason::kept_sphere_terms));
}

// A name the table does not hold (a fit's code, or one a stored file names) is kept as it came: it reads
// back as `other` with its text, and is written and shown unchanged. Known answers: the names themselves.
TEST(SweepReason, AnyOtherNameIsKeptAsItCame) {
    const ReasonCode fit{"tilt_unknown"}, own{"platform_moving"};
    EXPECT_EQ(fit.reason(), SweepReason::other);
    EXPECT_EQ(fit.name(), "tilt_unknown");
    EXPECT_EQ(own.reason(), SweepReason::platform_moving);
    EXPECT_EQ(reason_names({fit, own, SweepReason::kept_sphere_terms}),
              (std::vector<std::string>{"tilt_unknown", "platform_moving", "kept_sphere_terms"}));
    EXPECT_NE(ReasonCode{"a_future_code"}, ReasonCode{"another_one"});
}

// make_collector() maps each mode to its collector. Known answers: only mode heading is ended by
// AcceptCalibration (and refuses to end without a hold); the others refuse a heading hold naming their mode.
TEST(Collector, EachModeHasItsCollector) {
    const std::vector<SweepSensor> sensors{{"s00"}};
    for (CalibrationMode mode : {CalibrationMode::sphere, CalibrationMode::level, CalibrationMode::heading}) {
        SweepOptions o;
        o.mode = mode;
        const std::unique_ptr<Collector> c = make_collector(sensors, o);
        ASSERT_NE(c, nullptr);
        EXPECT_EQ(c->ends_on_accept(), mode == CalibrationMode::heading) << to_string(mode);
        EXPECT_FALSE(c->done(0)) << to_string(mode);
        EXPECT_TRUE(c->input(GravityInput{magcal::Vec3::UnitZ()})) << to_string(mode);
        const magcal::Status hold = c->input(HeadingHoldInput{90});
        ASSERT_FALSE(hold) << to_string(mode);   // heading: no samples for the hold yet
        EXPECT_EQ(hold.error().code, "not_allowed");
        if (mode != CalibrationMode::heading)
            EXPECT_NE(hold.error().message.find("this calibration is mode " + std::string(to_string(mode))), std::string::npos)
                << hold.error().message;
        else
            EXPECT_EQ(c->prepare_end().error().code, "not_allowed");
    }
}
