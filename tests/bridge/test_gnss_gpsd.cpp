// The bridge's gpsd client (gnss_gpsd.hpp) against a real loopback TCP server playing gpsd: what it sends
// after the connect, lines split across reads, the TPVs it passes and skips, and a line over the limit
// (the connection is dropped and made again after the backoff).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "gnss_gpsd.hpp"
#include "magcald_link.hpp"

using namespace magcald::bridge;

namespace {

struct Listener {
    int fd = -1;
    Endpoint endpoint;
    Listener() {
        fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
        ::listen(fd, 4);
        socklen_t len = sizeof a;
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
        std::memcpy(&endpoint.addr, &a, sizeof a);
        endpoint.addr_len = sizeof a;
        endpoint.text = "127.0.0.1:" + std::to_string(ntohs(a.sin_port));
    }
    ~Listener() { ::close(fd); }
};

// Runs the client's poll loop until `done` or `limit`.
bool drive(GpsdClient& c, const std::function<bool()>& done, std::chrono::milliseconds limit = std::chrono::seconds(5)) {
    const auto end = std::chrono::steady_clock::now() + limit;
    std::vector<pollfd> fds;
    while (std::chrono::steady_clock::now() < end) {
        if (done()) return true;
        fds.clear();
        c.add_pollfds(fds);
        const int t = c.timeout_ms(monotonic_ns());
        ::poll(fds.data(), fds.size(), t < 0 || t > 20 ? 20 : t);
        c.process(fds, monotonic_ns());
    }
    return done();
}

int accept_within(GpsdClient& c, int listen_fd) {
    int peer = -1;
    drive(c, [&] {
        pollfd p{listen_fd, POLLIN, 0};
        if (::poll(&p, 1, 0) == 1) peer = ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
        return peer >= 0;
    });
    return peer;
}

void send_all(int fd, const std::string& s) { ASSERT_EQ(::send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size())); }

}  // namespace

TEST(GpsdClient, WatchesThenPassesFastFixesOnly) {
    Listener l;
    std::vector<CourseSample> got;
    GpsdClient c({l.endpoint, 3.0}, [&](const CourseSample& s) { got.push_back(s); });
    const int peer = accept_within(c, l.fd);
    ASSERT_GE(peer, 0);
    ASSERT_TRUE(drive(c, [&] { return c.watching(); }));
    char buf[128] = {};
    ASSERT_EQ(::recv(peer, buf, sizeof buf - 1, 0), 35);
    EXPECT_STREQ(buf, "?WATCH={\"enable\":true,\"json\":true}\n");   // gpsd_json(5)'s request

    // gpsd's greeting, then a TPV cut in two sends, a no-fix TPV and a slow one (CR LF line ends too).
    send_all(peer, "{\"class\":\"VERSION\",\"release\":\"3.22\",\"proto_major\":3,\"proto_minor\":14}\r\n"
                   "{\"class\":\"TPV\",\"mode\":3,\"track\":271.");
    drive(c, [&] { return c.counters().tpv > 0; }, std::chrono::milliseconds(300));   // half a line is no report
    EXPECT_EQ(c.counters().tpv, 0u);
    EXPECT_TRUE(got.empty());
    send_all(peer, "5,\"speed\":9.5,\"epd\":1.25}\n{\"class\":\"TPV\",\"mode\":1,\"track\":10,\"speed\":20}\n"
                   "{\"class\":\"TPV\",\"mode\":3,\"track\":20,\"speed\":1.0}\n{\"class\":\"SKY\",\"satellites\":[]}\n");
    ASSERT_TRUE(drive(c, [&] { return c.counters().tpv == 3; }));
    ASSERT_EQ(got.size(), 1u);
    EXPECT_DOUBLE_EQ(got[0].track_deg, 271.5);
    EXPECT_DOUBLE_EQ(got[0].speed_mps, 9.5);
    EXPECT_DOUBLE_EQ(got[0].sigma_deg, 1.25);
    EXPECT_EQ(c.counters().no_fix, 1u);
    EXPECT_EQ(c.counters().too_slow, 1u);
    EXPECT_EQ(c.counters().bad_lines, 0u);
    ::close(peer);
}

TEST(GpsdClient, AnOverlongLineDropsTheConnectionAndItIsMadeAgain) {
    Listener l;
    GpsdClient c({l.endpoint, 3.0}, nullptr);
    int peer = accept_within(c, l.fd);
    ASSERT_GE(peer, 0);
    ASSERT_TRUE(drive(c, [&] { return c.watching(); }));
    send_all(peer, std::string(GpsdClient::kMaxLineBytes + 4096, 'x'));
    ASSERT_TRUE(drive(c, [&] { return !c.watching(); }));
    EXPECT_EQ(c.counters().outages, 1u);
    ::close(peer);
    const auto t0 = std::chrono::steady_clock::now();
    peer = accept_within(c, l.fd);   // after the backoff (0.5 s)
    ASSERT_GE(peer, 0);
    EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(400));
    ASSERT_TRUE(drive(c, [&] { return c.watching(); }));
    EXPECT_EQ(c.counters().connects, 2u);
    ::close(peer);
}

TEST(GpsdClient, NoGpsdIsRetriedWithoutEndingAnything) {
    Endpoint closed;
    {
        Listener l;   // a port that was just free: nothing listens on it after this scope
        closed = l.endpoint;
    }
    GpsdClient c({closed, 3.0}, nullptr);
    drive(c, [&] { return c.counters().outages == 1; });
    EXPECT_EQ(c.counters().outages, 1u);   // logged once, retried with backoff
    EXPECT_FALSE(c.watching());
    EXPECT_GE(c.timeout_ms(monotonic_ns()), 0);   // a retry is due
}
