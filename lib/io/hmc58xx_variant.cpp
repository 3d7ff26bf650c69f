#include "io/hmc58xx_variant.hpp"

namespace magcal::io {
namespace {

// hardware.md tables 1.5 (rates) and 1.7 (gains); 1.6 for the self-test values.
constexpr HmcVariantInfo kHmc5843{
    HmcVariant::hmc5843, "hmc5843",
    {1620, 1300, 970, 780, 530, 460, 390, 280},
    {0.5, 1, 2, 5, 10, 20, 50, 0},
    false, 0x1f,
    1, {0.55, 0.55, 0.55},       // 715 counts at 1300 counts/G (ArduPilot's check)
    0.7, 1.3};
constexpr HmcVariantInfo kHmc5883l{
    HmcVariant::hmc5883l, "hmc5883l",
    {1370, 1090, 820, 660, 440, 390, 330, 230},
    {0.75, 1.5, 3, 7.5, 15, 30, 75, 0},
    true, 0x7f,
    5, {1.16, 1.16, 1.08},       // ≈1.1 G; datasheet: +452/+421 counts at gain 5, limits 243..575
    243.0 / 452.0, 575.0 / 421.0};
constexpr HmcVariantInfo kHmc5983{
    HmcVariant::hmc5983, "hmc5983",
    {1370, 1090, 820, 660, 440, 390, 330, 230},
    {0.75, 1.5, 3, 7.5, 15, 30, 75, 220},
    true, 0xff,
    5, {1.16, 1.16, 1.08},
    243.0 / 452.0, 575.0 / 421.0};

}  // namespace

const HmcVariantInfo& hmc_variant_info(HmcVariant v) {
    switch (v) {
        case HmcVariant::hmc5843: return kHmc5843;
        case HmcVariant::hmc5883l: return kHmc5883l;
        case HmcVariant::hmc5983: return kHmc5983;
    }
    return kHmc5843;
}

double hmc_lsb_uT(HmcVariant v, int gain) {
    const auto& info = hmc_variant_info(v);
    return kMicroteslaPerGauss / info.counts_per_gauss[std::size_t(gain < 0 ? 0 : gain > 7 ? 7 : gain)];
}

double hmc_full_scale_uT(HmcVariant v, int gain) { return 2047.0 * hmc_lsb_uT(v, gain); }

std::optional<int> hmc_rate_code_for(HmcVariant v, double rate_hz) {
    const auto& info = hmc_variant_info(v);
    for (int code = 0; code < 8; ++code)
        if (info.rates_hz[code] > 0 && info.rates_hz[code] >= rate_hz) return code;
    return std::nullopt;
}

}  // namespace magcal::io
