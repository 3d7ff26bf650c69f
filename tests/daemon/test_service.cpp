// magcald::Service on emulated hardware: command errors with their codes, a sweep that calibrates the
// emulated sensors (known truth), accept/store/restart, the accept rules, stream claims and sample
// batches, a faulted sensor's state, corrupt stored files, and reload.
#include <gtest/gtest.h>
#include <poll.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include <Eigen/Eigenvalues>

#include "core/service.hpp"
#include "core/store.hpp"
#include "acquisition_helpers.hpp"
#include "emulated_platform.hpp"
#include "service_fixture.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;
using magcald::test::rig_options;
using magcald::test::run_service_until;
using magcald::test::sweep_config;
using magcal::Mat3;
using magcal::Vec3;

namespace {

Mat3 sqrtm_spd(const Mat3& m) {
    Eigen::SelfAdjointEigenSolver<Mat3> es(m);
    return es.eigenvectors() * es.eigenvalues().cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

TEST(Service, CommandErrorsHaveTheirCodes) {
    auto rig = EmulatedRig::paper_like(3);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    c.sensors[2].enabled = false;
    ServiceOptions o = rig_options(*rig);
    o.acquire = false;
    Service s(c, o);
    s.start();
    auto code = [](const magcal::Status& st) { return st ? std::string("ok") : st.error().code; };
    EXPECT_EQ(code(s.start_calibration({"nope"})), "unknown_sensor");
    EXPECT_EQ(code(s.reset_calibration("nope")), "unknown_sensor");
    EXPECT_EQ(code(s.start_calibration({"s02"})), "not_allowed");   // disabled (Manager1.xml: NotAllowed)
    EXPECT_EQ(code(s.cancel_calibration()), "not_running");
    EXPECT_EQ(code(s.accept_calibration({}, false)), "not_running");
    EXPECT_EQ(code(s.set_attitude(Vec3(0, NAN, 1))), "invalid_argument");
    EXPECT_EQ(code(s.set_attitude(Vec3(0, 0, INFINITY))), "invalid_argument");
    EXPECT_EQ(code(s.release_stream(":1.7")), "not_running");
    EXPECT_EQ(code(s.rollback_calibration("s00", 1)), "invalid_argument");   // no history
    EXPECT_EQ(code(s.start_calibration({"s00"})), "ok");
    EXPECT_EQ(code(s.start_calibration({})), "already_running");
    EXPECT_EQ(code(s.accept_calibration({"s00"}, false)), "not_running");   // still collecting
    EXPECT_EQ(s.manager().calibration_state, SweepState::collecting);
    EXPECT_EQ(s.sensor("s00")->state, SensorState::calibrating);
    EXPECT_EQ(s.sensor("s01")->state, SensorState::uncalibrated);
    EXPECT_EQ(s.sensor("s02")->state, SensorState::disabled);
    EXPECT_EQ(code(s.cancel_calibration()), "ok");
    EXPECT_EQ(s.manager().calibration_state, SweepState::cancelled);
    EXPECT_EQ(code(s.accept_calibration({}, true)), "not_running");
    // Messages say what to do.
    EXPECT_NE(s.start_calibration({"nope"}).error().message.find("no sensor named \"nope\""), std::string::npos);
}

TEST(Service, ViewsBeforeAnySampleAreNaN) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    ServiceOptions o = rig_options(*rig);
    o.acquire = false;
    Service s(sweep_config(*rig, d / "state"), o);
    s.start();
    auto v = s.sensor("s00");
    ASSERT_TRUE(v);
    EXPECT_EQ(v->state, SensorState::uncalibrated);
    EXPECT_TRUE(std::isnan(v->field_platform_uT.x()));
    EXPECT_TRUE(std::isnan(v->heading_deg));
    EXPECT_TRUE(std::isnan(v->sigma_uT));
    EXPECT_TRUE(std::isnan(v->calibration_age_s));
    ManagerView m = s.manager();
    EXPECT_EQ(m.calibration_state, SweepState::idle);
    EXPECT_NEAR(m.field_norm_uT, Vec3(16.5, 4.0, 52.9).norm(), 1e-12);   // [field] norm_uT
    EXPECT_TRUE(std::isnan(m.declination_deg));                          // no location
    EXPECT_TRUE(std::isnan(m.heading_deg));
    EXPECT_EQ(m.sensors, (std::vector<std::string>{"s00", "s01"}));
    EXPECT_EQ(s.status_summary(), "2 sensors: 2 uncalibrated");
}

TEST(Service, SweepCalibratesAcceptsStoresAndSurvivesARestart) {
    auto rig = EmulatedRig::paper_like(4, magcal::emu::Phase::Kind::sweep, 300);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    c.calibration.min_samples = 300;    // the defaults: what a user gets
    c.calibration.min_coverage = 0.8;
    {
        Service s(c, rig_options(*rig));
        EXPECT_TRUE(s.start().empty());
        ASSERT_TRUE(s.start_calibration({}));
        run_service_until(s, [&](const ProcessResult&) { return s.manager().calibration_state != SweepState::collecting; });
        ManagerView m = s.manager();
        ASSERT_EQ(m.calibration_state, SweepState::fitted) << m.calibration_failure;
        EXPECT_DOUBLE_EQ(m.calibration_progress, 1.0);
        auto report = s.sweep_report();
        ASSERT_EQ(report.size(), 4u);
        for (const SweepReport& r : report) {
            const auto& truth = rig->emulation.buses[0].sensors[static_cast<std::size_t>(std::stoi(r.name.substr(1)))];
            // Known answer: the emulated chip's bias and sqrtm((AAᵀ)⁻¹), through HMC5843 quantisation.
            const Mat3 c = sqrtm_spd((truth.A * truth.A.transpose()).inverse());
            EXPECT_LT((r.bias_uT - truth.b_uT).norm(), 0.3) << r.name;
            EXPECT_LT((r.correction - c).norm() / c.norm(), 0.005) << r.name;
            std::string reasons;
            for (auto& x : r.reasons) reasons += x + " ";
            std::printf("%s: %s (%s), %d samples, |Δb| = %.3f µT, correction error %.3f%%, alignment %.2f°\n", r.name.c_str(),
                        magcal::to_string(r.verdict).data(), reasons.c_str(), r.used_samples, (r.bias_uT - truth.b_uT).norm(),
                        100 * (r.correction - c).norm() / c.norm(), r.alignment_deg);
        }
        EXPECT_EQ(s.sensor("s00")->state, SensorState::uncalibrated);   // not in force before acceptance
        ASSERT_TRUE(s.accept_calibration({}, true));
        EXPECT_EQ(s.manager().calibration_state, SweepState::accepted);
        auto v = s.sensor("s03");
        EXPECT_EQ(v->state, SensorState::ok);
        EXPECT_TRUE(v->calibrated);
        EXPECT_NEAR(v->calibration_age_s, 0, 5);
        // The inter-sensor alignment of the four-sensor sweep is stored with the calibration: the paper's
        // distortions rotate the symmetric roots by at most ~1° (als.md §4.3), so the angles are small.
        EXPECT_TRUE(std::isfinite(v->alignment_deg));
        EXPECT_LT(v->alignment_deg, 3.0);
        // Calibrated vectors (new samples: a client streams) now have the field's norm.
        ASSERT_TRUE(s.claim_stream("c"));
        const std::int64_t before = s.sensor("s03")->last_sample_ns;
        run_service_until(s, [&](const ProcessResult&) { return s.sensor("s03")->last_sample_ns > before; }, 5);
        EXPECT_NEAR(s.sensor("s03")->field_platform_uT.norm(), Vec3(16.5, 4.0, 52.9).norm(), 2.0);
        s.stop();
    }
    // A new daemon on the same state directory has the calibrations in force.
    Service again(c, rig_options(*rig));
    EXPECT_TRUE(again.start().empty());
    for (const char* n : {"s00", "s01", "s02", "s03"}) {
        auto v = again.sensor(n);
        EXPECT_TRUE(v->calibrated) << n;
        EXPECT_TRUE(std::isfinite(v->sigma_uT)) << n;
        EXPECT_TRUE(std::isfinite(v->alignment_deg)) << n;
    }
    auto json = again.calibration_file_json("s01");
    ASSERT_TRUE(json);
    EXPECT_NE(json->find("\"software_version\""), std::string::npos);
}

TEST(Service, LevelTurnsGiveAResultThatCannotBeAccepted) {
    auto rig = EmulatedRig::paper_like(1, magcal::emu::Phase::Kind::yaw, 360);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    c.calibration.min_samples = 60;
    c.calibration.min_coverage = 0.05;   // let the sweep end; the fit's own checks must refuse it
    Service s(c, rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.start_calibration({"s00"}));
    run_service_until(s, [&](const ProcessResult&) { return s.manager().calibration_state != SweepState::collecting; });
    // Samples on one horizontal circle leave the quadric's vertical axis to the noise: the fit comes out
    // either as an ellipsoid judged not good, or as no ellipsoid at all (the sweep fails). Known answer:
    // either way nothing can be accepted and the sensor stays uncalibrated.
    if (s.manager().calibration_state == SweepState::failed) {
        EXPECT_NE(s.manager().calibration_failure.find("s00"), std::string::npos) << s.manager().calibration_failure;
        EXPECT_FALSE(s.accept_calibration({}, true));
        EXPECT_FALSE(s.sensor("s00")->calibrated);
        return;
    }
    ASSERT_EQ(s.manager().calibration_state, SweepState::fitted) << s.manager().calibration_failure;
    auto rep = s.sweep_report();
    ASSERT_EQ(rep.size(), 1u);
    EXPECT_NE(rep[0].verdict, magcal::Verdict::good);
    auto st = s.accept_calibration({}, rep[0].verdict == magcal::Verdict::poor ? false : true);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, "not_allowed");
    EXPECT_FALSE(s.sensor("s00")->calibrated);   // the previous state (uncalibrated) stays in force
    EXPECT_EQ(s.sensor("s00")->verdict, rep[0].verdict);
}

TEST(Service, StreamClaimsGateTheBatches) {
    auto rig = EmulatedRig::paper_like(3);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    EXPECT_FALSE(s.streaming());
    ASSERT_TRUE(s.claim_stream(":1.5"));
    ASSERT_TRUE(s.claim_stream(":1.5"));   // claims count
    EXPECT_TRUE(s.streaming());
    std::size_t batches = 0, entries = 0;
    std::set<std::int64_t> cycles;
    run_service_until(s, [&](const ProcessResult& r) {
        for (const SampleBatch& b : r.batches) {
            ++batches;
            cycles.insert(b.t_ns);
            entries += b.entries.size();
            for (const auto& e : b.entries) EXPECT_TRUE(std::isfinite(e.raw_sensor_uT.norm()));
        }
        return batches >= 20;
    });
    EXPECT_GE(batches, 20u);
    // One cycle reads all three sensors of the bus at one stamp (a cycle that straddles two process()
    // calls comes as two batches with that stamp): three entries per stamp, but for the first and last.
    EXPECT_GE(entries, 3 * cycles.size() - 4);
    EXPECT_LE(entries, 3 * cycles.size());
    ASSERT_TRUE(s.release_stream(":1.5"));
    EXPECT_TRUE(s.streaming());            // one claim left
    s.release_client(":1.5");              // the client left the bus
    EXPECT_FALSE(s.streaming());
    s.process();
    bool any = false;
    run_service_until(s, [&](const ProcessResult& r) { any |= !r.batches.empty(); return false; }, 0.5);
    EXPECT_FALSE(any);
}

TEST(Service, CyclesOfTwoBusesAreWholeOnceBothWatermarksPassThem) {
    auto rig = EmulatedRig::paper_like(6, magcal::emu::Phase::Kind::sweep, 90, 50, 2);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream(":1.5"));
    std::int64_t complete = 0;
    std::map<std::int64_t, std::size_t> entries;   // cycle stamp -> sensors seen
    std::size_t calls = 0;
    run_service_until(s, [&](const ProcessResult& r) {
        for (const SampleBatch& b : r.batches) {
            // Known answer: nothing arrives for a cycle already declared whole (it would be published twice).
            EXPECT_GE(b.t_ns, complete) << "a batch for a cycle declared complete";
            entries[b.t_ns] += b.entries.size();
        }
        EXPECT_GE(r.complete_before_ns, complete) << "watermarks go forward";
        complete = r.complete_before_ns;
        return ++calls > 5 && entries.size() >= 50;
    });
    ASSERT_GE(entries.size(), 50u);
    // Whole cycles: three sensors on each bus, read in lockstep. The watermarks pass every cycle but
    // the newest; on a quiet machine nearly every cycle has all six (a missed deadline removes one).
    std::size_t whole = 0, done = 0;
    for (const auto& [t, n] : entries) {
        EXPECT_LE(n, 6u);
        if (t < complete) ++done, whole += n == 6;
    }
    EXPECT_GE(done, entries.size() - 2);
    EXPECT_GE(whole, done * 8 / 10);
}

TEST(Service, FaultedSensorIsReportedAndComesBack) {
    auto rig = EmulatedRig::paper_like(3);
    TempDir d;
    Service s(sweep_config(*rig, d / "state"), rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream("c"));
    run_service_until(s, [&](const ProcessResult&) { return s.sensor("s01")->counters.samples > 10; }, 10);
    magcal::emu::SensorFaults f;
    f.disconnect_after_s = rig->hardware->now_s() + 0.1;
    f.reconnect_after_s = rig->hardware->now_s() + 1.0;
    rig->set_faults("s01", f);
    bool saw_faulted = false;
    run_service_until(s, [&](const ProcessResult&) {
        if (s.sensor("s01")->state == SensorState::faulted) {
            saw_faulted = true;
            EXPECT_FALSE(s.sensor("s01")->fault.empty());
        }
        return saw_faulted && s.sensor("s01")->state == SensorState::uncalibrated;
    });
    EXPECT_TRUE(saw_faulted);
    EXPECT_EQ(s.sensor("s01")->state, SensorState::uncalibrated);   // back, and still without calibration
    EXPECT_EQ(s.sensor("s01")->counters.faults, 1u);
    EXPECT_EQ(s.sensor("s01")->counters.recoveries, 1u);
    EXPECT_EQ(s.sensor("s00")->counters.faults, 0u);
    EXPECT_NE(s.status_summary().find("3 uncalibrated"), std::string::npos);
}

TEST(Service, CorruptStoredFileIsReportedAndMovedAside) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    d.write("state/s01.json", "{ this is not json");
    ServiceOptions o = rig_options(*rig);
    o.acquire = false;
    Service s(sweep_config(*rig, d / "state"), o);
    auto problems = s.start();
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("s01"), std::string::npos);
    EXPECT_NE(problems[0].find("corrupt"), std::string::npos);
    auto v = s.sensor("s01");
    EXPECT_EQ(v->state, SensorState::uncalibrated);
    EXPECT_NE(v->fault.find("moved to"), std::string::npos) << v->fault;
    EXPECT_FALSE(std::filesystem::exists(d / "state/s01.json"));
}

TEST(Service, StoredCalibrationOfAnotherBusPositionIsNotUsed) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    Store store(d / "state");
    CalibrationRecord rec;
    rec.calibration.field_norm_uT = 56;
    rec.provenance.verdict = magcal::Verdict::good;
    rec.provenance.sensor = {"s00", "/dev/i2c-1", "hmc5843", 0x70, 5, 0x1e, 1};   // config says channel 0
    ASSERT_TRUE(store.save("s00", rec));
    ServiceOptions o = rig_options(*rig);
    o.acquire = false;
    Service s(sweep_config(*rig, d / "state"), o);
    auto problems = s.start();
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("not used"), std::string::npos) << problems[0];
    EXPECT_FALSE(s.sensor("s00")->calibrated);
}

TEST(Service, ReloadAddsAndRemovesSensorsWithoutStoppingTheOthers) {
    auto rig = EmulatedRig::paper_like(4);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    Config first = c;
    first.sensors.pop_back();   // s03 not configured yet
    Service s(first, rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream("c"));
    run_service_until(s, [&](const ProcessResult&) { return s.sensor("s00")->counters.samples > 10; }, 10);
    Config next = c;
    next.sensors.erase(next.sensors.begin() + 1);   // remove s01, add s03
    ASSERT_TRUE(s.reload(next));
    EXPECT_EQ(s.sensor_names(), (std::vector<std::string>{"s00", "s02", "s03"}));
    run_service_until(s, [&](const ProcessResult&) { return s.sensor("s03")->counters.samples > 5; }, 10);
    EXPECT_GT(s.sensor("s03")->counters.samples, 5u);
    EXPECT_FALSE(s.has_sensor("s01"));

    // A reload that changes a sensor being calibrated is refused; the running config stays.
    ASSERT_TRUE(s.start_calibration({"s00"}));
    Config changed = next;
    changed.sensors[0].rate_hz = 20;
    auto st = s.reload(changed);
    ASSERT_FALSE(st);
    EXPECT_EQ(st.error().code, "invalid_argument");
    EXPECT_DOUBLE_EQ(s.config().sensors[0].rate_hz, 50);
}

TEST(Service, AcquisitionReloadRestartsTheBusWorkersAndCountersCarryOn) {
    auto rig = EmulatedRig::paper_like(2);
    TempDir d;
    Config c = sweep_config(*rig, d / "state");
    c.acquisition.realtime_priority = 0;
    Service s(c, rig_options(*rig));
    s.start();
    ASSERT_TRUE(s.claim_stream("c"));
    run_service_until(s, [&](const ProcessResult&) { return s.sensor("s00")->counters.samples > 20; }, 10);
    EXPECT_FALSE(s.sensor("s00")->realtime);   // priority 0: ordinary scheduling asked for
    const std::uint64_t before = s.sensor("s00")->counters.samples;
    Config next = c;
    next.acquisition.realtime_priority = 10;
    next.acquisition.retry_max_s = 0.8;
    ASSERT_TRUE(s.reload(next));
    EXPECT_EQ(s.config().acquisition.realtime_priority, 10);
    // Known answers: the samples of the replaced workers still count (the counter never goes back), the
    // new workers deliver on top, and they run real-time exactly when this process may.
    EXPECT_GE(s.sensor("s00")->counters.samples, before);
    run_service_until(s, [&](const ProcessResult&) { return s.sensor("s00")->counters.samples > before + 20; }, 10);
    EXPECT_GT(s.sensor("s00")->counters.samples, before + 20);
    EXPECT_EQ(s.sensor("s00")->realtime, magcald::test::realtime_permitted());
}
