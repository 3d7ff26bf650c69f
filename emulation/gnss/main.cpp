// magcald-emu-gnss --emulation FILE [--state PATH] [--fixes N]
// The emulated platform's GNSS receiver: at [platform.gnss] rate_hz it sends RMC, GGA and VTG
// (emulation/nmea_gnss.hpp) of the platform's true course (plus noise), speed and position, one UDP
// datagram per sentence to nmea_udp and/or appended to nmea_log, until SIGTERM/SIGINT or N fixes.
// It opens the same shared emulation state as the preload library (MAGCALD_EMULATION_STATE or the
// default path of the file), so its platform time is the daemon's: the course it sends is the one the
// daemon's emulated magnetometers see at that moment. Fix times are the system's UTC clock.
// Exit codes: 0 stopped (signal or N fixes), 1 the file, the state or the outputs could not be used, 2 usage.
#include <fcntl.h>
#include <netdb.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "emulation/hardware.hpp"
#include "emulation/nmea_gnss.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

int fail(const std::string& what) {
    std::fprintf(stderr, "magcald-emu-gnss: %s\n", what.c_str());
    return 1;
}

double utc_now_s() {
    timespec ts{};
    clock_gettime(CLOCK_REALTIME, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A connected UDP socket to "HOST:PORT", or −1 with the reason in `why`.
int udp_to(const std::string& host_port, std::string& why) {
    const auto colon = host_port.rfind(':');
    std::string host = host_port.substr(0, colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    const std::string port = host_port.substr(colon + 1);
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* res = nullptr;
    if (int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &res); rc != 0) {
        why = host_port + ": " + gai_strerror(rc);
        return -1;
    }
    int fd = -1;
    for (addrinfo* a = res; a && fd < 0; a = a->ai_next) {
        fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
        if (fd >= 0 && connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
            close(fd);
            fd = -1;
        }
    }
    freeaddrinfo(res);
    if (fd < 0) why = host_port + ": cannot open a UDP socket to it";
    return fd;
}

}  // namespace

int main(int argc, char** argv) {
    using namespace magcal::emu;
    CLI::App app{"Sends the emulated platform's GNSS fixes as NMEA ([platform.gnss] of the emulation file)"};
    std::string emulation, state_path;
    long long fixes = 0;
    app.add_option("--emulation", emulation, "emulation file (config/emulation.md)")->required();
    app.add_option("--state", state_path, "shared emulation state (default: the preload's, MAGCALD_EMULATION_STATE or /dev/shm)");
    app.add_option("--fixes", fixes, "stop after this many fixes (0: until SIGTERM)")->check(CLI::Range(0LL, LLONG_MAX));
    CLI11_PARSE(app, argc, argv);

    std::ifstream in(emulation);
    if (!in) return fail("cannot read " + emulation);
    std::stringstream text;
    text << in.rdbuf();
    if (state_path.empty()) {
        char resolved[PATH_MAX];
        state_path = SharedState::default_path_for(realpath(emulation.c_str(), resolved) ? resolved : emulation);
    }
    auto world = build_emulated_world(text.str(), emulation, state_path);
    if (!world) return fail(world.error().message);
    const Platform& platform = *world->platform;
    const auto& gnss = platform.config().gnss;
    if (!gnss) return fail(emulation + ": no [platform.gnss] table");

    int udp = -1, log = -1;
    if (!gnss->nmea_udp.empty()) {
        std::string why;
        if ((udp = udp_to(gnss->nmea_udp, why)) < 0) return fail("platform.gnss.nmea_udp: " + why);
    }
    if (!gnss->nmea_log.empty()) {
        log = open(gnss->nmea_log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (log < 0) return fail("platform.gnss.nmea_log: cannot open " + gnss->nmea_log);
    }
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);

    const double period = 1.0 / gnss->rate_hz;
    auto index = static_cast<std::uint64_t>(std::max(0.0, std::ceil(world->hardware->now_s() / period)));
    for (long long sent = 0; !g_stop && (fixes == 0 || sent < fixes); ++sent, ++index) {
        const double due = static_cast<double>(index) * period;
        for (double wait = due - world->hardware->now_s(); wait > 0 && !g_stop; wait = due - world->hardware->now_s())
            std::this_thread::sleep_for(std::chrono::duration<double>(std::min(wait, 0.2)));
        if (g_stop) break;
        const GnssFix f = gnss_fix(platform, due, utc_now_s(), index);
        const std::string sentences[3] = {nmea_rmc(f), nmea_gga(f), nmea_vtg(f)};
        std::string all;
        for (const std::string& s : sentences) {
            all += s;
            if (udp >= 0) (void)!send(udp, s.data(), s.size(), 0);   // nobody listening yet: not an error
        }
        if (log >= 0 && write(log, all.data(), all.size()) != static_cast<ssize_t>(all.size()))
            return fail("platform.gnss.nmea_log: write failed");
    }
    if (udp >= 0) close(udp);
    if (log >= 0) close(log);
    return 0;
}
