#include "calibration_json.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include "common/json_scan.hpp"
#include "core/limits.hpp"
#include "model/validate.hpp"

namespace magcald {
namespace {

using nlohmann::json;
using magcal::Error;
using magcal::Result;

constexpr std::string_view kConvention =
    "h = correction * (raw - bias_uT); column vectors; uT; correction = A^-1, row-major";

Error json_error(std::string_view source, const std::string& what) {
    return Error{"bad_json", std::string(source) + ": " + what};
}

bool read_vec3(const json& j, magcal::Vec3& v) {
    if (!j.is_array() || j.size() != 3) return false;
    for (std::size_t i = 0; i < 3; ++i) {
        if (!j[i].is_number()) return false;
        v[Eigen::Index(i)] = j[i].get<double>();
    }
    return true;
}

bool read_mat3(const json& j, magcal::Mat3& m) {
    if (!j.is_array()) return false;
    if (j.size() == 9) {  // flat row-major, as the D-Bus Correction property (ad, 9)
        for (std::size_t i = 0; i < 9; ++i) {
            if (!j[i].is_number()) return false;
            m(Eigen::Index(i / 3), Eigen::Index(i % 3)) = j[i].get<double>();
        }
        return true;
    }
    if (j.size() != 3) return false;
    for (std::size_t r = 0; r < 3; ++r) {
        magcal::Vec3 row;
        if (!read_vec3(j[r], row)) return false;
        m.row(Eigen::Index(r)) = row.transpose();
    }
    return true;
}

Result<magcal::SensorCalibration> one_from_json(const json& j, std::string_view source, std::size_t index) {
    const std::string where = "calibration " + std::to_string(index + 1);
    if (!j.is_object()) return json_error(source, where + " is not an object");
    magcal::SensorCalibration out;
    for (const char* key : {"sensor", "name"})
        if (j.contains(key) && j[key].is_string()) {
            out.sensor = j[key].get<std::string>();
            break;
        }
    if (!j.contains("bias_uT") || !read_vec3(j["bias_uT"], out.calibration.bias_uT))
        return json_error(source, where + ": \"bias_uT\" must be an array of 3 numbers");
    if (!j.contains("correction") || !read_mat3(j["correction"], out.calibration.correction))
        return json_error(source, where + ": \"correction\" must be a 3x3 array of numbers (row-major)");
    for (auto [key, dst] : {std::pair{"field_norm_uT", &out.calibration.field_norm_uT},
                            std::pair{"sigma_uT", &out.calibration.sigma_uT}}) {
        if (!j.contains(key)) continue;
        if (!j[key].is_number()) return json_error(source, where + ": \"" + key + "\" must be a number");
        *dst = j[key].get<double>();
    }
    return out;
}

}  // namespace

std::string calibrations_to_json(const std::vector<magcal::SensorCalibration>& calibrations) {
    nlohmann::ordered_json doc;
    doc["format"] = "magcald-calibration";
    doc["version"] = 1;
    doc["convention"] = kConvention;
    doc["calibrations"] = nlohmann::ordered_json::array();
    for (const auto& s : calibrations) {
        nlohmann::ordered_json c;
        c["sensor"] = s.sensor;
        const auto& b = s.calibration.bias_uT;
        c["bias_uT"] = {b.x(), b.y(), b.z()};
        c["correction"] = nlohmann::ordered_json::array();
        for (int r = 0; r < 3; ++r)
            c["correction"].push_back({s.calibration.correction(r, 0), s.calibration.correction(r, 1), s.calibration.correction(r, 2)});
        c["field_norm_uT"] = s.calibration.field_norm_uT;
        c["sigma_uT"] = s.calibration.sigma_uT;
        doc["calibrations"].push_back(std::move(c));
    }
    return doc.dump(2);
}

Result<std::vector<magcal::SensorCalibration>> calibrations_from_json(std::string_view text, std::string_view source) {
    // Bounded before nlohmann builds anything (common/json_scan.hpp), with the line each calibration starts on.
    const magcal::JsonScan shape =
        magcal::scan_json(text, {limits::kCalibrationJsonDepth, limits::kCalibrationJsonValues}, "calibrations");
    if (!shape.error.empty())
        return Error{"bad_json", std::string(source) + ":" + std::to_string(shape.error_line) + ": " + shape.error};
    json doc;
    try {
        doc = json::parse(text.begin(), text.end());
    } catch (const json::parse_error& e) {
        // "FILE:LINE: what", the line found from nlohmann's byte offset of the error.
        const std::size_t upto = std::min<std::size_t>(e.byte, text.size());
        const long line = 1 + std::count(text.begin(), text.begin() + long(upto > 0 ? upto - 1 : 0), '\n');
        return Error{"bad_json", std::string(source) + ":" + std::to_string(line) + ": not valid JSON"};
    } catch (const json::exception&) {  // the scan refuses what else nlohmann throws for; never a raw message
        return Error{"bad_json", std::string(source) + ":1: not a JSON text magcalctl can read"};
    }
    const json* list = &doc;
    if (doc.is_object() && doc.contains("calibrations")) list = &doc["calibrations"];
    std::vector<magcal::SensorCalibration> out;
    const std::vector<int>& lines = shape.element_lines;
    auto read_one = [&](const json& j, std::size_t i) -> magcal::Status {
        const int line = i < lines.size() ? lines[i] : 1;
        auto c = one_from_json(j, std::string(source) + ":" + std::to_string(line), i);
        if (!c) return c.error();
        c->source_line = line;
        out.push_back(std::move(c.value()));
        return {};
    };
    if (list->is_array()) {
        for (std::size_t i = 0; i < list->size(); ++i)
            if (auto st = read_one((*list)[i], i); !st) return st.error();
    } else if (auto st = read_one(*list, 0); !st) {
        return st.error();
    }
    if (out.empty()) return json_error(std::string(source) + ":1", "no calibration in the file");
    return out;
}

Result<std::vector<magcal::SensorCalibration>> read_calibrations(std::string_view text, std::string_view source) {
    const std::size_t first = text.find_first_not_of(" \t\r\n");
    if (first != std::string_view::npos && (text[first] == '{' || text[first] == '['))
        return calibrations_from_json(text, source);
    auto imported = magcal::import_text(text, source);
    if (!imported) return imported.error();
    return std::move(imported->calibrations);
}

namespace {

std::string where_in(std::string_view source, const magcal::SensorCalibration& s) {
    return std::string(source) + ":" + std::to_string(std::max(1, s.source_line)) + ": ";
}

}  // namespace

magcal::Status check_sensor_names(const std::vector<magcal::SensorCalibration>& calibrations, std::string_view source) {
    for (std::size_t i = 0; i < calibrations.size(); ++i) {
        const magcal::SensorCalibration& s = calibrations[i];
        if (!s.sensor.empty() && !magcal::valid_sensor_name(s.sensor))
            return magcal::Status::fail("bad_name", where_in(source, s) + "calibration " + std::to_string(i + 1) + ": the sensor name \"" +
                                                        magcal::escaped_name(s.sensor) + "\" is not a sensor name (letters, digits and _, at most " +
                                                        std::to_string(magcal::kSensorNameBytes) + " bytes; the configuration's rule)");
    }
    return {};
}

magcal::Status check_calibrations(const std::vector<magcal::SensorCalibration>& calibrations, std::string_view source) {
    if (magcal::Status st = check_sensor_names(calibrations, source); !st) return st;
    for (std::size_t i = 0; i < calibrations.size(); ++i) {
        const magcal::SensorCalibration& s = calibrations[i];
        if (magcal::Status st = magcal::validate_import(s.calibration); !st)
            return magcal::Status::fail(st.error().code, where_in(source, s) + "calibration " + std::to_string(i + 1) +
                                                             (s.sensor.empty() ? "" : " (sensor " + s.sensor + ")") + ": " + st.error().message);
    }
    return {};
}

Result<std::vector<magcal::SensorCalibration>> read_calibration_file(const std::string& path) {
    auto text = read_text_file(path, limits::kCalibrationFileBytes);
    if (!text) return text.error();
    return read_calibrations(*text, path);
}

Result<std::string> read_text_file(const std::string& path, std::size_t max_bytes, std::size_t max_line_bytes) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return Error{"unreadable", path + ": " + std::strerror(errno)};
    // In chunks, whatever the file claims to be: pipes, devices and growing files get the same bounds.
    std::string text;
    char chunk[65536];
    std::size_t line_start = 0, line = 1;
    while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
        const std::size_t from = text.size();
        text.append(chunk, std::size_t(in.gcount()));
        if (max_line_bytes > 0) {
            for (std::size_t i = from; i < text.size(); ++i)
                if (text[i] == '\n') line_start = i + 1, ++line;
            if (text.size() - line_start > max_line_bytes)
                return Error{"unreadable", path + ":" + std::to_string(line) + ": the line is longer than " +
                                               std::to_string(max_line_bytes) + " bytes; not a text file of samples"};
        }
        if (text.size() > max_bytes)
            return Error{"unreadable", path + ": larger than " + std::to_string(max_bytes) + " bytes; not read"};
    }
    if (in.bad()) return Error{"unreadable", path + ": read error"};
    return text;
}

}  // namespace magcald
