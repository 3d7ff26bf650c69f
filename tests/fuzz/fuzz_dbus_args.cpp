// libFuzzer target: the argument checks behind the D-Bus methods. The input is a little program of
// commands (StartCalibration/AcceptCalibration/ForceAccept with a sensor-name list, SetAttitude with
// three raw doubles — NaN, inf, denormals included —, Cancel, Reset, Rollback(n), Claim/ReleaseStream)
// run through check_sensor_list() (daemon/dbus) and then the Service (daemon/core, no acquisition
// threads), exactly the order the adaptors use. Properties: never a crash; every refusal is one of the
// documented error names; an invalid gravity is always refused.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <sdbus-c++/Error.h>
#include <spdlog/spdlog.h>

#include "core/config.hpp"
#include "core/service.hpp"
#include "manager_object.hpp"
#include "names.hpp"

namespace {

class Input {
public:
    Input(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
    bool empty() const { return i_ >= n_; }
    std::uint8_t byte() { return i_ < n_ ? d_[i_++] : 0; }
    double real() {
        std::uint64_t bits = 0;
        for (int k = 0; k < 8; ++k) bits = bits << 8 | byte();
        double v;
        std::memcpy(&v, &bits, sizeof v);
        return v;
    }
    std::string name() {
        static const char* pool[] = {"s00", "s01", "s02", "s99", "", "S00", "s00 ", "../s00", "s0\n0"};
        std::uint8_t b = byte();
        if (b < 200) return pool[b % (sizeof pool / sizeof *pool)];
        std::size_t len = byte() % 40;
        std::string s;
        while (len-- && !empty()) s.push_back(static_cast<char>(byte()));
        return s;
    }
    std::vector<std::string> names() {
        std::vector<std::string> v(byte() % 6);
        for (auto& n : v) n = name();
        return v;
    }

private:
    const std::uint8_t* d_;
    std::size_t n_, i_ = 0;
};

const std::set<std::string> kErrorNames = {
    magcald::dbus::error::kUnknownSensor, magcald::dbus::error::kAlreadyRunning, magcald::dbus::error::kNotRunning,
    magcald::dbus::error::kInvalidArgument, magcald::dbus::error::kNotAllowed, magcald::dbus::error::kStorageFailed};

void check(const magcal::Status& s) {
    if (s.ok()) return;
    if (!kErrorNames.count(magcald::dbus::error_name_for(s.error().code))) std::abort();   // undocumented code
    if (s.error().message.empty()) std::abort();
}

// Runs `body` only if the adaptor's list check passes, as ManagerObject does.
template <typename F>
void with_list(const std::vector<std::string>& names, F&& body) {
    try {
        magcald::dbus::check_sensor_list(names, "Fuzz");
    } catch (const sdbus::Error& e) {
        if (e.getName() != magcald::dbus::error::kInvalidArgument) std::abort();
        return;
    }
    body();
}

magcald::Config make_config() {
    std::string global = "[field]\nnorm_uT = 56.0\n[daemon]\nlog_level = \"off\"\n";
    std::vector<std::pair<std::string, std::string>> sensors;
    for (int i = 0; i < 3; ++i) {
        std::string n = "s0" + std::to_string(i);
        sensors.emplace_back("sensors.d/" + n + ".conf", "name = \"" + n + "\"\ndevice = \"/dev/i2c-1\"\nmux = { address = 0x70, channel = " +
                                                              std::to_string(i) + " }\nrate_hz = 50\n");
    }
    auto load = magcald::parse_config(global, "magcald.conf", sensors);
    if (!load.ok()) std::abort();
    return load.config;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const magcald::Config config = [] {
        spdlog::set_level(spdlog::level::off);
        return make_config();
    }();
    static const std::filesystem::path state = std::filesystem::temp_directory_path() / ("magcal-fuzz-dbus-" + std::to_string(getpid()));
    std::filesystem::remove_all(state);
    magcald::ServiceOptions opt;
    opt.acquire = false;
    opt.state_dir = state;
    magcald::Service service(config, opt);
    service.start();
    Input in(data, size);
    for (int step = 0; step < 64 && !in.empty(); ++step) {
        switch (in.byte() % 10) {
            case 0: { auto v = in.names(); with_list(v, [&] { check(service.start_calibration(v)); }); break; }
            case 1: { auto v = in.names(); with_list(v, [&] { check(service.accept_calibration(v, false)); }); break; }
            case 2: { auto v = in.names(); with_list(v, [&] { check(service.accept_calibration(v, true)); }); break; }
            case 3: check(service.cancel_calibration()); break;
            case 4: {
                magcal::Vec3 g(in.real(), in.real(), in.real());
                magcal::Status s = service.set_attitude(g);
                check(s);
                if (!g.allFinite() && s.ok()) std::abort();
                break;
            }
            case 5: check(service.reset_calibration(in.name())); break;
            case 6: check(service.rollback_calibration(in.name(), static_cast<int>(static_cast<std::int8_t>(in.byte())))); break;
            case 7: check(service.claim_stream(in.name())); break;
            case 8: check(service.release_stream(in.name())); break;
            case 9: {
                (void)service.process();
                (void)service.manager();
                for (const auto& v : service.sensors()) (void)v.name;
                auto json = service.calibration_file_json(in.name());
                (void)json;
                break;
            }
        }
    }
    service.stop();
    return 0;
}
