// Ground-truth CSV rows (see truth_log.hpp).
#include "emulation/truth_log.hpp"

#include <charconv>
#include <cmath>

namespace magcal::emu {
namespace {

void append(std::string& line, double v, int decimals) {
    if (std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;   // no "-0.0000" from rounding noise
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
    line.push_back(',');
    line.append(buf, res.ptr);
}

void append3(std::string& line, const Vec3& v, int decimals) {
    for (int i = 0; i < 3; ++i) append(line, v[i], decimals);
}

}  // namespace

std::string TruthLogWriter::header() const {
    std::string h = "t_s,roll_deg,pitch_deg,yaw_deg,qw,qx,qy,qz,platform_x_uT,platform_y_uT,platform_z_uT";
    for (std::size_t i = 0; i < platform_.sensor_count(); ++i) {
        const std::string& n = platform_.sensor(i).name;
        h += "," + n + "_x_uT," + n + "_y_uT," + n + "_z_uT";
    }
    if (platform_.moves()) h += ",north_m,east_m,speed_mps,course_deg";
    return h + "\n";
}

std::string TruthLogWriter::row(double t_s) const {
    std::string line;
    line.reserve(64 + 40 * platform_.sensor_count());
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, t_s, std::chars_format::fixed, 4);
    line.append(buf, res.ptr);
    const Quat q = platform_.attitude(t_s);
    append3(line, quat_to_rpy_deg(q), 4);
    for (double c : {q.w(), q.x(), q.y(), q.z()}) append(line, c, 9);
    const Vec3 platform_field = platform_.true_field_platform_uT(t_s);
    append3(line, platform_field, 5);
    for (std::size_t i = 0; i < platform_.sensor_count(); ++i)
        append3(line, platform_.sensor(i).mounting.transpose() * platform_field, 5);
    if (platform_.moves()) {
        const Motion m = platform_.motion(t_s);
        append(line, m.north_m, 3);
        append(line, m.east_m, 3);
        append(line, m.speed_mps, 3);
        append(line, m.course_deg, 4);
    }
    line.push_back('\n');
    return line;
}

}  // namespace magcal::emu
