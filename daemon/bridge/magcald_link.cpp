#include "magcald_link.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include "log/log.hpp"

#include "names.hpp"
#include "open_bus.hpp"
#include "sample_checks.hpp"

namespace magcald::bridge {
namespace {

constexpr double kBackoffMin_s = 0.25;
constexpr double kBackoffMax_s = 2.0;   // a restarted magcald is found within about 2 s at worst
constexpr auto kCallTimeout = std::chrono::seconds(2);
constexpr const char* kDriver = "org.freedesktop.DBus";   // the bus itself: the sender of its own signals
// Samples flags (dbus/org.magcald.Manager1.xml): bit 0 no usable field, bit 1 the sensor is disturbed.
constexpr std::uint32_t kFlagNoField = 1u << 0;
constexpr std::uint32_t kFlagDisturbed = 1u << 1;

std::int64_t seconds_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

std::string describe(const sdbus::Error& e) {
    const std::string& name = e.getName();
    if (name == "org.freedesktop.DBus.Error.ServiceUnknown" || name == "org.freedesktop.DBus.Error.NameHasNoOwner")
        return std::string("magcald is not on the bus (no owner of ") + dbus::kBusName + ")";
    return e.getMessage() + " [" + name + "]";
}

}  // namespace

std::int64_t monotonic_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The manager object's signals, from one unique name: the proxy is made for magcald's unique name, so
// sdbus-c++ 1.2 adds match rules with sender=':1.N', which both dbus-daemon (broadcasts) and sd-bus
// (unicasts, delivered whatever the rules say) compare exactly. Samples (dbus/org.magcald.Manager1.xml:
// t a(st(ddd)(ddd)du) d d d) is read in place rather than through the generated proxy's typed handler:
// 50 batches a second of twelve entries each, decoded into a vector of structs and strings, were most
// of the bridge's CPU time.
class MagcaldLink::Manager {
public:
    Manager(sdbus::IConnection& c, MagcaldLink& link, const std::string& owner)
        : proxy_(sdbus::createProxy(c, owner, dbus::kManagerPath)), link_(link) {
        proxy_->registerSignalHandler(dbus::kManagerInterface, "Samples", [this](sdbus::Signal& s) { on_samples(s); });
        proxy_->registerSignalHandler("org.freedesktop.DBus.Properties", "PropertiesChanged",
                                      [this](sdbus::Signal& s) { on_properties(s); });
        proxy_->finishRegistration();
    }
    sdbus::IProxy& proxy() { return *proxy_; }   // for the asynchronous calls

private:
    void on_properties(sdbus::Signal& s) {
        if (!link_.from_owner(s, "PropertiesChanged")) return;
        std::string iface;
        std::map<std::string, sdbus::Variant> changed;
        std::vector<std::string> invalidated;
        s >> iface >> changed >> invalidated;
        if (!s || iface != dbus::kManagerInterface) return;
        auto it = changed.find("Declination");
        if (it != changed.end() && it->second.containsValueOfType<double>()) link_.on_declination(it->second.get<double>());
    }

    void on_samples(sdbus::Signal& s) {
        if (!link_.from_owner(s, "Samples")) return;
        std::uint64_t time_us = 0, t = 0;
        std::uint32_t flags = 0;
        double x = 0, heading = 0, true_heading = 0, accuracy = 0;
        s >> time_us;
        s.enterContainer("(st(ddd)(ddd)du)");
        std::size_t n = 0, usable = 0, disturbed = 0;
        // Into a staging vector (both keep their capacity): a batch refused halfway leaves latest() as it was.
        while (s.enterStruct("st(ddd)(ddd)du")) {
            if (n == kMaxBatchSensors) {
                link_.rejected("batch", fmt::format("a Samples batch with more than {} sensors", kMaxBatchSensors));
                return;   // the rest is not read: nothing of it is kept
            }
            if (staging_.size() <= n) staging_.resize(n + 1);
            SensorReading& r = staging_[n++];
            s >> r.name >> t;
            s.enterStruct("ddd");
            s >> x >> x >> x;
            s.exitStruct();
            s.enterStruct("ddd");
            s >> x >> x >> x;
            s.exitStruct();
            s >> r.magnetic_deg >> flags;
            s.exitStruct();
            if (!(flags & kFlagNoField)) {
                ++usable;
                if (flags & kFlagDisturbed) ++disturbed;
            }
            if (r.name.size() > kMaxSensorNameBytes || !valid_heading(r.magnetic_deg)) {
                link_.rejected("sensor", fmt::format("a Samples batch with a sensor name of {} bytes or heading {}",
                                                     r.name.size(), r.magnetic_deg));
                return;
            }
        }
        s.clearFlags();
        s.exitContainer();
        s >> heading >> true_heading >> accuracy;
        if (!s) return;   // not the signature of the contract: ignored
        if (!valid_heading(heading) || !valid_heading(true_heading) || !valid_accuracy(accuracy)) {
            link_.rejected("heading", fmt::format("a Samples batch with heading {}, true heading {}, accuracy {}",
                                                  heading, true_heading, accuracy));
            return;
        }
        std::swap(staging_, link_.latest_.sensors);
        link_.on_samples(time_us, n, heading, true_heading, accuracy, usable > 0 && disturbed == usable);
    }
    std::unique_ptr<sdbus::IProxy> proxy_;
    MagcaldLink& link_;
    std::vector<SensorReading> staging_;
};

MagcaldLink::MagcaldLink(std::string bus, double stale_after_s, std::function<void()> on_batch)
    : bus_(std::move(bus)),
      stale_ns_(seconds_ns(stale_after_s)),
      quiet_ns_(std::max(seconds_ns(2 * stale_after_s), seconds_ns(2.0))),
      on_batch_(std::move(on_batch)) {}

MagcaldLink::~MagcaldLink() {
    if (manager_ && (state_ == State::claimed || state_ == State::claiming)) {
        try {
            manager_->proxy()
                .callMethod("ReleaseStream")
                .onInterface(dbus::kManagerInterface)
                .withTimeout(std::chrono::milliseconds(500));
        } catch (const sdbus::Error& e) {
            magcald::log::debug("ReleaseStream: {}", describe(e));
        }
    }
    disconnect();
}

void MagcaldLink::disconnect() {
    owner_watch_.reset();
    manager_.reset();
    course_calls_ = 0;   // a proxy's pending calls go with it
    driver_.reset();
    owner_.clear();
    conn_.reset();
    state_ = State::disconnected;
}

void MagcaldLink::forget_heading() {
    const double decl = latest_.declination_deg;
    latest_ = HeadingState{};
    latest_.declination_deg = decl;   // a property of the place, kept until magcald says otherwise
}

void MagcaldLink::problem(const std::string& what) {
    if (!outage_logged_) {
        magcald::log::warn("{}; no headings are sent until it is back (retrying every {}-{} s)", what, kBackoffMin_s, kBackoffMax_s);
        outage_logged_ = true;
    } else {
        magcald::log::debug("{}", what);
    }
    forget_heading();
    next_try_ns_ = monotonic_ns() + seconds_ns(backoff_s_);
    backoff_s_ = std::min(backoff_s_ * 2, kBackoffMax_s);
}

void MagcaldLink::connect(std::int64_t now_ns) {
    try {
        conn_ = dbus::open_bus(bus_);
        driver_ = sdbus::createProxy(*conn_, kDriver, "/org/freedesktop/DBus");
        const std::string rule = std::string("type='signal',sender='org.freedesktop.DBus',interface='org.freedesktop.DBus',"
                                             "member='NameOwnerChanged',arg0='") + dbus::kBusName + "'";
        owner_watch_ = conn_->addMatch(rule, [this](sdbus::Message& m) {
            // sender='org.freedesktop.DBus' in a rule matches any unique name in sd-bus: a forged unicast
            // NameOwnerChanged would hand the stream to its sender. Only the driver's own count.
            if (m.getSender() != kDriver) {
                rejected("owner", "a NameOwnerChanged signal from " + m.getSender() + ", not from the bus");
                return;
            }
            std::string name, old_owner, new_owner;
            m >> name >> old_owner >> new_owner;
            if (m && name == dbus::kBusName) on_owner_changed(new_owner);
        });
        state_ = State::need_claim;
        next_try_ns_ = now_ns;
    } catch (const sdbus::Error& e) {
        disconnect();
        problem("cannot connect to the " + bus_ + " bus: " + e.getMessage());
    }
}

void MagcaldLink::resolve_owner() {
    state_ = State::resolving;
    driver_->callMethodAsync("GetNameOwner")
        .onInterface(kDriver)
        .withTimeout(kCallTimeout)
        .withArguments(std::string(dbus::kBusName))
        .uponReplyInvoke([this](const sdbus::Error* error, std::string owner) {
            if (state_ != State::resolving) return;
            state_ = State::need_claim;
            if (error) {
                problem(describe(*error));
                return;
            }
            on_owner(owner);
            next_try_ns_ = monotonic_ns();
        });
}

void MagcaldLink::on_owner(const std::string& owner) {
    if (owner == owner_ && manager_) return;
    manager_.reset();
    course_calls_ = 0;
    owner_.clear();
    if (owner.empty() || owner.front() != ':') return;
    magcald::log::debug("{} is owned by {}", dbus::kBusName, owner);
    manager_ = std::make_unique<Manager>(*conn_, *this, owner);
    owner_ = owner;
}

bool MagcaldLink::from_owner(const sdbus::Message& m, const char* what) {
    const std::string sender = m.getSender();
    if (!owner_.empty() && sender == owner_) return true;
    rejected(std::string("sender ") + what,
             fmt::format("a {} signal from {}, which does not own {} (its owner: {})", what, sender, dbus::kBusName,
                         owner_.empty() ? "not known" : owner_));
    return false;
}

void MagcaldLink::rejected(const std::string& kind, const std::string& what) {
    ++rejected_;
    if (std::find(rejected_kinds_.begin(), rejected_kinds_.end(), kind) == rejected_kinds_.end() &&
        rejected_kinds_.size() < 16) {
        rejected_kinds_.push_back(kind);
        magcald::log::warn("ignored {} (logged once; {} refused so far)", what, rejected_);
    } else {
        magcald::log::debug("ignored {}", what);
    }
}

void MagcaldLink::on_declination(double deg) {
    if (!valid_declination(deg)) {
        rejected("declination", fmt::format("Declination {} (expected -180..180 degrees)", deg));
        return;
    }
    latest_.declination_deg = deg;
}

void MagcaldLink::claim(std::int64_t now_ns) {
    state_ = State::claiming;
    claimed_ns_ = now_ns;
    manager_->proxy()
        .callMethodAsync("ClaimStream")
        .onInterface(dbus::kManagerInterface)
        .withTimeout(kCallTimeout)
        .uponReplyInvoke([this](const sdbus::Error* error) { on_claim_reply(error); });
}

void MagcaldLink::on_claim_reply(const sdbus::Error* error) {
    if (state_ != State::claiming) return;
    if (error) {
        state_ = State::need_claim;
        resolve_again_ = true;   // the owner may have changed meanwhile (its proxy is replaced outside its own callback)
        problem("ClaimStream failed: " + describe(*error));
        return;
    }
    state_ = State::claimed;
    claimed_ns_ = monotonic_ns();
    backoff_s_ = kBackoffMin_s;
    if (outage_logged_) magcald::log::info("stream claimed on the {} bus: sending headings again", bus_);
    else magcald::log::info("stream claimed on the {} bus", bus_);
    outage_logged_ = false;
    manager_->proxy()
        .callMethodAsync("Get")
        .onInterface("org.freedesktop.DBus.Properties")
        .withTimeout(kCallTimeout)
        .withArguments(std::string(dbus::kManagerInterface), std::string("Declination"))
        .uponReplyInvoke([this](const sdbus::Error* e, sdbus::Variant v) {
            if (!e && v.containsValueOfType<double>()) on_declination(v.get<double>());   // the owner's reply
            else if (e) magcald::log::debug("Declination: {}", describe(*e));
        });
}

void MagcaldLink::on_owner_changed(const std::string& new_owner) {
    if (!conn_) return;
    on_owner(new_owner);
    if (new_owner.empty()) {
        if (state_ != State::need_claim || !outage_logged_) {
            state_ = State::need_claim;
            backoff_s_ = kBackoffMin_s;
            problem(std::string(dbus::kBusName) + " left the bus");
        }
        return;
    }
    // A (new) magcald: claim at once; its stream claims start empty.
    forget_heading();
    latest_.declination_deg = HeadingState::kNaN;
    state_ = State::need_claim;
    backoff_s_ = kBackoffMin_s;
    next_try_ns_ = monotonic_ns();
}

void MagcaldLink::on_samples(std::uint64_t time_us, std::size_t sensors, double heading, double true_heading, double accuracy,
                             bool array_disturbed) {
    // The batch's per-sensor entries are in latest_.sensors already (read in place by Manager).
    latest_.sensor_count = sensors;
    if (state_ != State::claimed) return;   // a batch for another client's claim, before ours is confirmed
    latest_.magnetic_deg = heading;
    latest_.true_deg = true_heading;
    latest_.accuracy_deg = accuracy;
    latest_.array_disturbed = array_disturbed;
    latest_.cycle_us = time_us;
    latest_.received_ns = monotonic_ns();
    ++batches_;
    if (on_batch_) on_batch_();
}

bool MagcaldLink::fresh(std::int64_t now_ns) const {
    return state_ == State::claimed && latest_.received_ns > 0 && now_ns - latest_.received_ns <= stale_ns_;
}

void MagcaldLink::add_pollfds(std::vector<pollfd>& fds) {
    if (!conn_) return;
    poll_ = conn_->getEventLoopPollData();   // timeout_ms() uses the same (one query per loop turn)
    fds.push_back({poll_.fd, poll_.events, 0});
}

int MagcaldLink::timeout_ms(std::int64_t now_ns) const {
    if (conn_ && more_) return 0;   // sd-bus may hold messages it has read already
    std::int64_t due = -1;
    auto earliest = [&](std::int64_t t) { due = due < 0 ? t : std::min(due, t); };
    if (state_ == State::disconnected || state_ == State::need_claim) earliest(next_try_ns_);
    if (state_ == State::claimed) earliest(std::max(latest_.received_ns, claimed_ns_) + quiet_ns_);
    if (conn_ && poll_.timeout_usec != UINT64_MAX) earliest(static_cast<std::int64_t>(poll_.timeout_usec) * 1000);
    if (due < 0) return -1;
    return static_cast<int>(std::clamp<std::int64_t>((due - now_ns + 999'999) / 1'000'000, 0, 60'000));
}

void MagcaldLink::process(const std::vector<pollfd>&, std::int64_t now_ns) {
    if (!conn_ && now_ns >= next_try_ns_) connect(now_ns);
    if (conn_) {
        try {
            more_ = false;
            for (int i = 0; i < 64 && (more_ = conn_->processPendingRequest()); ++i) {
            }
        } catch (const sdbus::Error& e) {
            disconnect();
            backoff_s_ = kBackoffMin_s;
            problem("lost the " + bus_ + " bus: " + e.getMessage());
            return;
        }
    }
    if (!conn_) return;
    now_ns = monotonic_ns();
    if (state_ == State::claimed && now_ns - std::max(latest_.received_ns, claimed_ns_) > quiet_ns_) {
        state_ = State::need_claim;
        problem("no Samples from magcald for " + std::to_string(quiet_ns_ / 1'000'000'000) + " s");
    }
    if (state_ == State::need_claim && now_ns >= next_try_ns_) {
        try {
            if (owner_.empty() || resolve_again_) {
                resolve_again_ = false;
                resolve_owner();
            } else {
                claim(now_ns);
            }
        } catch (const sdbus::Error& e) {
            state_ = State::need_claim;
            resolve_again_ = true;
            problem("ClaimStream: " + describe(e));
        }
    }
}

bool MagcaldLink::set_course_reference(double track_deg, double speed_mps, double sigma_deg) {
    if (!manager_ || course_calls_ >= kMaxCourseCalls) return false;
    try {
        manager_->proxy()
            .callMethodAsync("SetCourseReference")
            .onInterface(dbus::kManagerInterface)
            .withTimeout(kCallTimeout)
            .withArguments(track_deg, speed_mps, sigma_deg)
            .uponReplyInvoke([this](const sdbus::Error* error) {
                course_calls_ = std::max(course_calls_ - 1, 0);
                if (!error) {
                    ++courses_ok_;
                    course_error_.clear();
                    return;
                }
                ++courses_failed_;
                // AccessDenied: the bridge's user is not in magcald's control group (sysusers: magcal).
                if (error->getName() != course_error_) {
                    course_error_ = error->getName();
                    magcald::log::warn("SetCourseReference failed: {} (logged once until it changes)", describe(*error));
                } else {
                    magcald::log::debug("SetCourseReference failed: {}", describe(*error));
                }
            });
    } catch (const sdbus::Error& e) {
        magcald::log::debug("SetCourseReference: {}", describe(e));
        return false;
    }
    ++course_calls_;
    return true;
}

}  // namespace magcald::bridge
