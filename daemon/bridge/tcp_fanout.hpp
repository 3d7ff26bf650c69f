#pragma once
// A TCP server that sends the same bytes to every connected client: at most `max_clients` at once and
// `max_clients_per_peer` from one source address (more are accepted and closed at once, so they never
// wait in the backlog), each with a bounded output buffer. A client is dropped, never buffered without
// bound and never allowed to block the others, when it falls behind by more than that buffer or when the
// oldest byte it has not acknowledged was queued more than `max_backlog_s` ago (a heading that old is of
// no use, and a client reading 1 byte/s would otherwise hold its slot as long as it likes). Clients need
// send nothing: the first kMaxClientInputBytes of what one sends are read and thrown away, then it is no
// longer read at all (TCP flow control stops the sender; no CPU is spent on it). When accept() fails
// (out of descriptors: EMFILE), a reserve descriptor is given up to accept and close the waiting
// connections, and the listener rests for a while instead of spinning; each change is logged once.
#include <poll.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "bridge_config.hpp"

namespace magcald::bridge {

// What one client may send in all before it is no longer read (an NMEA or Signal K listener needs none:
// a few KiB leave room for clients that announce themselves or echo sentences).
inline constexpr std::uint64_t kMaxClientInputBytes = 4096;

struct TcpCounters {
    std::uint64_t accepted = 0;
    std::uint64_t refused = 0;        // over max_clients
    std::uint64_t refused_peer = 0;   // over max_clients_per_peer
    std::uint64_t shed = 0;           // accepted and closed at once for want of descriptors
    std::uint64_t dropped_slow = 0;   // output buffer overflowed
    std::uint64_t dropped_stale = 0;  // backlog older than max_backlog_s
    std::uint64_t input_stopped = 0;  // sent more than kMaxClientInputBytes: no longer read
    std::uint64_t closed = 0;         // the client hung up or failed
};

class TcpFanout {
public:
    // Binds and listens; throws std::runtime_error naming `what` (e.g. "nmea.tcp.listen 127.0.0.1:10110").
    TcpFanout(const TcpListen& config, std::string what);
    ~TcpFanout();
    TcpFanout(const TcpFanout&) = delete;
    TcpFanout& operator=(const TcpFanout&) = delete;

    // Appends this server's descriptors to `fds` (the listener unless it rests, then each client: POLLIN
    // while its input is still read, POLLOUT while it has buffered output) and remembers where they start.
    void add_pollfds(std::vector<pollfd>& fds, std::int64_t now_ns);
    // Milliseconds until the listener is due back (-1: not resting).
    int timeout_ms(std::int64_t now_ns) const;
    // Handles the events poll() reported on the descriptors add_pollfds() appended.
    void handle(const std::vector<pollfd>& fds, std::int64_t now_ns);
    // Queues `data` for every client and writes as much as the sockets take now.
    void send(std::string_view data, std::int64_t now_ns);

    std::size_t clients() const { return clients_.size(); }
    const TcpCounters& counters() const { return counters_; }
    std::uint16_t port() const { return port_; }

private:
    using PeerKey = std::array<unsigned char, 16>;   // the source address (IPv4 as ::ffff:a.b.c.d)
    struct Mark {
        std::uint64_t end = 0;     // bytes queued up to here (since the connection began) ...
        std::int64_t at_ns = 0;    // ... were queued at or after this time
    };
    static constexpr std::size_t kMarks = 64;
    struct Client {
        int fd = -1;
        PeerKey peer{};
        std::unique_ptr<char[]> buf;   // pending output, [head, head + size)
        std::size_t head = 0, size = 0;
        std::uint64_t queued = 0;      // bytes ever queued (buffer + kernel + delivered)
        std::uint64_t input = 0;       // bytes read from it so far
        bool reading = true;
        std::array<Mark, kMarks> marks{};
        std::size_t mark_first = 0, mark_count = 0;
    };
    void accept_all(std::int64_t now_ns);
    void out_of_descriptors(int err, std::int64_t now_ns);
    bool flush(Client& c);           // false: the client failed
    bool drain_input(Client& c);     // false: the client hung up
    void mark(Client& c, std::size_t len, std::int64_t now_ns);
    // Seconds since the oldest byte this client has not acknowledged was queued (0: none outstanding).
    double backlog_age_s(Client& c, std::int64_t now_ns);
    void close_client(std::size_t i);

    TcpListen config_;
    std::string what_;
    int listen_fd_ = -1;
    int reserve_fd_ = -1;            // /dev/null, closed to make room for accept-and-close
    std::int64_t rest_until_ns_ = 0; // the listener is not polled before this
    double rest_s_ = 0;
    int accept_errno_ = 0;           // the accept() error of the current state (0: accepting)
    std::int64_t mark_gap_ns_;
    std::uint16_t port_ = 0;
    std::vector<Client> clients_;
    std::size_t poll_begin_ = 0;
    bool listener_polled_ = false;
    TcpCounters counters_;
};

}  // namespace magcald::bridge
