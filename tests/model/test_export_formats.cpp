// Export formats (lib/model/export_formats): the numbers mean the same in every convention.
// Each foreign formula is written out here independently, the way that tool applies it.
#include <gtest/gtest.h>

#include <random>

#include "model/export_formats.hpp"
#include "model/validate.hpp"

using namespace magcal;

namespace {

Calibration sample_calibration() {
    Calibration c;
    Mat3 m;
    m << 1.031, 0.021, -0.024,  //
        0.021, 0.987, -0.008,   //
        -0.024, -0.008, 1.012;
    c.correction = m;  // symmetric positive definite, as the fit produces
    c.bias_uT = Vec3(4.29, 44.15, -27.86);
    c.field_norm_uT = 56.7;
    c.sigma_uT = 0.39;
    return c;
}

std::vector<Vec3> raw_samples() {
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 60.0);
    std::vector<Vec3> out;
    for (int i = 0; i < 50; ++i) out.emplace_back(n(rng), n(rng), n(rng));
    return out;
}

void expect_same_calibration(const Calibration& a, const Calibration& b, double tol) {
    EXPECT_LT((a.correction - b.correction).norm(), tol);
    EXPECT_LT((a.bias_uT - b.bias_uT).norm(), tol * 100);
    EXPECT_NEAR(a.field_norm_uT, b.field_norm_uT, tol * 100);
    EXPECT_NEAR(a.sigma_uT, b.sigma_uT, tol);
}

}  // namespace

// Known answer: MATLAB's row-vector C = (D − b)·A equals magcald's h = C(raw − b) for every sample.
TEST(ExportFormats, MatlabRowConventionMeansTheSame) {
    const Calibration c = sample_calibration();
    const MatlabMagcal m = to_matlab_magcal(c);
    for (const Vec3& raw : raw_samples()) {
        const Eigen::RowVector3d d = raw.transpose();
        const Eigen::RowVector3d row = (d - m.b) * m.A;  // MATLAB: C = (D - b) * A
        EXPECT_LT((row.transpose() - c.apply(raw)).norm(), 1e-12);
    }
    // A non-symmetric correction survives too (MATLAB's A is its transpose).
    Calibration skew = c;
    skew.correction(0, 1) += 0.05;
    const MatlabMagcal ms = to_matlab_magcal(skew);
    const Vec3 raw(10, 20, 30);
    EXPECT_LT((((raw.transpose() - ms.b) * ms.A).transpose() - skew.apply(raw)).norm(), 1e-12);
}

// Known answer: ArduPilot's field_mG = M(raw_mG + ofs) is 10× magcald's µT result; b=(10,-20,30) µT
// gives offsets (-100, 200, -300) mG.
TEST(ExportFormats, ArduPilotAddsOffsetsInMilligauss) {
    const Calibration c = sample_calibration();
    const ArduPilotCompass a = to_ardupilot(c);
    Mat3 M;
    M << a.diagonals.x(), a.offdiagonals.x(), a.offdiagonals.y(),  //
        a.offdiagonals.x(), a.diagonals.y(), a.offdiagonals.z(),   //
        a.offdiagonals.y(), a.offdiagonals.z(), a.diagonals.z();
    for (const Vec3& raw : raw_samples()) {
        const Vec3 field_mG = M * (raw * 10.0 + a.offsets_mG);
        EXPECT_LT((field_mG / 10.0 - c.apply(raw)).norm(), 1e-11);
    }
    Calibration simple;
    simple.bias_uT = Vec3(10, -20, 30);
    EXPECT_LT((to_ardupilot(simple).offsets_mG - Vec3(-100, 200, -300)).norm(), 1e-12);
    EXPECT_EQ(to_ardupilot(simple).diagonals, Vec3::Ones());
}

// Known answer: PX4's field_G = S(raw_G − off) is 0.01× magcald's µT result; b=(10,-20,30) µT gives
// CAL_MAG offsets (0.1, -0.2, 0.3) G.
TEST(ExportFormats, Px4SubtractsOffsetsInGauss) {
    const Calibration c = sample_calibration();
    const Px4Mag p = to_px4(c);
    Mat3 S = Mat3::Zero();
    S.diagonal() = p.scale;
    S(0, 1) = S(1, 0) = p.offdiag.x();  // PX4 set_offdiagonal: (0,1), (0,2), (1,2)
    S(0, 2) = S(2, 0) = p.offdiag.y();
    S(1, 2) = S(2, 1) = p.offdiag.z();
    for (const Vec3& raw : raw_samples()) {
        const Vec3 field_G = S * (raw * 0.01 - p.offset_G);
        EXPECT_LT((field_G / 0.01 - c.apply(raw)).norm(), 1e-11);
    }
    Calibration simple;
    simple.bias_uT = Vec3(10, -20, 30);
    EXPECT_LT((to_px4(simple).offset_G - Vec3(0.1, -0.2, 0.3)).norm(), 1e-15);
}

// Known answer: export → import gives back the calibration (10 significant digits) and the sensor
// names, in order, for every format; each text states its convention.
TEST(ExportFormats, TextRoundTripsAndStatesConvention) {
    std::vector<SensorCalibration> cals{{"s00", sample_calibration()}, {"s01", sample_calibration()}};
    cals[1].calibration.bias_uT = Vec3(-1.5, 2.25, 100.0);
    cals[1].calibration.correction(2, 2) = 0.95;
    struct Case {
        ExportFormat f;
        const char* convention;
    };
    for (Case k : {Case{ExportFormat::matlab, "C = (D - b) * A"},
                   Case{ExportFormat::ardupilot, "field_mGauss = M * (raw_mGauss + COMPASS_OFS)"},
                   Case{ExportFormat::px4, "field_gauss = S * (raw_gauss - CAL_MAGn_OFF)"}}) {
        auto text = export_text(k.f, cals);
        ASSERT_TRUE(text.ok()) << text.error().message;
        EXPECT_NE(text->find(k.convention), std::string::npos) << *text;
        auto back = import_text(*text, "x");
        ASSERT_TRUE(back.ok()) << back.error().message << "\n" << *text;
        EXPECT_EQ(back->format, k.f);
        ASSERT_EQ(back->calibrations.size(), 2u);
        for (std::size_t i = 0; i < 2; ++i) {
            EXPECT_EQ(back->calibrations[i].sensor, cals[i].sensor);
            expect_same_calibration(back->calibrations[i].calibration, cals[i].calibration, 1e-9);
        }
    }
}

// Known answer: an unnamed calibration stays unnamed through a parameter file ("sensor=-").
TEST(ExportFormats, UnnamedSurvivesParameterFiles) {
    std::vector<SensorCalibration> one{{"", sample_calibration()}};
    for (ExportFormat f : {ExportFormat::ardupilot, ExportFormat::px4}) {
        auto text = export_text(f, one);
        ASSERT_TRUE(text.ok());
        auto back = import_text(*text, "p");
        ASSERT_TRUE(back.ok()) << back.error().message;
        EXPECT_EQ(back->calibrations[0].sensor, "");
    }
}

// Known answer: ArduPilot has 3 compass slots, PX4 4; a non-symmetric matrix cannot go to either.
TEST(ExportFormats, RefusesWhatTheFormatCannotHold) {
    std::vector<SensorCalibration> four(4, {"s", sample_calibration()});
    auto ap = export_text(ExportFormat::ardupilot, four);
    ASSERT_FALSE(ap.ok());
    EXPECT_EQ(ap.error().code, "too_many_sensors");
    EXPECT_TRUE(export_text(ExportFormat::px4, four).ok());
    std::vector<SensorCalibration> five(5, {"s", sample_calibration()});
    EXPECT_EQ(export_text(ExportFormat::px4, five).error().code, "too_many_sensors");

    std::vector<SensorCalibration> skew{{"s", sample_calibration()}};
    skew[0].calibration.correction(0, 1) += 0.01;
    EXPECT_EQ(export_text(ExportFormat::px4, skew).error().code, "not_symmetric");
    EXPECT_TRUE(export_text(ExportFormat::matlab, skew).ok());
    skew[0].calibration.bias_uT.x() = std::nan("");
    EXPECT_EQ(export_text(ExportFormat::matlab, skew).error().code, "not_finite");
}

// Known answer: a hand-written MATLAB script (multi-line A, column b, other variables) reads back.
TEST(ExportFormats, ImportsHandWrittenMatlab) {
    const char* script =
        "% from magcal\n"
        "D = load('x.csv');  %% not ours\n"
        "A = [1.1, 0, 0\n"
        "     0 0.9 0;\n"
        "     0 0 1];\n"
        "b = [1 ; 2 ; 3];\n"
        "expmfs = 48.5;\n";
    auto r = import_text(script, "m.m");
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->calibrations.size(), 1u);
    const Calibration& c = r->calibrations[0].calibration;
    EXPECT_DOUBLE_EQ(c.correction(0, 0), 1.1);
    EXPECT_DOUBLE_EQ(c.correction(1, 1), 0.9);
    EXPECT_EQ(c.bias_uT, Vec3(1, 2, 3));
    EXPECT_DOUBLE_EQ(c.field_norm_uT, 48.5);
}

// Known answer: broken inputs name the line; a parameter file accepts "NAME,VALUE" and QGC rows.
TEST(ExportFormats, ImportErrorsAndParamVariants) {
    auto bad = import_text("A = [1 2 3; 4 5];\n", "m.m");
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, "bad_import");
    EXPECT_EQ(bad.error().message.rfind("m.m:1:", 0), 0u) << bad.error().message;

    auto nan = import_text("x\nCOMPASS_OFS_X nan\n", "p.parm");
    ASSERT_FALSE(nan.ok());
    EXPECT_EQ(nan.error().message, "p.parm:2: COMPASS_OFS_X has no finite value");

    auto partial = import_text("COMPASS_OFS_X,1\nCOMPASS_OFS_Y,2\n", "p.parm");
    EXPECT_FALSE(partial.ok());

    auto ok = import_text("COMPASS_OFS_X,-100\nCOMPASS_OFS_Y,200\nCOMPASS_OFS_Z,-300\n", "p.parm");
    ASSERT_TRUE(ok.ok()) << ok.error().message;
    EXPECT_LT((ok->calibrations[0].calibration.bias_uT - Vec3(10, -20, 30)).norm(), 1e-12);
    EXPECT_EQ(ok->calibrations[0].calibration.correction, Mat3::Identity());

    auto qgc = import_text("1\t1\tCAL_MAG0_XOFF\t0.1\t9\n1\t1\tCAL_MAG0_YOFF\t0\t9\n1\t1\tCAL_MAG0_ZOFF\t0\t9\n", "q.params");
    ASSERT_TRUE(qgc.ok()) << qgc.error().message;
    EXPECT_NEAR(qgc->calibrations[0].calibration.bias_uT.x(), 10.0, 1e-12);

    EXPECT_FALSE(import_text("", "e").ok());
    EXPECT_FALSE(import_text("\x01\x02garbage ]]]", "g").ok());
}

// A sensor name is written through escaped_name(): whatever it holds, every line of the exported file is
// a comment or one of the format's own statements (known answer: no "system(" line in the .m file, no
// ARMING_CHECK/COMPASS_USE parameter in the .param file), and reading the file back gives the escaped name.
TEST(ExportFormats, ASensorNameCannotAddALine) {
    const std::vector<SensorCalibration> cals{
        {"s00\nsystem('id')\r\n% x", sample_calibration()},
        {"s01\nARMING_CHECK,0\nCOMPASS_USE,0 sensor=z field_norm_uT=1\n#", sample_calibration()}};
    struct Case {
        ExportFormat format;
        std::vector<std::string> allowed;   // line prefixes
    };
    for (const Case& k : {Case{ExportFormat::matlab, {"%", "sensor_", "s00", "s01"}}, Case{ExportFormat::ardupilot, {"#", "COMPASS_"}},
                          Case{ExportFormat::px4, {"#", "param set CAL_MAG"}}}) {
        auto text = export_text(k.format, cals);
        ASSERT_TRUE(text) << text.error().message;
        std::size_t pos = 0;
        while (pos < text->size()) {
            const std::size_t end = text->find('\n', pos);
            const std::string line = text->substr(pos, end - pos);
            pos = end + 1;
            EXPECT_EQ(line.find('\r'), std::string::npos) << line;
            bool ok = false;
            for (const auto& p : k.allowed) ok = ok || line.rfind(p, 0) == 0;
            EXPECT_TRUE(ok) << "format " << int(k.format) << ": " << line;
            if (line.rfind("%", 0) != 0 && line.rfind("#", 0) != 0) {   // a statement: only the format's own
                EXPECT_EQ(line.find("system("), std::string::npos) << line;
                EXPECT_NE(line.rfind("ARMING_CHECK", 0), 0u) << line;
                EXPECT_NE(line.rfind("COMPASS_USE", 0), 0u) << line;
            }
        }
        auto back = import_text(*text);
        ASSERT_TRUE(back) << back.error().message;
        ASSERT_EQ(back->calibrations.size(), 2u);
        EXPECT_EQ(back->calibrations[0].sensor, escaped_name(cals[0].sensor));
        EXPECT_EQ(back->calibrations[1].sensor, escaped_name(cals[1].sensor));
        EXPECT_NEAR(back->calibrations[1].calibration.field_norm_uT, 56.7, 1e-9);   // not the forged field_norm_uT=1
    }
}

// ArduPilot's export with an interference term. Known answer: identity correction, k = (0.6, 0, −0.3) µT/A on
// slot 1 and none on slot 2, k = (0, 0.2, 0) on slot 3: COMPASS_MOTCT 2 once, COMPASS_MOT_X −6,
// COMPASS_MOT_Z 3 (mGauss per A: −10·k), no COMPASS_MOT2_*, COMPASS_MOT3_Y −2; importing the text back
// still reads three calibrations (the MOT lines are not offsets).
TEST(ExportFormats, ArduPilotWritesTheInterferenceAsCompassMot) {
    std::vector<magcal::SensorCalibration> cals(3);
    for (std::size_t i = 0; i < 3; ++i) {
        cals[i].sensor = "s0" + std::to_string(i);
        cals[i].calibration.field_norm_uT = 50;
    }
    cals[0].interference_uT_per_A = magcal::Vec3(0.6, 0, -0.3);
    cals[2].interference_uT_per_A = magcal::Vec3(0, 0.2, 0);
    auto text = magcal::export_text(magcal::ExportFormat::ardupilot, cals);
    ASSERT_TRUE(text);
    auto count = [&](const std::string& what) {
        std::size_t n = 0;
        for (std::size_t p = text->find(what); p != std::string::npos; p = text->find(what, p + 1)) ++n;
        return n;
    };
    EXPECT_EQ(count("COMPASS_MOTCT 2\n"), 1u) << *text;
    EXPECT_EQ(count("COMPASS_MOT_X -6\n"), 1u) << *text;
    EXPECT_EQ(count("COMPASS_MOT_Z 3\n"), 1u) << *text;
    EXPECT_EQ(count("COMPASS_MOT2_"), 0u) << *text;
    EXPECT_EQ(count("COMPASS_MOT3_Y -2\n"), 1u) << *text;
    auto back = magcal::import_text(*text);
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->calibrations.size(), 3u);
}
