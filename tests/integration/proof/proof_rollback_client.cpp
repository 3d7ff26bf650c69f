// Calls Sensor1.Rollback(1) on the given sensors, round robin, until killed (proof_kill_daemon.sh):
//   proof_rollback_client ADDRESS SENSOR...
// Each call makes magcald rewrite that sensor's calibration file. One sd-bus connection and one call in
// flight, like the busctl loop it replaces, without a process start per call: the kill test's clients
// then cost the machine little next to the daemon's writes, so the test can run beside the others.
// Errors (the daemon not yet on the bus, killed mid-call) are expected and skipped: reconnects on any.
#include <systemd/sd-bus.h>
#include <time.h>

#include <cstdio>
#include <string>
#include <vector>

namespace {

constexpr const char* kName = "org.magcald.Magcald1";
constexpr const char* kSensorIface = "org.magcald.Sensor1";

void pause_ms(long ms) {
    timespec ts{0, ms * 1000000L};
    nanosleep(&ts, nullptr);
}

sd_bus* connect(const char* address) {
    sd_bus* bus = nullptr;
    if (sd_bus_new(&bus) < 0) return nullptr;
    if (sd_bus_set_address(bus, address) < 0 || sd_bus_set_bus_client(bus, 1) < 0 || sd_bus_start(bus) < 0) {
        sd_bus_unref(bus);
        return nullptr;
    }
    return bus;
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: %s ADDRESS SENSOR...\n", argv[0]);
        return 2;
    }
    std::vector<std::string> paths;
    for (int i = 2; i < argc; ++i) paths.push_back(std::string("/org/magcald/Magcald1/sensors/") + argv[i]);
    sd_bus* bus = nullptr;
    for (;;) {
        for (const auto& path : paths) {
            if (!bus && !(bus = connect(argv[1]))) {
                pause_ms(20);
                continue;
            }
            sd_bus_error error = SD_BUS_ERROR_NULL;
            sd_bus_message* reply = nullptr;
            const int r = sd_bus_call_method(bus, kName, path.c_str(), kSensorIface, "Rollback", &error, &reply, "u", 1u);
            sd_bus_message_unref(reply);
            sd_bus_error_free(&error);
            if (r < 0) {
                if (!sd_bus_is_open(bus)) {
                    sd_bus_flush_close_unref(bus);
                    bus = nullptr;
                }
                pause_ms(1);   // no spinning while the daemon is gone
            }
        }
    }
}
