// `magcalctl fit` on a 100 000-row CSV: the whole command as a process, and
// its two parts in-process (CSV parsing, calibrate()). The CSV is the paper's screw configuration
// from the simulator, HMC5843-quantised, written once to a temporary file.
// The magcalctl binary is found next to this bench in the build tree (../daemon/magcalctl/magcalctl)
// or through $MAGCALCTL.
#include <benchmark/benchmark.h>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/csv_samples.hpp"
#include "emulation/simulator.hpp"
#include "fit/calibrator.hpp"

extern char** environ;

namespace {

constexpr int kRows = 100000;

const std::string& csv_text() {
    static const std::string text = [] {
        magcal::emu::SimOptions o;
        o.samples = kRows;
        o.seed = 42;
        o.counts_per_gauss = 1300.0;
        std::string s = "t,x,y,z\n";
        s.reserve(std::size_t(kRows) * 40);
        char line[128];
        for (const auto& m : magcal::emu::simulate(o, magcal::emu::paper_screw())) {
            if (m.overflow) continue;
            std::snprintf(line, sizeof line, "%.3f,%.6f,%.6f,%.6f\n", m.t_s, m.raw_uT.x(), m.raw_uT.y(), m.raw_uT.z());
            s += line;
        }
        return s;
    }();
    return text;
}

const std::string& csv_file() {
    static const std::string path = [] {
        const std::string p = (std::filesystem::temp_directory_path() / ("bench_ctl_fit_" + std::to_string(getpid()) + ".csv")).string();
        std::ofstream(p, std::ios::binary) << csv_text();
        std::atexit([] { std::filesystem::remove(csv_file()); });
        return p;
    }();
    return path;
}

std::string magcalctl_path() {
    if (const char* env = std::getenv("MAGCALCTL")) return env;
    std::error_code ec;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
    const auto candidate = self.parent_path().parent_path() / "daemon" / "magcalctl" / "magcalctl";
    return std::filesystem::exists(candidate) ? candidate.string() : std::string();
}

void BM_CsvParse100k(benchmark::State& state) {
    const std::string& text = csv_text();
    for (auto _ : state) {
        auto r = magcal::read_csv_samples(text);
        if (!r) state.SkipWithError(r.error().message.c_str());
        benchmark::DoNotOptimize(r);
    }
    state.SetItemsProcessed(state.iterations() * kRows);
    state.SetBytesProcessed(state.iterations() * std::int64_t(text.size()));
}
BENCHMARK(BM_CsvParse100k)->Unit(benchmark::kMillisecond);

void BM_Calibrate100k(benchmark::State& state) {
    auto samples = magcal::read_csv_samples(csv_text());
    magcal::CalibratorOptions options;
    options.field_norm_uT = 55.558;
    for (auto _ : state) {
        auto report = magcal::calibrate(samples->xyz, options);
        benchmark::DoNotOptimize(report);
    }
    state.SetItemsProcessed(state.iterations() * kRows);
}
BENCHMARK(BM_Calibrate100k)->Unit(benchmark::kMillisecond);

// The whole command, as a user runs it: process start, file read, parse, fit, JSON out (to /dev/null).
void BM_MagcalctlFitProcess100k(benchmark::State& state) {
    const std::string exe = magcalctl_path();
    if (exe.empty()) {
        state.SkipWithError("magcalctl not found (build it, or set MAGCALCTL)");
        return;
    }
    const std::string file = csv_file();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    std::string a0 = exe, a1 = "fit", a2 = "--json", a3 = "--field-norm", a4 = "55.558", a5 = file;
    char* argv[] = {a0.data(), a1.data(), a2.data(), a3.data(), a4.data(), a5.data(), nullptr};
    double child_cpu_s = 0.0;  // user + system time of the magcalctl processes (wall time suffers from load)
    for (auto _ : state) {
        pid_t pid = 0;
        if (posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv, environ) != 0) {
            state.SkipWithError("posix_spawn failed");
            break;
        }
        int status = 0;
        rusage usage{};
        wait4(pid, &status, 0, &usage);
        child_cpu_s += double(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * double(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
        if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            state.SkipWithError("magcalctl fit did not exit 0");
            break;
        }
    }
    posix_spawn_file_actions_destroy(&actions);
    state.counters["child_cpu_ms"] = benchmark::Counter(1e3 * child_cpu_s / double(std::max<std::int64_t>(1, state.iterations())));
    state.SetItemsProcessed(state.iterations() * kRows);
}
BENCHMARK(BM_MagcalctlFitProcess100k)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
