#pragma once
// The HMC5843 family's per-variant facts (hardware.md §1.2–1.9), shared by the driver and the
// emulated chip so both read the same tables.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace magcal::io {

enum class HmcVariant { hmc5843, hmc5883l, hmc5983 };

namespace hmc_reg {
inline constexpr std::uint8_t cra = 0x00, crb = 0x01, mode = 0x02, data = 0x03, status = 0x09, ident = 0x0a;
inline constexpr std::uint8_t status_rdy = 0x01, status_lock = 0x02, status_ren = 0x04;
inline constexpr std::uint8_t mode_continuous = 0, mode_single = 1, mode_idle = 2, mode_sleep = 3;
inline constexpr std::uint8_t ms_normal = 0, ms_positive_bias = 1, ms_negative_bias = 2;
inline constexpr std::int16_t overflow_code = -4096;   // an axis whose ADC or bias arithmetic overflowed
}  // namespace hmc_reg

struct HmcVariantInfo {
    HmcVariant variant;
    std::string_view name;
    std::array<double, 8> counts_per_gauss;   // by CRB gain field GN 0..7
    std::array<double, 8> rates_hz;           // by CRA field DO 0..7 (0 = not available)
    bool xzy_order;                           // data registers X, Z, Y (5883L, 5983) instead of X, Y, Z
    std::uint8_t cra_writable_mask;           // bits a write to CRA keeps (5843: no averaging bits)
    int self_test_gain;                       // GN used for the self test (keeps the bias field in range)
    std::array<double, 3> self_test_gauss;    // expected bias field per axis X, Y, Z
    double self_test_min_ratio, self_test_max_ratio;   // accepted measured/expected
};

const HmcVariantInfo& hmc_variant_info(HmcVariant v);
// The smallest output-rate code whose rate is >= rate_hz; empty when the chip is not that fast.
std::optional<int> hmc_rate_code_for(HmcVariant v, double rate_hz);

inline constexpr double kMicroteslaPerGauss = 100.0;

// One count at gain GN, µT (hardware.md §1.7): 100/(counts per gauss).
double hmc_lsb_uT(HmcVariant v, int gain);
// Per-axis measurement range at gain GN, µT: the ADC's full scale, 2047 counts (hardware.md §1.3, §1.7);
// beyond it the chip reports −4096 (overflow) and the sample is lost. The datasheet's recommended field
// range (±1.0 G at GN 1 on the HMC5843) is narrower: there its linearity is specified; the chip
// saturates only at full scale (2047/1300 G = 157 µT at GN 1).
double hmc_full_scale_uT(HmcVariant v, int gain);

}  // namespace magcal::io
