#pragma once
// The bridge's D-Bus side: a client of magcald like any navigation app. It claims the stream
// (Manager1.ClaimStream), takes heading, true heading and accuracy from every Samples batch and the
// Declination property (read once per claim, then from PropertiesChanged), and releases the claim on exit.
// It never blocks: every call is asynchronous and the connection is driven from the bridge's poll() loop.
// Signals count only from the current unique owner of org.magcald.Magcald1 (GetNameOwner, then
// NameOwnerChanged from the bus driver itself): the system bus lets anyone send a signal, also unicast to
// the bridge, and sd-bus matches a rule's well-known sender= against any unique name. So the manager's
// proxy is made for the owner's unique name (its match rules carry sender=':1.N') and every handler checks
// the sender again; values outside their ranges (sample_checks.hpp) and batches of more than 256 sensors
// are dropped, each kind logged once.
// A bus that cannot be reached, a magcald that is not there or restarts, or a stream that goes quiet are
// retried with backoff (0.25 s doubling to 2 s), logged once per outage; meanwhile headings are unknown.
#include <poll.h>

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <sdbus-c++/sdbus-c++.h>

namespace magcald::bridge {

struct SensorReading {
    std::string name;
    double magnetic_deg = std::numeric_limits<double>::quiet_NaN();
};

struct HeadingState {
    static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    double magnetic_deg = kNaN;
    double true_deg = kNaN;
    double accuracy_deg = kNaN;
    double declination_deg = kNaN;
    bool array_disturbed = false;     // every sensor with a usable field flags a disturbance (Manager1.Disturbance "external")
    std::uint64_t cycle_us = 0;       // the batch's cycle, µs of CLOCK_MONOTONIC (Manager1.Samples time_us)
    std::int64_t received_ns = 0;     // CLOCK_MONOTONIC when the batch arrived; 0: none since the claim
    std::vector<SensorReading> sensors;
    std::size_t sensor_count = 0;     // valid entries of `sensors` (the vector keeps its capacity)
};

std::int64_t monotonic_ns();

class MagcaldLink {
public:
    // on_batch runs (on the loop thread) after every Samples batch has been stored in latest().
    MagcaldLink(std::string bus, double stale_after_s, std::function<void()> on_batch);
    ~MagcaldLink();   // releases the claim (bounded wait) and closes the connection
    MagcaldLink(const MagcaldLink&) = delete;
    MagcaldLink& operator=(const MagcaldLink&) = delete;

    void add_pollfds(std::vector<pollfd>& fds);
    // Milliseconds until this link needs process() again without any event (-1: none); after add_pollfds().
    int timeout_ms(std::int64_t now_ns) const;
    // Dispatches D-Bus traffic and runs the retry timers; call once per loop turn.
    void process(const std::vector<pollfd>& fds, std::int64_t now_ns);

    const HeadingState& latest() const { return latest_; }
    // A heading from a batch younger than stale_after_s while the claim holds.
    bool fresh(std::int64_t now_ns) const;
    bool claimed() const { return state_ == State::claimed; }
    std::uint64_t batches() const { return batches_; }
    std::uint64_t rejected() const { return rejected_; }   // signals or values refused (not the owner's, out of range)
    // Manager1.SetCourseReference, asynchronous. False, and nothing sent, while magcald's
    // owner is not known or kMaxCourseCalls are unanswered (the newest reference is the one that matters).
    bool set_course_reference(double track_deg, double speed_mps, double sigma_deg);
    std::uint64_t courses_sent() const { return courses_ok_; }
    std::uint64_t courses_failed() const { return courses_failed_; }
    static constexpr int kMaxCourseCalls = 4;

private:
    class Manager;
    enum class State { disconnected, need_claim, resolving, claiming, claimed };

    void connect(std::int64_t now_ns);
    void disconnect();
    void claim(std::int64_t now_ns);
    void on_claim_reply(const sdbus::Error* error);
    void resolve_owner();
    void on_owner(const std::string& owner);   // the unique name now owning org.magcald.Magcald1 ("" = none)
    void on_owner_changed(const std::string& new_owner);
    void on_samples(std::uint64_t time_us, std::size_t sensors, double heading, double true_heading, double accuracy,
                    bool array_disturbed);
    void on_declination(double deg);
    // Logs the first rejection of each kind at warn, later ones at debug; counts all.
    void rejected(const std::string& kind, const std::string& what);
    bool from_owner(const sdbus::Message& m, const char* what);
    void problem(const std::string& what);   // logs the first problem of an outage, schedules a retry
    void forget_heading();

    std::string bus_;
    std::int64_t stale_ns_;
    std::int64_t quiet_ns_;    // no batch for this long while claimed: claim again
    std::function<void()> on_batch_;
    std::unique_ptr<sdbus::IConnection> conn_;
    std::unique_ptr<Manager> manager_;      // for owner_ only
    std::unique_ptr<sdbus::IProxy> driver_;   // org.freedesktop.DBus, for GetNameOwner
    sdbus::Slot owner_watch_;
    std::string owner_;                     // unique name of org.magcald.Magcald1's owner; "" = not known
    bool resolve_again_ = false;            // ask the bus for the owner before the next claim
    std::vector<std::string> rejected_kinds_;
    std::uint64_t rejected_ = 0;
    State state_ = State::disconnected;
    std::int64_t next_try_ns_ = 0;
    double backoff_s_ = 0.25;
    bool outage_logged_ = false;
    bool more_ = false;       // the last dispatch stopped at its burst limit
    sdbus::IConnection::PollData poll_{-1, 0, UINT64_MAX};   // from the last add_pollfds()
    std::int64_t claimed_ns_ = 0;
    std::uint64_t batches_ = 0;
    HeadingState latest_;
    int course_calls_ = 0;              // SetCourseReference calls unanswered (reset with the manager's proxy)
    std::uint64_t courses_ok_ = 0, courses_failed_ = 0;
    std::string course_error_;          // the last error name logged at warn
};

}  // namespace magcald::bridge
