#include "bridge_config.hpp"

#include <netdb.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include <cstring>

#include "gnss_config.hpp"
#include "nav/nmea.hpp"
#include "toml_reader.hpp"

namespace magcald::bridge {
namespace {

// "HOST:PORT", "[v6]:PORT": split, check the port, resolve (numeric forms without DNS).
std::optional<Endpoint> endpoint(TableReader& r, std::string_view key, bool passive, const std::string* fallback = nullptr) {
    std::optional<std::string> text = r.string(key, "\"HOST:PORT\"");
    if (!text) {
        if (r.has(key) || !fallback) return std::nullopt;
        text = *fallback;
    }
    const std::string& s = *text;
    std::string host, port;
    if (!s.empty() && s.front() == '[') {
        auto close = s.find(']');
        if (close == std::string::npos || close + 1 >= s.size() || s[close + 1] != ':') {
            r.error(key, fmt::format("expected \"HOST:PORT\" or \"[IPv6]:PORT\" (got \"{}\")", s));
            return std::nullopt;
        }
        host = s.substr(1, close - 1);
        port = s.substr(close + 2);
    } else {
        auto colon = s.rfind(':');
        if (colon == std::string::npos || s.find(':') != colon) {
            r.error(key, fmt::format("expected \"HOST:PORT\" (IPv6 as \"[::1]:PORT\") (got \"{}\")", s));
            return std::nullopt;
        }
        host = s.substr(0, colon);
        port = s.substr(colon + 1);
    }
    // Digits only: strtol alone would take "+47247" and " 47247" (getaddrinfo then accepts them too).
    const bool digits = !port.empty() && port.size() <= 5 &&
                        std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; });
    const long p = digits ? std::strtol(port.c_str(), nullptr, 10) : -1;
    if (host.empty() || p < 1 || p > 65535) {
        r.error(key, fmt::format("expected \"HOST:PORT\" with a port from 1 to 65535 (got \"{}\")", s));
        return std::nullopt;
    }
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = passive ? SOCK_STREAM : SOCK_DGRAM;
    hints.ai_flags = AI_NUMERICSERV | (passive ? AI_PASSIVE : 0);
    addrinfo* res = nullptr;
    int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
    if (rc != 0 || !res) {
        r.error(key, fmt::format("cannot resolve \"{}\": {}", host, ::gai_strerror(rc)));
        return std::nullopt;
    }
    Endpoint e;
    e.text = s;
    e.line = r.line_of(key);
    std::memcpy(&e.addr, res->ai_addr, res->ai_addrlen);
    e.addr_len = res->ai_addrlen;
    ::freeaddrinfo(res);
    return e;
}

bool is_multicast_or_broadcast(const sockaddr_storage& a) {
    if (a.ss_family == AF_INET) {
        const std::uint32_t v = ntohl(reinterpret_cast<const sockaddr_in&>(a).sin_addr.s_addr);
        return (v >> 28) == 0xe || v == 0xffffffffu;   // 224.0.0.0/4, 255.255.255.255
    }
    if (a.ss_family == AF_INET6) return reinterpret_cast<const sockaddr_in6&>(a).sin6_addr.s6_addr[0] == 0xff;
    return false;
}

int line_of_table(const toml::table& t) { return static_cast<int>(t.source().begin.line); }

std::optional<TcpListen> tcp_table(TableReader& parent, const std::string& prefix, const std::string* default_listen,
                                   const std::string& file, std::vector<ConfigMessage>& errors) {
    const toml::table* t = parent.subtable("tcp");
    if (!t) return std::nullopt;
    TableReader r(*t, file, prefix + ".tcp", line_of_table(*t), errors);
    if (!default_listen) r.require("listen", "\"HOST:PORT\"");
    TcpListen out;
    auto e = endpoint(r, "listen", true, default_listen);
    if (e) {
        if (std::string why = listen_address_problem(*e); !why.empty()) {
            r.error("listen", fmt::format("cannot listen on \"{}\": {}", e->text, why));
            e.reset();
        } else {
            out.listen = *e;
        }
    }
    if (auto v = r.integer("max_clients", 1, kMaxTcpClients)) out.max_clients = static_cast<int>(*v);
    if (auto v = r.integer("max_clients_per_peer", 1, kMaxTcpClients)) out.max_clients_per_peer = static_cast<int>(*v);
    if (auto v = r.integer("client_buffer_bytes", 1024, 1 << 20)) out.client_buffer_bytes = static_cast<int>(*v);
    if (auto v = r.number("max_backlog_s", 0.5, 60.0)) out.max_backlog_s = *v;
    r.reject_unknown({"listen", "max_clients", "max_clients_per_peer", "client_buffer_bytes", "max_backlog_s"});
    return e ? std::optional<TcpListen>(out) : std::nullopt;
}

std::optional<Endpoint> udp_table(TableReader& parent, const std::string& prefix, const std::string& file,
                                  std::vector<ConfigMessage>& errors) {
    const toml::table* t = parent.subtable("udp");
    if (!t) return std::nullopt;
    TableReader r(*t, file, prefix + ".udp", line_of_table(*t), errors);
    r.require("send_to", "\"HOST:PORT\" (a unicast or broadcast address)");
    auto e = endpoint(r, "send_to", false);
    r.reject_unknown({"send_to"});
    return e;
}

void parse_nmea(const toml::table& t, const std::string& file, BridgeConfig& cfg, std::vector<ConfigMessage>& errors) {
    TableReader r(t, file, "nmea", line_of_table(t), errors);
    NmeaConfig n;
    if (auto v = r.string("talker", "a two-character talker ID")) {
        if (magcal::nav::valid_talker(*v)) n.talker = *v;
        else r.error("talker", fmt::format("expected two upper-case letters or digits, e.g. \"HC\" (got \"{}\")", *v));
    }
    if (auto v = r.number("rate_hz", 1.0, 50.0)) n.rate_hz = *v;
    if (auto v = r.number("max_accuracy_deg", 0.01, 180.0)) n.max_accuracy_deg = *v;
    if (const toml::node* s = r.get("sentences")) {
        const toml::array* a = s->as_array();
        const std::string expected = "an array of \"HDG\", \"HDT\", \"HDM\"";
        if (!a || a->empty()) {
            r.error("sentences", fmt::format("expected {} (got {})", expected, a ? "an empty array" : type_name(*s)));
        } else {
            n.sentences.clear();
            for (const toml::node& el : *a) {
                auto v = el.value<std::string>();
                SentenceKind k;
                if (v && *v == "HDG") k = SentenceKind::hdg;
                else if (v && *v == "HDT") k = SentenceKind::hdt;
                else if (v && *v == "HDM") k = SentenceKind::hdm;
                else {
                    r.error("sentences", fmt::format("expected {} (got {})", expected, v ? "\"" + *v + "\"" : type_name(el)),
                            static_cast<int>(el.source().begin.line));
                    continue;
                }
                if (std::find(n.sentences.begin(), n.sentences.end(), k) != n.sentences.end())
                    r.error("sentences", fmt::format("\"{}\" is listed twice", *v), static_cast<int>(el.source().begin.line));
                else
                    n.sentences.push_back(k);
            }
        }
    }
    const std::string def = kDefaultNmeaListen;
    n.tcp = tcp_table(r, "nmea", &def, file, errors);
    n.udp = udp_table(r, "nmea", file, errors);
    r.reject_unknown({"talker", "rate_hz", "max_accuracy_deg", "sentences", "tcp", "udp"});
    cfg.nmea = n;
}

bool valid_source(const std::string& s) {
    if (s.empty() || s.size() > 64) return false;
    return std::all_of(s.begin(), s.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    });
}

void parse_signalk(const toml::table& t, const std::string& file, BridgeConfig& cfg, std::vector<ConfigMessage>& errors) {
    TableReader r(t, file, "signalk", line_of_table(t), errors);
    SignalKConfig k;
    if (auto v = r.string("source", "a source label")) {
        if (valid_source(*v)) k.source = *v;
        else r.error("source", fmt::format("expected 1 to 64 letters, digits, '_', '-' or '.' (got \"{}\")", *v));
    }
    if (auto v = r.number("rate_hz", 1.0, 50.0)) k.rate_hz = *v;
    if (auto v = r.number("max_accuracy_deg", 0.01, 180.0)) k.max_accuracy_deg = *v;
    if (auto v = r.boolean("per_sensor")) k.per_sensor = *v;
    k.tcp = tcp_table(r, "signalk", nullptr, file, errors);
    k.udp = udp_table(r, "signalk", file, errors);
    r.reject_unknown({"source", "rate_hz", "max_accuracy_deg", "per_sensor", "tcp", "udp"});
    cfg.signalk = k;
}

void parse_dbus(const toml::table& t, const std::string& file, BridgeConfig& cfg, std::vector<ConfigMessage>& errors) {
    TableReader r(t, file, "dbus", line_of_table(t), errors);
    if (auto v = r.string("bus", "\"system\", \"session\" or a D-Bus address")) {
        if (*v == "system" || *v == "session" || v->find(':') != std::string::npos) cfg.bus = *v;
        else r.error("bus", fmt::format("expected \"system\", \"session\" or a D-Bus address like \"unix:path=/run/bus\" (got \"{}\")", *v));
    }
    if (auto v = r.number("stale_after_s", 0.1, 60.0)) cfg.stale_after_s = *v;
    r.reject_unknown({"bus", "stale_after_s"});
}

void parse_log(const toml::table& t, const std::string& file, BridgeConfig& cfg, std::vector<ConfigMessage>& errors) {
    TableReader r(t, file, "log", line_of_table(t), errors);
    if (auto v = r.one_of("level", {"trace", "debug", "info", "warn", "error", "critical", "off"})) cfg.log_level = *v;
    r.reject_unknown({"level"});
}

// The top-level tables, in the order they are read (and their messages listed). A new section is its
// parser (it may live in its own file) and one line here.
using SectionParser = void (*)(const toml::table&, const std::string&, BridgeConfig&, std::vector<ConfigMessage>&);
struct Section {
    const char* name;
    SectionParser parse;
};
const Section kSections[] = {
    {"dbus", parse_dbus},
    {"log", parse_log},
    {"nmea", parse_nmea},
    {"signalk", parse_signalk},
    {"gnss", parse_gnss},   // gnss_config.cpp
};

std::uint16_t port_of(const Endpoint& e) {
    if (e.addr.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in&>(e.addr).sin_port);
    if (e.addr.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6&>(e.addr).sin6_port);
    return 0;
}

}  // namespace

std::optional<Endpoint> config_endpoint(TableReader& r, std::string_view key) {
    return endpoint(r, key, true);   // SOCK_STREAM; AI_PASSIVE only matters without a host, which is refused
}

std::string listen_address_problem(const Endpoint& e) {
    if (is_multicast_or_broadcast(e.addr)) return "a multicast or broadcast address; a TCP server needs an address of this host";
    sockaddr_storage a = e.addr;
    if (a.ss_family == AF_INET) reinterpret_cast<sockaddr_in&>(a).sin_port = 0;
    else if (a.ss_family == AF_INET6) reinterpret_cast<sockaddr_in6&>(a).sin6_port = 0;
    const int fd = ::socket(a.ss_family, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return std::string("socket: ") + std::strerror(errno);
    const int rc = ::bind(fd, reinterpret_cast<const sockaddr*>(&a), e.addr_len);
    const int err = errno;
    ::close(fd);
    if (rc == 0) return "";
    if (err == EADDRNOTAVAIL) return "not an address of this host (bind: Cannot assign requested address)";
    return std::string("bind: ") + std::strerror(err);
}

BridgeConfigLoad parse_bridge_config(const std::string& text, const std::string& name) {
    BridgeConfigLoad out;
    auto root = parse_toml(text, name, out.errors);
    if (!root) return out;
    TableReader top(*root, name, "", 1, out.errors);
    std::vector<std::string> known;
    for (const Section& s : kSections) {
        known.emplace_back(s.name);
        if (const toml::table* t = top.subtable(s.name)) s.parse(*t, name, out.config, out.errors);
    }
    top.reject_unknown(known);
    // Two TCP servers on one port: whatever their addresses, the second cannot bind (0.0.0.0 and [::] cover
    // every address) or serves another protocol on the same number; refused here rather than at start.
    const TcpListen* nt = out.config.nmea && out.config.nmea->tcp ? &*out.config.nmea->tcp : nullptr;
    const TcpListen* kt = out.config.signalk && out.config.signalk->tcp ? &*out.config.signalk->tcp : nullptr;
    if (nt && kt && port_of(nt->listen) == port_of(kt->listen))
        out.errors.push_back({name, kt->listen.line, "signalk.tcp.listen",
                              fmt::format("port {} is nmea.tcp.listen's already (line {}: \"{}\"); each TCP server needs its own port",
                                          port_of(kt->listen), nt->listen.line, nt->listen.text)});
    if (out.ok()) {
        const bool nmea_out = out.config.nmea && (out.config.nmea->tcp || out.config.nmea->udp);
        const bool sk_out = out.config.signalk && (out.config.signalk->tcp || out.config.signalk->udp);
        if (!nmea_out && !sk_out && !out.config.gnss)
            out.errors.push_back({name, 1, "", "no output: add at least one of [nmea.tcp], [nmea.udp], [signalk.udp], [signalk.tcp], or [gnss]"});
    }
    return out;
}

BridgeConfigLoad load_bridge_config(const std::filesystem::path& file) {
    std::string why;
    auto text = read_text(file, why);
    if (!text) {
        BridgeConfigLoad out;
        out.errors.push_back({file.string(), 0, "", why});
        return out;
    }
    return parse_bridge_config(*text, file.string());
}

}  // namespace magcald::bridge
