// Mode interference's collector through the sweep, on simulated samples with a known truth:
// raw = A·h(t) + b + k·L(t) + ε, h the Earth field turning slowly (2 °/s about z), L(t) steps of 0, 20, 5,
// 15 A every 1.5 s, SetLoad's value arriving 20 ms after each change. Known answers:
//   - the sweep ends by itself (fitted) after 10-13 s of samples, verdict good, k within 0.005 µT/A of
//     (0.6, −0.3, 0.2) per axis (σ 0.1 µT noise: σ(k) ≈ 5e-4), the calibration in force unchanged;
//   - noise-free and still, with SetLoad 80 ms late, k is exact within 1e-4 (the fit's ridge leaves 5e-6): the samples near a step are left out
//     (4 of 75 mislabelled per step would bias it by several percent);
//   - a load that never changes: never done, AcceptCalibration's end refused (not_allowed), the timeout
//     names the missing load change; NextHeading refused (not_allowed);
//   - turning at 40 °/s: poor with platform_moving (the baseline cannot follow);
//   - every mode takes SetLoad's input (the test below states it).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/calibration_session.hpp"
#include "core/collector.hpp"
#include "core/sweep_reasons.hpp"

using namespace magcald;
using magcal::Mat3;
using magcal::Vec3;

namespace {

constexpr std::int64_t kInterfPeriodNs = 20'000'000;   // 50 Hz
const Vec3 kInterfK(0.6, -0.3, 0.2);
const Vec3 kInterfBias(12.0, -7.0, 30.0);
const Vec3 kInterfFieldNed(16.5, 4.0, 52.9);

Mat3 interf_distortion() {
    Mat3 a;
    a << 1.05, 0.02, -0.01, 0.02, 0.97, 0.03, -0.01, 0.03, 1.01;
    return a;
}

double interf_load_at(double t_s) {
    static const double steps[] = {0, 20, 5, 15};
    return steps[static_cast<int>(t_s / 1.5) % 4];
}

SweepSensor interf_sensor() {
    SweepSensor s{"s00"};
    s.current.correction = interf_distortion().inverse();
    s.current.bias_uT = kInterfBias;
    s.current.field_norm_uT = kInterfFieldNed.norm();
    s.current.sigma_uT = 0.1;
    return s;
}

SweepOptions interf_options() {
    SweepOptions o;
    o.mode = CalibrationMode::interference;
    o.thresholds.timeout_s = 60;
    return o;
}

struct InterfRun {
    double noise_uT = 0.1;
    double turn_dps = 2.0;
    std::int64_t setload_late_ns = 20'000'000;
    bool vary = true;
    double seconds = 40;
};

// Feeds the sweep until it leaves collecting or `seconds` pass; returns the seconds fed.
double interf_feed(Sweep& s, const InterfRun& run) {
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(0.0, run.noise_uT);
    double last_told = -1;
    std::int64_t pending_t = -1;
    double pending_load = 0;
    const Mat3 a = interf_distortion();
    int k = 0;
    for (;; ++k) {
        const std::int64_t t = k * kInterfPeriodNs;
        const double ts = t * 1e-9;
        if (ts > run.seconds || s.state() != SweepState::collecting) break;
        const double load = run.vary ? interf_load_at(ts) : 10.0;
        if (load != last_told && pending_t < 0) {
            pending_t = t + run.setload_late_ns;
            pending_load = load;
            last_told = load;
        }
        if (pending_t >= 0 && t >= pending_t) {
            (void)s.input(LoadInput{pending_load, pending_t});
            pending_t = -1;
        }
        const double yaw = run.turn_dps * ts * M_PI / 180;
        const Vec3 h(std::cos(yaw) * kInterfFieldNed.x() + std::sin(yaw) * kInterfFieldNed.y(),
                     -std::sin(yaw) * kInterfFieldNed.x() + std::cos(yaw) * kInterfFieldNed.y(), kInterfFieldNed.z());
        const Vec3 raw = a * h + kInterfBias + kInterfK * load + Vec3(noise(rng), noise(rng), noise(rng));
        s.add(0, t, raw);
        if (k % 25 == 0) s.tick(t);
    }
    return k * kInterfPeriodNs * 1e-9;
}

bool interf_has(const std::vector<ReasonCode>& v, SweepReason r) { return has_reason(v, r); }

}  // namespace

TEST(InterferenceCollector, EndsByItselfWithKWithinFiveThousandthsOfTheTruth) {
    Sweep s({interf_sensor()}, interf_options(), 0);
    (void)s.input(LoadInput{0.0, 0});
    const double fed = interf_feed(s, InterfRun{});
    ASSERT_EQ(s.state(), SweepState::fitted) << s.message();
    EXPECT_GE(fed, 10.0);
    EXPECT_LE(fed, 13.0);
    const SweepResult& r = s.results().at(0);
    ASSERT_TRUE(r.fitted);
    ASSERT_TRUE(r.interference.has_value());
    EXPECT_EQ(r.verdict, magcal::Verdict::good) << ::testing::PrintToString(r.reasons);
    EXPECT_EQ(r.mode, CalibrationMode::interference);
    EXPECT_TRUE(interf_has(r.reasons, SweepReason::interference_fitted));
    EXPECT_LT((r.interference->k_uT_per_A - kInterfK).cwiseAbs().maxCoeff(), 0.005) << r.interference->k_uT_per_A.transpose();
    EXPECT_LT(r.interference->k_sigma.maxCoeff(), 0.002);
    EXPECT_DOUBLE_EQ(r.interference->load_min_a, 0.0);
    EXPECT_DOUBLE_EQ(r.interference->load_max_a, 20.0);
    EXPECT_EQ(r.calibration.bias_uT, kInterfBias);   // the calibration in force, unchanged
    EXPECT_EQ(r.calibration.correction, interf_sensor().current.correction);
}

TEST(InterferenceCollector, SamplesNearALoadStepAreLeftOut) {
    Sweep s({interf_sensor()}, interf_options(), 0);
    (void)s.input(LoadInput{0.0, 0});
    InterfRun run;
    run.noise_uT = 0;
    run.turn_dps = 0;   // still: the baseline is exact, so only mislabelled samples could move k
    run.setload_late_ns = 80'000'000;
    interf_feed(s, run);
    ASSERT_EQ(s.state(), SweepState::fitted) << s.message();
    const SweepResult& r = s.results().at(0);
    ASSERT_TRUE(r.interference.has_value());
    EXPECT_LT((r.interference->k_uT_per_A - kInterfK).cwiseAbs().maxCoeff(), 1e-4) << r.interference->k_uT_per_A.transpose();
}

TEST(InterferenceCollector, ALoadThatNeverChangesIsNeverDoneAndCannotBeEnded) {
    Sweep s({interf_sensor()}, interf_options(), 0);
    (void)s.input(LoadInput{10.0, 0});
    EXPECT_EQ(s.next_heading(90).error().code, "not_allowed");
    interf_feed(s, InterfRun{.vary = false, .seconds = 20});
    EXPECT_EQ(s.state(), SweepState::collecting);
    const magcal::Status end = s.end_for_accept();
    ASSERT_FALSE(end);
    EXPECT_EQ(end.error().code, "not_allowed");
    EXPECT_NE(end.error().message.find("the load has not changed"), std::string::npos) << end.error().message;
    ASSERT_EQ(s.sensor_progress().at(0).missing_regions, std::vector<std::string>{"load change"});
    s.tick(61'000'000'000);
    EXPECT_EQ(s.state(), SweepState::failed);
    EXPECT_NE(s.failure_reason().find("s00 saw no change of the load"), std::string::npos) << s.failure_reason();
}

TEST(InterferenceCollector, TurningFastIsPoorWithPlatformMoving) {
    Sweep s({interf_sensor()}, interf_options(), 0);
    (void)s.input(LoadInput{0.0, 0});
    InterfRun run;
    run.turn_dps = 40;
    run.seconds = 30;
    interf_feed(s, run);
    if (s.state() == SweepState::collecting) s.end_for_accept();
    ASSERT_EQ(s.state(), SweepState::fitted) << s.message();
    const SweepResult& r = s.results().at(0);
    EXPECT_EQ(r.verdict, magcal::Verdict::poor);
    EXPECT_TRUE(interf_has(r.reasons, SweepReason::platform_moving)) << ::testing::PrintToString(r.reasons);
}

// SetLoad reaches the collector of whatever mode collects. Known answers: every mode takes a LoadInput
// without an error (the level and heading collectors once took any non-gravity input for a hold:
// std::bad_variant_access); mode interference is ended by AcceptCalibration and refuses to end before the
// load changed (not_allowed), and refuses a heading hold naming its mode.
TEST(InterferenceCollector, EveryModeTakesTheLoadAsAStateInput) {
    const std::vector<SweepSensor> sensors{interf_sensor()};
    for (CalibrationMode mode : {CalibrationMode::sphere, CalibrationMode::level, CalibrationMode::heading, CalibrationMode::interference}) {
        SweepOptions o;
        o.mode = mode;
        const std::unique_ptr<Collector> c = make_collector(sensors, o);
        ASSERT_NE(c, nullptr);
        magcal::Status st;
        EXPECT_NO_THROW(st = c->input(LoadInput{5.0, 1'000'000'000})) << to_string(mode);
        EXPECT_TRUE(st) << to_string(mode);
    }
    SweepOptions o;
    o.mode = CalibrationMode::interference;
    const std::unique_ptr<Collector> c = make_collector(sensors, o);
    EXPECT_TRUE(c->ends_on_accept());
    (void)c->input(LoadInput{5.0, 0});
    EXPECT_EQ(c->prepare_end().error().code, "not_allowed");
    (void)c->input(LoadInput{6.0, 1});
    EXPECT_TRUE(c->prepare_end());
    const magcal::Status hold = c->input(HeadingHoldInput{90});
    ASSERT_FALSE(hold);
    EXPECT_NE(hold.error().message.find("this calibration is mode interference"), std::string::npos) << hold.error().message;
}
