// validate() and the sensor-name rule (lib/model/validate): the one rule the daemon's import, its store
// and magcalctl share. Known answers: a fitted calibration passes; each broken field fails with its reason.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "model/validate.hpp"

using namespace magcal;

namespace {

// The screw configuration's calibration (paper Table 3 as the fit returns it): symmetric positive definite.
Calibration good() {
    Calibration c;
    c.correction << 1.031, 0.021, -0.024,  //
        0.021, 0.987, -0.008,              //
        -0.024, -0.008, 1.012;
    c.bias_uT = Vec3(4.29, 44.15, -27.86);
    c.field_norm_uT = 55.558;
    c.sigma_uT = 0.39;
    return c;
}

std::string reason(const Status& st) { return st ? "ok" : st.error().code; }

}  // namespace

TEST(Validate, AFittedCalibrationPasses) {
    EXPECT_EQ(reason(validate(good())), "ok");
    EXPECT_EQ(reason(validate_import(good())), "ok");
    EXPECT_EQ(reason(validate(Calibration::identity(50.0))), "ok");
    Calibration no_hm = good();
    no_hm.field_norm_uT = 0;   // import: "use the daemon's Hm"
    EXPECT_EQ(reason(validate_import(no_hm)), "ok");
    // Rounding-level asymmetry (a float32 parameter file: 1e-7 relative) is the same matrix.
    Calibration rounded = good();
    rounded.correction(0, 1) += 1e-7;
    EXPECT_EQ(reason(validate(rounded)), "ok");
}

TEST(Validate, EachBrokenFieldFailsWithItsReason) {
    const double inf = std::numeric_limits<double>::infinity();
    auto with = [](auto change) {
        Calibration c = good();
        change(c);
        return reason(validate(c));
    };
    EXPECT_EQ(with([](Calibration& c) { c.correction(1, 1) = NAN; }), "not_finite");
    EXPECT_EQ(with([&](Calibration& c) { c.bias_uT.z() = inf; }), "not_finite");
    EXPECT_EQ(with([](Calibration& c) { c.sigma_uT = NAN; }), "not_finite");
    EXPECT_EQ(with([&](Calibration& c) { c.field_norm_uT = inf; }), "not_finite");
    // Singular A⁻¹: rank 2 (a zero row and column) and eigenvalue 1e-4 (an axis shrunk below one count).
    EXPECT_EQ(with([](Calibration& c) { c.correction = Vec3(1, 1, 0).asDiagonal(); }), "not_positive_definite");
    EXPECT_EQ(with([](Calibration& c) { c.correction = Vec3(1, 1, 1e-4).asDiagonal(); }), "singular");
    EXPECT_EQ(with([](Calibration& c) { c.correction = Vec3(1, 1, 2e-3).asDiagonal(); }), "ok");   // just inside
    EXPECT_EQ(with([](Calibration& c) { c.correction(2, 2) = -1.0; }), "not_positive_definite");
    EXPECT_EQ(with([](Calibration& c) { c.correction(0, 1) = 0.3; }), "not_symmetric");
    EXPECT_EQ(with([](Calibration& c) { c.correction(0, 1) += 2e-6; }), "not_symmetric");   // 2e-6 of 1.031
    EXPECT_EQ(with([](Calibration& c) { c.correction = 1001.0 * Mat3::Identity(); }), "correction_out_of_range");
    // Bias beyond the chip-independent limit 1e4 µT (HMC58x3 full scale is 810 µT); 1e300 as in a hostile file.
    EXPECT_EQ(with([](Calibration& c) { c.bias_uT.x() = 1e300; }), "bias_out_of_range");
    EXPECT_EQ(with([](Calibration& c) { c.bias_uT.y() = -1.0001e4; }), "bias_out_of_range");
    EXPECT_EQ(with([](Calibration& c) { c.bias_uT.y() = -1e4; }), "ok");
    EXPECT_EQ(with([](Calibration& c) { c.sigma_uT = -0.1; }), "negative_sigma");
    EXPECT_EQ(with([](Calibration& c) { c.field_norm_uT = -1; }), "negative_field_norm");
    // The message names the field.
    Calibration far = good();
    far.bias_uT.x() = 1e300;
    EXPECT_NE(validate(far).error().message.find("bias component (bias_uT)"), std::string::npos) << validate(far).error().message;
}

TEST(Validate, ImportAlsoBoundsTheFieldAndTheNoise) {
    Calibration c = good();
    c.field_norm_uT = 1e308;
    EXPECT_EQ(reason(validate(c)), "ok");   // the store keeps a fit's estimated Hm
    EXPECT_EQ(reason(validate_import(c)), "field_norm_out_of_range");
    EXPECT_NE(validate_import(c).error().message.find("field norm (field_norm_uT) 1e+308 µT is outside 1..200"), std::string::npos);
    c.field_norm_uT = 0.5;
    EXPECT_EQ(reason(validate_import(c)), "field_norm_out_of_range");
    c = good();
    c.sigma_uT = 1e300;
    EXPECT_EQ(reason(validate_import(c)), "sigma_above_field");
    c.bias_uT.x() = 1e300;   // validate()'s reasons come first
    EXPECT_EQ(reason(validate_import(c)), "bias_out_of_range");
}

TEST(SensorName, TheConfigurationsRule) {
    EXPECT_TRUE(valid_sensor_name("s00"));
    EXPECT_TRUE(valid_sensor_name("Port_Aft_2"));
    EXPECT_TRUE(valid_sensor_name(std::string(32, 'a')));
    EXPECT_FALSE(valid_sensor_name(std::string(33, 'a')));
    EXPECT_FALSE(valid_sensor_name(""));
    for (const char* bad : {"s0\nARMING_CHECK,0", "<script>alert(1)</script>", "../../etc/x", "s 0", "s-0", "s.0", "s\xc3\xa9"})
        EXPECT_FALSE(valid_sensor_name(bad)) << bad;
}

TEST(SensorName, EscapedNamesCannotEndALine) {
    EXPECT_EQ(escaped_name("s00"), "s00");
    EXPECT_EQ(escaped_name("x\n$ system('id')\r"), "x\\x0a\\x24\\x20system\\x28\\x27id\\x27\\x29\\x0d");
    EXPECT_EQ(escaped_name("../../etc/x"), "../../etc/x");   // shown as it is; valid_sensor_name refuses it
    EXPECT_EQ(escaped_name("a\\b"), "a\\x5cb");               // a backslash cannot fake an escape
    const std::string shown = escaped_name(std::string(100, 'a'));
    EXPECT_EQ(shown, std::string(64, 'a') + "...");
    for (char c : escaped_name(std::string("\x01\x7f\xff\"#%,= \t", 11)))
        EXPECT_TRUE(c > 0x20 && c < 0x7f && c != '#' && c != '%' && c != ',' && c != '=' && c != '"') << int(c);
}
