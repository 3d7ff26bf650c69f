// The config line lib/heading/mounting_suspect.hpp prints is accepted by the real config reader and gives
// back the same matrix: the line a user pastes into sensors.d/NAME.conf.
#include <gtest/gtest.h>

#include "core/config.hpp"
#include "heading/frames.hpp"
#include "heading/mounting_suspect.hpp"

namespace {

magcald::ConfigLoad parse_with(const std::string& line) {
    const std::string text = "device = \"/dev/i2c-1\"\nchip = \"hmc5843\"\n" + line + "\n";
    return magcald::parse_config("", "magcald.conf", {{"sensors.d/s00.conf", text}});
}

}  // namespace

TEST(MountingLine, EveryRightAngleRotationAndANonRightAngleOneRoundTrip) {
    // Known answers: each of the 24 right-angle rotations, and the paper ring's Ry(30°)·Rx(90°) printed
    // with 9 significant digits, parse without error to the same matrix (1e-8).
    std::vector<magcal::Mat3> ms(magcal::right_angle_rotations().begin(), magcal::right_angle_rotations().end());
    ms.push_back(Eigen::AngleAxisd(30 * M_PI / 180, magcal::Vec3::UnitY()).toRotationMatrix() *
                 magcal::rotation_from_rpy_deg(magcal::Vec3(90, 0, 0)));
    for (const magcal::Mat3& m : ms) {
        const std::string line = magcal::mounting_config_line(m);
        const magcald::ConfigLoad c = parse_with(line);
        ASSERT_TRUE(c.ok()) << line << "\n" << c.summary();
        ASSERT_EQ(c.config.sensors.size(), 1u);
        EXPECT_LT((c.config.sensors[0].mounting - m).cwiseAbs().maxCoeff(), 1e-8) << line;
    }
}
