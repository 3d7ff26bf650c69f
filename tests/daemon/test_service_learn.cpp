// In-use monitoring and learning wired into the Service (lib/fit/inuse_monitor.hpp): a sensor whose hard
// iron moves by a known step while the platform tumbles turns drifting, its learned bias is the truth,
// [calibration] learn decides what happens with it, and the other sensors are left alone.
#include <gtest/gtest.h>

#include <poll.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>

#include "core/service.hpp"
#include "core/store.hpp"
#include "emulated_platform.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedBusFactory;
using magcald::test::EmulatedRig;
using magcald::test::kHm;
using magcald::test::rig_options;
using magcald::test::status_code;
using magcald::test::sweep_config;
using magcald::test::TempDir;
using magcal::Vec3;

namespace {

const Vec3 kStep(10.0, 0.0, 0.0);   // the hard-iron step of s01, µT, sensor frame

// The rig's sensor i as the emulation makes it (emulated_platform.hpp): its exact calibration.
magcal::Calibration truth(int i) {
    const magcal::emu::SensorTruth t = i == 3 ? magcal::emu::paper_screw() : magcal::emu::paper_void();
    magcal::Calibration c;
    c.correction = t.A.inverse();
    c.correction = 0.5 * (c.correction + c.correction.transpose()).eval();
    c.bias_uT = t.b_uT + Vec3(0.5 * i, -0.3 * i, 0.2 * i);
    c.field_norm_uT = kHm;
    c.sigma_uT = 0.39;
    return c;
}

// paper_like(n) whose sensor 1 gets kStep added to its raw field once `step` is set.
std::unique_ptr<EmulatedRig> stepped_rig(int n, const std::shared_ptr<std::atomic<bool>>& step) {
    auto rig = EmulatedRig::paper_like(n);
    const magcal::emu::Platform* p = rig->platform.get();
    auto hw = magcal::emu::Hardware::create(rig->emulation, [p, step](std::size_t i, double t, std::uint64_t k) {
        Vec3 raw = p->raw_field_uT(i, t, k);
        if (i == 1 && step->load()) raw += kStep;
        return raw;
    });
    if (!hw) throw std::runtime_error(hw.error().message);
    rig->factory = std::make_shared<EmulatedBusFactory>(hw.value()->opener());
    rig->hardware = std::move(hw.value());
    return rig;
}

// Runs every service's loop until done() or limit_s.
void run_until(std::initializer_list<Service*> services, const std::function<bool()>& done, double limit_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
    while (std::chrono::steady_clock::now() < end) {
        for (Service* s : services) {
            pollfd p{s->wake_fd(), POLLIN, 0};
            ::poll(&p, 1, 20);
            s->process();
        }
        if (done()) return;
    }
}

Config learn_config(const EmulatedRig& rig, const TempDir& d, const char* dir, const char* learn) {
    Config c = sweep_config(rig, d / dir);
    c.calibration.learn = learn;
    return c;
}

void import_truth(Service& s, int n) {
    for (int i = 0; i < n; ++i) ASSERT_EQ(status_code(s.import_calibration("s0" + std::to_string(i), truth(i), "truth")), "ok");
}

}  // namespace

// learn = "apply", four sensors calibrated with their exact truth, all ok; then s01's hard iron moves by
// 10 µT: Health says drifting (though the array check finds it inconsistent too), the daemon stores by itself a calibration with bias within 0.6 µT of the new truth, provenance
// "learned", the same A⁻¹ and Hm; the others keep theirs and stay ok; Rollback brings the old one back.
TEST(ServiceLearn, ApplyStoresTheLearnedBiasAndRollbackRestoresThePrevious) {
    auto step = std::make_shared<std::atomic<bool>>(false);
    auto rig = stepped_rig(4, step);
    TempDir d;
    Service s(learn_config(*rig, d, "state", "apply"), rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream(":1.7"));   // the chips are read while someone streams
    import_truth(s, 4);
    auto all_ok = [&] {
        for (const SensorView& v : s.sensors())
            if (v.health != HealthState::ok) return false;
        return true;
    };
    run_until({&s}, all_ok, 30);
    for (const SensorView& v : s.sensors()) std::printf("%s: %s\n", v.name.c_str(), v.health == HealthState::ok ? "ok" : v.health == HealthState::drifting ? "drifting" : v.health == HealthState::inconsistent ? "inconsistent" : "unknown");
    ASSERT_TRUE(all_ok()) << "not every sensor ok before the step";
    EXPECT_FALSE(s.sensor("s01")->learned_bias_uT.allFinite());
    step->store(true);
    const Vec3 moved = truth(1).bias_uT + kStep;
    const auto t0 = std::chrono::steady_clock::now();
    // Four sensors: the array check trips on s01 within 1 s of the step, and Health must still say
    // drifting (the cause) before the learned bias is in force, not inconsistent for good.
    bool seen_drifting = false, seen_inconsistent = false;
    run_until({&s}, [&] {
        const auto v = s.sensor("s01");
        seen_drifting |= v->health == HealthState::drifting;
        seen_inconsistent |= v->health == HealthState::inconsistent;
        return (v->bias_uT - truth(1).bias_uT).norm() > 1.0;
    }, 60);
    EXPECT_TRUE(seen_drifting) << "s01's Health never drifting (inconsistent seen: " << seen_inconsistent << ")";
    const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto v = s.sensor("s01");
    ASSERT_GT((v->bias_uT - truth(1).bias_uT).norm(), 1.0) << "nothing learned within 60 s";
    std::printf("learned after %.1f s: bias error %.3f µT\n", took_s, (v->bias_uT - moved).norm());
    EXPECT_LT((v->bias_uT - moved).norm(), 0.6);
    EXPECT_LT((v->correction - truth(1).correction).norm(), 1e-12);
    for (int i : {0, 2, 3}) {
        const auto o = s.sensor("s0" + std::to_string(i));
        EXPECT_EQ(o->bias_uT, truth(i).bias_uT) << i;
        EXPECT_EQ(o->health, HealthState::ok) << i;
    }
    Store store(d / "state");
    auto f = store.load("s01");
    ASSERT_TRUE(f && f->current);
    EXPECT_EQ(f->current->provenance.origin, "learned");
    EXPECT_EQ(f->current->calibration.field_norm_uT, kHm);
    ASSERT_FALSE(f->history.empty());
    EXPECT_EQ(f->history[0].provenance.origin, "import");
    ASSERT_EQ(status_code(s.rollback_calibration("s01", 1)), "ok");
    EXPECT_EQ(s.sensor("s01")->bias_uT, truth(1).bias_uT);
}

// learn = "suggest" and "off" side by side (two sensors: the array check judges nobody, so Health is the
// monitor's own). suggest: Health drifting, LearnedBias within 0.6 µT of the truth, the bias in force
// unchanged until AcceptLearned stores it (origin "learned"). off: drifting too (it is monitored) but
// nothing learned: LearnedBias NaN, AcceptLearned not_running, the bias unchanged.
TEST(ServiceLearn, SuggestWaitsForAcceptLearnedAndOffNeverLearns) {
    auto step = std::make_shared<std::atomic<bool>>(false);
    auto rig_s = stepped_rig(2, step), rig_o = stepped_rig(2, step);
    TempDir d;
    Service sug(learn_config(*rig_s, d, "suggest", "suggest"), rig_options(*rig_s));
    Service off(learn_config(*rig_o, d, "off", "off"), rig_options(*rig_o));
    sug.start();
    off.start();
    ASSERT_TRUE(sug.claim_stream(":1.7"));
    ASSERT_TRUE(off.claim_stream(":1.7"));
    import_truth(sug, 2);
    import_truth(off, 2);
    run_until({&sug, &off}, [] { return false; }, 3);
    EXPECT_EQ(status_code(sug.accept_learned({"s01"})), "not_running");   // nothing learned yet
    step->store(true);
    const Vec3 moved = truth(1).bias_uT + kStep;
    run_until({&sug, &off}, [&] {
        return sug.sensor("s01")->learned_bias_uT.allFinite() && off.sensor("s01")->health == HealthState::drifting;
    }, 60);
    const auto v = sug.sensor("s01");
    ASSERT_TRUE(v->learned_bias_uT.allFinite()) << "suggest learned nothing within 60 s; drift " << v->drift_uT.transpose();
    EXPECT_EQ(v->health, HealthState::drifting);
    EXPECT_LT((v->learned_bias_uT - moved).norm(), 0.6);
    EXPECT_GT(v->drift_uT.x(), 9.0);
    EXPECT_EQ(v->bias_uT, truth(1).bias_uT);   // waits for AcceptLearned
    EXPECT_NE(sug.sensor("s00")->health, HealthState::drifting);
    EXPECT_FALSE(sug.sensor("s00")->learned_bias_uT.allFinite());

    const auto o = off.sensor("s01");
    EXPECT_EQ(o->health, HealthState::drifting);
    EXPECT_FALSE(o->learned_bias_uT.allFinite());
    EXPECT_EQ(status_code(off.accept_learned({"s01"})), "not_running");
    EXPECT_EQ(off.sensor("s01")->bias_uT, truth(1).bias_uT);

    EXPECT_EQ(status_code(sug.accept_learned({"nope"})), "unknown_sensor");
    EXPECT_EQ(status_code(sug.accept_learned({"s00"})), "not_running");
    ASSERT_EQ(status_code(sug.accept_learned({"s01"})), "ok");
    EXPECT_LT((sug.sensor("s01")->bias_uT - moved).norm(), 0.6);
    EXPECT_FALSE(sug.sensor("s01")->learned_bias_uT.allFinite());
    Store store(d / "suggest");
    auto f = store.load("s01");
    ASSERT_TRUE(f && f->current);
    EXPECT_EQ(f->current->provenance.origin, "learned");
}
