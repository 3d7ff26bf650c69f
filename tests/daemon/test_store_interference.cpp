// The interference term in the calibration file and in use. Known answers: a record with an interference
// term serialises and parses back to the same numbers; a file written before the key existed (no
// "interference") parses with none; a coefficient of 150 µT/A (beyond limits::kInterferenceMaxUTPerA) or a
// verdict "rejected" makes the file corrupt; in use, b = b0 + k·load: k = (0.6, 0, −0.3) at 20 A moves
// the bias by (12, 0, −6) µT, and a record without a term ignores the load.
#include <gtest/gtest.h>

#include "core/in_use_bias.hpp"
#include "core/store.hpp"

using namespace magcald;
using magcal::Vec3;

namespace {

CalibrationRecord interf_record() {
    CalibrationRecord r;
    r.calibration.bias_uT = Vec3(10, -5, 30);
    r.calibration.correction << 1.02, 0.01, 0, 0.01, 0.99, 0, 0, 0, 1.0;
    r.calibration.field_norm_uT = 55.1;
    r.calibration.sigma_uT = 0.1;
    r.provenance.time_utc = "2026-12-22T10:00:00Z";
    r.provenance.time_unix_s = 1797847200;
    r.provenance.field_norm_uT = 55.1;
    r.provenance.sensor = {"s00", "/dev/i2c-1", "hmc5843", 0x70, 0, 0x1e, 1};
    return r;
}

Interference interf_term() {
    Interference i;
    i.k_uT_per_A = Vec3(0.6, 0, -0.3);
    i.k_sigma = Vec3(0.001, 0.002, 0.003);
    i.load_min_a = 0;
    i.load_max_a = 20;
    i.samples = 612;
    i.residual_rms_uT = 0.05;
    i.verdict = magcal::Verdict::good;
    i.time_utc = "2026-12-22T10:05:00Z";
    i.time_unix_s = 1797847500;
    i.software_version = "0.1.0";
    return i;
}

std::string interf_file_text(const CalibrationRecord& r) {
    SensorFile f;
    f.sensor = "s00";
    f.current = r;
    return serialize_calibration_file(f);
}

}  // namespace

TEST(StoreInterference, RoundTripKeepsTheTermAndItsProvenance) {
    CalibrationRecord r = interf_record();
    r.interference = interf_term();
    auto back = parse_calibration_file(interf_file_text(r));
    ASSERT_TRUE(back) << back.error().message;
    ASSERT_TRUE(back->current && back->current->interference);
    const Interference& i = *back->current->interference;
    EXPECT_EQ(i.k_uT_per_A, interf_term().k_uT_per_A);
    EXPECT_EQ(i.k_sigma, interf_term().k_sigma);
    EXPECT_EQ(i.load_max_a, 20);
    EXPECT_EQ(i.samples, 612);
    EXPECT_EQ(i.time_utc, "2026-12-22T10:05:00Z");
    EXPECT_EQ(i.time_unix_s, 1797847500);
    EXPECT_EQ(i.verdict, magcal::Verdict::good);
    EXPECT_EQ(back->current->calibration.bias_uT, interf_record().calibration.bias_uT);
}

TEST(StoreInterference, AFileWithoutTheKeyHasNone) {
    const std::string text = interf_file_text(interf_record());
    ASSERT_EQ(text.find("interference"), std::string::npos);   // an older daemon's file
    auto back = parse_calibration_file(text);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_FALSE(back->current->interference.has_value());
}

TEST(StoreInterference, ImplausibleOrRejectedTermsMakeTheFileCorrupt) {
    CalibrationRecord r = interf_record();
    r.interference = interf_term();
    r.interference->k_uT_per_A = Vec3(150, 0, 0);
    auto big = parse_calibration_file(interf_file_text(r));
    ASSERT_FALSE(big);
    EXPECT_NE(big.error().message.find("interference.k_uT_per_A"), std::string::npos) << big.error().message;
    r.interference = interf_term();
    r.interference->verdict = magcal::Verdict::rejected;
    EXPECT_FALSE(parse_calibration_file(interf_file_text(r)));
}

TEST(StoreInterference, InUseTheBiasMovesWithTheLoad) {
    CalibrationRecord r = interf_record();
    EXPECT_EQ(in_use_bias(r, OperatingPoint{20.0}), r.calibration.bias_uT);   // no term: the load is ignored
    r.interference = interf_term();
    EXPECT_LT((in_use_bias(r, OperatingPoint{20.0}) - (r.calibration.bias_uT + Vec3(12, 0, -6))).norm(), 1e-12);
    EXPECT_EQ(in_use_bias(r, OperatingPoint{0.0}), r.calibration.bias_uT);
    const Vec3 raw(40, 10, 20);
    EXPECT_LT((in_use_apply(r, raw, OperatingPoint{20.0}) - r.calibration.correction * (raw - r.calibration.bias_uT - Vec3(12, 0, -6))).norm(),
              1e-12);
}
