// Benchmarks of the in-use monitor (lib/fit/inuse_monitor.hpp; goal: add() ≤ 0.5 µs per sensor-sample),
// and of update() (once a second per sensor: the sphere-centre fit from the summaries).
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "fit/inuse_monitor.hpp"

namespace {

using magcal::Vec3;

std::vector<Vec3> stream(int n) {
    std::mt19937_64 rng(1);
    std::normal_distribution<double> g;
    std::vector<Vec3> x;
    for (int i = 0; i < n; ++i) x.push_back(55.6 * Vec3(g(rng), g(rng), g(rng)).normalized() + 0.4 * Vec3(g(rng), g(rng), g(rng)));
    return x;
}

void BM_MonitorAdd(benchmark::State& state) {
    const auto x = stream(4096);
    magcal::InUseMonitor m(magcal::MonitorCalibration{});
    std::size_t i = 0;
    for (auto _ : state) {
        m.add(x[i++ & 4095]);
        benchmark::ClobberMemory();
    }
    benchmark::DoNotOptimize(m.effective_samples());
}
BENCHMARK(BM_MonitorAdd);

void BM_MonitorUpdate(benchmark::State& state) {
    const auto x = stream(4096);
    magcal::InUseMonitor m(magcal::MonitorCalibration{});
    for (const auto& v : x) m.add(v);
    for (auto _ : state) benchmark::DoNotOptimize(m.update(1.0));
}
BENCHMARK(BM_MonitorUpdate);

}  // namespace
