// Bad D-Bus input against magcald, with sd-bus directly (a client library that is not the daemon's).
//   proof_dbus_abuse ADDRESS bad-input | vanish | shutdown-burst N | authz | read-all | hostile
//   (hostile: the rows of RELIABILITY.md "Hostile and careless use" that need arguments busctl cannot
//   pass, each answer's name and the words its message must contain)
// Prints one line per case ("ok <case>: <error name>") and exits 1 if any answer is not the documented one.
#include <sys/socket.h>
#include <sys/un.h>
#include <systemd/sd-bus.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace {

constexpr const char* kName = "org.magcald.Magcald1";
constexpr const char* kPath = "/org/magcald/Magcald1";
constexpr const char* kIface = "org.magcald.Manager1";
constexpr const char* kSIface = "org.magcald.Sensor1";
constexpr const char* kProps = "org.freedesktop.DBus.Properties";
const std::string kInvalidArgs = "org.freedesktop.DBus.Error.InvalidArgs";
const std::string kInvalid = "org.magcald.Error.InvalidArgument";
const std::string kUnknown = "org.magcald.Error.UnknownSensor";
const std::string kNotRunning = "org.magcald.Error.NotRunning";
const std::string kNotAllowed = "org.magcald.Error.NotAllowed";
const std::string kDenied = "org.freedesktop.DBus.Error.AccessDenied";
const std::string kOk = "success";

const char* g_address = nullptr;
int g_failures = 0;

sd_bus* connect() {
    sd_bus* b = nullptr;
    sd_bus_new(&b);
    sd_bus_set_address(b, g_address);
    sd_bus_set_bus_client(b, 1);
    if (sd_bus_start(b) < 0) {
        std::fprintf(stderr, "cannot connect to %s\n", g_address);
        std::exit(1);
    }
    return b;
}

struct Answer {
    std::string error;   // "success" or the error name
    std::string message;
    sd_bus_message* reply = nullptr;
    ~Answer() { sd_bus_message_unref(reply); }
};

using Builder = std::function<int(sd_bus_message*)>;

void call(sd_bus* b, const std::string& path, const char* iface, const char* method, const Builder& args, Answer& out,
          std::uint64_t timeout_us = 30000000) {
    sd_bus_message* m = nullptr;
    sd_bus_message_new_method_call(b, &m, kName, path.c_str(), iface, method);
    if (args && args(m) < 0) {
        out.error = "client-could-not-build";
        sd_bus_message_unref(m);
        return;
    }
    sd_bus_error err = SD_BUS_ERROR_NULL;
    int r = sd_bus_call(b, m, timeout_us, &err, &out.reply);
    if (r >= 0) out.error = kOk;
    else {
        out.error = err.name ? err.name : std::string("errno:") + std::strerror(-r);
        out.message = err.message ? err.message : "";
    }
    sd_bus_error_free(&err);
    sd_bus_message_unref(m);
}

void expect(const std::string& what, sd_bus* b, const std::string& path, const char* iface, const char* method, const Builder& args,
            std::set<std::string> ok) {
    Answer a;
    call(b, path, iface, method, args, a);
    if (ok.count(a.error)) {
        std::printf("ok %s: %s%s%s\n", what.c_str(), a.error.c_str(), a.message.empty() ? "" : ": ", a.message.substr(0, 100).c_str());
    } else {
        std::printf("FAIL %s: got %s: %s\n", what.c_str(), a.error.c_str(), a.message.substr(0, 300).c_str());
        ++g_failures;
    }
}

Builder strv(std::vector<std::string> v) {
    return [v](sd_bus_message* m) {
        int r = sd_bus_message_open_container(m, 'a', "s");
        for (const auto& s : v) r = r < 0 ? r : sd_bus_message_append_basic(m, 's', s.c_str());
        return r < 0 ? r : sd_bus_message_close_container(m);
    };
}
Builder ddd(double x, double y, double z) { return [=](sd_bus_message* m) { return sd_bus_message_append(m, "ddd", x, y, z); }; }
Builder u32(std::uint32_t v) { return [=](sd_bus_message* m) { return sd_bus_message_append(m, "u", v); }; }
Builder str(std::string s) { return [s](sd_bus_message* m) { return sd_bus_message_append(m, "s", s.c_str()); }; }
Builder none() { return {}; }
Builder dbl(double v) { return [=](sd_bus_message* m) { return sd_bus_message_append(m, "d", v); }; }
// StartCalibrationWithOptions(as, a{sv}) with no sensors and one option of type s or u.
Builder options_s(std::string key, std::string v) {
    return [=](sd_bus_message* m) { return sd_bus_message_append(m, "asa{sv}", 0, 1, key.c_str(), "s", v.c_str()); };
}
Builder options_u(std::string key, std::uint32_t v) {
    return [=](sd_bus_message* m) { return sd_bus_message_append(m, "asa{sv}", 0, 1, key.c_str(), "u", v); };
}
// ImportCalibration(s sensor, ad bias, ad correction, d field_norm, d sigma, s source, b force).
Builder import_args() {
    return [](sd_bus_message* m) {
        const double bias[3] = {0, 0, 0};
        const double correction[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        int r = sd_bus_message_append(m, "s", "s00");
        r = r < 0 ? r : sd_bus_message_append_array(m, 'd', bias, sizeof bias);
        r = r < 0 ? r : sd_bus_message_append_array(m, 'd', correction, sizeof correction);
        return r < 0 ? r : sd_bus_message_append(m, "ddsb", 55.0, 0.4, "proof", 0);
    };
}

std::vector<std::string> sensor_paths(sd_bus* b) {
    std::vector<std::string> out;
    Answer a;
    call(b, kPath, kProps, "Get", [](sd_bus_message* m) { return sd_bus_message_append(m, "ss", kIface, "Sensors"); }, a);
    if (a.error != kOk) return out;
    char** v = nullptr;
    if (sd_bus_message_enter_container(a.reply, 'v', "ao") >= 0 && sd_bus_message_read_strv(a.reply, &v) >= 0 && v) {
        for (char** p = v; *p; ++p) out.emplace_back(*p), std::free(*p);
        std::free(v);
    }
    return out;
}

void read_all(sd_bus* b) {
    std::vector<std::pair<std::string, const char*>> objs = {{kPath, kIface}};
    for (auto& p : sensor_paths(b)) objs.emplace_back(p, kSIface);
    for (auto& [p, i] : objs) {
        const char* iface = i;
        expect("GetAll " + p.substr(p.rfind('/') + 1), b, p, kProps, "GetAll", [iface](sd_bus_message* m) { return sd_bus_message_append(m, "s", iface); }, {kOk});
    }
    std::printf("   %zu objects read\n", objs.size());
}

void bad_input(sd_bus* b) {
    const std::string s00 = std::string(kPath) + "/sensors/s00";
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    // Wrong types and counts.
    expect("StartCalibration(s)", b, kPath, kIface, "StartCalibration", str("s00"), {kInvalidArgs});
    expect("StartCalibration(asu)", b, kPath, kIface, "StartCalibration",
           [](sd_bus_message* m) { int r = strv({"s00"})(m); return r < 0 ? r : sd_bus_message_append(m, "u", 1u); }, {kInvalidArgs});
    expect("StartCalibration()", b, kPath, kIface, "StartCalibration", none(), {kInvalidArgs});
    expect("SetAttitude(sss)", b, kPath, kIface, "SetAttitude", [](sd_bus_message* m) { return sd_bus_message_append(m, "sss", "0", "0", "9.8"); }, {kInvalidArgs});
    expect("SetAttitude(dd)", b, kPath, kIface, "SetAttitude", [](sd_bus_message* m) { return sd_bus_message_append(m, "dd", 0.0, 9.8); }, {kInvalidArgs});
    expect("SetAttitude(iii)", b, kPath, kIface, "SetAttitude", [](sd_bus_message* m) { return sd_bus_message_append(m, "iii", 0, 0, 9); }, {kInvalidArgs});
    expect("Rollback(s)", b, s00, kSIface, "Rollback", str("1"), {kInvalidArgs});
    expect("Rollback(i -1)", b, s00, kSIface, "Rollback", [](sd_bus_message* m) { return sd_bus_message_append(m, "i", -1); }, {kInvalidArgs});
    expect("ResetCalibration(u)", b, s00, kSIface, "ResetCalibration", u32(1), {kInvalidArgs});
    expect("unknown method", b, kPath, kIface, "SelfDestruct", none(), {"org.freedesktop.DBus.Error.UnknownMethod"});
    expect("unknown sensor object", b, std::string(kPath) + "/sensors/nope", kSIface, "ResetCalibration", none(),
           {"org.freedesktop.DBus.Error.UnknownObject", "org.freedesktop.DBus.Error.UnknownMethod"});
    expect("Set of a read-only property", b, kPath, kProps, "Set",
           [](sd_bus_message* m) { return sd_bus_message_append(m, "ssv", kIface, "Heading", "d", 1.0); },
           {"org.freedesktop.DBus.Error.PropertyReadOnly", kDenied, kInvalidArgs, "org.freedesktop.DBus.Error.UnknownProperty"});
    expect("Get of an unknown property", b, kPath, kProps, "Get", [](sd_bus_message* m) { return sd_bus_message_append(m, "ss", kIface, "Nope"); },
           {"org.freedesktop.DBus.Error.UnknownProperty", kInvalidArgs});
    // Unknown sensors and bad names.
    expect("StartCalibration([nope])", b, kPath, kIface, "StartCalibration", strv({"nope"}), {kUnknown});
    expect("StartCalibration([s00,nope])", b, kPath, kIface, "StartCalibration", strv({"s00", "nope"}), {kUnknown});
    expect("StartCalibration([''])", b, kPath, kIface, "StartCalibration", strv({""}), {kInvalid});
    expect("StartCalibration([s00,s00])", b, kPath, kIface, "StartCalibration", strv({"s00", "s00"}), {kInvalid});
    expect("StartCalibration([../s00])", b, kPath, kIface, "StartCalibration", strv({"../s00"}), {kUnknown, kInvalid});
    expect("AcceptCalibration([nope])", b, kPath, kIface, "AcceptCalibration", strv({"nope"}), {kUnknown, kNotRunning, kInvalid});
    // Huge arrays and strings.
    auto t0 = std::chrono::steady_clock::now();
    std::vector<std::string> many;
    for (int i = 0; i < 100000; ++i) many.push_back("x" + std::to_string(i));
    expect("StartCalibration(100000 names)", b, kPath, kIface, "StartCalibration", strv(many), {kInvalid});
    expect("StartCalibration(1 MB name)", b, kPath, kIface, "StartCalibration", strv({std::string(1 << 20, 'y')}), {kInvalid});
    expect("AcceptCalibration(100000 x s00)", b, kPath, kIface, "AcceptCalibration", strv(std::vector<std::string>(100000, "s00")), {kInvalid});
    std::printf("   huge arrays answered in %.2f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    // NaN, inf, extremes.
    for (double v : {nan, inf, -inf}) {
        expect("SetAttitude(" + std::to_string(v) + ",0,9.8)", b, kPath, kIface, "SetAttitude", ddd(v, 0, 9.8), {kInvalid});
        expect("SetAttitude(0,0," + std::to_string(v) + ")", b, kPath, kIface, "SetAttitude", ddd(0, 0, v), {kInvalid});
    }
    expect("SetAttitude(1e308 x3)", b, kPath, kIface, "SetAttitude", ddd(1e308, 1e308, 1e308), {kInvalid});
    expect("SetAttitude(denormal)", b, kPath, kIface, "SetAttitude", ddd(5e-324, 0, 0), {kInvalid});
    expect("SetAttitude(0,0,0) clears", b, kPath, kIface, "SetAttitude", ddd(0, 0, 0), {kOk});
    // Empty arrays and state errors.
    expect("AcceptCalibration([]) before any sweep", b, kPath, kIface, "AcceptCalibration", strv({}), {kNotRunning, kNotAllowed, kInvalid});
    expect("ForceAcceptCalibration([]) before any sweep", b, kPath, kIface, "ForceAcceptCalibration", strv({}), {kNotRunning, kNotAllowed, kInvalid});
    expect("CancelCalibration when idle", b, kPath, kIface, "CancelCalibration", none(), {kNotRunning});
    expect("Rollback(0)", b, s00, kSIface, "Rollback", u32(0), {kInvalid});
    expect("Rollback(2^32-1)", b, s00, kSIface, "Rollback", u32(4294967295u), {kInvalid});
    expect("ResetCalibration when uncalibrated", b, s00, kSIface, "ResetCalibration", none(), {kOk, kNotRunning, kInvalid});
    expect("ReleaseStream without a claim", b, kPath, kIface, "ReleaseStream", none(), {kNotRunning, kInvalid});
    // StartCalibrationWithOptions: unknown keys, wrong types and unknown modes are InvalidArgument.
    expect("StartCalibrationWithOptions({bogus})", b, kPath, kIface, "StartCalibrationWithOptions", options_s("bogus", "x"), {kInvalid});
    expect("StartCalibrationWithOptions({mode: u})", b, kPath, kIface, "StartCalibrationWithOptions", options_u("mode", 1), {kInvalid});
    expect("StartCalibrationWithOptions({mode: upside})", b, kPath, kIface, "StartCalibrationWithOptions", options_s("mode", "upside"),
           {kInvalid});
    expect("StartCalibrationWithOptions({timeout_s: s})", b, kPath, kIface, "StartCalibrationWithOptions", options_s("timeout_s", "9"),
           {kInvalid});
    expect("StartCalibrationWithOptions({timeout_s: 0})", b, kPath, kIface, "StartCalibrationWithOptions", options_u("timeout_s", 0),
           {kInvalid});
    // The config's range (1..86400 s): 4294967295 s would be 136 years of a sweep.
    expect("StartCalibrationWithOptions({timeout_s: 86401})", b, kPath, kIface, "StartCalibrationWithOptions",
           options_u("timeout_s", 86401), {kInvalid});
    expect("StartCalibrationWithOptions({timeout_s: 4294967295})", b, kPath, kIface, "StartCalibrationWithOptions",
           options_u("timeout_s", 4294967295u), {kInvalid});
    expect("NextHeading(90) with nothing collecting", b, kPath, kIface, "NextHeading", dbl(90), {kNotRunning});
    expect("StartCalibration([])", b, kPath, kIface, "StartCalibration", strv({}), {kOk});
    expect("StartCalibration again", b, kPath, kIface, "StartCalibration", strv({}), {"org.magcald.Error.AlreadyRunning"});
    expect("AcceptCalibration while collecting", b, kPath, kIface, "AcceptCalibration", strv({}),
           {kNotRunning, kNotAllowed, kInvalid, "org.magcald.Error.AlreadyRunning"});
    expect("CancelCalibration", b, kPath, kIface, "CancelCalibration", none(), {kOk});
    read_all(b);
}

void vanish(sd_bus* b) {
    // 1. A call sent, the connection closed before the answer.
    for (int i = 0; i < 30; ++i) {
        sd_bus* c = connect();
        sd_bus_message* m = nullptr;
        sd_bus_message_new_method_call(c, &m, kName, (std::string(kPath) + "/sensors/s00").c_str(), kSIface, "History");
        sd_bus_send(c, m, nullptr);
        sd_bus_message_unref(m);
        sd_bus_message_new_method_call(c, &m, kName, kPath, kProps, "GetAll");
        sd_bus_message_append(m, "s", kIface);
        sd_bus_send(c, m, nullptr);
        sd_bus_message_unref(m);
        sd_bus_flush(c);
        sd_bus_close_unref(c);
    }
    // 2. Stream claimers that vanish: NameOwnerChanged must release their claims.
    for (int i = 0; i < 20; ++i) {
        sd_bus* c = connect();
        Answer a;
        call(c, kPath, kIface, "ClaimStream", none(), a);
        if (a.error != kOk) { std::printf("FAIL ClaimStream: %s\n", a.error.c_str()); ++g_failures; }
        sd_bus_close_unref(c);
    }
    // 3. Half-open connections: authentication started, never finished.
    std::string addr = g_address;
    std::string path = addr.substr(addr.find("path=") + 5);
    path = path.substr(0, path.find(','));
    for (int i = 0; i < 10; ++i) {
        int fd = socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un sa{};
        sa.sun_family = AF_UNIX;
        std::strncpy(sa.sun_path, path.c_str(), sizeof sa.sun_path - 1);
        if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0) (void)!::write(fd, "\0AUTH EXTERNAL 30\r\n", 19);
        ::close(fd);
    }
    unsigned clients = 99;
    for (int i = 0; i < 50 && clients; ++i) {
        sd_bus_error err = SD_BUS_ERROR_NULL;
        sd_bus_get_property_trivial(b, kName, kPath, kIface, "StreamClients", &err, 'u', &clients);
        sd_bus_error_free(&err);
        if (clients) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    std::printf("%s StreamClients after 20 vanished claimers: %u\n", clients == 0 ? "ok" : "FAIL", clients);
    if (clients) ++g_failures;
    read_all(b);
}

void shutdown_burst(int n) {
    std::vector<sd_bus*> conns;
    for (int i = 0; i < 4; ++i) conns.push_back(connect());
    int sent = 0;
    for (int i = 0; i < n; ++i) {
        sd_bus* c = conns[static_cast<std::size_t>(i) % conns.size()];
        sd_bus_message* m = nullptr;
        switch (i % 4) {
            case 0: sd_bus_message_new_method_call(c, &m, kName, kPath, kIface, "StartCalibration"); strv({})(m); break;
            case 1: sd_bus_message_new_method_call(c, &m, kName, kPath, kIface, "CancelCalibration"); break;
            case 2: sd_bus_message_new_method_call(c, &m, kName, kPath, kProps, "GetAll"); sd_bus_message_append(m, "s", kIface); break;
            default: sd_bus_message_new_method_call(c, &m, kName, kPath, kIface, "ClaimStream"); break;
        }
        if (sd_bus_send(c, m, nullptr) >= 0) ++sent;
        sd_bus_message_unref(m);
        sd_bus_flush(c);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    for (auto* c : conns) sd_bus_close_unref(c);
    std::printf("ok shutdown-burst: %d calls sent\n", sent);
}

void authz(sd_bus* b) {
    // Every method of an org.magcald.* interface found by introspection; state-changing ones must be
    // AccessDenied, the reading ones (History, GetSweepSamples, ClaimStream, ReleaseStream) allowed.
    const std::set<std::string> reading = {"History", "GetSweepSamples", "ClaimStream", "ReleaseStream"};
    std::vector<std::string> paths = {kPath};
    auto sp = sensor_paths(b);
    paths.insert(paths.end(), sp.begin(), sp.begin() + std::min<std::size_t>(2, sp.size()));
    int checked = 0;
    for (const auto& p : paths) {
        Answer a;
        call(b, p, "org.freedesktop.DBus.Introspectable", "Introspect", none(), a);
        const char* xml = nullptr;
        if (a.error != kOk || sd_bus_message_read(a.reply, "s", &xml) < 0) { std::printf("FAIL introspect %s\n", p.c_str()); ++g_failures; continue; }
        std::string text = xml;
        std::regex iface_re(R"re(<interface name="(org\.magcald\.[A-Za-z0-9]+)">([\s\S]*?)</interface>)re");
        std::regex method_re(R"re(<method name="([A-Za-z0-9]+)"\s*(/>|>([\s\S]*?)</method>))re");
        std::regex arg_re(R"re(<arg[^>]*type="([^"]+)"[^>]*direction="in")re");
        for (std::sregex_iterator it(text.begin(), text.end(), iface_re), end; it != end; ++it) {
            std::string iface = (*it)[1], body = (*it)[2];
            for (std::sregex_iterator m(body.begin(), body.end(), method_re); m != end; ++m) {
                std::string method = (*m)[1], args = (*m)[3], sig;
                for (std::sregex_iterator g(args.begin(), args.end(), arg_re); g != end; ++g) sig += (*g)[1];
                Builder build;
                if (sig == "as") build = strv({});
                else if (sig == "ddd") build = ddd(0, 0, 9.81);
                else if (sig == "u") build = u32(1);
                else if (sig == "d") build = dbl(90);
                else if (sig == "asa{sv}") build = options_s("mode", "level");
                else if (sig == "sadadddsb") build = import_args();   // ImportCalibration: a valid identity calibration
                else if (!sig.empty()) { std::printf("FAIL no arguments known for %s(%s)\n", method.c_str(), sig.c_str()); ++g_failures; continue; }
                std::string what = iface + "." + method + " on " + p.substr(p.rfind('/') + 1) + " as uid " + std::to_string(getuid());
                if (reading.count(method)) expect(what, b, p, iface.c_str(), method.c_str(), build, {kOk, kNotRunning});
                else expect(what, b, p, iface.c_str(), method.c_str(), build, {kDenied});
                ++checked;
            }
        }
    }
    std::printf("   %d methods checked by introspection\n", checked);
    if (checked < 10) { std::printf("FAIL only %d methods found\n", checked); ++g_failures; }
    read_all(b);
}

// ImportCalibration of a plausible calibration (bias 0, identity correction) for `sensor`.
Builder import_of(std::string sensor, double field_norm, std::string source, bool force) {
    return [=](sd_bus_message* m) {
        const double bias[3] = {0, 0, 0};
        const double correction[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        int r = sd_bus_message_append(m, "s", sensor.c_str());
        r = r < 0 ? r : sd_bus_message_append_array(m, 'd', bias, sizeof bias);
        r = r < 0 ? r : sd_bus_message_append_array(m, 'd', correction, sizeof correction);
        return r < 0 ? r : sd_bus_message_append(m, "ddsb", field_norm, 0.4, source.c_str(), force ? 1 : 0);
    };
}

// Like expect(), and the message must contain every one of `words` (and none of `never`).
void expect_words(const std::string& what, sd_bus* b, const std::string& path, const char* iface, const char* method,
                  const Builder& args, const std::string& name, std::vector<std::string> words, std::vector<std::string> never = {}) {
    Answer a;
    call(b, path, iface, method, args, a);
    bool good = a.error == name;
    for (const auto& w : words) good = good && a.message.find(w) != std::string::npos;
    for (const auto& w : never) good = good && a.message.find(w) == std::string::npos;
    good = good && a.message.size() < 2000;   // nothing huge is echoed back
    std::printf("%s %s: %s: %s\n", good ? "ok" : "FAIL", what.c_str(), a.error.c_str(), a.message.substr(0, 300).c_str());
    g_failures += !good;
}

void hostile(sd_bus* b) {
    const std::string s01 = std::string(kPath) + "/sensors/s01";
    expect_words("ImportCalibration(10 MB source, force)", b, kPath, kIface, "ImportCalibration",
                 import_of("s01", 0, std::string(10'000'000, 'x'), true), kInvalid, {"10000000 bytes", "at most 1024"});
    expect_words("ImportCalibration(field_norm 1e308, force)", b, kPath, kIface, "ImportCalibration", import_of("s01", 1e308, "p", true),
                 kInvalid, {"field norm", "outside 1..200"});
    expect_words("ImportCalibration(a 33-byte sensor name)", b, kPath, kIface, "ImportCalibration",
                 import_of(std::string(33, 's'), 0, "p", false), kInvalid, {"at most 32"});
    expect_words("SetAttitude(1e308 x3)", b, kPath, kIface, "SetAttitude", ddd(1e308, 1e308, 1e308), kInvalid, {"norm is inf"});
    expect_words("SetAttitude(5e-324,0,0)", b, kPath, kIface, "SetAttitude", ddd(5e-324, 0, 0), kInvalid, {"norm"});
    expect_words("Rollback(2^31)", b, s01, kSIface, "Rollback", u32(2147483648u), kInvalid, {"expected n from 1 to", "(got 2147483648)"},
                 {"or more"});
    expect_words("StartCalibration(257 names)", b, kPath, kIface, "StartCalibration",
                 strv([] { std::vector<std::string> v; for (int i = 0; i < 257; ++i) v.push_back("n" + std::to_string(i)); return v; }()),
                 kInvalid, {"257 sensor names; at most 256"});
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) { std::fprintf(stderr, "usage: %s ADDRESS bad-input|vanish|shutdown-burst N|authz|read-all\n", argv[0]); return 2; }
    g_address = argv[1];
    std::string cmd = argv[2];
    if (cmd == "shutdown-burst") { shutdown_burst(argc > 3 ? std::atoi(argv[3]) : 100); return 0; }
    sd_bus* b = connect();
    if (cmd == "bad-input") bad_input(b);
    else if (cmd == "vanish") vanish(b);
    else if (cmd == "authz") authz(b);
    else if (cmd == "read-all") read_all(b);
    else if (cmd == "hostile") hostile(b);
    else { std::fprintf(stderr, "unknown command %s\n", cmd.c_str()); return 2; }
    sd_bus_flush_close_unref(b);
    return g_failures ? 1 : 0;
}
