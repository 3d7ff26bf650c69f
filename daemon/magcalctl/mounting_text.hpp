#pragma once
// Sensor1.MountingSuspect as the line to put in the sensor's file in sensors.d (the format
// lib/heading/mounting_suspect.hpp prints and daemon/core/config.cpp reads). No CLI11 here: a small TU.
#include <string>
#include <vector>

namespace magcald::ctl {

// "mounting = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]" for 9 finite row-major entries; "" for none (empty: the
// configured mounting is right or nothing was named), or anything else an older/other daemon sends.
std::string mounting_suspect_line(const std::vector<double>& row_major);

// The advice `magcalctl status` and `magcalctl calibrate` print under a sensor with a suspect.
std::string mounting_suspect_advice(const std::string& sensor, const std::string& line);

}  // namespace magcald::ctl
