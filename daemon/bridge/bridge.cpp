#include "bridge.hpp"

#include <signal.h>
#include <sys/signalfd.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "log/log.hpp"
#include <systemd/sd-daemon.h>

#include "nav/nmea.hpp"

namespace magcald::bridge {
namespace {

constexpr std::size_t kDeltaBytes = 8192;   // the array update plus ~60 per-sensor updates
constexpr const char* kHeadingNotification = "notifications.navigation.headingMagnetic";

sigset_t loop_signals() {
    sigset_t s;
    sigemptyset(&s);
    sigaddset(&s, SIGTERM);
    sigaddset(&s, SIGINT);
    return s;
}

std::int64_t realtime_ms() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1'000'000;
}

}  // namespace

void block_signals() {
    sigset_t s = loop_signals();
    sigprocmask(SIG_BLOCK, &s, nullptr);
    signal(SIGPIPE, SIG_IGN);
}

Bridge::Bridge(BridgeConfig config) : config_(std::move(config)) {
    if (config_.nmea) {
        const NmeaConfig& n = *config_.nmea;
        if (n.tcp) nmea_tcp_ = std::make_unique<TcpFanout>(*n.tcp, "nmea.tcp.listen " + n.tcp->listen.text);
        if (n.udp) nmea_udp_ = std::make_unique<UdpSender>(*n.udp, "nmea.udp.send_to " + n.udp->text);
        if (n.tcp || n.udp) {
            nmea_gate_.emplace(n.rate_hz);
            nmea_valid_.emplace(n.max_accuracy_deg);
        }
    }
    if (config_.signalk) {
        const SignalKConfig& k = *config_.signalk;
        if (k.tcp) signalk_tcp_ = std::make_unique<TcpFanout>(*k.tcp, "signalk.tcp.listen " + k.tcp->listen.text);
        if (k.udp) signalk_udp_ = std::make_unique<UdpSender>(*k.udp, "signalk.udp.send_to " + k.udp->text);
        if (k.tcp || k.udp) {
            signalk_gate_.emplace(k.rate_hz);
            signalk_valid_.emplace(k.max_accuracy_deg);
        }
    }
    sigset_t s = loop_signals();
    signal_fd_ = signalfd(-1, &s, SFD_NONBLOCK | SFD_CLOEXEC);
    if (signal_fd_ < 0) throw std::runtime_error(std::string("signalfd: ") + std::strerror(errno));
    delta_buf_.resize(kDeltaBytes);
    fds_.reserve(4 + 2 * (kMaxTcpClients + 1));
    link_ = std::make_unique<MagcaldLink>(config_.bus, config_.stale_after_s, [this] { on_batch(); });
    if (config_.gnss)
        gpsd_ = std::make_unique<GpsdClient>(*config_.gnss, [this](const CourseSample& c) {
            if (!link_->set_course_reference(c.track_deg, c.speed_mps, c.sigma_deg)) ++courses_unsent_;
        });
}

Bridge::~Bridge() {
    link_.reset();   // releases the claim before the sockets close
    if (signal_fd_ >= 0) ::close(signal_fd_);
}

void Bridge::on_batch() {
    const std::int64_t now = monotonic_ns();
    if (!link_->fresh(now)) return;
    if (nmea_gate_ && nmea_gate_->on_batch(now)) send_nmea(now, true);
    if (signalk_gate_ && signalk_gate_->on_batch(now)) send_signalk(now, true);
}

void Bridge::on_timers(std::int64_t now_ns) {
    // Repeats keep the configured rate when magcald delivers slower; an unknown heading sends nothing.
    const bool fresh = link_->fresh(now_ns);
    if (nmea_gate_ && nmea_gate_->on_timer(now_ns) && fresh) send_nmea(now_ns, false);
    if (signalk_gate_ && signalk_gate_->on_timer(now_ns) && fresh) send_signalk(now_ns, false);
}

Withheld Bridge::check_heading(HeadingGate& gate, const char* proto) {
    const HeadingState& h = link_->latest();
    const Withheld w = gate.check(h.magnetic_deg, h.accuracy_deg, h.array_disturbed);
    if (gate.began_withholding(w))
        magcald::log::warn("{}: no heading sent: {} (logged once until a heading is sent again)", proto, gate.why(w, h.accuracy_deg));
    else if (gate.ended_withholding())
        magcald::log::info("{}: heading valid again (accuracy {:.2f}°): sending", proto, h.accuracy_deg);
    return w;
}

void Bridge::send_nmea(std::int64_t now_ns, bool fresh_batch) {
    const HeadingState& h = link_->latest();
    const NmeaConfig& n = *config_.nmea;
    if (check_heading(*nmea_valid_, "nmea") != Withheld::no) {
        ++nmea_withheld_;
        return;
    }
    // One write per TCP client for all sentences of a period (a syscall each costs more than the rest);
    // UDP keeps one sentence per datagram, as instruments expect.
    char batch[3 * (magcal::nav::kMaxSentence + 1)];
    std::size_t batch_len = 0;
    bool any = false;
    for (SentenceKind k : n.sentences) {
        magcal::nav::Sentence s;
        switch (k) {
            case SentenceKind::hdg: s = magcal::nav::hdg(n.talker, h.magnetic_deg, h.declination_deg); break;
            case SentenceKind::hdt: s = magcal::nav::hdt(n.talker, h.true_deg); break;
            case SentenceKind::hdm: s = magcal::nav::hdm(n.talker, h.magnetic_deg); break;
        }
        if (s.empty()) continue;   // NaN: no sentence
        std::memcpy(batch + batch_len, s.text.data(), s.size);
        batch_len += s.size;
        if (nmea_udp_) nmea_udp_->send(s.view());
        any = true;
    }
    if (!any) return;
    if (nmea_tcp_) nmea_tcp_->send({batch, batch_len}, now_ns);
    ++nmea_sent_;
    if (fresh_batch) nmea_latency_.add(monotonic_ns() - static_cast<std::int64_t>(h.cycle_us) * 1000);
}

void Bridge::write_signalk(std::size_t len, std::int64_t now_ns) {
    if (signalk_udp_) signalk_udp_->send({delta_buf_.data(), len});
    if (signalk_tcp_) {
        delta_buf_[len] = '\r';
        delta_buf_[len + 1] = '\n';
        signalk_tcp_->send({delta_buf_.data(), len + 2}, now_ns);
    }
}

void Bridge::send_signalk(std::int64_t now_ns, bool fresh_batch) {
    const HeadingState& h = link_->latest();
    const SignalKConfig& k = *config_.signalk;
    // A withheld heading becomes an alarm on its path, repeated every slot (a server or display that
    // joins later sees it too); the first heading after it clears the alarm ("normal") first.
    const Withheld w = check_heading(*signalk_valid_, "signalk");
    if (w != Withheld::no || signalk_valid_->ended_withholding()) {
        const std::string why = signalk_valid_->why(w, h.accuracy_deg);
        const std::string message = w != Withheld::no ? "magcald: no heading: " + why : "magcald: heading valid again";
        const magcal::nav::Notification n{k.source, realtime_ms(), kHeadingNotification, w != Withheld::no, message};
        const std::size_t len = magcal::nav::signalk_notification(n, delta_buf_.data(), delta_buf_.size() - 2);
        if (len > 0) write_signalk(len, now_ns);
        if (w != Withheld::no) {
            ++signalk_withheld_;
            return;
        }
    }
    sensor_view_.clear();
    if (k.per_sensor)
        for (std::size_t i = 0; i < h.sensor_count; ++i) sensor_view_.push_back({h.sensors[i].name, h.sensors[i].magnetic_deg});
    // The measurement's wall time: now, minus how long ago its cycle was.
    const std::int64_t age_ms = (now_ns - static_cast<std::int64_t>(h.cycle_us) * 1000) / 1'000'000;
    magcal::nav::HeadingUpdate u{k.source, realtime_ms() - std::max<std::int64_t>(age_ms, 0), h.magnetic_deg,
                                 h.true_deg, h.declination_deg, sensor_view_};
    // Leave room for the line end TCP readers split on.
    std::size_t len = magcal::nav::signalk_delta(u, delta_buf_.data(), delta_buf_.size() - 2);
    if (len == 0) return;
    write_signalk(len, now_ns);
    ++signalk_sent_;
    if (fresh_batch) signalk_latency_.add(monotonic_ns() - static_cast<std::int64_t>(h.cycle_us) * 1000);
}

void Bridge::log_summary() const {
    if (nmea_gate_)
        magcald::log::info("nmea: {} sends, {} withheld (no valid heading); latency cycle->socket p50 {:.1f} ms, p99 {:.1f} ms, "
                     "max {:.1f} ms over {} fresh batches",
                     nmea_sent_, nmea_withheld_, nmea_latency_.quantile_ms(0.5), nmea_latency_.quantile_ms(0.99), nmea_latency_.max_ms(),
                     nmea_latency_.count());
    if (signalk_gate_)
        magcald::log::info("signalk: {} sends, {} withheld (alarm sent instead); latency cycle->socket p50 {:.1f} ms, "
                     "p99 {:.1f} ms, max {:.1f} ms over {} fresh batches",
                     signalk_sent_, signalk_withheld_, signalk_latency_.quantile_ms(0.5), signalk_latency_.quantile_ms(0.99),
                     signalk_latency_.max_ms(), signalk_latency_.count());
    for (const TcpFanout* t : {nmea_tcp_.get(), signalk_tcp_.get()})
        if (t)
            magcald::log::info("tcp port {}: {} accepted, {} refused (max_clients), {} refused (max_clients_per_peer), {} closed at "
                         "once (out of descriptors), {} dropped for not reading ({} by bytes, {} by backlog age), {} no "
                         "longer read (input), {} closed",
                         t->port(), t->counters().accepted, t->counters().refused, t->counters().refused_peer,
                         t->counters().shed, t->counters().dropped_slow + t->counters().dropped_stale,
                         t->counters().dropped_slow, t->counters().dropped_stale, t->counters().input_stopped,
                         t->counters().closed);
    if (gpsd_) {
        const GpsdCounters& g = gpsd_->counters();
        magcald::log::info("gnss: {} TPV reports ({} no fix, {} no course, {} below min_speed_mps), {} course references: {} "
                     "accepted by magcald, {} refused, {} not sent (magcald away or busy); {} connects, {} outages",
                     g.tpv, g.no_fix, g.no_course, g.too_slow, g.courses, link_->courses_sent(), link_->courses_failed(),
                     courses_unsent_, g.connects, g.outages);
    }
    if (link_->rejected()) magcald::log::info("d-bus: {} signals or values ignored (not magcald's, or out of range)", link_->rejected());
    for (const UdpSender* u : {nmea_udp_.get(), signalk_udp_.get()})
        if (u) magcald::log::info("udp: {} datagrams sent, {} failed", u->sent(), u->failed());
}

int Bridge::run() {
    std::string outputs;
    if (nmea_tcp_) outputs += " nmea tcp " + config_.nmea->tcp->listen.text;
    if (nmea_udp_) outputs += " nmea udp " + config_.nmea->udp->text;
    if (signalk_tcp_) outputs += " signalk tcp " + config_.signalk->tcp->listen.text;
    if (signalk_udp_) outputs += " signalk udp " + config_.signalk->udp->text;
    if (gpsd_) outputs += " gnss from gpsd " + config_.gnss->gpsd.text;
    magcald::log::info("magcald-bridge {} ready:{}", MAGCALD_VERSION, outputs);
    sd_notify(0, "READY=1");

    for (;;) {
        const std::int64_t now = monotonic_ns();
        link_->process(fds_, now);   // D-Bus first: batches may send right away
        on_timers(monotonic_ns());

        fds_.clear();
        fds_.push_back({signal_fd_, POLLIN, 0});
        link_->add_pollfds(fds_);
        const std::int64_t t = monotonic_ns();
        if (nmea_tcp_) nmea_tcp_->add_pollfds(fds_, t);
        if (signalk_tcp_) signalk_tcp_->add_pollfds(fds_, t);
        if (gpsd_) gpsd_->add_pollfds(fds_);

        int timeout = link_->timeout_ms(t);
        for (const TcpFanout* tcp : {nmea_tcp_.get(), signalk_tcp_.get()}) {
            const int ms = tcp ? tcp->timeout_ms(t) : -1;
            if (ms >= 0) timeout = timeout < 0 ? ms : std::min(timeout, ms);
        }
        auto gate_timeout = [&](const std::optional<RateGate>& g) {
            if (!g) return;
            const int ms = static_cast<int>(std::max<std::int64_t>(0, (g->repeat_at() - t + 999'999) / 1'000'000));
            timeout = timeout < 0 ? ms : std::min(timeout, ms);
        };
        gate_timeout(nmea_gate_);
        gate_timeout(signalk_gate_);
        if (const int ms = gpsd_ ? gpsd_->timeout_ms(t) : -1; ms >= 0) timeout = timeout < 0 ? ms : std::min(timeout, ms);

        int n = ::poll(fds_.data(), fds_.size(), timeout);
        if (n < 0) {
            if (errno == EINTR) continue;
            magcald::log::critical("poll: {}", std::strerror(errno));
            return 1;
        }
        if (fds_[0].revents & POLLIN) {
            signalfd_siginfo si{};
            while (::read(signal_fd_, &si, sizeof si) == sizeof si) {
            }
            magcald::log::info("stopping");
            sd_notify(0, "STOPPING=1");
            log_summary();
            return 0;
        }
        const std::int64_t after = monotonic_ns();
        if (nmea_tcp_) nmea_tcp_->handle(fds_, after);
        if (signalk_tcp_) signalk_tcp_->handle(fds_, after);
        if (gpsd_) gpsd_->process(fds_, after);   // its course references go out on the next D-Bus dispatch
    }
}

}  // namespace magcald::bridge
