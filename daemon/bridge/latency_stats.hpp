#pragma once
// Latency from a heading's acquisition cycle (Samples time_us) to its bytes handed to the sockets, as a
// fixed histogram (0.1 ms bins up to 500 ms): no allocation per sample, exact enough for p50/p99.
#include <array>
#include <cstdint>

namespace magcald::bridge {

class LatencyStats {
public:
    void add(std::int64_t ns) {
        if (ns < 0) ns = 0;
        std::size_t bin = static_cast<std::size_t>(ns / kBinNs);
        ++bins_[bin < kBins ? bin : kBins];
        ++count_;
        if (ns > max_ns_) max_ns_ = ns;
    }
    std::uint64_t count() const { return count_; }
    double max_ms() const { return static_cast<double>(max_ns_) / 1e6; }
    // The q-quantile (0..1), upper edge of its bin, ms; NaN-free: 0 when empty.
    double quantile_ms(double q) const {
        if (count_ == 0) return 0;
        const auto want = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
        std::uint64_t seen = 0;
        for (std::size_t b = 0; b <= kBins; ++b) {
            seen += bins_[b];
            if (seen >= want) return static_cast<double>((b + 1) * kBinNs) / 1e6;
        }
        return max_ms();
    }

private:
    static constexpr std::int64_t kBinNs = 100'000;
    static constexpr std::size_t kBins = 5000;
    std::array<std::uint64_t, kBins + 1> bins_{};
    std::uint64_t count_ = 0;
    std::int64_t max_ns_ = 0;
};

}  // namespace magcald::bridge
