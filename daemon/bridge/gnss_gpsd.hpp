#pragma once
// The bridge's gpsd client: gpsd's JSON protocol over TCP (gpsd_json(5)), driven from the bridge's poll()
// loop like the other sockets (non-blocking connect, reads, no thread). After the connect it sends
// ?WATCH={"enable":true,"json":true} and reads one JSON report per line; every TPV that gives a course
// reference (gnss_tpv.hpp: fix, track, speed ≥ min_speed_mps) goes to on_course.
// gpsd not there, going away, or sending a line longer than kMaxLineBytes: the socket is closed and the
// connect retried with backoff (0.5 s doubling to 5 s), logged once per outage; the bridge runs on.
#include <poll.h>
#include <sys/socket.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bridge_config.hpp"
#include "gnss_tpv.hpp"

namespace magcald::bridge {

struct GpsdCounters {
    std::uint64_t connects = 0, outages = 0;
    std::uint64_t tpv = 0, courses = 0;                       // TPV lines read, course references from them
    std::uint64_t no_fix = 0, no_course = 0, too_slow = 0;    // TPVs that gave none, by reason
    std::uint64_t bad_lines = 0;                              // not JSON (other classes are not counted)
};

class GpsdClient {
public:
    static constexpr std::size_t kMaxLineBytes = 65536;   // gpsd's longest reports (SKY, AIS) are a few kB

    GpsdClient(GnssConfig config, std::function<void(const CourseSample&)> on_course);
    ~GpsdClient();
    GpsdClient(const GpsdClient&) = delete;
    GpsdClient& operator=(const GpsdClient&) = delete;

    void add_pollfds(std::vector<pollfd>& fds);
    int timeout_ms(std::int64_t now_ns) const;   // -1: none
    // Handles the events on the descriptor add_pollfds() appended and runs the retry timer.
    void process(const std::vector<pollfd>& fds, std::int64_t now_ns);

    bool watching() const { return state_ == State::watching; }
    const GpsdCounters& counters() const { return counters_; }

private:
    enum class State { idle, connecting, watching };
    void start_connect(std::int64_t now_ns);
    bool finish_connect();
    bool read_lines();
    void on_line(std::string_view line);
    void problem(const std::string& what, std::int64_t now_ns);

    GnssConfig config_;
    std::function<void(const CourseSample&)> on_course_;
    int fd_ = -1;
    State state_ = State::idle;
    std::size_t poll_at_ = SIZE_MAX;   // index of fd_ in the last add_pollfds()
    std::int64_t next_try_ns_ = 0;
    double backoff_s_ = 0.5;
    bool outage_logged_ = false;
    std::string in_;
    GpsdCounters counters_;
};

}  // namespace magcald::bridge
