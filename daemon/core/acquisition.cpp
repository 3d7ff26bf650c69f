// Acquisition workers: one thread per root bus, absolute CLOCK_MONOTONIC deadlines, fault isolation
// with exponential backoff, idle chips when nobody needs data.
#include "acquisition.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <future>
#include <system_error>
#include <thread>

#include <fmt/format.h>
#include "log/log.hpp"

#include "io/chips.hpp"
#include "io/iio_sensor.hpp"
#include "io/linux_i2c_bus.hpp"
#include "io/tca9548a.hpp"

namespace magcald {
namespace {

std::int64_t monotonic_now_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

int checked_fd(int fd, const char* what) {
    if (fd < 0) throw std::system_error(errno, std::generic_category(), what);
    return fd;
}

class LinuxBusFactory final : public BusFactory {
public:
    magcal::Result<std::shared_ptr<magcal::io::I2cBus>> open(const std::string& device) override {
        auto bus = magcal::io::LinuxI2cBus::open(device);
        if (!bus) return bus.error();
        return std::shared_ptr<magcal::io::I2cBus>(std::move(bus.value()));
    }
};

void copy_reason(char (&dst)[48], const std::string& src) {
    std::size_t n = std::min(src.size(), sizeof dst - 1);
    std::memcpy(dst, src.data(), n);
    dst[n] = '\0';
}

bool same_config(const SensorConfig& a, const SensorConfig& b) { return a.name == b.name && same_reading(a, b); }

}  // namespace

std::shared_ptr<BusFactory> make_linux_bus_factory() { return std::make_shared<LinuxBusFactory>(); }

// Bus worker ids are unique for the process lifetime, across Acquisition objects (a reload may replace
// one while watermarks of the old workers are still queued).
std::atomic<std::uint32_t> Acquisition::next_bus_id_{1'000'000};   // apart from sensor ids in logs

// ---------------------------------------------------------------------------------------------------
// A worker lives in a shared_ptr that its thread holds too: one stuck in a system call (a device that
// never answers) can be abandoned by stop(): the loop stops waiting for it, it queues nothing more, and
// it frees itself when the call returns.
class Acquisition::Worker {
public:
    static std::shared_ptr<Worker> start(std::uint32_t bus_id, RootBusKey bus, std::vector<AcquiredSensor> sensors,
                                         AcquisitionConfig config, std::shared_ptr<BusFactory> factory, SampleQueue& queue,
                                         std::int64_t t0_ns, std::shared_ptr<const std::atomic<bool>> active) {
        std::shared_ptr<Worker> w(new Worker(bus_id, std::move(bus), std::move(sensors), config, std::move(factory), queue, t0_ns,
                                             std::move(active)));
        w->thread_ = std::thread([w] {
            w->run();
            w->done_.set_value();
        });
        return w;
    }

    // A new sensor list for this bus, applied by the worker thread between cycles: sensors whose
    // config is unchanged keep their driver, deadlines and counters (their stream is not interrupted).
    void update(std::vector<AcquiredSensor> sensors) {
        requested_ = sensors;
        {
            std::lock_guard lock(mu_);
            pending_ = std::move(sensors);
        }
        wake();
    }
    ~Worker() {
        if (thread_.joinable()) {   // not stopped through stop_and_wait (never left running)
            request_stop();
            thread_.join();
        }
        ::close(timer_fd_);
    }

    // Asks the thread to end after what it is doing; stop_and_wait then waits for it.
    void request_stop() {
        stopping_.store(true);
        wake();
    }
    // Joins the thread if it ends by `deadline`. Otherwise it is blocked (in a device's system call: a
    // bus or sysfs file that never answers) and is abandoned with a log line instead of wedging the
    // caller (the main loop, a reload, shutdown): it queues nothing more, leaves no chip idle behind a
    // successor, and frees itself when the call returns. Returns whether it ended in time.
    bool stop_and_wait(std::chrono::steady_clock::time_point deadline) {
        request_stop();
        if (!thread_.joinable()) return true;
        if (done_future_.wait_until(deadline) == std::future_status::ready) {
            thread_.join();
            return true;
        }
        {
            std::lock_guard lock(link_mu_);
            abandoned_ = true;
        }
        thread_.detach();
        std::string names;
        for (const AcquiredSensor& a : requested_) names += (names.empty() ? "" : ", ") + a.config.name;
        magcald::log::error("acquisition on {} ({}) did not stop in time: its thread is blocked in a system call on the device; "
                      "abandoned (it sends nothing more and ends when the call returns)",
                      label_, names);
        return false;
    }
    // Ends the worker's sleep now (mode change, new sensor list, stop): the flag says the timer was
    // moved, and a timer set to the past wakes a read() blocked on it (sleep_until).
    void wake() {
        wake_requested_.store(true);
        itimerspec now{};
        now.it_value.tv_nsec = 1;   // absolute 1 ns: already passed, expires at once
        ::timerfd_settime(timer_fd_, TFD_TIMER_ABSTIME, &now, nullptr);
    }
    std::uint32_t bus_id() const { return bus_id_; }
    // An IIO worker serves one sysfs device directory (its "bus"); configure() keys it apart from buses.
    bool iio() const { return bus_.backend == SensorBackend::iio; }
    bool realtime() const { return realtime_.load(); }

    // Caller's thread only (compares with what it asked for last).
    bool same_sensors(const std::vector<AcquiredSensor>& sensors) const {
        if (sensors.size() != requested_.size()) return false;
        for (std::size_t i = 0; i < sensors.size(); ++i)
            if (sensors[i].id != requested_[i].id || !same_config(sensors[i].config, requested_[i].config)) return false;
        return true;
    }

    std::optional<SensorHealth> health(std::uint32_t id) const {
        std::lock_guard lock(mu_);
        for (const Slot& s : slots_)
            if (s.id == id) {
                SensorHealth h = s.health;
                h.realtime = realtime_.load();
                return h;
            }
        return std::nullopt;
    }

private:
    Worker(std::uint32_t bus_id, RootBusKey bus, std::vector<AcquiredSensor> sensors, AcquisitionConfig config,
           std::shared_ptr<BusFactory> factory, SampleQueue& queue, std::int64_t t0_ns, std::shared_ptr<const std::atomic<bool>> active)
        : bus_id_(bus_id), bus_(std::move(bus)), label_(bus_.label()), config_(config),
          factory_(std::move(factory)), queue_(queue), t0_ns_(t0_ns),
          active_(std::move(active)), requested_(sensors),
          timer_fd_(checked_fd(::timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC), "timerfd_create")) {   // blocking reads
        for (AcquiredSensor& s : sensors) slots_.push_back(make_slot(std::move(s)));
        pass_.reserve(2 * slots_.size() + 8);
    }

    // Every event goes through here: an abandoned worker queues nothing (its sensors may be gone or
    // driven by a successor). Samples wait in pass_ and go with the pass's watermark (one hand-over,
    // one wake-up of the loop per cycle); any other event flushes them first, so the order stays.
    void emit(const AcqEvent& ev) {
        if (ev.kind == AcqEventKind::sample) {
            pass_.push_back(ev);   // reserved: no allocation once the pass has been as long once
            return;
        }
        pass_.push_back(ev);
        flush_pass();
    }
    void flush_pass() {
        {
            std::lock_guard lock(link_mu_);
            if (!abandoned_) queue_.push_all(pass_);
        }
        pass_.clear();
    }
    bool abandoned() const {
        std::lock_guard lock(link_mu_);
        return abandoned_;
    }

    struct Slot {
        std::uint32_t id = 0;
        SensorConfig config;
        std::int64_t period_ns = 0;
        std::unique_ptr<magcal::io::Magnetometer> chip;
        bool initialised = false;     // init() succeeded since the last fault
        bool faulted = false;
        bool confirmed = true;        // enough changing samples arrived since the last (re)initialisation
        int confirmations = 0;        // changing usable samples while not confirmed
        int consecutive_failures = 0;
        double backoff_s = 0;
        std::int64_t retry_ns = 0;
        std::int64_t next_ns = 0;     // next deadline (on the t0 + k·period grid)
        std::int64_t last_check_ns = 0;
        bool measuring = false;       // chip set to continuous by us
        SensorHealth health;          // guarded by mu_ (copied out by health())
        // chip->counters().bus_errors when count_error last looked, for the chip it looked at.
        std::array<std::uint64_t, magcal::io::kI2cErrorKindCount> bus_errors_seen{};
        const magcal::io::Magnetometer* counted_chip = nullptr;
        std::string logged_note;      // the chip's init_note() last logged
    };

    static constexpr int kConfirmSamples = 3;

    static Slot make_slot(AcquiredSensor s) {
        Slot slot;
        slot.id = s.id;
        slot.config = std::move(s.config);
        slot.period_ns = static_cast<std::int64_t>(std::llround(1e9 / slot.config.rate_hz));
        return slot;
    }

    std::unique_ptr<magcal::io::Magnetometer> make_chip(const SensorConfig& c) {
        const int stuck = config_.stuck_after_samples > 0 ? config_.stuck_after_samples : 25;
        if (c.backend == SensorBackend::iio) return std::make_unique<magcal::io::IioSensor>(c.iio_device, c.rate_hz, stuck, c.iio_scale);
        const magcal::io::ChipInfo* chip = magcal::io::find_chip(c.chip);
        if (!chip) return nullptr;   // the config accepts table names only
        if (c.mux) root_->add_mux(c.mux->address);
        auto view = c.mux ? root_->channel(c.mux->address, c.mux->channel) : root_->direct();
        magcal::io::ChipSettings settings = c.chip_settings();
        settings.stuck_threshold = stuck;
        return magcal::io::make_magnetometer(*chip, view, settings);
    }

    void apply_pending() {
        std::optional<std::vector<AcquiredSensor>> next;
        {
            std::lock_guard lock(mu_);
            next.swap(pending_);
        }
        if (!next) return;
        std::vector<Slot> slots;
        for (AcquiredSensor& a : *next) {
            auto old = std::find_if(slots_.begin(), slots_.end(), [&](const Slot& s) { return s.id == a.id && same_config(s.config, a.config); });
            if (old != slots_.end()) {
                slots.push_back(std::move(*old));   // leaves old->chip empty: not idled below
            } else {
                slots.push_back(make_slot(std::move(a)));
                if (opened_) slots.back().chip = make_chip(slots.back().config);
            }
        }
        for (Slot& s : slots_)
            if (s.chip && s.initialised) (void)s.chip->set_idle();   // removed or changed: leave it idle
        std::lock_guard lock(mu_);
        slots_ = std::move(slots);
    }

    bool wants_data(const Slot& s) const { return s.config.always_on || active_->load(); }

    std::int64_t next_grid_deadline(const Slot& s, std::int64_t after_ns) const {
        // Smallest t0 + k·period strictly after after_ns: lockstep across sensors and buses.
        std::int64_t k = (after_ns - t0_ns_) / s.period_ns + 1;
        return t0_ns_ + k * s.period_ns;
    }

    // One failed operation. Its kind comes from the driver's typed counters (the bus errors it counted
    // since the last look), not from the error's text; a failure without a bus error (identity,
    // configuration, a bus that cannot be opened) is "other".
    void count_error(Slot& s, const magcal::Error& e) {
        using magcal::io::I2cErrorKind;
        std::array<std::uint64_t, magcal::io::kI2cErrorKindCount> fresh{};
        if (s.chip) {
            if (s.chip.get() != s.counted_chip) {   // a new driver counts from zero
                s.bus_errors_seen = {};
                s.counted_chip = s.chip.get();
            }
            const auto& now = s.chip->counters().bus_errors;
            for (std::size_t k = 0; k < now.size(); ++k) fresh[k] = now[k] - s.bus_errors_seen[k];
            s.bus_errors_seen = now;
        }
        const auto saw = [&](I2cErrorKind k) { return fresh[static_cast<std::size_t>(k)] > 0; };
        std::lock_guard lock(mu_);
        ++s.health.counters.errors;
        if (saw(I2cErrorKind::no_ack)) ++s.health.counters.no_ack;
        else if (saw(I2cErrorKind::timeout)) ++s.health.counters.timeouts;
        else ++s.health.counters.other_errors;
        s.health.last_error = e.message.empty() ? e.code : e.message;
    }

    void push_state(Slot& s, AcqEventKind kind, std::int64_t now_ns, const std::string& why) {
        AcqEvent ev;
        ev.kind = kind;
        ev.sensor_id = s.id;
        ev.t_ns = now_ns;
        ev.read_ns = now_ns;
        copy_reason(ev.error, why);
        emit(ev);
    }

    // A failure of any kind: after fault_after_errors in a row (or any failure while re-initialising)
    // the sensor is faulted and retried later.
    void fail(Slot& s, const std::string& code, const std::string& message, std::int64_t now_ns) {
        ++s.consecutive_failures;
        const bool probing = !s.confirmed;
        if (!s.faulted && (s.consecutive_failures >= config_.fault_after_errors || probing || !s.initialised)) {
            s.faulted = true;
            s.initialised = false;
            s.measuring = false;
            s.backoff_s = config_.retry_initial_s;
            {
                std::lock_guard lock(mu_);
                s.health.faulted = true;
                s.health.measuring = false;
                s.health.last_error = message;
                ++s.health.counters.faults;
            }
            magcald::log::warn("sensor {} ({}) faulted: {}", s.config.name, s.config.location(), message);
            push_state(s, AcqEventKind::faulted, now_ns, code);
            std::lock_guard lock(mu_);
            s.health.probed = true;   // after the event: whoever sees probed finds the fault in the queue
        } else if (s.faulted) {
            s.initialised = false;
            s.backoff_s = std::min(config_.retry_max_s, std::max(config_.retry_initial_s, s.backoff_s * 2));
        }
        if (s.faulted) s.retry_ns = now_ns + static_cast<std::int64_t>(s.backoff_s * 1e9);
    }

    void succeed(Slot& s, std::int64_t now_ns) {
        s.consecutive_failures = 0;
        s.confirmed = true;
        if (s.faulted) {
            s.faulted = false;
            {
                std::lock_guard lock(mu_);
                s.health.faulted = false;
                ++s.health.counters.recoveries;
            }
            magcald::log::info("sensor {} ({}) recovered", s.config.name, s.config.location());
            push_state(s, AcqEventKind::recovered, now_ns, "");
        }
    }

    // Brings the chip to the wanted mode (continuous or idle), initialising it when needed.
    void settle_mode(Slot& s, std::int64_t now_ns) {
        const bool want = wants_data(s);
        if (!s.initialised) {
            if (s.faulted && now_ns < s.retry_ns) return;
            if (!s.chip) return;
            magcal::Status st = s.chip->init();
            if (!st) {
                count_error(s, st.error());
                fail(s, st.error().code, st.error().message, now_ns);
                return;
            }
            s.initialised = true;
            if (std::string note = s.chip->init_note(); !note.empty() && note != s.logged_note) {
                magcald::log::info("sensor {}: {}", s.config.name, note);
                s.logged_note = std::move(note);
            }
            s.confirmed = false;
            s.confirmations = 0;
            s.measuring = true;
            s.next_ns = next_grid_deadline(s, now_ns);
            s.last_check_ns = now_ns;
            if (!want) {
                if (magcal::Status idle = s.chip->set_idle(); !idle) {
                    count_error(s, idle.error());
                    fail(s, idle.error().code, idle.error().message, now_ns);
                    return;
                }
                s.measuring = false;
                succeed(s, now_ns);   // answers and configures: healthy, just not measuring
            }
        } else if (want && !s.measuring) {
            if (magcal::Status st = s.chip->set_continuous(); !st) {
                count_error(s, st.error());
                fail(s, st.error().code, st.error().message, now_ns);
                return;
            }
            s.measuring = true;
            s.next_ns = next_grid_deadline(s, now_ns);
        } else if (!want && s.measuring) {
            if (magcal::Status st = s.chip->set_idle(); !st) {
                count_error(s, st.error());
                fail(s, st.error().code, st.error().message, now_ns);
                return;
            }
            s.measuring = false;
        }
        std::lock_guard lock(mu_);
        s.health.measuring = s.measuring && s.initialised;
        if (s.initialised) s.health.probed = true;
    }

    void read_one(Slot& s, std::int64_t deadline_ns) {
        auto r = s.chip->read();
        const std::int64_t read_ns = monotonic_now_ns();
        if (!r) {
            count_error(s, r.error());
            fail(s, r.error().code, r.error().message, read_ns);
            return;
        }
        const magcal::io::MagSample& m = *r;
        if (m.settling) return;   // measured before the configuration took effect: not data, not a failure
        if (m.overflow || m.stuck) {
            {
                std::lock_guard lock(mu_);
                if (m.overflow) ++s.health.counters.overflows;
                if (m.stuck) ++s.health.counters.stuck;
                s.health.last_error = m.overflow ? "overflow: some axis beyond the chip's range at its gain/range setting"
                                                 : "stuck: the data registers stopped changing";
            }
            if (m.overflow) {
                AcqEvent ev;
                ev.kind = AcqEventKind::overflow;
                ev.sensor_id = s.id;
                ev.t_ns = deadline_ns;
                ev.read_ns = read_ns;
                emit(ev);
            }
            fail(s, m.overflow ? "overflow" : "stuck", m.overflow ? "overflow" : "stuck", read_ns);
            return;
        }
        if (!s.confirmed) {
            // After a (re)initialisation the data must be seen changing before the sensor counts as ok:
            // a stuck chip answers every read but repeats the same sample.
            if (!m.repeated) ++s.confirmations;
            if (s.confirmations < kConfirmSamples) return;
        }
        {
            std::lock_guard lock(mu_);
            ++s.health.counters.samples;
            if (m.repeated) ++s.health.counters.not_ready;
        }
        succeed(s, read_ns);
        AcqEvent ev;
        ev.kind = AcqEventKind::sample;
        ev.sensor_id = s.id;
        ev.t_ns = deadline_ns;
        ev.read_ns = read_ns;
        ev.raw_uT = m.field_uT;
        ev.temperature_c = m.temperature_c;
        emit(ev);
    }

    bool open_bus(std::int64_t now_ns) {
        if (iio()) {   // the kernel's driver owns the chip: each sensor opens its sysfs directory in init()
            for (Slot& s : slots_) s.chip = make_chip(s.config);
            opened_ = true;
            return true;
        }
        auto bus = factory_->open(bus_.device);
        if (!bus) {
            const std::string msg = fmt::format("cannot open {}: {}", label_, bus.error().message.empty() ? bus.error().code : bus.error().message);
            for (Slot& s : slots_) {
                count_error(s, magcal::Error{bus.error().code, msg});
                fail(s, bus.error().code, msg, now_ns);
            }
            bus_retry_s_ = std::min(config_.retry_max_s, std::max(config_.retry_initial_s, bus_retry_s_ * 2));
            bus_retry_ns_ = now_ns + static_cast<std::int64_t>(bus_retry_s_ * 1e9);
            return false;
        }
        root_ = magcal::io::RootBus::create(bus.value());
        opened_ = true;
        for (Slot& s : slots_)
            if (s.config.mux) root_->add_mux(s.config.mux->address);
        for (Slot& s : slots_) s.chip = make_chip(s.config);
        return true;
    }

    // SCHED_FIFO at config_.realtime_priority for this thread only: the loop, D-Bus and clients stay
    // ordinary, so a busy machine delays them, not the deadlines. Refused without CAP_SYS_NICE or an
    // RLIMIT_RTPRIO (systemd: LimitRTPRIO=); acquisition then runs on, at the scheduler's mercy.
    void enter_realtime() {
        if (config_.realtime_priority <= 0) return;
        sched_param p{};
        p.sched_priority = config_.realtime_priority;
        if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p); rc != 0) {
            magcald::log::warn("acquisition on {}: real-time priority {} refused ({}); deadlines now depend on the machine's load "
                         "(grant it with LimitRTPRIO= or CAP_SYS_NICE)",
                         label_, config_.realtime_priority, std::strerror(rc));
            return;
        }
        realtime_.store(true);
        magcald::log::info("acquisition on {}: real-time priority {} (SCHED_FIFO)", label_, config_.realtime_priority);
    }

    // Sleeps until the absolute CLOCK_MONOTONIC time next_ns (timerfd: no drift, no lock) or a wake().
    // Returns when it woke. One system call per cycle in the steady state: the timer is armed periodic
    // with the shortest period of the measuring sensors, so a next deadline on that grid needs no
    // timerfd_settime, and the blocking read() is the sleep (no poll: wake() moves the timer instead of
    // writing another descriptor). Every other deadline (retries, other rates, after a wake) re-arms it.
    std::int64_t sleep_until(std::int64_t next_ns, std::int64_t period_ns) {
        next_ns = std::max<std::int64_t>(next_ns, 1);   // 0 would disarm the timer
        if (armed_period_ns_ == 0 || next_ns != armed_at_ns_ || period_ns != armed_period_ns_) {
            itimerspec at{};
            at.it_value.tv_sec = static_cast<time_t>(next_ns / 1'000'000'000);
            at.it_value.tv_nsec = static_cast<long>(next_ns % 1'000'000'000);
            at.it_interval.tv_sec = static_cast<time_t>(period_ns / 1'000'000'000);
            at.it_interval.tv_nsec = static_cast<long>(period_ns % 1'000'000'000);
            ::timerfd_settime(timer_fd_, TFD_TIMER_ABSTIME, &at, nullptr);   // also forgets past expirations
            armed_at_ns_ = next_ns;
            armed_period_ns_ = period_ns;
        }
        // A wake() before the read: its settime may have come before ours and been overwritten.
        if (wake_requested_.exchange(false)) {
            armed_period_ns_ = 0;
            return monotonic_now_ns();
        }
        std::uint64_t expirations = 0;
        while (::read(timer_fd_, &expirations, sizeof expirations) < 0 && errno == EINTR) {
        }
        const std::int64_t woke = monotonic_now_ns();
        if (wake_requested_.exchange(false)) armed_period_ns_ = 0;   // wake() moved the timer: re-arm next time
        else if (armed_period_ns_ > 0) armed_at_ns_ += static_cast<std::int64_t>(expirations) * armed_period_ns_;
        return woke;
    }

    // The timer's period: the shortest of the measuring sensors' (0: one-shot, nothing measures).
    std::int64_t timer_period_ns() const {
        std::int64_t p = 0;
        for (const Slot& s : slots_)
            if (s.initialised && s.measuring && (p == 0 || s.period_ns < p)) p = s.period_ns;
        return p;
    }

    // The latest point of s's deadline grid at or before t: the acquisition cycle a read at t belongs to.
    std::int64_t cycle_at(const Slot& s, std::int64_t t) const { return next_grid_deadline(s, t) - s.period_ns; }

    // Deadlines of s between the one it waited for and the cycle it reads now were missed. Those that
    // had already passed when the kernel woke the thread (after a sleep that started in time) are the
    // machine's: late_wakeups. The rest came after the wake-up, from the worker's own work, locks or
    // bus transfers: the daemon's (missed_deadlines - late_wakeups).
    void count_missed(Slot& s, std::int64_t cycle, std::int64_t woke_ns) {
        const std::int64_t missed = (cycle - s.next_ns) / s.period_ns;
        if (missed <= 0) return;
        const std::int64_t before_wake = woke_ns > s.next_ns ? (woke_ns - s.next_ns) / s.period_ns : 0;
        std::lock_guard g(mu_);
        s.health.counters.missed_deadlines += static_cast<std::uint64_t>(missed);
        s.health.counters.late_wakeups += static_cast<std::uint64_t>(std::min(missed, before_wake));
    }

    // One pass: every sensor whose deadline has come, in config order (one acquisition cycle).
    void read_due(std::int64_t woke_ns) {
        for (Slot& s : slots_) {
            if (stopping_.load()) return;
            const std::int64_t now = monotonic_now_ns();
            if (!s.initialised || !s.measuring || s.next_ns > now) continue;
            // Stamped with the cycle it is read in (not the deadline it waited for): a late read carries
            // the field of now, and its timestamp says so to within one period.
            const std::int64_t cycle = cycle_at(s, now);
            count_missed(s, cycle, woke_ns);
            s.next_ns = cycle + s.period_ns;
            read_one(s, cycle);
            // Registers checked (and repaired) every 5 s: a glitch or brown-out reverts them.
            if (s.initialised && now - s.last_check_ns > 5'000'000'000) {
                s.last_check_ns = now;
                if (auto c = s.chip->check_and_repair(); !c) {
                    count_error(s, c.error());
                    fail(s, c.error().code, c.error().message, now);
                }
            }
        }
    }

    // When the worker next has something to do: a deadline, a retry, or at the latest in a second.
    std::int64_t next_wake(std::int64_t now) const {
        std::int64_t next = now + 1'000'000'000;
        if (!opened_) return std::min(next, bus_retry_ns_);   // no chip can be retried before the bus
        for (const Slot& s : slots_) {
            if (s.initialised && s.measuring) next = std::min(next, s.next_ns);
            if (s.faulted && !s.initialised) next = std::min(next, s.retry_ns);
        }
        return next;
    }

    // Tells the loop that every event of this bus stamped before `before_ns` is queued: cycles up to
    // there are complete and can be published without waiting for the next cycle.
    void push_watermark(std::int64_t before_ns) {
        AcqEvent ev;
        ev.kind = AcqEventKind::watermark;
        ev.sensor_id = bus_id_;
        ev.t_ns = before_ns;
        ev.read_ns = before_ns;
        emit(ev);
    }

    void run() {
        enter_realtime();
        std::int64_t woke = 0;   // when the last sleep ended; 0 after a pass that overran its next deadline
        while (!stopping_.load()) {
            apply_pending();
            std::int64_t now = monotonic_now_ns();
            if (!opened_ && now >= bus_retry_ns_) open_bus(now);
            if (opened_) {
                for (Slot& s : slots_)
                    if (!stopping_.load()) settle_mode(s, now);
                read_due(woke);
            }
            now = monotonic_now_ns();
            const std::int64_t next = next_wake(now);
            push_watermark(next);
            if (next <= now) {   // overran: the next deadline passed while working; no sleep, no excuse
                woke = 0;
                continue;
            }
            woke = sleep_until(next, timer_period_ns());
        }
        // Leave the chips idle (no current drawn, no stale continuous mode); an abandoned worker's chips
        // may have a successor already.
        if (abandoned()) return;
        for (Slot& s : slots_)
            if (s.initialised && s.chip) (void)s.chip->set_idle();
    }

    std::uint32_t bus_id_;
    RootBusKey bus_;
    std::string label_;                        // bus_.label(), for the log
    AcquisitionConfig config_;
    std::shared_ptr<BusFactory> factory_;
    SampleQueue& queue_;
    std::int64_t t0_ns_;
    std::shared_ptr<const std::atomic<bool>> active_;
    std::vector<AcquiredSensor> requested_;
    std::shared_ptr<magcal::io::RootBus> root_;
    bool opened_ = false;                      // the bus is open (I2C) or there is none to open (IIO)
    double bus_retry_s_ = 0;
    std::int64_t bus_retry_ns_ = 0;
    std::vector<Slot> slots_;
    std::vector<AcqEvent> pass_;               // this pass's samples, not handed over yet (worker thread)
    std::optional<std::vector<AcquiredSensor>> pending_;   // guarded by mu_
    // Guards what the loop thread reads (health) or hands over (pending_). Priority inheritance: the
    // worker may be real-time and the loop is not.
    mutable PiMutex mu_;
    int timer_fd_;
    std::int64_t armed_at_ns_ = 0;             // the timer's next expiry, when armed_period_ns_ > 0
    std::int64_t armed_period_ns_ = 0;         // 0: one-shot or moved by wake(); re-armed before the next sleep
    std::atomic<bool> wake_requested_{false};
    std::atomic<bool> stopping_{false};
    std::atomic<bool> realtime_{false};
    mutable PiMutex link_mu_;                  // guards abandoned_ and every push to queue_
    bool abandoned_ = false;
    std::promise<void> done_;                  // set by the thread when run() returned
    std::shared_future<void> done_future_ = done_.get_future().share();
    std::thread thread_;
};

// ---------------------------------------------------------------------------------------------------
Acquisition::Acquisition(AcquisitionConfig config, std::shared_ptr<BusFactory> buses, SampleQueue& queue)
    : config_(config), buses_(buses ? std::move(buses) : make_linux_bus_factory()), queue_(queue) {
    // A whole second as the epoch keeps the deadline grid readable in logs.
    t0_ns_ = monotonic_now_ns() / 1'000'000'000 * 1'000'000'000;
}

Acquisition::~Acquisition() { stop(); }

void Acquisition::configure(const std::vector<AcquiredSensor>& sensors) {
    std::map<RootBusKey, std::vector<AcquiredSensor>> by_device;
    for (const AcquiredSensor& s : sensors)
        if (s.config.enabled) by_device[RootBusKey{s.config.backend, s.config.device}].push_back(s);
    std::lock_guard lock(mu_);
    std::vector<std::shared_ptr<Worker>> removed;
    for (auto it = workers_.begin(); it != workers_.end();) {
        auto want = by_device.find(it->first);
        if (want == by_device.end()) {
            removed.push_back(std::move(it->second));
            it = workers_.erase(it);
        } else {
            if (!it->second->same_sensors(want->second)) it->second->update(want->second);
            ++it;
        }
    }
    stop_workers(removed);   // before any successor starts: one bus is never driven by two workers
    for (auto& [bus, list] : by_device)
        if (!workers_.count(bus))
            workers_[bus] = Worker::start(next_bus_id_.fetch_add(1), bus, list, config_, buses_, queue_, t0_ns_, active_);
}

void Acquisition::stop_workers(std::vector<std::shared_ptr<Worker>>& workers) {
    for (auto& w : workers) w->request_stop();   // all at once: they end in parallel
    const auto deadline = std::chrono::steady_clock::now() + kStopWait;
    for (auto& w : workers) w->stop_and_wait(deadline);
    workers.clear();
}

void Acquisition::set_active(bool active) {
    if (active_->exchange(active) == active) return;
    std::lock_guard lock(mu_);
    for (auto& [device, w] : workers_) w->wake();
}

void Acquisition::stop() {
    std::lock_guard lock(mu_);
    std::vector<std::shared_ptr<Worker>> all;
    for (auto& [device, w] : workers_) all.push_back(std::move(w));
    workers_.clear();
    stop_workers(all);
}

std::optional<SensorHealth> Acquisition::health(std::uint32_t id) const {
    std::lock_guard lock(mu_);
    for (const auto& [device, w] : workers_)
        if (auto h = w->health(id)) return h;
    return std::nullopt;
}

void Acquisition::bus_ids(std::vector<std::uint32_t>& out) const {
    out.clear();
    std::lock_guard lock(mu_);
    for (const auto& [device, w] : workers_) out.push_back(w->bus_id());
}

std::vector<std::string> Acquisition::devices() const {
    std::lock_guard lock(mu_);
    std::vector<std::string> out;
    for (const auto& [bus, w] : workers_) out.push_back(bus.label());
    return out;
}

}  // namespace magcald
