// Load and latency client for magcald (sd-bus, one thread, poll() over every connection):
//   --streamers N   connections that ClaimStream and count every Samples signal (latency = receipt time
//                   on CLOCK_MONOTONIC minus the signal's time_us, which is the acquisition deadline on
//                   the same clock)
//   --readers N     connections that Get/GetAll properties back to back (one call in flight each)
//   --stuck N       connections that ClaimStream, subscribe to Samples and then never read their socket
//                   (until the end, when they drain it: stuck_received, stuck_connected)
//   --seconds S     how long to run (after all connections are set up)
// A canary thread on the daemon's 20 ms grid counts the deadlines the machine's scheduler made it miss
// (canary_missed of canary_cycles): the reference for "missed deadlines attributable to the daemon".
// Prints one JSON object: per-kind counts, batches expected from the time_us range vs received (per
// streamer, min), the largest gap between consecutive batches' time_us, latency p50/p99/max in ms over all streamers, reader calls/s, errors.
#include <poll.h>
#include <systemd/sd-bus.h>
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <thread>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

constexpr const char* kName = "org.magcald.Magcald1";
constexpr const char* kPath = "/org/magcald/Magcald1";
constexpr const char* kIface = "org.magcald.Manager1";

std::int64_t mono_us() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

struct Client {
    enum Kind { streamer, reader, stuck } kind = streamer;
    sd_bus* bus = nullptr;
    // streamer
    std::uint64_t signals = 0, entries = 0, bad = 0;
    std::uint64_t first_t = 0, last_t = 0, max_gap_us = 0;
    std::vector<float> latency_ms;
    // reader
    std::uint64_t calls = 0, call_errors = 0;
    unsigned next_prop = 0;
    bool done = false;
};

std::vector<std::string> g_sensor_paths;
bool g_stop = false;

// The scheduling canary: a thread on absolute 20 ms deadlines (CLOCK_MONOTONIC, like the daemon's
// acquisition) that counts the deadlines it woke up too late for by a whole period or more — the
// daemon's own definition of a missed deadline. It asks for the bus workers' priority (SCHED_FIFO 10)
// and reports whether it got it: what a real-time canary misses, nothing in the guest caused (the
// machine itself stalled: a hypervisor, firmware).
std::atomic<bool> g_canary_stop{false};
std::uint64_t g_canary_cycles = 0, g_canary_missed = 0;
bool g_canary_realtime = false;
void canary(double period_ms) {
    sched_param prio{};
    prio.sched_priority = 10;
    g_canary_realtime = pthread_setschedparam(pthread_self(), SCHED_FIFO, &prio) == 0;
    const std::int64_t period_ns = static_cast<std::int64_t>(period_ms * 1e6);
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    std::int64_t next = static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec + period_ns;
    while (!g_canary_stop.load(std::memory_order_relaxed)) {
        timespec d{static_cast<time_t>(next / 1000000000), static_cast<long>(next % 1000000000)};
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &d, nullptr);
        clock_gettime(CLOCK_MONOTONIC, &ts);
        const std::int64_t now = static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
        ++g_canary_cycles;
        next += period_ns;
        if (next <= now) {
            const std::int64_t skipped = (now - next) / period_ns + 1;
            g_canary_missed += static_cast<std::uint64_t>(skipped);
            g_canary_cycles += static_cast<std::uint64_t>(skipped);
            next += skipped * period_ns;
        }
    }
}

int on_samples(sd_bus_message* m, void* userdata, sd_bus_error*) {
    auto* c = static_cast<Client*>(userdata);
    const std::int64_t now = mono_us();
    std::uint64_t t_us = 0;
    if (sd_bus_message_read(m, "t", &t_us) < 0) { ++c->bad; return 0; }
    int r = sd_bus_message_enter_container(m, 'a', "(st(ddd)(ddd)du)");
    if (r < 0) { ++c->bad; return 0; }
    std::uint64_t n = 0;
    while ((r = sd_bus_message_skip(m, "(st(ddd)(ddd)du)")) > 0) ++n;
    sd_bus_message_exit_container(m);
    ++c->signals;
    c->entries += n;
    if (!c->first_t) c->first_t = t_us;
    else if (t_us > c->last_t) c->max_gap_us = std::max<std::uint64_t>(c->max_gap_us, t_us - c->last_t);
    c->last_t = std::max<std::uint64_t>(c->last_t, t_us);
    c->latency_ms.push_back(static_cast<float>((now - static_cast<std::int64_t>(t_us)) / 1000.0));
    return 0;
}

int issue_read(Client* c);

int on_reply(sd_bus_message* m, void* userdata, sd_bus_error*) {
    auto* c = static_cast<Client*>(userdata);
    if (sd_bus_message_is_method_error(m, nullptr)) ++c->call_errors;
    else ++c->calls;
    if (!g_stop) issue_read(c);
    else c->done = true;
    return 0;
}

// Alternates: Manager Get Heading, Manager GetAll, a sensor's GetAll, a sensor's Get Field.
int issue_read(Client* c) {
    unsigned k = c->next_prop++;
    const std::string& sp = g_sensor_paths.empty() ? std::string(kPath) : g_sensor_paths[k / 4 % g_sensor_paths.size()];
    switch (k % 4) {
        case 0: return sd_bus_call_method_async(c->bus, nullptr, kName, kPath, "org.freedesktop.DBus.Properties", "Get", on_reply, c, "ss", kIface, "Heading");
        case 1: return sd_bus_call_method_async(c->bus, nullptr, kName, kPath, "org.freedesktop.DBus.Properties", "GetAll", on_reply, c, "s", kIface);
        case 2: return sd_bus_call_method_async(c->bus, nullptr, kName, sp.c_str(), "org.freedesktop.DBus.Properties", "GetAll", on_reply, c, "s", "org.magcald.Sensor1");
        default: return sd_bus_call_method_async(c->bus, nullptr, kName, sp.c_str(), "org.freedesktop.DBus.Properties", "Get", on_reply, c, "ss", "org.magcald.Sensor1", "Field");
    }
}

sd_bus* connect(const char* address) {
    sd_bus* b = nullptr;
    if (sd_bus_new(&b) < 0) return nullptr;
    sd_bus_set_address(b, address);
    sd_bus_set_bus_client(b, 1);
    if (sd_bus_start(b) < 0) { sd_bus_unref(b); return nullptr; }
    return b;
}

bool claim(sd_bus* b) {
    sd_bus_error err = SD_BUS_ERROR_NULL;
    sd_bus_message* reply = nullptr;
    int r = sd_bus_call_method(b, kName, kPath, kIface, "ClaimStream", &err, &reply, "");
    if (r < 0) std::fprintf(stderr, "ClaimStream: %s\n", err.message ? err.message : std::strerror(-r));
    sd_bus_error_free(&err);
    sd_bus_message_unref(reply);
    return r >= 0;
}

double pct(std::vector<float>& v, double p) {
    if (v.empty()) return NAN;
    std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(i), v.end());
    return v[i];
}

// JSON has no NaN: unknown figures are null.
std::string jnum(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return buf;
}

}  // namespace

int main(int argc, char** argv) {
    const char* address = nullptr;
    int streamers = 1, readers = 0, stuck = 0;
    double seconds = 10, period_ms = 20;
    for (int i = 1; i + 1 < argc; i += 2) {
        std::string a = argv[i];
        if (a == "--address") address = argv[i + 1];
        else if (a == "--streamers") streamers = std::atoi(argv[i + 1]);
        else if (a == "--readers") readers = std::atoi(argv[i + 1]);
        else if (a == "--stuck") stuck = std::atoi(argv[i + 1]);
        else if (a == "--seconds") seconds = std::atof(argv[i + 1]);
        else if (a == "--period-ms") period_ms = std::atof(argv[i + 1]);
        else { std::fprintf(stderr, "unknown option %s\n", argv[i]); return 2; }
    }
    if (!address) { std::fprintf(stderr, "usage: %s --address ADDR [--streamers N] [--readers N] [--stuck N] [--seconds S]\n", argv[0]); return 2; }

    std::vector<Client> clients;
    clients.reserve(static_cast<std::size_t>(streamers + readers + stuck));
    auto add = [&](Client::Kind kind) -> Client* {
        sd_bus* b = connect(address);
        if (!b) { std::fprintf(stderr, "cannot connect to %s\n", address); std::exit(1); }
        clients.emplace_back();
        clients.back().kind = kind;
        clients.back().bus = b;
        return &clients.back();
    };
    // Sensor object paths from the Sensors property.
    {
        sd_bus* b = connect(address);
        if (!b) return 1;
        sd_bus_error err = SD_BUS_ERROR_NULL;
        char** paths = nullptr;
        sd_bus_message* reply = nullptr;
        if (sd_bus_get_property(b, kName, kPath, kIface, "Sensors", &err, &reply, "ao") >= 0 &&
            sd_bus_message_read_strv(reply, &paths) >= 0 && paths) {
            for (char** p = paths; *p; ++p) { g_sensor_paths.emplace_back(*p); std::free(*p); }
            std::free(paths);
        }
        sd_bus_message_unref(reply);
        sd_bus_error_free(&err);
        sd_bus_flush_close_unref(b);
    }
    for (int i = 0; i < stuck; ++i) {
        Client* c = add(Client::stuck);
        sd_bus_match_signal(c->bus, nullptr, kName, kPath, kIface, "Samples", on_samples, c);
        if (!claim(c->bus)) return 1;
    }
    for (int i = 0; i < streamers; ++i) {
        Client* c = add(Client::streamer);
        c->latency_ms.reserve(static_cast<std::size_t>(seconds * 1000 / period_ms * 1.2) + 16);
        sd_bus_match_signal(c->bus, nullptr, kName, kPath, kIface, "Samples", on_samples, c);
        if (!claim(c->bus)) return 1;
    }
    for (int i = 0; i < readers; ++i) {
        Client* c = add(Client::reader);
        c->next_prop = static_cast<unsigned>(i);
        if (issue_read(c) < 0) return 1;
    }
    // Drop what arrived during set-up, so every streamer's window starts now.
    for (auto& c : clients)
        if (c.kind == Client::streamer) { while (sd_bus_process(c.bus, nullptr) > 0) {} c.signals = c.entries = 0; c.first_t = c.last_t = c.max_gap_us = 0; c.latency_ms.clear(); }

    const std::int64_t t_end = mono_us() + static_cast<std::int64_t>(seconds * 1e6);
    std::thread canary_thread(canary, period_ms);
    std::vector<pollfd> fds;
    std::vector<Client*> owner;
    while (true) {
        const std::int64_t now = mono_us();
        if (now >= t_end) g_stop = true;
        bool pending = false;
        for (auto& c : clients)
            if (c.kind == Client::reader && !c.done) pending = true;
        if (g_stop && (!pending || now >= t_end + 2000000)) break;
        fds.clear();
        owner.clear();
        for (auto& c : clients) {
            if (c.kind == Client::stuck) continue;   // never read: the point of a stuck client
            while (sd_bus_process(c.bus, nullptr) > 0) {}
            int ev = sd_bus_get_events(c.bus);
            fds.push_back({sd_bus_get_fd(c.bus), static_cast<short>(ev < 0 ? POLLIN : ev), 0});
            owner.push_back(&c);
        }
        poll(fds.data(), fds.size(), 50);
    }
    g_canary_stop = true;
    canary_thread.join();

    // The stuck clients finally read what the bus kept for them: batches produced meanwhile minus those
    // received is what the bus dropped for them (bounded queue); a closed connection means it was cut off.
    std::uint64_t stuck_received = 0, stuck_connected = 0;
    for (auto& c : clients) {
        if (c.kind != Client::stuck) continue;
        const std::int64_t drain_end = mono_us() + 1000000;
        while (mono_us() < drain_end) {
            int r = sd_bus_process(c.bus, nullptr);
            if (r < 0) break;
            if (r == 0) sd_bus_wait(c.bus, 100000);
        }
        stuck_received += c.signals;
        stuck_connected += sd_bus_is_open(c.bus) > 0;
    }

    // Report.
    std::vector<float> all;
    std::uint64_t max_gap_us = 0;
    std::uint64_t min_recv = UINT64_MAX, max_recv = 0, min_expected_gap = UINT64_MAX, missing_max = 0, entries = 0, bad = 0;
    double recv_ratio_min = 1.0;
    std::uint64_t reader_calls = 0, reader_errors = 0;
    for (auto& c : clients) {
        if (c.kind == Client::streamer) {
            std::uint64_t expected = c.signals ? static_cast<std::uint64_t>(std::llround((c.last_t - c.first_t) / (period_ms * 1000.0))) + 1 : 0;
            min_recv = std::min(min_recv, c.signals);
            max_gap_us = std::max(max_gap_us, c.max_gap_us);
            max_recv = std::max(max_recv, c.signals);
            missing_max = std::max<std::uint64_t>(missing_max, expected > c.signals ? expected - c.signals : 0);
            if (expected) recv_ratio_min = std::min(recv_ratio_min, static_cast<double>(c.signals) / static_cast<double>(expected));
            else recv_ratio_min = 0;
            min_expected_gap = std::min(min_expected_gap, expected);
            entries += c.entries;
            bad += c.bad;
            all.insert(all.end(), c.latency_ms.begin(), c.latency_ms.end());
        } else if (c.kind == Client::reader) {
            reader_calls += c.calls;
            reader_errors += c.call_errors;
        }
    }
    if (streamers == 0) min_recv = 0;
    std::printf("{\"seconds\": %.1f, \"streamers\": %d, \"readers\": %d, \"stuck\": %d, "
                "\"signals_min\": %llu, \"signals_max\": %llu, \"batches_expected_min\": %llu, \"missing_max\": %llu, "
                "\"receive_ratio_min\": %.4f, \"max_gap_ms\": %.1f, \"entries_total\": %llu, \"bad_messages\": %llu, "
                "\"latency_ms_p50\": %s, \"latency_ms_p99\": %s, \"latency_ms_max\": %s, \"latency_samples\": %zu, "
                "\"reader_calls\": %llu, \"reader_calls_per_s\": %.0f, \"reader_errors\": %llu, "
                "\"stuck_received\": %llu, \"stuck_connected\": %llu, \"canary_cycles\": %llu, \"canary_missed\": %llu, \"canary_realtime\": %s}\n",
                seconds, streamers, readers, stuck, (unsigned long long)min_recv, (unsigned long long)max_recv,
                (unsigned long long)(streamers ? min_expected_gap : 0), (unsigned long long)missing_max, recv_ratio_min, max_gap_us / 1000.0,
                (unsigned long long)entries, (unsigned long long)bad, jnum(pct(all, 0.5)).c_str(), jnum(pct(all, 0.99)).c_str(),
                jnum(all.empty() ? NAN : *std::max_element(all.begin(), all.end())).c_str(), all.size(), (unsigned long long)reader_calls,
                reader_calls / seconds, (unsigned long long)reader_errors,
                (unsigned long long)stuck_received, (unsigned long long)stuck_connected,
                (unsigned long long)g_canary_cycles, (unsigned long long)g_canary_missed, g_canary_realtime ? "true" : "false");
    for (auto& c : clients) sd_bus_close_unref(c.bus);
    return 0;
}
