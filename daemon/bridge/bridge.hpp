#pragma once
// The bridge's single poll() loop: the D-Bus link to magcald, the TCP servers and UDP senders of the
// configured transports, one RateGate (when) and one HeadingGate (whether) per protocol, and a signalfd
// for SIGTERM/SIGINT.
#include <memory>
#include <optional>
#include <vector>

#include "bridge_config.hpp"
#include "gnss_gpsd.hpp"

#include "heading_gate.hpp"
#include "latency_stats.hpp"
#include "magcald_link.hpp"
#include "nav/signalk.hpp"
#include "rate_gate.hpp"
#include "tcp_fanout.hpp"
#include "udp_sender.hpp"

namespace magcald::bridge {

// Blocks SIGTERM/SIGINT (read through the loop's signalfd) and ignores SIGPIPE; call before threads start.
void block_signals();

class Bridge {
public:
    // Binds every configured socket; throws std::runtime_error naming the key when one cannot be opened.
    explicit Bridge(BridgeConfig config);
    ~Bridge();
    // Runs until SIGTERM/SIGINT; returns the exit code.
    int run();

private:
    void on_batch();
    void on_timers(std::int64_t now_ns);
    void send_nmea(std::int64_t now_ns, bool fresh_batch);
    void send_signalk(std::int64_t now_ns, bool fresh_batch);
    // Withheld::no when the latest heading may go out on `proto`; logs the start and end of a withheld run.
    Withheld check_heading(HeadingGate& gate, const char* proto);
    void write_signalk(std::size_t len, std::int64_t now_ns);   // delta_buf_[0, len) to every Signal K transport
    void log_summary() const;

    BridgeConfig config_;
    std::unique_ptr<MagcaldLink> link_;
    std::unique_ptr<GpsdClient> gpsd_;   // [gnss]: course references to magcald
    std::unique_ptr<TcpFanout> nmea_tcp_, signalk_tcp_;
    std::unique_ptr<UdpSender> nmea_udp_, signalk_udp_;
    std::optional<RateGate> nmea_gate_, signalk_gate_;
    std::optional<HeadingGate> nmea_valid_, signalk_valid_;
    int signal_fd_ = -1;
    std::vector<pollfd> fds_;
    std::vector<magcal::nav::SensorHeading> sensor_view_;
    std::vector<char> delta_buf_;
    LatencyStats nmea_latency_, signalk_latency_;
    std::uint64_t nmea_sent_ = 0, signalk_sent_ = 0;
    std::uint64_t courses_unsent_ = 0;   // from gpsd while magcald was not reachable

    std::uint64_t nmea_withheld_ = 0, signalk_withheld_ = 0;   // send slots without a heading (gate closed)
};

}  // namespace magcald::bridge
