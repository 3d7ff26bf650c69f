#pragma once
// A sensor whose field norm is off from the reference field Hm ([field] norm_uT or the model's) by more
// than kFactor (2×) is warned about: that is a units or scale error, not iron. Why 2×: the fit rejects a
// calibration whose scale is outside [0.5, 2] as implausible_scale ("wrong units or Hm", als.md §7), so a
// properly scaled sensor's calibrated norm is within 2× of Hm; the raw norm |A·h + b| of an uncalibrated
// one adds its hard iron b, which moves single samples but not a whole window of them: the check takes
// the window's largest norm against Hm/2 and its smallest against 2·Hm (a sensor whose every sample in
// kWindowNs is below Hm/2, or above 2·Hm, is reading something else). The errors it is for are factors
// of 100 (the kernel's hmc5843 driver's scale: 0.55 µT for a 55 µT field) to 10⁴ (gauss taken as µT).
// One verdict per window (tumbling): O(1) per sample, no allocation.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <fmt/format.h>

namespace magcald {

class FieldNormCheck {
public:
    static constexpr double kFactor = 2.0;
    static constexpr std::int64_t kWindowNs = 5'000'000'000;
    static constexpr int kMinSamples = 5;

    // One sample's norm (µT) at t_ns against the reference Hm (NaN or ≤ 0: unknown, nothing checked).
    // Returns true when the verdict changed; warning() then says what ("" when the sensor is fine again).
    bool add(double norm_uT, std::int64_t t_ns, double reference_uT) {
        if (!(reference_uT > 0) || !std::isfinite(norm_uT)) return false;
        if (n_ == 0) start_ns_ = t_ns;
        lo_ = std::min(lo_, norm_uT);
        hi_ = std::max(hi_, norm_uT);
        ++n_;
        if (t_ns - start_ns_ < kWindowNs || n_ < kMinSamples) return false;
        std::string w;
        if (hi_ < reference_uT / kFactor)
            w = fmt::format("field norm at most {:.3g} µT over {} samples, {:.3g}× below the reference field {:.3g} µT: "
                            "a units or scale error (IIO: set iio_scale)",
                            hi_, n_, reference_uT / hi_, reference_uT);
        else if (lo_ > reference_uT * kFactor)
            w = fmt::format("field norm at least {:.3g} µT over {} samples, {:.3g}× above the reference field {:.3g} µT: "
                            "a units or scale error (IIO: set iio_scale)",
                            lo_, n_, lo_ / reference_uT, reference_uT);
        reset_window();
        const bool changed = w.empty() != warning_.empty();
        warning_ = std::move(w);   // the numbers refresh; a change of verdict is what is reported
        return changed;
    }
    const std::string& warning() const { return warning_; }
    void reset() {
        reset_window();
        warning_.clear();
    }

private:
    void reset_window() {
        n_ = 0;
        lo_ = std::numeric_limits<double>::infinity();
        hi_ = 0;
    }
    int n_ = 0;
    std::int64_t start_ns_ = 0;
    double lo_ = std::numeric_limits<double>::infinity(), hi_ = 0;
    std::string warning_;
};

}  // namespace magcald
