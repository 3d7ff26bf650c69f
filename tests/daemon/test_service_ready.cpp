// Service::sensors_probed(), the signal READY=1 waits for: every enabled sensor initialised or faulted
// once, a missing chip's fault visible after the next process(), disabled sensors not waited for.
#include <gtest/gtest.h>
#include <poll.h>

#include <chrono>

#include "core/service.hpp"
#include "emulated_platform.hpp"
#include "temp_dir.hpp"

using namespace magcald;
using magcald::test::EmulatedRig;
using magcald::test::TempDir;

TEST(ServiceReady, ProbedOnceEverySensorAnsweredOrFaulted) {
    auto rig = EmulatedRig::paper_like(3);
    TempDir d;
    Config c;
    c.field_norm_uT = 56.0;
    c.daemon.state_dir = (d / "state").string();
    c.sensors = rig->sensors;
    c.acquisition.retry_initial_s = 0.05;
    // A sensor configured where no chip sits (0x71 channel 5: NACK), and a disabled one.
    SensorConfig missing = rig->sensors[0];
    missing.name = "s09";
    missing.mux = MuxConfig{0x71, 5};
    missing.source = "sensors.d/s09.conf";
    SensorConfig off = rig->sensors[0];
    off.name = "s10";
    off.mux = MuxConfig{0x71, 4};
    off.enabled = false;
    off.source = "sensors.d/s10.conf";
    c.sensors.push_back(missing);
    c.sensors.push_back(off);
    ServiceOptions o;
    o.bus_factory = rig->factory;
    Service s(c, o);
    EXPECT_FALSE(s.sensors_probed());   // nothing probed before start()
    s.start();
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);   // safety net only
    while (!s.sensors_probed() && std::chrono::steady_clock::now() < end) {
        pollfd p{s.wake_fd(), POLLIN, 0};
        ::poll(&p, 1, 20);
        s.process();
    }
    ASSERT_TRUE(s.sensors_probed());
    s.process();
    // Known answer: the missing chip is faulted at once (its fault was queued before `probed`), the
    // three emulated chips answer (uncalibrated, not faulted), the disabled one is disabled.
    EXPECT_EQ(s.sensor("s09")->state, SensorState::faulted);
    EXPECT_FALSE(s.sensor("s09")->fault.empty());
    for (const char* n : {"s00", "s01", "s02"}) EXPECT_EQ(s.sensor(n)->state, SensorState::uncalibrated) << n;
    EXPECT_EQ(s.sensor("s10")->state, SensorState::disabled);
    EXPECT_EQ(s.status_summary(), "5 sensors: 1 disabled, 1 faulted, 3 uncalibrated");
    s.stop();
}

TEST(ServiceReady, WithoutAcquisitionThereIsNothingToWaitFor) {
    auto rig = EmulatedRig::paper_like(1);
    TempDir d;
    Config c;
    c.field_norm_uT = 56.0;
    c.daemon.state_dir = (d / "state").string();
    c.sensors = rig->sensors;
    ServiceOptions o;
    o.bus_factory = rig->factory;
    o.acquire = false;
    Service s(c, o);
    s.start();
    EXPECT_TRUE(s.sensors_probed());
}
