// TcpFanout against real loopback sockets: the per-peer limit, the input allowance, the backlog age.
// Known answers: 4 of 6 connections from one address are served (max_clients_per_peer 4) and one from
// another address still is; a client that sends 1 MiB costs the server 4 KiB of reads and is served on;
// a client that never reads is dropped by the age of its backlog (max_backlog_s 0.5) within seconds while
// its bytes are far below client_buffer_bytes, and one that reads keeps its place.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <poll.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "tcp_fanout.hpp"

using namespace magcald::bridge;

namespace {

std::int64_t now_ns() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

TcpListen loopback(int per_peer = 4, double backlog_s = 5.0, int buffer = 16384) {
    TcpListen l;
    auto* a = reinterpret_cast<sockaddr_in*>(&l.listen.addr);
    a->sin_family = AF_INET;
    a->sin_port = 0;   // any free port
    a->sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    l.listen.addr_len = sizeof(sockaddr_in);
    l.listen.text = "127.0.0.1:0";
    l.max_clients_per_peer = per_peer;
    l.max_backlog_s = backlog_s;
    l.client_buffer_bytes = buffer;
    return l;
}

// A client socket from `from` (e.g. "127.0.0.2": any 127/8 address is this host's) to the server's port.
int connect_from(const char* from, std::uint16_t port, int rcvbuf = 0) {
    int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (rcvbuf) ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in src{};
    src.sin_family = AF_INET;
    inet_pton(AF_INET, from, &src.sin_addr);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&src), sizeof src), 0);
    sockaddr_in dst{};
    dst.sin_family = AF_INET;
    dst.sin_port = htons(port);
    dst.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&dst), sizeof dst), 0) << std::strerror(errno);
    return fd;
}

// One loop turn of the bridge for this server.
void turn(TcpFanout& f, int timeout_ms = 10) {
    std::vector<pollfd> fds;
    f.add_pollfds(fds, now_ns());
    ::poll(fds.data(), fds.size(), timeout_ms);
    f.handle(fds, now_ns());
}

std::size_t read_all(int fd) {
    char buf[65536];
    std::size_t total = 0;
    for (;;) {
        ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
        if (n <= 0) return total;
        total += static_cast<std::size_t>(n);
    }
}

}  // namespace

TEST(TcpFanout, AtMostMaxClientsPerPeerFromOneAddress) {
    TcpFanout f(loopback(4), "test");
    std::vector<int> fds;
    for (int i = 0; i < 6; ++i) fds.push_back(connect_from("127.0.0.1", f.port()));
    fds.push_back(connect_from("127.0.0.2", f.port()));
    for (int i = 0; i < 20 && f.counters().accepted + f.counters().refused_peer < 7; ++i) turn(f);
    EXPECT_EQ(f.clients(), 5u);   // 4 from 127.0.0.1, 1 from 127.0.0.2
    EXPECT_EQ(f.counters().refused_peer, 2u);
    for (int fd : fds) ::close(fd);
}

TEST(TcpFanout, InputBeyondTheAllowanceIsNotRead) {
    TcpFanout f(loopback(), "test");
    int c = connect_from("127.0.0.1", f.port());
    for (int i = 0; i < 20 && f.clients() == 0; ++i) turn(f);
    ASSERT_EQ(f.clients(), 1u);
    ::fcntl(c, F_SETFL, O_NONBLOCK);
    std::string junk(65536, 'x');
    std::size_t sent = 0;
    for (int i = 0; i < 200; ++i) {   // as much as the kernel lets the sender push
        ssize_t n = ::send(c, junk.data(), junk.size(), MSG_NOSIGNAL);
        if (n > 0) sent += static_cast<std::size_t>(n);
        turn(f, 1);
    }
    EXPECT_EQ(f.counters().input_stopped, 1u);
    EXPECT_EQ(f.clients(), 1u);   // still served
    EXPECT_LT(sent, std::size_t{64} << 20) << "flow control stops the sender once the server stops reading";
    f.send("$HCHDT,100.0,T*00\r\n", now_ns());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    EXPECT_EQ(read_all(c), 19u);
    ::close(c);
}

TEST(TcpFanout, NeverReadingClientDroppedByBacklogAgeNotBytes) {
    TcpFanout f(loopback(4, 0.5, 1 << 20), "test");   // a 1 MiB buffer: bytes alone would take minutes
    int stuck = connect_from("127.0.0.1", f.port(), 1024);
    int good = connect_from("127.0.0.2", f.port());
    for (int i = 0; i < 20 && f.clients() < 2; ++i) turn(f);
    ASSERT_EQ(f.clients(), 2u);
    const std::string s = "$HCHDG,100.1,,,13.3,E*00\r\n$HCHDT,113.4,T*00\r\n";   // 46 bytes at 50 Hz
    const auto t0 = std::chrono::steady_clock::now();
    double dropped_after = -1;
    std::size_t got = 0;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(8)) {
        f.send(s, now_ns());
        turn(f, 20);
        got += read_all(good);
        if (dropped_after < 0 && f.counters().dropped_stale == 1)
            dropped_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (dropped_after > 0 && std::chrono::steady_clock::now() - t0 > std::chrono::seconds(3)) break;
    }
    EXPECT_EQ(f.counters().dropped_stale, 1u) << "the never-reading client is still connected";
    EXPECT_EQ(f.counters().dropped_slow, 0u);
    EXPECT_EQ(f.clients(), 1u) << "the reading client must keep its place";
    EXPECT_GT(dropped_after, 0.5);
    EXPECT_LT(dropped_after, 6.0);
    EXPECT_GT(got, 46u * 50);
    std::printf("never-reading client (SO_RCVBUF 1024) dropped after %.2f s; the reader got %zu bytes\n", dropped_after, got);
    ::close(stuck);
    ::close(good);
}
