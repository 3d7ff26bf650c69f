#pragma once
// Datagrams to one configured address (unicast or broadcast), never blocking: a datagram the kernel
// cannot take now is lost, as UDP output to instruments is meant to be.
#include <cstdint>
#include <string>
#include <string_view>

#include "bridge_config.hpp"

namespace magcald::bridge {

class UdpSender {
public:
    UdpSender(const Endpoint& to, std::string what);   // throws std::runtime_error
    ~UdpSender();
    UdpSender(const UdpSender&) = delete;
    UdpSender& operator=(const UdpSender&) = delete;

    void send(std::string_view datagram);
    std::uint64_t sent() const { return sent_; }
    std::uint64_t failed() const { return failed_; }

private:
    Endpoint to_;
    std::string what_;
    int fd_ = -1;
    std::uint64_t sent_ = 0, failed_ = 0;
    int last_errno_ = 0;   // logged once per run of the same error
};

}  // namespace magcald::bridge
