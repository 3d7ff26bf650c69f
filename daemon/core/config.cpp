// Config parsing and validation: toml++ (exceptions, Debian's compiled library) -> plain structs.
// Strict: unknown keys, wrong types and out-of-range values are errors naming file, line and key.
#include "config.hpp"

#include "limits.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "geo/model_locator.hpp"
#include "heading/frames.hpp"
#include "io/chips.hpp"
#include "io/iio_values.hpp"
#include "toml_reader.hpp"

namespace magcald {
namespace {

// The sensor-name rule, shared with the store and magcalctl (lib/model/validate.hpp).
bool valid_name(const std::string& s) { return magcal::valid_sensor_name(s); }

// A 3-element numeric array.
std::optional<std::vector<double>> numbers(TableReader& r, const toml::node& n, std::string_view key, std::size_t count) {
    const toml::array* a = n.as_array();
    std::string expected = fmt::format("an array of {} numbers", count);
    if (!a || a->size() != count) {
        r.error(key, fmt::format("expected {} (got {})", expected, a ? fmt::format("{} elements", a->size()) : type_name(n)),
                static_cast<int>(n.source().begin.line));
        return std::nullopt;
    }
    std::vector<double> out;
    for (const toml::node& el : *a) {
        auto d = el.is_number() ? el.value<double>() : std::nullopt;
        if (!d || !std::isfinite(*d)) {
            r.error(key, fmt::format("expected {} (got {})", expected, d ? fmt_number(*d) : type_name(el)),
                    static_cast<int>(el.source().begin.line));
            return std::nullopt;
        }
        out.push_back(*d);
    }
    return out;
}

std::optional<magcal::Mat3> read_mounting(TableReader& r) {
    const bool has_m = r.has("mounting"), has_rpy = r.has("mounting_rpy_deg");
    if (has_m && has_rpy) {
        r.get("mounting_rpy_deg");
        r.error("mounting_rpy_deg", "give either mounting or mounting_rpy_deg, not both");
    }
    if (has_m) {
        const toml::node* n = r.get("mounting");
        const toml::array* rows = n->as_array();
        if (!rows || rows->size() != 3) {
            r.error("mounting", fmt::format("expected a 3x3 rotation matrix [[..],[..],[..]] (got {})",
                                            rows ? fmt::format("{} rows", rows->size()) : type_name(*n)));
            return std::nullopt;
        }
        magcal::Mat3 m;
        for (int i = 0; i < 3; ++i) {
            auto row = numbers(r, (*rows)[static_cast<std::size_t>(i)], "mounting", 3);
            if (!row) return std::nullopt;
            for (int j = 0; j < 3; ++j) m(i, j) = (*row)[static_cast<std::size_t>(j)];
        }
        const double orth = (m * m.transpose() - magcal::Mat3::Identity()).cwiseAbs().maxCoeff();
        if (orth > 1e-3 || m.determinant() < 0) {
            r.error("mounting", fmt::format("expected a rotation matrix (orthonormal rows, determinant +1; got |M·Mᵀ − I| = {:.3g}, det = {:.3g})",
                                            orth, m.determinant()));
            return std::nullopt;
        }
        return m;
    }
    if (has_rpy) {
        const toml::node* n = r.get("mounting_rpy_deg");
        auto v = numbers(r, *n, "mounting_rpy_deg", 3);
        if (!v) return std::nullopt;
        magcal::Mat3 m = magcal::rotation_from_rpy_deg(magcal::Vec3((*v)[0], (*v)[1], (*v)[2]));   // ZYX, frames.hpp
        return m;
    }
    return magcal::Mat3::Identity();
}

std::string rates_text(const std::vector<double>& rates) {
    std::string out;
    for (std::size_t i = 0; i < rates.size(); ++i) out += (i ? ", " : "") + fmt_number(rates[i]);
    return out;
}

void parse_global_table(const toml::table& root, const std::string& file, Config& cfg, std::vector<ConfigMessage>& errors) {
    TableReader top(root, file, "", 1, errors);
    if (const toml::table* t = top.subtable("location")) {
        TableReader r(*t, file, "location", static_cast<int>(t->source().begin.line), errors);
        r.require("lat", "a latitude in degrees from -90 to 90");
        r.require("lon", "a longitude in degrees from -180 to 180");
        LocationConfig loc;
        auto lat = r.number("lat", -90, 90);
        auto lon = r.number("lon", -180, 180);
        auto alt = r.number("alt_m", -1000, 1e6, "a height in metres from -1000 to 1000000");
        if (lat) loc.lat_deg = *lat;
        if (lon) loc.lon_deg = *lon;
        if (alt) loc.alt_m = *alt;
        if (lat && lon) cfg.location = loc;
        r.reject_unknown({"lat", "lon", "alt_m"});
    }
    if (const toml::table* t = top.subtable("field")) {
        TableReader r(*t, file, "field", static_cast<int>(t->source().begin.line), errors);
        r.require("norm_uT", "the local field magnitude in µT, from 1 to 200");
        if (auto v = r.number("norm_uT", 1, 200, "the local field magnitude in µT, from 1 to 200")) cfg.field_norm_uT = *v;
        r.reject_unknown({"norm_uT"});
    }
    if (const toml::table* t = top.subtable("magnetic_model")) {
        TableReader r(*t, file, "magnetic_model", static_cast<int>(t->source().begin.line), errors);
        if (auto v = r.string("name", "a model name such as \"wmm2025\" or \"igrf14\"")) {
            bool ok = !v->empty() && v->size() < 64 &&
                      std::all_of(v->begin(), v->end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_'; });
            if (ok) cfg.magnetic_model.name = *v;
            else r.error("name", fmt::format("expected a model name of letters, digits, - or _ such as \"wmm2025\" (got \"{}\")", *v));
        }
        if (auto v = r.string("path", "a directory path")) {
            if (v->empty() || (*v)[0] != '/') r.error("path", fmt::format("expected an absolute directory path (got \"{}\")", *v));
            else cfg.magnetic_model.path = *v;
        }
        r.reject_unknown({"name", "path"});
    }
    if (const toml::table* t = top.subtable("dbus")) {
        TableReader r(*t, file, "dbus", static_cast<int>(t->source().begin.line), errors);
        if (auto v = r.string("bus", "\"system\", \"session\" or a D-Bus address such as \"unix:path=/run/bus\"")) {
            if (*v == "system" || *v == "session" || (v->find(':') != std::string::npos && v->find('=') != std::string::npos))
                cfg.dbus.bus = *v;
            else
                r.error("bus", fmt::format("expected \"system\", \"session\" or a D-Bus address such as \"unix:path=/run/bus\" (got \"{}\")", *v));
        }
        r.reject_unknown({"bus"});
    }
    if (const toml::table* t = top.subtable("daemon")) {
        TableReader r(*t, file, "daemon", static_cast<int>(t->source().begin.line), errors);
        if (auto v = r.string("state_dir", "an absolute directory path")) {
            if (v->empty() || (*v)[0] != '/') r.error("state_dir", fmt::format("expected an absolute directory path (got \"{}\")", *v));
            else {
                cfg.daemon.state_dir = *v;
                cfg.daemon.state_dir_set = true;
            }
        }
        if (auto v = r.one_of("log_level", {"trace", "debug", "info", "warn", "error", "critical", "off"})) cfg.daemon.log_level = *v;
        if (auto v = r.string("control_group", "a group name")) {
            bool ok = !v->empty() && v->size() <= 32 &&
                      std::all_of(v->begin(), v->end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'; });
            if (ok) cfg.daemon.control_group = *v;
            else r.error("control_group", fmt::format("expected a group name (letters, digits, _ - .; got \"{}\")", *v));
        }
        r.reject_unknown({"state_dir", "log_level", "control_group"});
    }
    if (const toml::table* t = top.subtable("calibration")) {
        TableReader r(*t, file, "calibration", static_cast<int>(t->source().begin.line), errors);
        CalibrationConfig& c = cfg.calibration;
        if (auto v = r.boolean("auto_accept")) c.auto_accept = *v;
        if (auto v = r.number("timeout_s", limits::kCalibrationTimeoutMinS, limits::kCalibrationTimeoutMaxS, "seconds from 1 to 86400"))
            c.timeout_s = *v;
        if (auto v = r.integer("min_samples", 20, 1000000)) c.min_samples = static_cast<int>(*v);
        if (auto v = r.number("min_coverage", 0, 1, "a fraction from 0 to 1")) c.min_coverage = *v;
        if (auto v = r.number("min_spacing_deg", 0, 45, "degrees from 0 to 45")) c.min_spacing_deg = *v;
        if (auto v = r.integer("max_samples", 20, 1000000)) c.max_samples = static_cast<int>(*v);
        if (auto v = r.number("outlier_sigma", 0, 100, "a multiple of σ̂ from 0 (no outlier refit) to 100")) c.outlier_sigma = *v;
        if (auto v = r.integer("history", 0, 100)) c.history = static_cast<int>(*v);
        if (auto v = r.boolean("apply_alignment")) c.apply_alignment = *v;
        if (auto v = r.one_of("learn", {"off", "suggest", "apply"})) c.learn = *v;
        if (c.max_samples < c.min_samples)
            r.error(r.has("max_samples") ? "max_samples" : "min_samples",
                    fmt::format("expected max_samples >= min_samples (got max_samples = {}, min_samples = {})", c.max_samples, c.min_samples));
        r.reject_unknown({"auto_accept", "timeout_s", "min_samples", "min_coverage", "min_spacing_deg", "max_samples",
                          "outlier_sigma", "history", "apply_alignment", "learn"});
    }
    if (const toml::table* t = top.subtable("acquisition")) {
        TableReader r(*t, file, "acquisition", static_cast<int>(t->source().begin.line), errors);
        AcquisitionConfig& a = cfg.acquisition;
        if (auto v = r.integer("fault_after_errors", 1, 1000)) a.fault_after_errors = static_cast<int>(*v);
        if (auto v = r.number("retry_initial_s", 0.01, 60, "seconds from 0.01 to 60")) a.retry_initial_s = *v;
        if (auto v = r.number("retry_max_s", 0.01, 600, "seconds from 0.01 to 600")) a.retry_max_s = *v;
        if (auto v = r.integer("stuck_after_samples", 0, 1000000)) a.stuck_after_samples = static_cast<int>(*v);
        if (auto v = r.integer("realtime_priority", 0, 99)) a.realtime_priority = static_cast<int>(*v);
        if (a.retry_max_s < a.retry_initial_s)
            r.error("retry_max_s", fmt::format("expected retry_max_s >= retry_initial_s (got {} < {})", a.retry_max_s, a.retry_initial_s));
        r.reject_unknown({"fault_after_errors", "retry_initial_s", "retry_max_s", "stuck_after_samples", "realtime_priority"});
    }
    top.reject_unknown({"location", "field", "magnetic_model", "dbus", "daemon", "calibration", "acquisition"});
}

// A chip setting with a fixed set of values (gain index, range, oversampling). A chip without that
// setting rejects the key and names the one it has instead (`instead`, may be empty).
void read_chip_choice(TableReader& r, const magcal::io::ChipInfo& chip, std::string_view key, const std::vector<int>& values,
                      int& out, std::string_view instead) {
    const toml::node* n = r.get(key);
    if (!n) return;
    if (values.empty()) {
        std::string hint = instead.empty() ? std::string() : fmt::format("; it has {}", instead);
        r.error(key, fmt::format("the {} has no {} setting{}", chip.name, key, hint));
        return;
    }
    const bool contiguous = values.back() - values.front() + 1 == static_cast<int>(values.size());
    if (contiguous) {   // an index such as the HMC58xx gain GN 0..7
        if (auto v = r.integer(key, values.front(), values.back())) out = static_cast<int>(*v);
        return;
    }
    std::string list;
    for (std::size_t i = 0; i < values.size(); ++i) list += (i ? (i + 1 == values.size() ? " or " : ", ") : "") + std::to_string(values[i]);
    auto v = n->value_exact<std::int64_t>();
    if (v && std::find(values.begin(), values.end(), *v) != values.end()) {
        out = static_cast<int>(*v);
        return;
    }
    r.error(key, fmt::format("expected {} for the {} (got {})", list, chip.name, v ? std::to_string(*v) : type_name(*n)));
}

// backend = "iio": the kernel's driver owns the chip; the sensor is its sysfs directory. The I2C
// keys describe a chip the daemon does not drive and are refused.
std::optional<SensorConfig> parse_iio_sensor(TableReader& r, SensorConfig s, std::vector<ConfigMessage>& errors, std::size_t before) {
    r.require("iio_device", "the IIO device directory, such as \"/sys/bus/iio/devices/iio:device0\"");
    if (auto v = r.string("iio_device", "the IIO device directory, such as \"/sys/bus/iio/devices/iio:device0\"")) {
        if (v->empty() || (*v)[0] != '/' || v->find("..") != std::string::npos)
            r.error("iio_device", fmt::format("expected an absolute directory path such as \"/sys/bus/iio/devices/iio:device0\" (got \"{}\")", *v));
        else s.iio_device = *v;
    }
    for (std::string_view key : {"device", "mux", "chip", "address", "gain", "range_gauss", "oversampling"})
        if (r.has(key)) {
            r.get(key);
            r.error(key, "not used with backend = \"iio\" (the kernel's driver configures the chip); remove it or use backend = \"i2c\"");
        }
    s.device = s.iio_device;   // the sensor's place, as the bus is for an I2C chip
    s.chip = "iio";
    s.address = 0;
    s.gain = 0;
    s.range_gauss = 0;
    s.oversampling = 0;
    s.rate_hz = 10.0;
    if (auto v = r.number("rate_hz", 0.1, 1000, "a rate in Hz from 0.1 to 1000")) s.rate_hz = *v;
    // The physical range of any magnetometer's resolution (lib/io/iio_values.hpp says why).
    if (auto v = r.number("iio_scale", magcal::io::kMinMicroteslaPerCount, magcal::io::kMaxMicroteslaPerCount,
                          "µT per count from 0.0001 to 1000 (the HMC5843 at its default gain: 0.07692)"))
        s.iio_scale = *v;
    if (auto m = read_mounting(r)) s.mounting = *m;
    if (auto v = r.boolean("enabled")) s.enabled = *v;
    if (auto v = r.boolean("always_on")) s.always_on = *v;
    r.reject_unknown({"name", "backend", "iio_device", "iio_scale", "device", "mux", "chip", "address", "gain", "range_gauss",
                      "oversampling", "rate_hz", "mounting", "mounting_rpy_deg", "enabled", "always_on"});
    if (errors.size() != before) return std::nullopt;
    return s;
}

std::optional<SensorConfig> parse_sensor_table(const toml::table& root, const std::string& file, std::vector<ConfigMessage>& errors) {
    const std::size_t before = errors.size();
    TableReader r(root, file, "", 1, errors);
    SensorConfig s;
    s.source = file;
    // Default name: the file's stem ("sensors.d/s03.conf" -> "s03").
    std::string stem = std::filesystem::path(file).stem().string();
    if (auto v = r.string("name", "a sensor name of letters, digits and _ (at most 32)")) {
        if (valid_name(*v)) s.name = *v;
        else r.error("name", fmt::format("expected a sensor name of letters, digits and _ (at most 32; got \"{}\")", *v));
    } else if (!r.has("name")) {
        if (valid_name(stem)) s.name = stem;
        else r.error("name", fmt::format("missing, and the file name \"{}\" is not a valid sensor name; expected name = \"s00\"", stem), 0);
    }
    if (auto v = r.one_of("backend", {"i2c", "iio"})) s.backend = *v == "iio" ? SensorBackend::iio : SensorBackend::i2c;
    if (s.backend == SensorBackend::iio) return parse_iio_sensor(r, std::move(s), errors, before);
    for (std::string_view key : {"iio_device", "iio_scale"})
        if (r.has(key)) {
            r.get(key);
            r.error(key, "only with backend = \"iio\" (this sensor is read over I2C: backend = \"i2c\", the default)");
        }
    r.require("device", "the root bus device path, such as \"/dev/i2c-1\"");
    if (auto v = r.string("device", "the root bus device path, such as \"/dev/i2c-1\"")) {
        if (v->empty() || (*v)[0] != '/') r.error("device", fmt::format("expected an absolute device path such as \"/dev/i2c-1\" (got \"{}\")", *v));
        else s.device = *v;
    }
    if (r.has("mux")) {
        const toml::node* n = r.get("mux");
        if (!n->is_table()) {
            r.error("mux", fmt::format("expected a table {{ address = 0x70, channel = 0 }} (got {})", type_name(*n)));
        } else {
            TableReader m(*n->as_table(), file, "mux", static_cast<int>(n->source().begin.line), errors);
            m.require("address", "the TCA9548A address, 0x70 to 0x77");
            m.require("channel", "the mux channel, 0 to 7");
            auto addr = m.integer("address", 0x70, 0x77, true);
            auto ch = m.integer("channel", 0, 7);
            if (addr && ch) s.mux = MuxConfig{static_cast<std::uint8_t>(*addr), static_cast<int>(*ch)};
            m.reject_unknown({"address", "channel"});
        }
    }
    std::vector<std::string> names;
    for (std::string_view n : magcal::io::chip_names()) names.emplace_back(n);
    if (auto v = r.one_of("chip", names)) s.chip = *v;
    const magcal::io::ChipInfo& chip = *magcal::io::find_chip(s.chip);   // one_of() kept only table names
    s.address = chip.default_address;
    if (auto v = r.integer("address", 0x03, 0x77, true)) s.address = static_cast<std::uint8_t>(*v);
    s.gain = chip.default_gain;
    s.range_gauss = chip.default_range_gauss;
    s.oversampling = chip.default_oversampling;
    read_chip_choice(r, chip, "gain", chip.gains, s.gain, "range_gauss");
    read_chip_choice(r, chip, "range_gauss", chip.ranges_gauss, s.range_gauss, "gain");
    read_chip_choice(r, chip, "oversampling", chip.oversampling, s.oversampling, "");
    s.rate_hz = chip.default_rate_hz;   // the chip's power-on rate
    if (const toml::node* n = r.get("rate_hz")) {
        const auto& rates = chip.rates_hz;
        auto v = n->is_number() ? n->value<double>() : std::nullopt;
        bool ok = v && std::any_of(rates.begin(), rates.end(), [&](double x) { return std::abs(x - *v) < 1e-9; });
        if (ok) s.rate_hz = *v;
        else r.error("rate_hz", fmt::format("expected one of {} (got {})", rates_text(rates), v ? fmt_number(*v) : type_name(*n)));
    }
    if (auto m = read_mounting(r)) s.mounting = *m;
    if (auto v = r.boolean("enabled")) s.enabled = *v;
    if (auto v = r.boolean("always_on")) s.always_on = *v;
    r.reject_unknown({"name", "backend", "device", "mux", "chip", "address", "gain", "range_gauss", "oversampling", "rate_hz",
                      "mounting", "mounting_rpy_deg", "enabled", "always_on"});
    if (errors.size() != before) return std::nullopt;
    return s;
}

// Lines of a sensor's keys for cross-file messages, recovered from the parsed table.
struct SensorLines {
    int name = 0, device = 0, address = 0;
};

// Two spellings of one I2C bus would make two workers drive one adapter and each sensor read whatever
// chip the other selected. Same bus: the same path once normalised (bus_path_key), or, where both nodes
// exist, the same character device (st_rdev).
bool same_bus(const std::string& a, const std::string& b) {
    if (bus_path_key(a) == bus_path_key(b)) return true;
    struct stat sa {}, sb {};
    return ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 && S_ISCHR(sa.st_mode) && S_ISCHR(sb.st_mode) &&
           sa.st_rdev == sb.st_rdev;
}

void check_bus_aliases(const std::vector<SensorConfig>& sensors, const std::map<std::string, SensorLines>& lines,
                       std::vector<ConfigMessage>& errors) {
    auto line_of = [&](const SensorConfig& s) {
        auto it = lines.find(s.source);
        return it == lines.end() ? 0 : it->second.device;
    };
    std::vector<const SensorConfig*> firsts;   // the first sensor of every distinct spelling
    for (const SensorConfig& s : sensors) {
        if (s.backend != SensorBackend::i2c) continue;
        bool seen = false;
        for (const SensorConfig* f : firsts) {
            if (f->device == s.device) { seen = true; break; }
            if (same_bus(f->device, s.device)) {
                errors.push_back({s.source, line_of(s), "device",
                                  fmt::format("\"{}\" is the same bus as \"{}\" of {} ({}:{}); expected one spelling per bus "
                                              "(write \"{}\" in both)",
                                              s.device, f->device, f->name, f->source, line_of(*f), bus_path_key(f->device))});
                seen = true;
                break;
            }
        }
        if (!seen) firsts.push_back(&s);
    }
}

void check_cross_sensor(std::vector<SensorConfig>& sensors, const std::map<std::string, SensorLines>& lines,
                        std::vector<ConfigMessage>& errors) {
    check_bus_aliases(sensors, lines, errors);
    std::map<std::string, const SensorConfig*> by_name;
    std::map<std::string, const SensorConfig*> by_location;
    auto line_of = [&](const SensorConfig& s, int SensorLines::*m) {
        auto it = lines.find(s.source);
        return it == lines.end() ? 0 : it->second.*m;
    };
    for (const SensorConfig& s : sensors) {
        if (auto [it, fresh] = by_name.emplace(s.name, &s); !fresh)
            errors.push_back({s.source, line_of(s, &SensorLines::name), "name",
                              fmt::format("\"{}\" is already the name of the sensor in {}; expected a unique name", s.name, it->second->source)});
        if (auto [it, fresh] = by_location.emplace(s.location(), &s); !fresh)
            errors.push_back({s.source, line_of(s, &SensorLines::address), "address",
                              fmt::format("{} is already used by {} ({}); expected each sensor at its own bus/mux/channel/address",
                                          s.location(), it->second->name, it->second->source)});
    }
    // A chip directly on the root bus answers whenever any mux channel is selected: it collides with
    // every muxed chip of the same address on that bus.
    for (const SensorConfig& d : sensors) {
        if (d.mux) continue;
        for (const SensorConfig& m : sensors)
            if (m.mux && m.device == d.device && m.address == d.address)
                errors.push_back({d.source, line_of(d, &SensorLines::address), "address",
                                  fmt::format("{} is directly on {} at {:#04x}, which collides with {} behind mux {:#04x} at the same address; "
                                              "expected a different address or a mux channel",
                                              d.name, d.device, d.address, m.name, m.mux->address)});
    }
    // A mux address that is also a sensor address on the same bus.
    for (const SensorConfig& m : sensors)
        if (m.mux)
            for (const SensorConfig& d : sensors)
                if (d.device == m.device && d.address == m.mux->address)
                    errors.push_back({d.source, line_of(d, &SensorLines::address), "address",
                                      fmt::format("{:#04x} is the address of the mux used by {}; expected another address", d.address, m.name)});
}

SensorLines lines_of(const toml::table& t) {
    auto l = [&](std::string_view k) { const toml::node* n = t.get(k); return n ? static_cast<int>(n->source().begin.line) : 0; };
    SensorLines s{l("name"), l("device"), l("address")};
    if (!s.address) s.address = l("mux") ? l("mux") : s.device;
    return s;
}

}  // namespace

std::string bus_path_key(const std::string& device) {
    std::string p = std::filesystem::path(device).lexically_normal().string();   // "//" and "/./" collapse
    while (p.size() > 1 && p.back() == '/') p.pop_back();
    static const std::string kUdevDir = "/dev/i2c/";   // udev's /dev/i2c/N names the adapter /dev/i2c-N
    if (p.rfind(kUdevDir, 0) == 0 && p.size() > kUdevDir.size() &&
        p.find_first_not_of("0123456789", kUdevDir.size()) == std::string::npos)
        p = "/dev/i2c-" + p.substr(kUdevDir.size());
    return p;
}

std::string SensorConfig::location() const {
    if (backend == SensorBackend::iio) return "iio " + iio_device;
    std::string out = device;
    if (mux) out += fmt::format(" mux {:#04x} ch {}", mux->address, mux->channel);
    out += fmt::format(" addr {:#04x}", address);
    return out;
}

const SensorConfig* Config::find(const std::string& name) const {
    for (const SensorConfig& s : sensors)
        if (s.name == name) return &s;
    return nullptr;
}

std::string ConfigLoad::summary() const {
    std::string out;
    for (const ConfigMessage& m : errors) out += m.to_string() + "\n";
    return out;
}

std::vector<double> allowed_rates_hz(const std::string& chip) {
    const magcal::io::ChipInfo* c = magcal::io::find_chip(chip);
    return c ? c->rates_hz : std::vector<double>{};
}

magcal::io::ChipSettings SensorConfig::chip_settings() const {
    magcal::io::ChipSettings c;
    c.address = address;
    c.rate_hz = rate_hz;
    c.gain = gain;
    c.range_gauss = range_gauss;
    c.oversampling = oversampling;
    return c;
}

ConfigLoad parse_config(const std::string& global_text, const std::string& global_name,
                        const std::vector<std::pair<std::string, std::string>>& sensor_files) {
    ConfigLoad out;
    if (auto root = parse_toml(global_text, global_name, out.errors)) parse_global_table(*root, global_name, out.config, out.errors);
    std::map<std::string, SensorLines> lines;
    for (const auto& [name, text] : sensor_files) {
        auto root = parse_toml(text, name, out.errors);
        if (!root) continue;
        if (auto s = parse_sensor_table(*root, name, out.errors)) {
            lines[name] = lines_of(*root);
            out.config.sensors.push_back(std::move(*s));
        }
    }
    std::stable_sort(out.config.sensors.begin(), out.config.sensors.end(),
                     [](const SensorConfig& a, const SensorConfig& b) { return a.name < b.name; });
    check_cross_sensor(out.config.sensors, lines, out.errors);
    if (sensor_files.empty()) out.errors.push_back({"sensors.d", 0, "", "no sensor files; expected one *.conf file per sensor"});
    return out;
}

ConfigLoad load_config(const std::filesystem::path& dir) { return load_config(dir, std::getenv("STATE_DIRECTORY")); }

ConfigLoad load_config(const std::filesystem::path& dir, const char* state_directory) {
    ConfigLoad out;
    std::string why;
    // No magcald.conf at all is not an error: every key has a built-in default (the commented file the
    // package ships says which). A file that exists but cannot be read or parsed still is.
    std::error_code missing_ec;
    std::optional<std::string> global;
    if (std::filesystem::symlink_status(dir / "magcald.conf", missing_ec).type() == std::filesystem::file_type::not_found) {
        out.global_missing = true;
        global = std::string();
    } else {
        global = read_text(dir / "magcald.conf", why);
        if (!global) out.errors.push_back({"magcald.conf", 0, "", fmt::format("{} ({})", why, (dir / "magcald.conf").string())});
    }
    std::vector<std::pair<std::string, std::string>> sensors;
    const std::filesystem::path sd = dir / "sensors.d";
    std::error_code ec;
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(sd, ec)) {
        for (auto it = std::filesystem::directory_iterator(sd, ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
            const auto& p = it->path();
            if (p.extension() != ".conf" || p.filename().string().front() == '.') continue;   // editor backups, dpkg files
            files.push_back(p);
        }
        if (ec) out.errors.push_back({"sensors.d", 0, "", fmt::format("cannot be listed: {}", ec.message())});
    } else {
        out.errors.push_back({"sensors.d", 0, "", fmt::format("missing directory ({}); expected one *.conf file per sensor", sd.string())});
    }
    std::sort(files.begin(), files.end());
    if (files.size() > limits::kSensors) {
        out.errors.push_back({"sensors.d", 0, "", fmt::format("{} sensor files; at most {} sensors are supported", files.size(), limits::kSensors)});
        files.resize(limits::kSensors);
    }
    for (const auto& p : files) {
        std::string rel = "sensors.d/" + p.filename().string();
        if (auto text = read_text(p, why)) sensors.emplace_back(rel, std::move(*text));
        else out.errors.push_back({rel, 0, "", why});
    }
    bool sensors_dir_ok = std::filesystem::is_directory(sd, ec);
    ConfigLoad parsed = parse_config(global.value_or(""), "magcald.conf", sensors);
    if (!sensors_dir_ok || (files.size() != sensors.size())) {
        // parse_config's "no sensor files" would repeat what is already said above.
        std::erase_if(parsed.errors, [](const ConfigMessage& m) { return m.file == "sensors.d" && m.line == 0; });
    }
    out.config = std::move(parsed.config);
    out.errors.insert(out.errors.end(), parsed.errors.begin(), parsed.errors.end());
    out.config.directory = dir;
    if (!out.config.daemon.state_dir_set && state_directory && state_directory[0] == '/') {
        std::string first(state_directory);
        first = first.substr(0, first.find(':'));
        out.config.daemon.state_dir = first;
    }
    return out;
}

std::vector<std::string> check_config(const std::filesystem::path& dir) {
    std::vector<std::string> out;
    ConfigLoad c = load_config(dir);
    for (const ConfigMessage& m : c.errors) out.push_back(m.to_string());
    // A location needs its magnetic model: say so now rather than run without Hm and declination.
    if (c.ok() && c.config.location) {
        auto found = magcal::geo::locate_model_dir(c.config.magnetic_model.name,
                                                   magcal::geo::default_model_search(c.config.magnetic_model.path));
        if (!found)
            out.push_back(ConfigMessage{"magcald.conf", 0, "magnetic_model",
                                        fmt::format("the model \"{}\" for [location] is not available: {}", c.config.magnetic_model.name,
                                                    found.error().message)}
                              .to_string());
    }
    return out;
}

bool same_reading(const SensorConfig& a, const SensorConfig& b) {
    const bool mux_same = a.mux.has_value() == b.mux.has_value() &&
                          (!a.mux || (a.mux->address == b.mux->address && a.mux->channel == b.mux->channel));
    return a.backend == b.backend && a.iio_device == b.iio_device && a.iio_scale == b.iio_scale && a.device == b.device &&
           mux_same && a.chip == b.chip && a.address == b.address && a.gain == b.gain && a.range_gauss == b.range_gauss &&
           a.oversampling == b.oversampling && a.rate_hz == b.rate_hz && a.enabled == b.enabled && a.always_on == b.always_on;
}

bool same_sensor(const SensorConfig& a, const SensorConfig& b) {
    return same_reading(a, b) && a.mounting.isApprox(b.mounting, 1e-12);
}

ConfigDiff diff(const Config& before, const Config& after) {
    ConfigDiff d;
    for (const SensorConfig& s : after.sensors) {
        const SensorConfig* old = before.find(s.name);
        if (!old) d.added.push_back(s.name);
        else if (!same_sensor(*old, s)) d.changed.push_back(s.name);
    }
    for (const SensorConfig& s : before.sensors)
        if (!after.find(s.name)) d.removed.push_back(s.name);
    auto loc_eq = [](const std::optional<LocationConfig>& a, const std::optional<LocationConfig>& b) {
        return a.has_value() == b.has_value() && (!a || (a->lat_deg == b->lat_deg && a->lon_deg == b->lon_deg && a->alt_m == b->alt_m));
    };
    const CalibrationConfig &ca = before.calibration, &cb = after.calibration;
    const AcquisitionConfig &aa = before.acquisition, &ab = after.acquisition;
    d.globals_changed = !loc_eq(before.location, after.location) || before.field_norm_uT != after.field_norm_uT ||
                        before.magnetic_model.name != after.magnetic_model.name || before.magnetic_model.path != after.magnetic_model.path ||
                        before.daemon.state_dir != after.daemon.state_dir || before.daemon.log_level != after.daemon.log_level ||
                        before.daemon.control_group != after.daemon.control_group || ca.auto_accept != cb.auto_accept ||
                        ca.timeout_s != cb.timeout_s || ca.min_samples != cb.min_samples || ca.min_coverage != cb.min_coverage ||
                        ca.min_spacing_deg != cb.min_spacing_deg || ca.max_samples != cb.max_samples ||
                        ca.outlier_sigma != cb.outlier_sigma || ca.history != cb.history || ca.apply_alignment != cb.apply_alignment || ca.learn != cb.learn ||
                        aa != ab;
    d.bus_changed = before.dbus.bus != after.dbus.bus;
    return d;
}

}  // namespace magcald
