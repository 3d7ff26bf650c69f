// daemon_notify_listen SOCKET SECONDS: a fake systemd NOTIFY_SOCKET for tests. Binds an AF_UNIX datagram
// socket at SOCKET and prints every datagram received (newlines inside one shown as '|'), one per line,
// prefixed with the milliseconds since start, until SECONDS have passed or "STOPPING=1" arrived.
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: daemon_notify_listen SOCKET SECONDS\n");
        return 2;
    }
    int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, argv[1], sizeof addr.sun_path - 1);
    ::unlink(argv[1]);
    if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        std::perror("daemon_notify_listen: bind");
        return 1;
    }
    const auto start = std::chrono::steady_clock::now();
    const auto end = start + std::chrono::duration<double>(std::atof(argv[2]));
    char buf[4096];
    while (std::chrono::steady_clock::now() < end) {
        pollfd p{fd, POLLIN, 0};
        if (poll(&p, 1, 100) <= 0) continue;
        ssize_t n = recv(fd, buf, sizeof buf - 1, 0);
        if (n <= 0) continue;
        std::string msg(buf, static_cast<std::size_t>(n));
        for (char& c : msg)
            if (c == '\n') c = '|';
        long ms = static_cast<long>(
            std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count());
        std::printf("%ld %s\n", ms, msg.c_str());
        std::fflush(stdout);
        if (msg.find("STOPPING=1") != std::string::npos) break;
    }
    ::unlink(argv[1]);
    return 0;
}
