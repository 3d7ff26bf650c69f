// `magcalctl watch [--rate HZ] [--seconds S] [--json]`: a live table of calibrated vectors and headings
// from the Samples signal (the stream is claimed while it runs and released on exit or Ctrl-C).
// `magcalctl record SENSOR... --seconds S --out FILE.csv`: raw samples (µT, sensor frame) for a later
// `magcalctl fit`; with several sensors, one file per sensor (FILE-<sensor>.csv).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "cmd_online_client.hpp"
#include "cmd_online_commands.hpp"

namespace magcald::ctl {
namespace {

using json = nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

json jnum(double v) { return std::isfinite(v) ? json(v) : json(); }

struct Latest {
    uint64_t time_us = 0;
    double field[3] = {0, 0, 0};
    double raw[3] = {0, 0, 0};
    double heading = 0;
    uint32_t flags = 0;
};

// Holds a stream claim for its lifetime.
class StreamClaim {
public:
    explicit StreamClaim(Client& c) : client_(c) { client_.manager().ClaimStream(); }
    ~StreamClaim() {
        try {
            client_.manager().ReleaseStream();
        } catch (const sdbus::Error&) {   // the daemon may be gone; leaving the bus releases it anyway
        }
    }
    StreamClaim(const StreamClaim&) = delete;
    StreamClaim& operator=(const StreamClaim&) = delete;

private:
    Client& client_;
};

std::string flags_text(uint32_t f) {
    std::string s;
    if (f & dbus::kFlagOverflow) s += "overflow ";
    if (f & dbus::kFlagDisturbed) s += "disturbed ";
    if (f & dbus::kFlagUncalibrated) s += "uncal ";
    if (f & dbus::kFlagStale) s += "stale ";
    return s;
}

int run_watch(double rate_hz, double seconds, bool as_json) {
    install_interrupt_handler();
    Client client(bus_option());
    std::mutex mu;
    std::map<std::string, Latest> latest;
    double heading = NAN, true_heading = NAN, accuracy = NAN;
    uint64_t batches = 0;
    client.manager().on_samples([&](uint64_t, const std::vector<SampleEntry>& samples, double h, double th, double acc) {
        std::lock_guard<std::mutex> lock(mu);
        for (const auto& s : samples) {
            Latest& l = latest[std::get<0>(s)];
            l.time_us = std::get<1>(s);
            const auto& f = std::get<2>(s);
            const auto& r = std::get<3>(s);
            l.field[0] = std::get<0>(f), l.field[1] = std::get<1>(f), l.field[2] = std::get<2>(f);
            l.raw[0] = std::get<0>(r), l.raw[1] = std::get<1>(r), l.raw[2] = std::get<2>(r);
            l.heading = std::get<4>(s);
            l.flags = std::get<5>(s);
        }
        heading = h, true_heading = th, accuracy = acc;
        ++batches;
    });
    client.start_event_loop();
    StreamClaim claim(client);
    const auto period = std::chrono::duration<double>(1.0 / std::clamp(rate_hz, 0.1, 50.0));
    const auto start = Clock::now();
    const bool tty = stdout_is_terminal() && !as_json;
    auto next = start + std::chrono::duration_cast<Clock::duration>(period);
    while (!interrupted() && (seconds <= 0 || Clock::now() - start < std::chrono::duration<double>(seconds))) {
        std::this_thread::sleep_until(next);
        next += std::chrono::duration_cast<Clock::duration>(period);
        std::string disturbance = get_string(client.manager_props(), "Disturbance");
        std::lock_guard<std::mutex> lock(mu);
        if (as_json) {
            json j;
            j["time_s"] = std::chrono::duration<double>(Clock::now() - start).count();
            j["heading_deg"] = jnum(heading);
            j["true_heading_deg"] = jnum(true_heading);
            j["heading_accuracy_deg"] = jnum(accuracy);
            j["disturbance"] = disturbance;
            j["batches"] = batches;
            j["sensors"] = json::array();
            for (const auto& [name, l] : latest)
                j["sensors"].push_back({{"name", name},
                                        {"time_us", l.time_us},
                                        {"field_uT", {jnum(l.field[0]), jnum(l.field[1]), jnum(l.field[2])}},
                                        {"raw_uT", {jnum(l.raw[0]), jnum(l.raw[1]), jnum(l.raw[2])}},
                                        {"heading_deg", jnum(l.heading)},
                                        {"disturbed", (l.flags & dbus::kFlagDisturbed) != 0},
                                        {"calibrated", (l.flags & dbus::kFlagUncalibrated) == 0}});
            std::cout << j.dump() << std::endl;
            continue;
        }
        if (tty) std::printf("\033[H\033[2J");
        std::printf("array heading %s° magnetic, %s° true, ±%s° (1σ); disturbance %s   [Ctrl-C to stop]\n",
                    num(heading, 1).c_str(), num(true_heading, 1).c_str(), num(accuracy, 2).c_str(),
                    disturbance.c_str());
        std::printf("%-8s %9s %9s %9s %9s %9s  %s\n", "sensor", "x_uT", "y_uT", "z_uT", "|h|_uT", "heading", "flags");
        for (const auto& [name, l] : latest) {
            double n = std::sqrt(l.field[0] * l.field[0] + l.field[1] * l.field[1] + l.field[2] * l.field[2]);
            std::printf("%-8s %9s %9s %9s %9s %9s  %s\n", name.c_str(), num(l.field[0]).c_str(), num(l.field[1]).c_str(),
                        num(l.field[2]).c_str(), num(n).c_str(), num(l.heading, 1).c_str(), flags_text(l.flags).c_str());
        }
        if (latest.empty()) std::printf("(no samples yet)\n");
        if (!tty) std::printf("\n");
        std::fflush(stdout);
    }
    return 0;
}

std::string file_for(const std::string& out, const std::string& sensor, bool several) {
    if (!several) return out;
    std::filesystem::path p(out);
    return (p.parent_path() / (p.stem().string() + "-" + sensor + p.extension().string())).string();
}

int run_record(const std::vector<std::string>& sensors, double seconds, const std::string& out, bool as_json) {
    if (!(seconds > 0)) throw CommandError{1, "--seconds must be > 0"};
    install_interrupt_handler();
    Client client(bus_option());
    client.check_sensors(sensors);
    std::mutex mu;
    std::map<std::string, std::vector<std::array<double, 4>>> rows;   // t_s, x, y, z
    for (const auto& s : sensors) rows[s];
    client.manager().on_samples([&](uint64_t, const std::vector<SampleEntry>& samples, double, double, double) {
        std::lock_guard<std::mutex> lock(mu);
        for (const auto& s : samples) {
            auto it = rows.find(std::get<0>(s));
            if (it == rows.end()) continue;
            const auto& r = std::get<3>(s);
            std::array<double, 4> row{std::get<1>(s) * 1e-6, std::get<0>(r), std::get<1>(r), std::get<2>(r)};
            if (!std::isfinite(row[1]) || !std::isfinite(row[2]) || !std::isfinite(row[3])) continue;   // overflow
            it->second.push_back(row);
        }
    });
    client.start_event_loop();
    {
        StreamClaim claim(client);
        auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
        while (!interrupted() && Clock::now() < end) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    std::lock_guard<std::mutex> lock(mu);
    json files = json::array();
    for (const auto& s : sensors) {
        const auto& r = rows[s];
        if (r.empty()) throw CommandError{1, "no samples of " + s + " arrived in " + num(seconds, 1) + " s; is it faulted? (see `magcalctl status`)"};
        std::string path = file_for(out, s, sensors.size() > 1);
        std::ofstream f(path);
        if (!f) throw CommandError{1, "cannot write " + path};
        f << "# magcalctl record: sensor " << s << ", raw field in uT (sensor frame), t_s = CLOCK_MONOTONIC seconds\n";
        f << "t_s,x,y,z\n";
        char buf[160];
        for (const auto& row : r) {
            std::snprintf(buf, sizeof buf, "%.6f,%.4f,%.4f,%.4f\n", row[0], row[1], row[2], row[3]);
            f << buf;
        }
        if (!f) throw CommandError{1, "writing " + path + " failed"};
        files.push_back({{"sensor", s}, {"file", path}, {"samples", r.size()}});
        if (!as_json) std::printf("%s: %zu samples -> %s\n", s.c_str(), r.size(), path.c_str());
    }
    if (as_json) std::cout << json{{"seconds", seconds}, {"files", files}}.dump() << "\n";
    return interrupted() ? 130 : 0;
}

}  // namespace

void watch_command(double rate_hz, double seconds, bool as_json) {
    exit_with(run_online("watch", [&] { return run_watch(rate_hz, seconds, as_json); }));
}

void record_command(const std::vector<std::string>& sensors, double seconds, const std::string& out, bool as_json) {
    exit_with(run_online("record", [&] { return run_record(sensors, seconds, out, as_json); }));
}

}  // namespace magcald::ctl
