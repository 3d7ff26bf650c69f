// A hostile local client against magcald-bridge, with sd-bus directly: signals that look like magcald's,
// sent unicast to the bridge's unique name (the system bus's default policy lets anyone send a signal).
//   proof_bridge_forge ADDRESS BRIDGE_PID samples SECONDS HEADING    Samples at 100 Hz (2 sensors, that heading)
//   proof_bridge_forge ADDRESS BRIDGE_PID declination VALUE          one PropertiesChanged(Declination = VALUE)
//   proof_bridge_forge ADDRESS BRIDGE_PID big N                      one Samples batch with N sensor entries
//   proof_bridge_forge ADDRESS BRIDGE_PID owner                      a NameOwnerChanged naming this client the owner
//   proof_bridge_forge ADDRESS BRIDGE_PID own-big N                  (root, magcald stopped) owns org.magcald.Magcald1
//                                                                    and broadcasts one batch of N entries
// The bridge's unique name is found by its PID (ListNames + GetConnectionUnixProcessID). Prints what it
// sent; exits 1 when it could not send (not when the bridge ignores it: the test checks that).
#include <systemd/sd-bus.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

namespace {

constexpr const char* kPath = "/org/magcald/Magcald1";
constexpr const char* kIface = "org.magcald.Manager1";

[[noreturn]] void die(const char* what, int r) {
    std::fprintf(stderr, "proof_bridge_forge: %s: %s\n", what, std::strerror(-r));
    std::exit(1);
}

std::string unique_name_of(sd_bus* b, unsigned pid) {
    sd_bus_message* reply = nullptr;
    sd_bus_error err = SD_BUS_ERROR_NULL;
    int r = sd_bus_call_method(b, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus", "ListNames",
                               &err, &reply, "");
    if (r < 0) die("ListNames", r);
    char** names = nullptr;
    sd_bus_message_read_strv(reply, &names);
    sd_bus_message_unref(reply);
    std::string found;
    for (char** n = names; n && *n; ++n) {
        if ((*n)[0] == ':' && found.empty()) {
            std::uint32_t p = 0;
            sd_bus_message* m = nullptr;
            sd_bus_error e = SD_BUS_ERROR_NULL;
            if (sd_bus_call_method(b, "org.freedesktop.DBus", "/org/freedesktop/DBus", "org.freedesktop.DBus",
                                   "GetConnectionUnixProcessID", &e, &m, "s", *n) >= 0 &&
                sd_bus_message_read(m, "u", &p) >= 0 && p == pid)
                found = *n;
            sd_bus_message_unref(m);
            sd_bus_error_free(&e);
        }
        std::free(*n);
    }
    std::free(names);
    sd_bus_error_free(&err);
    if (found.empty()) {
        std::fprintf(stderr, "proof_bridge_forge: no connection of pid %u on the bus\n", pid);
        std::exit(1);
    }
    return found;
}

int append_entry(sd_bus_message* m, const char* name, double heading) {
    int r = sd_bus_message_open_container(m, 'r', "st(ddd)(ddd)du");
    r = r < 0 ? r : sd_bus_message_append(m, "st", name, std::uint64_t{1});
    r = r < 0 ? r : sd_bus_message_append(m, "(ddd)", 20.0, 0.0, 40.0);
    r = r < 0 ? r : sd_bus_message_append(m, "(ddd)", 20.0, 0.0, 40.0);
    r = r < 0 ? r : sd_bus_message_append(m, "du", heading, std::uint32_t{0});
    return r < 0 ? r : sd_bus_message_close_container(m);
}

void send_samples(sd_bus* b, const std::string& dest, std::size_t entries, double heading) {
    sd_bus_message* m = nullptr;
    int r = sd_bus_message_new_signal(b, &m, kPath, kIface, "Samples");
    if (!dest.empty()) r = r < 0 ? r : sd_bus_message_set_destination(m, dest.c_str());   // "": broadcast
    const auto now = std::chrono::steady_clock::now().time_since_epoch();
    r = r < 0 ? r : sd_bus_message_append(m, "t", static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(now).count()));
    r = r < 0 ? r : sd_bus_message_open_container(m, 'a', "(st(ddd)(ddd)du)");
    for (std::size_t i = 0; r >= 0 && i < entries; ++i) r = append_entry(m, i % 2 ? "s01" : "s00", heading);
    r = r < 0 ? r : sd_bus_message_close_container(m);
    r = r < 0 ? r : sd_bus_message_append(m, "ddd", heading, heading, 0.1);
    r = r < 0 ? r : sd_bus_send(b, m, nullptr);
    sd_bus_message_unref(m);
    if (r < 0) die("sending Samples", r);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 4) {
        std::fprintf(stderr, "usage: proof_bridge_forge ADDRESS BRIDGE_PID samples SECONDS HEADING | declination VALUE | big N | owner\n");
        return 2;
    }
    sd_bus* b = nullptr;
    sd_bus_new(&b);
    sd_bus_set_address(b, argv[1]);
    sd_bus_set_bus_client(b, 1);
    if (int r = sd_bus_start(b); r < 0) die("connecting", r);
    const std::string dest = unique_name_of(b, static_cast<unsigned>(std::strtoul(argv[2], nullptr, 10)));
    const char* unique = nullptr;
    sd_bus_get_unique_name(b, &unique);
    const std::string mode = argv[3];
    if (mode == "samples" && argc == 6) {
        const double seconds = std::strtod(argv[4], nullptr), heading = std::strtod(argv[5], nullptr);
        const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
        int n = 0;
        while (std::chrono::steady_clock::now() < end) {
            send_samples(b, dest, 2, heading);
            sd_bus_flush(b);
            ++n;
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        std::printf("%s sent %d Samples (heading %g) to %s\n", unique, n, heading, dest.c_str());
    } else if (mode == "big" && argc == 5) {
        const std::size_t n = std::strtoul(argv[4], nullptr, 10);
        send_samples(b, dest, n, 235.5);
        sd_bus_flush(b);
        std::printf("%s sent one Samples batch of %zu sensors to %s\n", unique, n, dest.c_str());
    } else if (mode == "declination" && argc == 5) {
        const double d = std::strtod(argv[4], nullptr);
        sd_bus_message* m = nullptr;
        int r = sd_bus_message_new_signal(b, &m, kPath, "org.freedesktop.DBus.Properties", "PropertiesChanged");
        r = r < 0 ? r : sd_bus_message_set_destination(m, dest.c_str());
        r = r < 0 ? r : sd_bus_message_append(m, "sa{sv}as", kIface, 1, "Declination", "d", d, 0);
        r = r < 0 ? r : sd_bus_send(b, m, nullptr);
        sd_bus_message_unref(m);
        if (r < 0) die("sending PropertiesChanged", r);
        sd_bus_flush(b);
        std::printf("%s sent PropertiesChanged(Declination = %g) to %s\n", unique, d, dest.c_str());
    } else if (mode == "owner") {
        sd_bus_message* m = nullptr;
        int r = sd_bus_message_new_signal(b, &m, "/org/freedesktop/DBus", "org.freedesktop.DBus", "NameOwnerChanged");
        r = r < 0 ? r : sd_bus_message_set_destination(m, dest.c_str());
        r = r < 0 ? r : sd_bus_message_append(m, "sss", "org.magcald.Magcald1", "", unique);
        r = r < 0 ? r : sd_bus_send(b, m, nullptr);
        sd_bus_message_unref(m);
        if (r < 0) die("sending NameOwnerChanged", r);
        sd_bus_flush(b);
        std::printf("%s sent NameOwnerChanged(org.magcald.Magcald1 -> %s) to %s\n", unique, unique, dest.c_str());
        std::this_thread::sleep_for(std::chrono::seconds(2));   // stay on the bus: a claim would come to us
    } else if (mode == "own-big" && argc == 5) {
        if (int r = sd_bus_request_name(b, "org.magcald.Magcald1", 0); r < 0) die("RequestName org.magcald.Magcald1", r);
        const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
        while (std::chrono::steady_clock::now() < until) {   // answer nothing, but let the bridge resolve us
            sd_bus_process(b, nullptr);
            sd_bus_wait(b, 50000);
        }
        const std::size_t n = std::strtoul(argv[4], nullptr, 10);
        send_samples(b, "", n, 235.5);
        sd_bus_flush(b);
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        std::printf("%s owned org.magcald.Magcald1 and broadcast one Samples batch of %zu sensors\n", unique, n);
    } else {
        std::fprintf(stderr, "proof_bridge_forge: unknown mode %s\n", mode.c_str());
        return 2;
    }
    sd_bus_flush_close_unref(b);
    return 0;
}
