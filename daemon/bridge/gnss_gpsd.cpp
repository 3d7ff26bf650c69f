#include "gnss_gpsd.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "log/log.hpp"

#include "magcald_link.hpp"   // monotonic_ns

namespace magcald::bridge {
namespace {

constexpr double kBackoffMin_s = 0.5;
constexpr double kBackoffMax_s = 5.0;   // a restarted gpsd is found within about 5 s
constexpr char kWatch[] = "?WATCH={\"enable\":true,\"json\":true}\n";
constexpr int kReadsPerTurn = 16;       // then the loop serves D-Bus and the TCP clients again

std::int64_t seconds_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

}  // namespace

GpsdClient::GpsdClient(GnssConfig config, std::function<void(const CourseSample&)> on_course)
    : config_(std::move(config)), on_course_(std::move(on_course)) {}

GpsdClient::~GpsdClient() {
    if (fd_ >= 0) ::close(fd_);
}

void GpsdClient::problem(const std::string& what, std::int64_t now_ns) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    state_ = State::idle;
    in_.clear();
    if (!outage_logged_) {
        magcald::log::warn("gpsd at {}: {}; no course references until it is back (retrying every {}-{} s)", config_.gpsd.text,
                     what, kBackoffMin_s, kBackoffMax_s);
        outage_logged_ = true;
        ++counters_.outages;
    } else {
        magcald::log::debug("gpsd at {}: {}", config_.gpsd.text, what);
    }
    next_try_ns_ = now_ns + seconds_ns(backoff_s_);
    backoff_s_ = std::min(backoff_s_ * 2, kBackoffMax_s);
}

void GpsdClient::start_connect(std::int64_t now_ns) {
    fd_ = ::socket(config_.gpsd.addr.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) {
        problem(std::string("socket: ") + std::strerror(errno), now_ns);
        return;
    }
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&config_.gpsd.addr), config_.gpsd.addr_len) == 0 ||
        errno == EINPROGRESS) {
        state_ = State::connecting;   // POLLOUT says when it is done
        return;
    }
    problem(std::string("connect: ") + std::strerror(errno), now_ns);
}

bool GpsdClient::finish_connect() {
    int err = 0;
    socklen_t len = sizeof err;
    if (::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len) != 0) err = errno;
    if (err != 0) {
        problem(std::string("connect: ") + std::strerror(err), monotonic_ns());
        return false;
    }
    // 35 bytes into an empty send buffer of a fresh connection: written whole or the connection is broken.
    const ssize_t n = ::send(fd_, kWatch, sizeof kWatch - 1, MSG_NOSIGNAL);
    if (n != static_cast<ssize_t>(sizeof kWatch - 1)) {
        problem(std::string("sending ?WATCH: ") + (n < 0 ? std::strerror(errno) : "short write"), monotonic_ns());
        return false;
    }
    state_ = State::watching;
    ++counters_.connects;
    backoff_s_ = kBackoffMin_s;
    if (outage_logged_) magcald::log::info("gpsd at {}: connected again, watching", config_.gpsd.text);
    else magcald::log::info("gpsd at {}: connected, watching (course references from {} m/s)", config_.gpsd.text,
                      config_.min_speed_mps);
    outage_logged_ = false;
    return true;
}

bool GpsdClient::read_lines() {
    char buf[4096];
    for (int i = 0; i < kReadsPerTurn; ++i) {
        const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
        if (n == 0) {
            problem("closed the connection", monotonic_ns());
            return false;
        }
        if (n < 0) {
            if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
            if (errno == EINTR) continue;
            problem(std::string("recv: ") + std::strerror(errno), monotonic_ns());
            return false;
        }
        in_.append(buf, static_cast<std::size_t>(n));
        std::size_t begin = 0;
        for (std::size_t nl; (nl = in_.find('\n', begin)) != std::string::npos; begin = nl + 1)
            on_line(std::string_view(in_).substr(begin, nl - begin));
        in_.erase(0, begin);
        if (in_.size() > kMaxLineBytes) {
            problem("a line of more than " + std::to_string(kMaxLineBytes) + " bytes (not gpsd's JSON?)", monotonic_ns());
            return false;
        }
    }
    return true;
}

void GpsdClient::on_line(std::string_view line) {
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line.empty()) return;
    // Other classes (VERSION, DEVICES, WATCH, SKY...) are skipped without a parse.
    if (line.find("\"TPV\"") == std::string_view::npos) return;
    auto tpv = parse_tpv(line);
    if (!tpv) {
        ++counters_.bad_lines;
        return;
    }
    ++counters_.tpv;
    CourseSample c;
    switch (course_from_tpv(*tpv, config_.min_speed_mps, c)) {
        case CourseSkip::no_fix: ++counters_.no_fix; return;
        case CourseSkip::no_course: ++counters_.no_course; return;
        case CourseSkip::too_slow: ++counters_.too_slow; return;
        case CourseSkip::none: break;
    }
    ++counters_.courses;
    if (on_course_) on_course_(c);
}

void GpsdClient::add_pollfds(std::vector<pollfd>& fds) {
    poll_at_ = SIZE_MAX;
    if (fd_ < 0) return;
    poll_at_ = fds.size();
    fds.push_back({fd_, static_cast<short>(state_ == State::connecting ? POLLOUT : POLLIN), 0});
}

int GpsdClient::timeout_ms(std::int64_t now_ns) const {
    if (state_ != State::idle) return -1;
    return static_cast<int>(std::clamp<std::int64_t>((next_try_ns_ - now_ns + 999'999) / 1'000'000, 0, 60'000));
}

void GpsdClient::process(const std::vector<pollfd>& fds, std::int64_t now_ns) {
    if (state_ == State::idle) {
        if (now_ns >= next_try_ns_) start_connect(now_ns);
        return;
    }
    if (poll_at_ >= fds.size() || fds[poll_at_].fd != fd_) return;   // not polled yet
    const short ev = fds[poll_at_].revents;
    if (ev == 0) return;
    if (state_ == State::connecting) {
        finish_connect();
        return;
    }
    if (ev & (POLLIN | POLLHUP | POLLERR)) {
        if (!read_lines()) return;
    }
    if (ev & POLLNVAL) problem("descriptor closed", now_ns);
}

}  // namespace magcald::bridge
