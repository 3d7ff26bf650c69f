#include "udp_sender.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "log/log.hpp"

namespace magcald::bridge {

UdpSender::UdpSender(const Endpoint& to, std::string what) : to_(to), what_(std::move(what)) {
    fd_ = ::socket(to_.addr.ss_family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(what_ + ": socket: " + std::strerror(errno));
    int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &one, sizeof one);   // send_to may be a broadcast address
}

UdpSender::~UdpSender() {
    if (fd_ >= 0) ::close(fd_);
}

void UdpSender::send(std::string_view datagram) {
    ssize_t n = ::sendto(fd_, datagram.data(), datagram.size(), MSG_DONTWAIT | MSG_NOSIGNAL,
                         reinterpret_cast<const sockaddr*>(&to_.addr), to_.addr_len);
    if (n == static_cast<ssize_t>(datagram.size())) {
        ++sent_;
        if (last_errno_) magcald::log::info("{}: sending again", what_);
        last_errno_ = 0;
        return;
    }
    ++failed_;
    const int e = n < 0 ? errno : EMSGSIZE;
    // ECONNREFUSED: an ICMP port unreachable from an earlier datagram (nobody listens yet): not worth a warning each time.
    if (e != last_errno_) magcald::log::warn("{}: send failed: {} (logged once until it changes)", what_, std::strerror(e));
    last_errno_ = e;
}

}  // namespace magcald::bridge
