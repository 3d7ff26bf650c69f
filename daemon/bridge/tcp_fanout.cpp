#include "tcp_fanout.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace magcald::bridge {
namespace {

// The kernel's send buffer of a client: small, so that a client which stops reading is noticed within
// seconds (its backlog then builds up in our bounded buffer instead of in megabytes of kernel memory).
constexpr int kClientSndBuf = 4096;   // the kernel doubles it; ~8 KiB is seconds of sentences

std::uint16_t bound_port(int fd) {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
    if (a.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&a)->sin_port);
    if (a.ss_family == AF_INET6) return ntohs(reinterpret_cast<sockaddr_in6*>(&a)->sin6_port);
    return 0;
}

}  // namespace

TcpFanout::TcpFanout(const TcpListen& config, std::string what) : config_(config), what_(std::move(what)) {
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
    clients_.reserve(static_cast<std::size_t>(config_.max_clients));
}

TcpFanout::~TcpFanout() {
    for (Client& c : clients_) ::close(c.fd);
    if (listen_fd_ >= 0) ::close(listen_fd_);
}

void TcpFanout::add_pollfds(std::vector<pollfd>& fds) {
    poll_begin_ = fds.size();
    fds.push_back({listen_fd_, POLLIN, 0});
    for (const Client& c : clients_) fds.push_back({c.fd, static_cast<short>(POLLIN | (c.size ? POLLOUT : 0)), 0});
}

void TcpFanout::handle(const std::vector<pollfd>& fds) {
    // Clients first, back to front, so closing one does not shift the entries still to be read.
    const std::size_t n = clients_.size();
    for (std::size_t k = n; k-- > 0;) {
        const std::size_t at = poll_begin_ + 1 + k;
        if (at >= fds.size() || fds[at].fd != clients_[k].fd) continue;
        const short ev = fds[at].revents;
        bool ok = true;
        if (ev & (POLLERR | POLLNVAL)) ok = false;
        if (ok && (ev & (POLLIN | POLLHUP))) ok = drain_input(clients_[k]);
        if (ok && (ev & POLLOUT)) ok = flush(clients_[k]);
        if (!ok) {
            ++counters_.closed;
            close_client(k);
        }
    }
    if (poll_begin_ < fds.size() && fds[poll_begin_].fd == listen_fd_ && (fds[poll_begin_].revents & POLLIN)) accept_all();
}

void TcpFanout::accept_all() {
    for (;;) {
        int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
        if (fd < 0) {
            if (errno == EINTR || errno == ECONNABORTED) continue;
            if (errno != EAGAIN && errno != EWOULDBLOCK)
                spdlog::warn("{}: accept: {}", what_, std::strerror(errno));   // EMFILE and the like: try again later
            return;
        }
        if (clients_.size() >= static_cast<std::size_t>(config_.max_clients)) {
            ++counters_.refused;
            if (counters_.refused == 1 || counters_.refused % 1000 == 0)
                spdlog::warn("{}: {} client(s) connected already (max_clients); refused a connection ({} so far)",
                             what_, clients_.size(), counters_.refused);
            ::close(fd);
            continue;
        }
        int sndbuf = kClientSndBuf, one = 1;
        ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);   // a sentence is due now, not with the next
        Client c;
        c.fd = fd;
        c.buf = std::make_unique<char[]>(static_cast<std::size_t>(config_.client_buffer_bytes));
        clients_.push_back(std::move(c));
        ++counters_.accepted;
        spdlog::debug("{}: client connected ({} now)", what_, clients_.size());
    }
}

bool TcpFanout::drain_input(Client& c) {
    char scratch[4096];
    for (int i = 0; i < 16; ++i) {   // bounded per turn: a client flooding us cannot starve the others
        ssize_t n = ::recv(c.fd, scratch, sizeof scratch, MSG_DONTWAIT);
        if (n > 0) continue;
        if (n == 0) return false;
        return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
    }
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

void TcpFanout::send(std::string_view data) {
    const std::size_t cap = static_cast<std::size_t>(config_.client_buffer_bytes);
    for (std::size_t k = clients_.size(); k-- > 0;) {
        Client& c = clients_[k];
        if (c.size + data.size() > cap) {
            ++counters_.dropped_slow;
            spdlog::warn("{}: dropped a client that stopped reading ({} bytes waiting)", what_, c.size);
            close_client(k);
            continue;
        }
        if (c.head + c.size + data.size() > cap) {   // compact: move the pending bytes to the front
            std::memmove(c.buf.get(), c.buf.get() + c.head, c.size);
            c.head = 0;
        }
        std::memcpy(c.buf.get() + c.head + c.size, data.data(), data.size());
        c.size += data.size();
        if (!flush(c)) {
            ++counters_.closed;
            close_client(k);
        }
    }
}

void TcpFanout::close_client(std::size_t i) {
    ::close(clients_[i].fd);
    clients_.erase(clients_.begin() + static_cast<std::ptrdiff_t>(i));
    spdlog::debug("{}: client gone ({} now)", what_, clients_.size());
}

}  // namespace magcald::bridge
