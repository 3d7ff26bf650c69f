#include "tcp_fanout.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>
#include <linux/sockios.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "log/log.hpp"

namespace magcald::bridge {
namespace {

// The kernel's send buffer of a client: small, so that a client which stops reading is noticed within
// seconds (its backlog then builds up in our bounded buffer instead of in megabytes of kernel memory).
constexpr int kClientSndBuf = 4096;   // the kernel doubles it; ~8 KiB is seconds of sentences
constexpr double kRestMin_s = 0.25;   // the listener's rest after an accept() error, doubling to ...
constexpr double kRestMax_s = 2.0;
constexpr int kShedPerTurn = 64;      // connections accepted and closed per turn when out of descriptors

std::uint16_t bound_port(int fd) {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
    if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&a)->sin_port);
    if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&a)->sin6_port);
    return 0;
}

std::array<unsigned char, 16> peer_key(const sockaddr_storage& a) {
    std::array<unsigned char, 16> k{};
    if (a.ss_family == AF_INET6) {
        std::memcpy(k.data(), &reinterpret_cast<const sockaddr_in6&>(a).sin6_addr, 16);
    } else if (a.ss_family == AF_INET) {   // as its IPv4-mapped IPv6 address, so both spellings are one peer
        k[10] = k[11] = 0xff;
        std::memcpy(k.data() + 12, &reinterpret_cast<const sockaddr_in&>(a).sin_addr, 4);
    }
    return k;
}

int open_reserve() { return ::open("/dev/null", O_RDONLY | O_CLOEXEC); }

std::int64_t seconds_ns(double s) { return static_cast<std::int64_t>(s * 1e9); }

}  // namespace

TcpFanout::TcpFanout(const TcpListen& config, std::string what)
    : config_(config), what_(std::move(what)), mark_gap_ns_(seconds_ns(config_.max_backlog_s / 32)) {
    const auto* sa = reinterpret_cast<const sockaddr*>(&config_.listen.addr);
    listen_fd_ = ::socket(sa->sa_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) throw std::runtime_error(what_ + ": socket: " + std::strerror(errno));
    int one = 1;
    ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(listen_fd_, sa, config_.listen.addr_len) != 0 || ::listen(listen_fd_, 64) != 0) {
        int e = errno;
        ::close(listen_fd_);
        throw std::runtime_error(what_ + ": cannot listen: " + std::strerror(e));
    }
    port_ = bound_port(listen_fd_);
    reserve_fd_ = open_reserve();
    clients_.reserve(static_cast<std::size_t>(config_.max_clients));
}

TcpFanout::~TcpFanout() {
    for (Client& c : clients_) ::close(c.fd);
    if (listen_fd_ >= 0) ::close(listen_fd_);
    if (reserve_fd_ >= 0) ::close(reserve_fd_);
}

void TcpFanout::add_pollfds(std::vector<pollfd>& fds, std::int64_t now_ns) {
    poll_begin_ = fds.size();
    listener_polled_ = now_ns >= rest_until_ns_;
    fds.push_back({listener_polled_ ? listen_fd_ : -1, POLLIN, 0});   // -1: poll() skips it while it rests
    for (const Client& c : clients_)
        fds.push_back({c.fd, static_cast<short>((c.reading ? POLLIN : 0) | (c.size ? POLLOUT : 0)), 0});
}

int TcpFanout::timeout_ms(std::int64_t now_ns) const {
    if (now_ns >= rest_until_ns_) return -1;
    return static_cast<int>((rest_until_ns_ - now_ns + 999'999) / 1'000'000);
}

void TcpFanout::handle(const std::vector<pollfd>& fds, std::int64_t now_ns) {
    // Clients first, back to front, so closing one does not shift the entries still to be read.
    const std::size_t n = clients_.size();
    for (std::size_t k = n; k-- > 0;) {
        const std::size_t at = poll_begin_ + 1 + k;
        if (at >= fds.size() || fds[at].fd != clients_[k].fd) continue;
        const short ev = fds[at].revents;
        Client& c = clients_[k];
        bool ok = true;
        if (ev & (POLLERR | POLLNVAL)) ok = false;
        if (ok && (ev & POLLHUP) && !c.reading) ok = false;   // both directions gone
        if (ok && c.reading && (ev & (POLLIN | POLLHUP))) ok = drain_input(c);
        if (ok && (ev & POLLOUT)) ok = flush(c);
        if (!ok) {
            ++counters_.closed;
            close_client(k);
        }
    }
    if (listener_polled_ && poll_begin_ < fds.size() && fds[poll_begin_].fd == listen_fd_ &&
        (fds[poll_begin_].revents & POLLIN))
        accept_all(now_ns);
    if (!listener_polled_ && now_ns >= rest_until_ns_) accept_all(now_ns);   // back from a rest: try at once
}

void TcpFanout::out_of_descriptors(int err, std::int64_t now_ns) {
    // Make room for one descriptor and refuse what waits (accept and close), so connections are not left
    // hanging in the backlog; then rest, doubling, instead of being woken for the same error at once.
    int shed = 0;
    if (reserve_fd_ >= 0) {
        ::close(reserve_fd_);
        reserve_fd_ = -1;
        for (; shed < kShedPerTurn; ++shed) {
            int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
            if (fd < 0) break;
            ::close(fd);
        }
        reserve_fd_ = open_reserve();
    }
    counters_.shed += static_cast<std::uint64_t>(shed);
    rest_s_ = rest_s_ == 0 ? kRestMin_s : std::min(rest_s_ * 2, kRestMax_s);
    rest_until_ns_ = now_ns + seconds_ns(rest_s_);
    if (err != accept_errno_)
        magcald::log::warn("{}: accept: {}: new connections are closed at once until it clears (retrying every {}-{} s; "
                     "logged once)", what_, std::strerror(err), kRestMin_s, kRestMax_s);
    accept_errno_ = err;
}

void TcpFanout::accept_all(std::int64_t now_ns) {
    for (;;) {
        sockaddr_storage from{};
        socklen_t from_len = sizeof from;
        int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&from), &from_len, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) {
            const int e = errno;
            if (e == EINTR || e == ECONNABORTED) continue;
            if (e == EAGAIN || e == EWOULDBLOCK) {
                rest_s_ = 0;
                return;
            }
            out_of_descriptors(e, now_ns);   // EMFILE, ENFILE, ENOBUFS, ENOMEM and the like
            return;
        }
        if (accept_errno_) {
            magcald::log::info("{}: accepting connections again ({} closed at once for want of descriptors so far)", what_,
                         counters_.shed);
            accept_errno_ = 0;
            rest_s_ = 0;
        }
        if (reserve_fd_ < 0) reserve_fd_ = open_reserve();
        if (clients_.size() >= static_cast<std::size_t>(config_.max_clients)) {
            ++counters_.refused;
            if (counters_.refused == 1 || counters_.refused % 1000 == 0)
                magcald::log::warn("{}: {} client(s) connected already (max_clients); refused a connection ({} so far)",
                             what_, clients_.size(), counters_.refused);
            ::close(fd);
            continue;
        }
        const PeerKey peer = peer_key(from);
        const auto same = std::count_if(clients_.begin(), clients_.end(), [&](const Client& c) { return c.peer == peer; });
        if (same >= config_.max_clients_per_peer) {
            ++counters_.refused_peer;
            if (counters_.refused_peer == 1 || counters_.refused_peer % 1000 == 0)
                magcald::log::warn("{}: {} client(s) from that address connected already (max_clients_per_peer); refused a "
                             "connection ({} so far)", what_, same, counters_.refused_peer);
            ::close(fd);
            continue;
        }
        int sndbuf = kClientSndBuf, one = 1;
        ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);   // a sentence is due now, not with the next
        Client c;
        c.fd = fd;
        c.peer = peer;
        c.buf = std::make_unique<char[]>(static_cast<std::size_t>(config_.client_buffer_bytes));
        clients_.push_back(std::move(c));
        ++counters_.accepted;
        magcald::log::debug("{}: client connected ({} now)", what_, clients_.size());
    }
}

bool TcpFanout::drain_input(Client& c) {
    char scratch[1024];
    while (c.input < kMaxClientInputBytes) {
        const std::size_t want = std::min<std::uint64_t>(sizeof scratch, kMaxClientInputBytes - c.input);
        ssize_t n = ::recv(c.fd, scratch, want, MSG_DONTWAIT);
        if (n > 0) {
            c.input += static_cast<std::uint64_t>(n);
            continue;
        }
        if (n == 0) return false;
        return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
    }
    // Its allowance is used up: no longer polled for input. Whatever else it sends stays in the kernel's
    // receive buffer until that is full, and then TCP stops the sender.
    c.reading = false;
    ++counters_.input_stopped;
    if (counters_.input_stopped == 1 || counters_.input_stopped % 1000 == 0)
        magcald::log::warn("{}: a client sent more than {} bytes (the bridge needs no input); it is no longer read ({} so far)",
                     what_, kMaxClientInputBytes, counters_.input_stopped);
    return true;
}

bool TcpFanout::flush(Client& c) {
    while (c.size > 0) {
        ssize_t n = ::send(c.fd, c.buf.get() + c.head, c.size, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0) {
            c.head += static_cast<std::size_t>(n);
            c.size -= static_cast<std::size_t>(n);
            continue;
        }
        if (n < 0 && errno == EINTR) continue;
        return n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK);
    }
    c.head = 0;
    return true;
}

void TcpFanout::mark(Client& c, std::size_t len, std::int64_t now_ns) {
    c.queued += len;
    if (c.mark_count > 0) {
        Mark& last = c.marks[(c.mark_first + c.mark_count - 1) % kMarks];
        // Within a gap of the last mark, or no room: extend it (its bytes then look up to a gap older).
        if (now_ns - last.at_ns < mark_gap_ns_ || c.mark_count == kMarks) {
            last.end = c.queued;
            return;
        }
    }
    c.marks[(c.mark_first + c.mark_count) % kMarks] = {c.queued, now_ns};
    ++c.mark_count;
}

double TcpFanout::backlog_age_s(Client& c, std::int64_t now_ns) {
    // Acknowledged by the peer = queued - still in our buffer - still in the kernel's send queue (SIOCOUTQ:
    // sent but not acknowledged, and not yet sent). A peer whose receive window is closed acknowledges
    // nothing more, so the oldest mark beyond it ages.
    int outq = 0;
    if (::ioctl(c.fd, SIOCOUTQ, &outq) != 0) outq = 0;
    const std::uint64_t pending = c.size + static_cast<std::uint64_t>(std::max(outq, 0));
    const std::uint64_t acked = c.queued > pending ? c.queued - pending : 0;
    while (c.mark_count > 0 && c.marks[c.mark_first].end <= acked) {
        c.mark_first = (c.mark_first + 1) % kMarks;
        --c.mark_count;
    }
    if (c.mark_count == 0) return 0;
    return static_cast<double>(now_ns - c.marks[c.mark_first].at_ns) / 1e9;
}

void TcpFanout::send(std::string_view data, std::int64_t now_ns) {
    const std::size_t cap = static_cast<std::size_t>(config_.client_buffer_bytes);
    for (std::size_t k = clients_.size(); k-- > 0;) {
        Client& c = clients_[k];
        if (c.size + data.size() > cap) {
            ++counters_.dropped_slow;
            magcald::log::warn("{}: dropped a client that stopped reading ({} bytes waiting)", what_, c.size);
            close_client(k);
            continue;
        }
        const double age = backlog_age_s(c, now_ns);
        if (age > config_.max_backlog_s) {
            ++counters_.dropped_stale;
            magcald::log::warn("{}: dropped a client that stopped reading (its oldest unacknowledged byte is {:.1f} s old; "
                         "max_backlog_s {})", what_, age, config_.max_backlog_s);
            close_client(k);
            continue;
        }
        if (c.head + c.size + data.size() > cap) {   // compact: move the pending bytes to the front
            std::memmove(c.buf.get(), c.buf.get() + c.head, c.size);
            c.head = 0;
        }
        std::memcpy(c.buf.get() + c.head + c.size, data.data(), data.size());
        c.size += data.size();
        mark(c, data.size(), now_ns);
        if (!flush(c)) {
            ++counters_.closed;
            close_client(k);
        }
    }
}

void TcpFanout::close_client(std::size_t i) {
    ::close(clients_[i].fd);
    clients_.erase(clients_.begin() + static_cast<std::ptrdiff_t>(i));
    magcald::log::debug("{}: client gone ({} now)", what_, clients_.size());
}

}  // namespace magcald::bridge
