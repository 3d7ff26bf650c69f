#pragma once
// Ground-truth CSV of the emulated platform (the file named by platform.truth_log): one row per call,
//   t_s, roll_deg, pitch_deg, yaw_deg, qw, qx, qy, qz,            platform attitude (platform -> NED)
//   platform_x_uT, platform_y_uT, platform_z_uT,                  true field, platform frame
//   <name>_x_uT, <name>_y_uT, <name>_z_uT  for every sensor        true field h, sensor frame
// The platform-frame field is the same for all sensors (rigid platform, uniform field), so it is
// written once; a sensor's own platform-frame view is mounting·h. Numbers are fixed-point, locale-free.
// A moving platform (a "drive" trajectory) adds, last: north_m, east_m (from the start), speed_mps and
// course_deg (true; = the heading, yaw_deg in [0, 360)).
// The writer formats only: the caller owns the stream (lib/ opens no files).
#include <ostream>
#include <string>

#include "emulation/platform.hpp"

namespace magcal::emu {

class TruthLogWriter {
public:
    explicit TruthLogWriter(const Platform& platform) : platform_(platform) {}
    std::string header() const;            // one line, ending in '\n'
    std::string row(double t_s) const;     // one line, ending in '\n'
    void write_header(std::ostream& out) const { out << header(); }
    void write_row(std::ostream& out, double t_s) const { out << row(t_s); }

private:
    const Platform& platform_;
};

}  // namespace magcal::emu
