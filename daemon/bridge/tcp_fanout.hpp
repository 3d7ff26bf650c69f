#pragma once
// A TCP server that sends the same bytes to every connected client: at most `max_clients` at once
// (more are accepted and closed at once, so they never wait in the backlog), each with a bounded output
// buffer. A client that falls behind by more than that buffer is dropped, never buffered without bound,
// and never blocks the others. Whatever a client sends is read and thrown away.
#include <poll.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "bridge_config.hpp"

namespace magcald::bridge {

struct TcpCounters {
    std::uint64_t accepted = 0;
    std::uint64_t refused = 0;        // over max_clients
    std::uint64_t dropped_slow = 0;   // output buffer overflowed
    std::uint64_t closed = 0;         // the client hung up or failed
};

class TcpFanout {
public:
    // Binds and listens; throws std::runtime_error naming `what` (e.g. "nmea.tcp.listen 127.0.0.1:10110").
    TcpFanout(const TcpListen& config, std::string what);
    ~TcpFanout();
    TcpFanout(const TcpFanout&) = delete;
    TcpFanout& operator=(const TcpFanout&) = delete;

    // Appends this server's descriptors to `fds` (the listener, then each client; POLLOUT while a client
    // has buffered output) and remembers where they start.
    void add_pollfds(std::vector<pollfd>& fds);
    // Handles the events poll() reported on the descriptors add_pollfds() appended.
    void handle(const std::vector<pollfd>& fds);
    // Queues `data` for every client and writes as much as the sockets take now.
    void send(std::string_view data);

    std::size_t clients() const { return clients_.size(); }
    const TcpCounters& counters() const { return counters_; }
    std::uint16_t port() const { return port_; }

private:
    struct Client {
        int fd = -1;
        std::unique_ptr<char[]> buf;   // pending output, [head, head + size)
        std::size_t head = 0, size = 0;
    };
    void accept_all();
    bool flush(Client& c);           // false: the client failed
    bool drain_input(Client& c);     // false: the client hung up
    void close_client(std::size_t i);

    TcpListen config_;
    std::string what_;
    int listen_fd_ = -1;
    std::uint16_t port_ = 0;
    std::vector<Client> clients_;
    std::size_t poll_begin_ = 0;
    TcpCounters counters_;
};

}  // namespace magcald::bridge
