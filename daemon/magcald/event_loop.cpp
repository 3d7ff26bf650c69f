#include "event_loop.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <ctime>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <string>

#include <sdbus-c++/sdbus-c++.h>
#include <spdlog/spdlog.h>

#include "log/log.hpp"

#include "frontend.hpp"
#include "names.hpp"
#include "open_bus.hpp"
#include "service.hpp"
#include "state_lock.hpp"

namespace magcald {
namespace {

// A file descriptor closed on scope exit.
struct Fd {
    int fd = -1;
    explicit Fd(int f) : fd(f) {}
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
};

void apply_log_level(const std::string& level) {
    auto l = spdlog::level::from_str(level);
    spdlog::set_level(l);
}

class Loop {
public:
    Loop(Config config, const LoopOptions& options) : options_(options), config_(std::move(config)) {}
    int run();

private:
    bool handle_signals();   // false: stop
    void reload();
    void on_timer();
    void process_service();
    void notify_status();
    void settle_probes();

    LoopOptions options_;
    Config config_;
    std::optional<StateLock> state_lock_;   // held for the whole run: one magcald per state directory
    std::unique_ptr<sdbus::IConnection> bus_;
    std::unique_ptr<Service> service_;
    std::unique_ptr<dbus::Frontend> frontend_;
    int signal_fd_ = -1;
    int timer_fd_ = -1;
    bool watchdog_ = false;
    std::string last_status_;
    ProcessResult result_;
};

void Loop::process_service() {
    service_->process(result_);   // reused: no allocation per cycle
    frontend_->begin_iteration();
    frontend_->publish(result_);
}

// The acquisition workers probe every chip as they start. READY=1 waits until the Service says every
// enabled sensor was probed (initialised, or faulted at least once), so the first STATUS tells the truth;
// a bus that hangs cannot hold READY back longer than kProbeMaxWait.
void Loop::settle_probes() {
    using namespace std::chrono;
    constexpr auto kProbeMaxWait = 2s;
    const auto start = steady_clock::now();
    while (!service_->sensors_probed()) {
        if (steady_clock::now() - start > kProbeMaxWait) {
            magcald::log::warn("not every sensor answered its first probe within {} s; ready anyway (STATUS tells the states)",
                         duration_cast<seconds>(kProbeMaxWait).count());
            break;
        }
        pollfd fd{service_->wake_fd(), POLLIN, 0};
        if (::poll(&fd, 1, 20) > 0 && (fd.revents & POLLIN)) process_service();
    }
    process_service();   // the fault events of the probes, queued before `probed` turned true
}

void Loop::notify_status() {
    std::string status = service_->status_summary();
    if (status == last_status_) return;
    last_status_ = status;
    sd_notifyf(0, "STATUS=%s", status.c_str());
}

void Loop::on_timer() {
    uint64_t expirations = 0;
    if (::read(timer_fd_, &expirations, sizeof expirations) < 0 && errno != EAGAIN)
        magcald::log::warn("timerfd read: {}", std::strerror(errno));
    process_service();   // also checks sweep timeouts when no sample arrives
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const std::int64_t now_ns = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
    frontend_->log_stream_summary(now_ns);
    frontend_->emit_property_changes();
    notify_status();
    if (watchdog_) sd_notify(0, "WATCHDOG=1");   // only a loop that turns pings
}

void Loop::reload() {
    magcald::log::info("SIGHUP: reloading {}", options_.config_dir.string());
    ConfigLoad load = load_config(options_.config_dir);
    if (!load.ok()) {
        for (const auto& m : load.errors) magcald::log::error("reload refused: {}", m.to_string());
        magcald::log::error("reload refused: the running configuration stays in force");
        return;
    }
    // A new state directory is locked before the Service touches it; the old lock is kept until then.
    std::optional<StateLock> new_lock;
    if (load.config.daemon.state_dir != service_->config().daemon.state_dir) {
        auto lock = StateLock::acquire(load.config.daemon.state_dir);
        if (!lock) {
            magcald::log::error("reload refused: {} (the running configuration stays in force)", lock.error().message);
            return;
        }
        new_lock.emplace(std::move(*lock));
    }
    std::string old_bus = service_->config().dbus.bus;
    std::string level = load.config.daemon.log_level;
    magcal::Status st = service_->reload(std::move(load.config));
    if (!st.ok()) {
        magcald::log::error("reload refused: {} (the running configuration stays in force)", st.error().message);
        return;
    }
    if (new_lock) state_lock_ = std::move(new_lock);
    if (service_->config().dbus.bus != old_bus)
        magcald::log::warn("reload: [dbus] bus changed; that takes effect at the next restart");
    apply_log_level(level);
    frontend_->sync_sensor_objects();
    magcald::log::info("reload: configuration applied ({} sensors)", service_->sensor_names().size());
}

bool Loop::handle_signals() {
    signalfd_siginfo si{};
    while (::read(signal_fd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) {
        if (si.ssi_signo == SIGHUP) {
            sd_notify(0, "RELOADING=1");
            reload();
            sd_notify(0, "READY=1");
        } else {
            magcald::log::info("{}: shutting down", si.ssi_signo == SIGTERM ? "SIGTERM" : "SIGINT");
            return false;
        }
    }
    return true;
}

int Loop::run() {
    apply_log_level(config_.daemon.log_level);
    Fd sigfd(-1), timerfd(-1);
    {
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGTERM);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGHUP);
        sigfd.fd = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
        timerfd.fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
        if (sigfd.fd < 0 || timerfd.fd < 0) {
            magcald::log::critical("signalfd/timerfd: {}", std::strerror(errno));
            return 1;
        }
        signal_fd_ = sigfd.fd;
        timer_fd_ = timerfd.fd;
    }

    // Before the store is prepared (temporary files removed, a journal recovered) and before any bus is
    // opened: a second instance must change nothing of the running one's.
    {
        auto lock = StateLock::acquire(config_.daemon.state_dir);
        if (lock) {
            state_lock_.emplace(std::move(*lock));
        } else if (lock.error().code == "unwritable") {
            // Calibrations cannot be stored either (the Service says so); nothing there can be damaged.
            magcald::log::warn("{}: running without the state directory's lock", lock.error().message);
        } else {
            magcald::log::critical("magcald: not starting: {}", lock.error().message);
            return 1;
        }
    }

    try {
        bus_ = dbus::open_bus(config_.dbus.bus);
    } catch (const sdbus::Error& e) {
        magcald::log::critical("cannot connect to the D-Bus {} bus: {}", config_.dbus.bus, e.getMessage());
        return 1;
    }

    ServiceOptions sopts;
    sopts.software_version = MAGCALD_VERSION;
    sopts.fit_in_background = true;   // the loop keeps answering and pinging the watchdog while a sweep is fitted
    service_ = std::make_unique<Service>(config_, sopts);
    frontend_ = std::make_unique<dbus::Frontend>(*bus_, *service_, MAGCALD_VERSION);
    frontend_->sync_sensor_objects();
    for (const auto& problem : service_->start()) magcald::log::warn("{}", problem);
    settle_probes();

    try {
        bus_->requestName(dbus::kBusName);   // objects exist before anyone can call us
    } catch (const sdbus::Error& e) {
        magcald::log::critical("cannot own {} on the {} bus: {} (another magcald running? bus policy installed?)",
                         dbus::kBusName, config_.dbus.bus, e.getMessage());
        service_->stop();
        return 1;
    }

    uint64_t wd_usec = 0;
    watchdog_ = sd_watchdog_enabled(0, &wd_usec) > 0;
    double period_s = 1.0 / std::clamp(options_.property_rate_hz, 0.2, 10.0);
    if (watchdog_) period_s = std::min(period_s, static_cast<double>(wd_usec) / 1e6 / 3.0);
    itimerspec its{};
    its.it_interval.tv_sec = static_cast<time_t>(period_s);
    its.it_interval.tv_nsec = static_cast<long>(std::fmod(period_s, 1.0) * 1e9);
    its.it_value = its.it_interval;
    timerfd_settime(timer_fd_, 0, &its, nullptr);

    last_status_ = service_->status_summary();
    sd_notifyf(0, "READY=1\nSTATUS=%s", last_status_.c_str());
    magcald::log::info("magcald {} ready on the {} bus as {}: {}", MAGCALD_VERSION, config_.dbus.bus, dbus::kBusName,
                 last_status_);

    int exit_code = 0;
    bool bus_due = true;   // sd-bus has work: its fd was ready, its timeout passed, or a burst was cut short
    for (bool running = true; running;) {
        // At most a burst of D-Bus messages per turn, so a flood of callers cannot starve the samples;
        // when the burst was cut short, poll without blocking (sd-bus may hold read messages already).
        // A turn that only the samples woke skips sd-bus (a read that finds nothing costs a system call).
        bool more = false;
        try {
            frontend_->begin_iteration();
            if (bus_due)
                for (int i = 0; i < 64 && (more = bus_->processPendingRequest()); ++i) frontend_->begin_iteration();
        } catch (const sdbus::Error& e) {
            magcald::log::critical("D-Bus connection failed: {}", e.getMessage());
            exit_code = 1;
            break;
        }
        auto pd = bus_->getEventLoopPollData();   // recomputed every iteration (POLLOUT, timeouts)
        pollfd fds[4] = {{pd.fd, static_cast<short>(pd.events), 0},
                         {service_->wake_fd(), POLLIN, 0},
                         {timer_fd_, POLLIN, 0},
                         {signal_fd_, POLLIN, 0}};
        const int timeout_ms = more ? 0 : pd.getPollTimeout();
        int n = ::poll(fds, 4, timeout_ms);
        bus_due = more || n <= 0 || timeout_ms == 0 || fds[0].revents != 0;
        if (n < 0) {
            if (errno == EINTR) continue;
            magcald::log::critical("poll: {}", std::strerror(errno));
            exit_code = 1;
            break;
        }
        try {
            if (fds[1].revents & POLLIN) process_service();
            if (fds[2].revents & POLLIN) on_timer();
            if (fds[3].revents & POLLIN) running = handle_signals();
        } catch (const sdbus::Error& e) {
            magcald::log::error("D-Bus emission failed: {}", e.getMessage());
        } catch (const std::exception& e) {
            magcald::log::error("main loop: {}", e.what());
        }
    }

    sd_notify(0, "STOPPING=1");
    service_->stop();   // workers stop; stores are synchronous, so every accepted calibration is on disk
    try {
        bus_->releaseName(dbus::kBusName);
    } catch (const sdbus::Error&) {
    }
    frontend_.reset();
    service_.reset();
    magcald::log::info("magcald stopped");
    return exit_code;
}

}  // namespace

void block_loop_signals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGHUP);
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    ::signal(SIGPIPE, SIG_IGN);
}

int run_daemon(Config config, const LoopOptions& options) {
    Loop loop(std::move(config), options);
    return loop.run();
}

}  // namespace magcald
