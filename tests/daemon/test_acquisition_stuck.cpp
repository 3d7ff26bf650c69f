// A bus worker stuck in a system call (a device that never answers: here open() of a bus that blocks
// in read() on an empty pipe, as an IIO FIFO once did) must not wedge the thread that stops it: the
// main loop on a reload that removes the bus, or shutdown. Known answers: configure() without that bus
// and stop() each return within Acquisition::kStopWait (+ 1 s of slack), the other bus keeps its
// samples, and once the call returns the abandoned worker queues nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <thread>

#include "acquisition_helpers.hpp"
#include "core/acquisition.hpp"
#include "emulated_platform.hpp"

using namespace magcald;
using magcald::test::acquired;
using magcald::test::drain_until;
using magcald::test::EmulatedRig;

namespace {

// Opens the emulated buses; "/dev/i2c-9" blocks in a real read() on a pipe until release().
class BlockingFactory final : public BusFactory {
public:
    explicit BlockingFactory(std::shared_ptr<BusFactory> inner) : inner_(std::move(inner)) {
        if (::pipe(fds_) != 0) throw std::runtime_error("pipe");
    }
    ~BlockingFactory() override {
        release();
        ::close(fds_[0]);
        ::close(fds_[1]);
    }
    magcal::Result<std::shared_ptr<magcal::io::I2cBus>> open(const std::string& device) override {
        if (device != "/dev/i2c-9") return inner_->open(device);
        entered.store(true);
        char c;
        (void)!::read(fds_[0], &c, 1);   // blocks: nobody writes until release()
        returned.store(true);
        return magcal::Error{"no_device", "cannot open /dev/i2c-9: the test released it"};
    }
    void release() {
        if (!released_.exchange(true)) (void)!::write(fds_[1], "x", 1);
    }
    std::atomic<bool> entered{false}, returned{false};

private:
    std::shared_ptr<BusFactory> inner_;
    int fds_[2];
    std::atomic<bool> released_{false};
};

double seconds_of(const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// A safety net, not the assertion: without abandonment the call under test would wait for the blocked
// read forever, so after 8 s the net releases it (and the test then fails on its own checks).
class SafetyNet {
public:
    explicit SafetyNet(BlockingFactory& f)
        : net_([&f, done = done_.get_future()] {
              done.wait_for(std::chrono::seconds(8));
              f.release();
          }) {}
    ~SafetyNet() {
        done_.set_value();
        net_.join();
    }

private:
    std::promise<void> done_;
    std::thread net_;
};

// How long a stop may take with one worker blocked: the bounded wait, and a second for the rest.
const double kStopLimitS = std::chrono::duration<double>(Acquisition::kStopWait).count() + 1.0;

}  // namespace

TEST(AcquisitionStuck, AWorkerBlockedInASystemCallIsAbandonedNotJoined) {
    auto rig = EmulatedRig::paper_like(1);
    auto factory = std::make_shared<BlockingFactory>(rig->factory);
    auto sensors = rig->sensors;
    SensorConfig stuck = sensors[0];
    stuck.name = "x00";
    stuck.device = "/dev/i2c-9";
    sensors.push_back(stuck);   // ids: s00 = 100, x00 = 101
    SampleQueue q;
    Acquisition acq(AcquisitionConfig{}, factory, q);
    acq.set_active(true);
    acq.configure(acquired(sensors));
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] { return factory->entered.load(); }, 10);
    ASSERT_TRUE(factory->entered.load());

    SafetyNet net(*factory);
    const double limit = kStopLimitS;
    // The reload that removes the stuck bus (x00's config gone): s00 keeps its worker.
    const double removed_s = seconds_of([&] { acq.configure(acquired({sensors[0]})); });
    EXPECT_LT(removed_s, limit) << "configure() waited for a worker blocked in a system call";
    EXPECT_FALSE(factory->returned.load()) << "the safety net released the read: the test proves nothing";
    ev.clear();
    drain_until(q, ev, [&] { return std::count_if(ev.begin(), ev.end(), [](const AcqEvent& e) { return e.sensor_id == 100 && e.kind == AcqEventKind::sample; }) >= 10; }, 10);
    EXPECT_GE(std::count_if(ev.begin(), ev.end(), [](const AcqEvent& e) { return e.sensor_id == 100 && e.kind == AcqEventKind::sample; }), 10);

    // The call returns (open fails): the abandoned worker ends without queuing its fault.
    factory->release();
    for (int i = 0; i < 100 && !factory->returned.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    ev.clear();
    q.drain(ev);
    EXPECT_EQ(std::count_if(ev.begin(), ev.end(), [](const AcqEvent& e) { return e.sensor_id == 101; }), 0)
        << "an abandoned worker queued events for a sensor that is gone";
}

TEST(AcquisitionStuck, StopDoesNotWaitForeverForABlockedWorker) {
    auto rig = EmulatedRig::paper_like(1);
    auto factory = std::make_shared<BlockingFactory>(rig->factory);
    SensorConfig stuck = rig->sensors[0];
    stuck.device = "/dev/i2c-9";
    SampleQueue q;
    auto acq = std::make_unique<Acquisition>(AcquisitionConfig{}, factory, q);
    acq->configure(acquired({rig->sensors[0], stuck}));
    std::vector<AcqEvent> ev;
    drain_until(q, ev, [&] { return factory->entered.load(); }, 10);
    ASSERT_TRUE(factory->entered.load());
    SafetyNet net(*factory);
    const double limit = kStopLimitS;
    const double stop_s = seconds_of([&] { acq.reset(); });   // SIGTERM's path: Service::stop -> ~Acquisition
    EXPECT_LT(stop_s, limit) << "stop() waited for a worker blocked in a system call";
    EXPECT_FALSE(factory->returned.load());
    factory->release();
    for (int i = 0; i < 100 && !factory->returned.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));   // the worker frees itself (ASan: no leak, no use after free)
}
