#pragma once
// magcald-bridge's configuration (/etc/magcald/bridge.conf, TOML, strict keys; every key is in
// config/README.md "bridge.conf"). A transport is on when its table is present. Problems are
// ConfigMessages naming file, line and key ("bridge.conf:7: nmea.rate_hz: expected a number from 1 to 50 (got 80)").
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <sys/socket.h>

#include "config_message.hpp"

namespace magcald::bridge {

// A resolved "HOST:PORT" (IPv4, [IPv6] or a host name, resolved once when the config is read).
struct Endpoint {
    std::string text;             // as written, for messages
    int line = 0;                 // where it is written (for messages that compare two of them)
    sockaddr_storage addr{};
    socklen_t addr_len = 0;
};

enum class SentenceKind { hdg, hdt, hdm };

inline constexpr double kDefaultMaxAccuracyDeg = 5.0;

struct TcpListen {
    Endpoint listen;
    int max_clients = 16;          // 1..16; more connections are accepted and closed at once
    int max_clients_per_peer = 4;  // 1..16; from one source address (loopback: 127.0.0.1 and ::1 each one)
    int client_buffer_bytes = 16384;   // per client; a client that falls further behind is dropped
    double max_backlog_s = 5.0;    // 0.5..60; a client whose oldest unacknowledged byte is older is dropped
};

struct NmeaConfig {
    std::string talker = "HC";
    double rate_hz = 10.0;
    std::vector<SentenceKind> sentences{SentenceKind::hdg, SentenceKind::hdt};
    double max_accuracy_deg = kDefaultMaxAccuracyDeg;   // a heading less accurate (HeadingAccuracy) is not sent
    std::optional<TcpListen> tcp;        // [nmea.tcp]
    std::optional<Endpoint> udp;         // [nmea.udp] send_to
};

struct SignalKConfig {
    std::string source = "magcald";
    double rate_hz = 10.0;
    bool per_sensor = false;             // also each sensor's headingMagnetic, $source "<source>.<sensor>"
    double max_accuracy_deg = kDefaultMaxAccuracyDeg;   // above it: no heading, a headingMagnetic alarm instead
    std::optional<TcpListen> tcp;        // [signalk.tcp]
    std::optional<Endpoint> udp;         // [signalk.udp] send_to
};

struct GnssConfig {                      // [gnss] (gnss_config.hpp)
    Endpoint gpsd;                       // gpsd's JSON service (TCP)
    double min_speed_mps = 3.0;          // no course reference below this speed
};

struct BridgeConfig {
    std::string bus = "system";          // "system" | "session" | a D-Bus address
    double stale_after_s = 1.0;          // a heading older than this is unknown (nothing is sent)
    std::string log_level = "info";
    std::optional<NmeaConfig> nmea;      // [nmea]; on when present (or when a [nmea.*] transport is)
    std::optional<SignalKConfig> signalk;
    std::optional<GnssConfig> gnss;      // [gnss]: course references from gpsd to magcald
};

struct BridgeConfigLoad {
    BridgeConfig config;
    std::vector<ConfigMessage> errors;
    bool ok() const { return errors.empty(); }
};

// Why a TCP listen address cannot be listened on by this host ("" if it can): a multicast or broadcast
// address, or one that is not an address of this host (a bind() to it with port 0 fails: the very call
// the start makes, so the check and the start cannot disagree). The port is not tried: at check time the
// running bridge may hold it.
std::string listen_address_problem(const Endpoint& e);

}  // namespace magcald::bridge
namespace magcald {
class TableReader;   // toml_reader.hpp
}
namespace magcald::bridge {

// A client's "HOST:PORT" key of `r` (resolved as the listen addresses are), for gnss_config.cpp.
std::optional<Endpoint> config_endpoint(magcald::TableReader& r, std::string_view key);

// Validates `text` (named `name` in messages).
BridgeConfigLoad parse_bridge_config(const std::string& text, const std::string& name);
// Reads and validates FILE; messages name the file as given.
BridgeConfigLoad load_bridge_config(const std::filesystem::path& file);

inline constexpr int kMaxTcpClients = 16;
inline constexpr const char* kDefaultNmeaListen = "127.0.0.1:10110";

}  // namespace magcald::bridge
