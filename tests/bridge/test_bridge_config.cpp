// bridge.conf checks that --check-config must make because the start would refuse (or, worse, accept)
// otherwise: ports of digits only, one port per TCP server, listen addresses this host can bind, and the
// client limits' keys. Each case states the exact message (file:line: key: text).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bridge_config.hpp"

using namespace magcald::bridge;

namespace {

std::string only_error(const std::string& text) {
    auto load = parse_bridge_config(text, "b.conf");
    if (load.errors.size() != 1) {
        std::string all;
        for (const auto& e : load.errors) all += e.to_string() + "\n";
        return "expected one error, got " + std::to_string(load.errors.size()) + ":\n" + all;
    }
    return load.errors[0].to_string();
}

}  // namespace

// "+47247" and " 47247" were taken by strtol (and getaddrinfo) and the bridge listened on 47247.
TEST(BridgeConfig, PortsAreDigitsOnly) {
    for (const char* port : {"+47247", " 47247", "47247 ", "0x10", "-1", "", "4.7", "047247"}) {
        const std::string listen = std::string("127.0.0.1:") + port;
        EXPECT_EQ(only_error("[nmea.tcp]\nlisten = \"" + listen + "\"\n"),
                  "b.conf:2: nmea.tcp.listen: expected \"HOST:PORT\" with a port from 1 to 65535 (got \"" + listen + "\")")
            << port;
    }
    auto load = parse_bridge_config("[nmea.tcp]\nlisten = \"127.0.0.1:47247\"\n", "b.conf");
    ASSERT_TRUE(load.ok());
    EXPECT_EQ(load.config.nmea->tcp->listen.line, 2);
    EXPECT_TRUE(parse_bridge_config("[nmea.udp]\nsend_to = \"127.0.0.1:+10110\"\n", "b.conf").errors.size() == 1);
}

// nmea.tcp and signalk.tcp on one port passed --check-config and then the start failed (EADDRINUSE).
TEST(BridgeConfig, OnePortPerTcpServer) {
    EXPECT_EQ(only_error("[nmea.tcp]\nlisten = \"127.0.0.1:47247\"\n[signalk.tcp]\nlisten = \"0.0.0.0:47247\"\n"),
              "b.conf:4: signalk.tcp.listen: port 47247 is nmea.tcp.listen's already (line 2: \"127.0.0.1:47247\"); "
              "each TCP server needs its own port");
    // The default nmea listen (127.0.0.1:10110) counts too; its line is its table's.
    EXPECT_EQ(only_error("[nmea.tcp]\n\n[signalk.tcp]\nlisten = \"127.0.0.1:10110\"\n"),
              "b.conf:4: signalk.tcp.listen: port 10110 is nmea.tcp.listen's already (line 1: \"127.0.0.1:10110\"); "
              "each TCP server needs its own port");
    EXPECT_TRUE(parse_bridge_config("[nmea.tcp]\nlisten = \"127.0.0.1:47247\"\n[signalk.tcp]\nlisten = \"127.0.0.1:47248\"\n"
                                    "[signalk.udp]\nsend_to = \"127.0.0.1:47247\"\n", "b.conf").ok());
}

TEST(BridgeConfig, ListenAddressesMustBeThisHosts) {
    EXPECT_EQ(only_error("[nmea.tcp]\nlisten = \"239.1.2.3:10110\"\n"),
              "b.conf:2: nmea.tcp.listen: cannot listen on \"239.1.2.3:10110\": a multicast or broadcast address; a TCP "
              "server needs an address of this host");
    EXPECT_EQ(only_error("[nmea.tcp]\nlisten = \"255.255.255.255:10110\"\n"),
              "b.conf:2: nmea.tcp.listen: cannot listen on \"255.255.255.255:10110\": a multicast or broadcast address; a "
              "TCP server needs an address of this host");
    EXPECT_EQ(only_error("[signalk.tcp]\nlisten = \"[ff02::1]:3858\"\n"),
              "b.conf:2: signalk.tcp.listen: cannot listen on \"[ff02::1]:3858\": a multicast or broadcast address; a TCP "
              "server needs an address of this host");
    // 192.0.2.1 (TEST-NET-1, RFC 5737) is no address of a test machine.
    EXPECT_EQ(only_error("[nmea.tcp]\nlisten = \"192.0.2.1:10110\"\n"),
              "b.conf:2: nmea.tcp.listen: cannot listen on \"192.0.2.1:10110\": not an address of this host (bind: Cannot "
              "assign requested address)");
    // A multicast destination is fine for UDP (it is where datagrams go, not an address to bind).
    EXPECT_TRUE(parse_bridge_config("[nmea.udp]\nsend_to = \"239.1.2.3:10110\"\n", "b.conf").ok());
    EXPECT_TRUE(parse_bridge_config("[nmea.tcp]\nlisten = \"0.0.0.0:10110\"\n", "b.conf").ok());
}

TEST(BridgeConfig, ClientLimitKeys) {
    auto load = parse_bridge_config("[nmea.tcp]\nmax_clients_per_peer = 2\nmax_backlog_s = 1.5\n", "b.conf");
    ASSERT_TRUE(load.ok());
    EXPECT_EQ(load.config.nmea->tcp->max_clients_per_peer, 2);
    EXPECT_DOUBLE_EQ(load.config.nmea->tcp->max_backlog_s, 1.5);
    auto def = parse_bridge_config("[nmea.tcp]\n", "b.conf");
    ASSERT_TRUE(def.ok());
    EXPECT_EQ(def.config.nmea->tcp->max_clients_per_peer, 4);
    EXPECT_DOUBLE_EQ(def.config.nmea->tcp->max_backlog_s, 5.0);
    EXPECT_EQ(only_error("[nmea.tcp]\nmax_clients_per_peer = 0\n"),
              "b.conf:2: nmea.tcp.max_clients_per_peer: expected an integer from 1 to 16 (got 0)");
    EXPECT_EQ(only_error("[signalk.tcp]\nlisten = \"127.0.0.1:3858\"\nmax_backlog_s = 0.1\n"),
              "b.conf:3: signalk.tcp.max_backlog_s: expected a number from 0.5 to 60 (got 0.1)");
}

// [gnss]: gpsd is required, min_speed_mps defaults to 3 and is checked; a config with only [gnss] is valid.
TEST(BridgeConfig, GnssTable) {
    auto load = parse_bridge_config("[gnss]\ngpsd = \"127.0.0.1:2947\"\n", "b.conf");
    ASSERT_TRUE(load.ok()) << (load.errors.empty() ? "" : load.errors[0].to_string());
    ASSERT_TRUE(load.config.gnss);
    EXPECT_EQ(load.config.gnss->gpsd.text, "127.0.0.1:2947");
    EXPECT_EQ(load.config.gnss->min_speed_mps, 3.0);
    EXPECT_FALSE(load.config.nmea);
    load = parse_bridge_config("[gnss]\ngpsd = \"[::1]:2947\"\nmin_speed_mps = 1.5\n", "b.conf");
    ASSERT_TRUE(load.ok());
    EXPECT_EQ(load.config.gnss->min_speed_mps, 1.5);
    EXPECT_EQ(only_error("[gnss]\nmin_speed_mps = 3\n"), "b.conf:1: gnss.gpsd: missing; expected \"HOST:PORT\" (gpsd's TCP port, usually 2947)");
    EXPECT_EQ(only_error("[gnss]\ngpsd = \"127.0.0.1:2947\"\nmin_speed_mps = 0.1\n"),
              "b.conf:3: gnss.min_speed_mps: expected a number from 0.5 to 100 (got 0.1)");
    EXPECT_EQ(only_error("[gnss]\ngpsd = \"127.0.0.1\"\n"),
              "b.conf:2: gnss.gpsd: expected \"HOST:PORT\" (IPv6 as \"[::1]:PORT\") (got \"127.0.0.1\")");
    EXPECT_EQ(only_error("[gnss]\ngpsd = \"127.0.0.1:2947\"\nmin_speed = 3\n"), "b.conf:3: gnss.min_speed: unknown key; expected one of gpsd, min_speed_mps");
    // Without [gnss] and without an output the config is still refused.
    EXPECT_EQ(only_error("[dbus]\nbus = \"session\"\n"),
              "b.conf:1: no output: add at least one of [nmea.tcp], [nmea.udp], [signalk.udp], [signalk.tcp], or [gnss]");
}

// The defaults a bare table gets (config/README.md "bridge.conf").
TEST(BridgeConfig, Defaults) {
    auto load = parse_bridge_config("[nmea.tcp]\n[signalk.udp]\nsend_to = \"127.0.0.1:47250\"\n", "b.conf");
    ASSERT_TRUE(load.ok()) << load.errors[0].to_string();
    const BridgeConfig& c = load.config;
    EXPECT_EQ(c.bus, "system");
    EXPECT_DOUBLE_EQ(c.stale_after_s, 1.0);
    EXPECT_EQ(c.log_level, "info");
    EXPECT_EQ(c.nmea->talker, "HC");
    EXPECT_DOUBLE_EQ(c.nmea->rate_hz, 10.0);
    EXPECT_DOUBLE_EQ(c.nmea->max_accuracy_deg, 5.0);
    EXPECT_EQ(c.nmea->sentences, (std::vector<SentenceKind>{SentenceKind::hdg, SentenceKind::hdt}));
    EXPECT_EQ(c.nmea->tcp->listen.text, "127.0.0.1:10110");
    EXPECT_EQ(c.signalk->source, "magcald");
    EXPECT_DOUBLE_EQ(c.signalk->max_accuracy_deg, 5.0);
    EXPECT_FALSE(c.signalk->per_sensor);
}

// The heading gate's limit: per protocol, 0.01..180 degrees.
TEST(BridgeConfig, MaxAccuracyDeg) {
    auto load = parse_bridge_config("[nmea]\nmax_accuracy_deg = 2.5\n[nmea.tcp]\n[signalk]\nmax_accuracy_deg = 10\n"
                                    "[signalk.udp]\nsend_to = \"127.0.0.1:47250\"\n", "b.conf");
    ASSERT_TRUE(load.ok()) << load.errors[0].to_string();
    EXPECT_DOUBLE_EQ(load.config.nmea->max_accuracy_deg, 2.5);
    EXPECT_DOUBLE_EQ(load.config.signalk->max_accuracy_deg, 10.0);
    EXPECT_EQ(only_error("[nmea]\nsentences = [\"HDT\"]\nmax_accuracy_deg = 0\n[nmea.tcp]\n"),
              "b.conf:3: nmea.max_accuracy_deg: expected a number from 0.01 to 180 (got 0)");
    EXPECT_EQ(only_error("[signalk]\n\nmax_accuracy_deg = \"5\"\n[signalk.udp]\nsend_to = \"127.0.0.1:47250\"\n"),
              "b.conf:3: signalk.max_accuracy_deg: expected a number from 0.01 to 180 (got a string)");
}

// Errors name file, line and dotted key, for values, unknown keys and syntax alike.
TEST(BridgeConfig, MessagesNameFileLineAndKey) {
    EXPECT_EQ(only_error("[nmea]\nrate_hz = 80\n[nmea.tcp]\n"),
              "b.conf:2: nmea.rate_hz: expected a number from 1 to 50 (got 80)");
    EXPECT_EQ(only_error("[nmea.tcp]\n[dbus]\n\nbuss = \"session\"\n"),
              "b.conf:4: dbus.buss: unknown key; expected one of bus, stale_after_s");
    EXPECT_EQ(only_error("[nmea]\ntalker = \"hc\"\n[nmea.tcp]\n"),
              "b.conf:2: nmea.talker: expected two upper-case letters or digits, e.g. \"HC\" (got \"hc\")");
    EXPECT_EQ(only_error("[nmea]\nsentences = [\"HDT\", \"HDT\"]\n[nmea.tcp]\n"),
              "b.conf:2: nmea.sentences: \"HDT\" is listed twice");
    EXPECT_EQ(only_error("[log]\nlevel = \"loud\"\n[nmea.tcp]\n"),
              "b.conf:2: log.level: expected one of trace, debug, info, warn, error, critical, off (got \"loud\")");
    EXPECT_EQ(only_error("[nmea]\n"), "b.conf:1: no output: add at least one of [nmea.tcp], [nmea.udp], [signalk.udp], [signalk.tcp], or [gnss]");
    const std::string syntax = only_error("[nmea.tcp]\nlisten = \n");
    EXPECT_EQ(syntax.rfind("b.conf:2: syntax error: ", 0), 0u) << syntax;
}
