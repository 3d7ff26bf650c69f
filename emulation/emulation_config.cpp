// parse_emulation(): the emulation file (TOML, config/emulation.md) into EmulationConfig. Strict: every
// unknown key, wrong type or out-of-range value is an error naming the file, line and key.
#include "emulation/emulation_config.hpp"

#include <toml++/toml.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>

#include <Eigen/SVD>
#include "common/eigen_solvers.hpp"  // their solvers compiled once

#include "io/chips.hpp"

namespace magcal::emu {
namespace {

// Internal only: thrown by the checks below, turned into a Result error by parse_emulation().
struct ConfigError {
    std::string message;
};

class Parser {
public:
    explicit Parser(std::string source) : source_(std::move(source)) {}

    EmulationConfig parse(const toml::table& root) {
        EmulationConfig c;
        c.source = source_;
        check_keys(root, "", {"platform", "bus"});
        if (const toml::node* p = root.get("platform"))
            parse_platform(table_of(*p, "platform"), c);
        else
            c.phases.push_back(Phase{});   // no [platform]: still, level
        const toml::node* buses = root.get("bus");
        if (!buses) fail(root, "bus", "expected at least one [[bus]] table");
        const toml::array& arr = array_of_tables(*buses, "bus", "[[bus]]");
        for (const toml::node& b : arr) c.buses.push_back(parse_bus(*b.as_table(), c));
        check_unique_buses(arr, c);
        resolve_events(c);
        return c;
    }

private:
    [[noreturn]] void fail(const toml::node& at, const std::string& key, const std::string& what) const {
        std::ostringstream m;
        m << source_ << ':' << at.source().begin.line << ": " << key << ": " << what;
        throw ConfigError{m.str()};
    }

    static std::string join(const std::string& prefix, std::string_view key) {
        return prefix.empty() ? std::string(key) : prefix + "." + std::string(key);
    }

    void check_keys(const toml::table& t, const std::string& prefix, std::initializer_list<std::string_view> allowed) {
        for (auto&& [key, node] : t) {
            bool known = false;
            for (std::string_view a : allowed) known = known || key.str() == a;
            if (known) continue;
            std::string list;
            for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
            fail(node, join(prefix, key.str()), "unknown key (expected one of: " + list + ")");
        }
    }

    const toml::table& table_of(const toml::node& n, const std::string& key) {
        if (!n.is_table()) fail(n, key, "expected a table");
        return *n.as_table();
    }

    const toml::array& array_of_tables(const toml::node& n, const std::string& key, const std::string& form) {
        const toml::array* a = n.as_array();
        if (!a || !a->is_array_of_tables()) fail(n, key, "expected an array of tables (" + form + ")");
        return *a;
    }

    double number(const toml::node& n, const std::string& key) {
        if (!n.is_number()) fail(n, key, "expected a number");
        const double v = *n.value<double>();
        if (!std::isfinite(v)) fail(n, key, "expected a finite number");
        return v;
    }

    double number_at_least(const toml::node& n, const std::string& key, double lo) {
        const double v = n.is_number() ? *n.value<double>() : NAN;
        if (!(v >= lo) || !std::isfinite(v)) {
            std::ostringstream w;
            w << "expected a number >= " << lo;
            fail(n, key, w.str());
        }
        return v;
    }

    std::int64_t integer_in(const toml::node& n, const std::string& key, std::int64_t lo, std::int64_t hi,
                            const std::string& what) {
        const auto v = n.value_exact<std::int64_t>();
        if (!v || *v < lo || *v > hi) fail(n, key, "expected " + what);
        return *v;
    }

    std::string string_of(const toml::node& n, const std::string& key) {
        const auto v = n.value_exact<std::string>();
        if (!v) fail(n, key, "expected a string");
        return *v;
    }

    Vec3 vec3(const toml::node& n, const std::string& key) {
        const toml::array* a = n.as_array();
        if (!a || a->size() != 3) fail(n, key, "expected an array of 3 numbers");
        Vec3 v;
        for (int i = 0; i < 3; ++i) {
            const toml::node& e = *a->get(static_cast<std::size_t>(i));
            if (!e.is_number() || !std::isfinite(*e.value<double>())) fail(n, key, "expected an array of 3 numbers");
            v[i] = *e.value<double>();
        }
        return v;
    }

    Mat3 mat3(const toml::node& n, const std::string& key) {
        const toml::array* rows = n.as_array();
        const std::string what = "expected a 3×3 matrix as 3 rows of 3 numbers, [[a,b,c],[d,e,f],[g,h,i]]";
        if (!rows || rows->size() != 3) fail(n, key, what);
        Mat3 m;
        for (int r = 0; r < 3; ++r) {
            const toml::array* row = rows->get(static_cast<std::size_t>(r))->as_array();
            if (!row || row->size() != 3) fail(n, key, what);
            for (int c = 0; c < 3; ++c) {
                const toml::node& e = *row->get(static_cast<std::size_t>(c));
                if (!e.is_number() || !std::isfinite(*e.value<double>())) fail(n, key, what);
                m(r, c) = *e.value<double>();
            }
        }
        return m;
    }

    // Trajectory names -> Phase::Kind.
    Phase::Kind trajectory_kind(const toml::node& n, const std::string& key) {
        const std::string s = string_of(n, key);
        if (s == "sweep") return Phase::Kind::sweep;
        if (s == "yaw") return Phase::Kind::yaw;
        if (s == "still") return Phase::Kind::still;
        if (s == "drive") return Phase::Kind::drive;
        fail(n, key, "expected \"sweep\", \"yaw\", \"still\" or \"drive\", got \"" + s + "\"");
    }

    void check_rate(const Phase& p, const toml::node& at, const std::string& key) {
        if (p.kind == Phase::Kind::sweep && !(p.rate_dps > 0)) fail(at, key, "expected a number > 0 for a sweep");
    }

    void parse_platform(const toml::table& t, EmulationConfig& c) {
        check_keys(t, "platform",
                   {"trajectory", "phase", "attitude_deg", "rate_dps", "seed", "field_ned_uT", "location", "truth_log",
                    "speed_mps", "leg_s", "turn_dps", "event", "gnss", "load", "temperature"});
        Vec3 attitude = Vec3::Zero();
        double rate = 60.0;
        const DriveOptions drive = drive_options(t, "platform", DriveOptions{});
        if (const toml::node* n = t.get("event")) {
            const toml::array& arr = array_of_tables(*n, "platform.event", "[[platform.event]]");
            for (const toml::node& e : arr) pending_events_.push_back(e.as_table());
        }
        if (const toml::node* n = t.get("gnss")) c.gnss = parse_gnss(table_of(*n, "platform.gnss"));
        if (const toml::node* n = t.get("load")) c.load_file = input_file(table_of(*n, "platform.load"), "platform.load");
        if (const toml::node* n = t.get("temperature"))
            c.temperature_file = input_file(table_of(*n, "platform.temperature"), "platform.temperature");
        if (const toml::node* n = t.get("attitude_deg")) attitude = vec3(*n, "platform.attitude_deg");
        if (const toml::node* n = t.get("rate_dps")) rate = number(*n, "platform.rate_dps");
        if (const toml::node* n = t.get("seed"))
            c.seed = static_cast<std::uint64_t>(integer_in(*n, "platform.seed", 0, INT64_MAX, "an integer >= 0"));
        if (const toml::node* n = t.get("field_ned_uT")) {
            c.field_ned_uT = vec3(*n, "platform.field_ned_uT");
            c.field_ned_given = true;
            if (c.field_ned_uT.norm() < 1.0 || c.field_ned_uT.norm() > 1000.0)
                fail(*n, "platform.field_ned_uT", "expected a field of 1..1000 µT magnitude (Earth: 22..67 µT)");
        }
        if (const toml::node* n = t.get("location")) c.location = parse_location(table_of(*n, "platform.location"));
        if (c.gnss && !c.location)
            fail(*t.get("gnss"), "platform.gnss", "needs platform.location (the start of the integrated position)");
        if (const toml::node* n = t.get("truth_log")) {
            c.truth_log = string_of(*n, "platform.truth_log");
            if (c.truth_log.empty()) fail(*n, "platform.truth_log", "expected a file path (omit the key for no log)");
        }

        const toml::node* traj = t.get("trajectory");
        const toml::node* phases = t.get("phase");
        if (traj && phases) fail(*phases, "platform.phase", "give either platform.trajectory or [[platform.phase]], not both");
        if (phases) {
            const toml::array& arr = array_of_tables(*phases, "platform.phase", "[[platform.phase]]");
            if (arr.empty()) fail(*phases, "platform.phase", "expected at least one [[platform.phase]]");
            for (std::size_t k = 0; k < arr.size(); ++k) {
                const toml::table& pt = *arr.get(k)->as_table();
                check_keys(pt, "platform.phase",
                           {"trajectory", "seconds", "rate_dps", "attitude_deg", "speed_mps", "leg_s", "turn_dps"});
                Phase p;
                p.drive = drive_options(pt, "platform.phase", drive);
                p.rate_dps = rate;
                p.attitude_rpy_deg = attitude;
                const toml::node* kind = pt.get("trajectory");
                if (!kind) fail(pt, "platform.phase.trajectory", "missing (expected \"sweep\", \"yaw\", \"still\" or \"drive\")");
                p.kind = trajectory_kind(*kind, "platform.phase.trajectory");
                const bool last = k + 1 == arr.size();
                if (const toml::node* n = pt.get("seconds")) {
                    p.seconds = number_at_least(*n, "platform.phase.seconds", 0.0);
                    if (!last && !(p.seconds > 0)) fail(*n, "platform.phase.seconds", "expected a number > 0");
                } else if (!last) {
                    fail(pt, "platform.phase.seconds", "missing (every phase but the last needs a duration)");
                }
                if (const toml::node* n = pt.get("rate_dps")) p.rate_dps = number(*n, "platform.phase.rate_dps");
                if (const toml::node* n = pt.get("attitude_deg")) p.attitude_rpy_deg = vec3(*n, "platform.phase.attitude_deg");
                check_rate(p, pt.get("rate_dps") ? *pt.get("rate_dps") : static_cast<const toml::node&>(pt),
                           "platform.phase.rate_dps");
                c.phases.push_back(p);
            }
        } else {
            Phase p;
            p.kind = traj ? trajectory_kind(*traj, "platform.trajectory") : Phase::Kind::still;
            p.rate_dps = rate;
            p.attitude_rpy_deg = attitude;
            p.drive = drive;
            check_rate(p, t.get("rate_dps") ? *t.get("rate_dps") : static_cast<const toml::node&>(t), "platform.rate_dps");
            c.phases.push_back(p);
        }
    }

    // speed_mps, leg_s, turn_dps of a drive (in [platform] or a [[platform.phase]]), over `base`.
    DriveOptions drive_options(const toml::table& t, const std::string& prefix, DriveOptions base) {
        auto positive = [&](const char* key, double& out) {
            if (const toml::node* n = t.get(key)) {
                out = number(*n, join(prefix, key));
                if (!(out > 0)) fail(*n, join(prefix, key), "expected a number > 0");
            }
        };
        positive("speed_mps", base.speed_mps);
        positive("leg_s", base.leg_s);
        positive("turn_dps", base.turn_dps);
        return base;
    }

    GnssConfig parse_gnss(const toml::table& t) {
        check_keys(t, "platform.gnss", {"nmea_udp", "nmea_log", "rate_hz", "course_noise_deg"});
        GnssConfig g;
        if (const toml::node* n = t.get("nmea_udp")) {
            g.nmea_udp = string_of(*n, "platform.gnss.nmea_udp");
            const auto colon = g.nmea_udp.rfind(':');
            int port = 0;
            if (colon == std::string::npos || colon == 0 || std::sscanf(g.nmea_udp.c_str() + colon + 1, "%d", &port) != 1 ||
                port < 1 || port > 65535 || g.nmea_udp.find_first_not_of("0123456789", colon + 1) != std::string::npos)
                fail(*n, "platform.gnss.nmea_udp", "expected \"HOST:PORT\" with a port in 1..65535");
        }
        if (const toml::node* n = t.get("nmea_log")) {
            g.nmea_log = string_of(*n, "platform.gnss.nmea_log");
            if (g.nmea_log.empty()) fail(*n, "platform.gnss.nmea_log", "expected a file path (omit the key for no log)");
        }
        if (g.nmea_udp.empty() && g.nmea_log.empty())
            fail(t, "platform.gnss", "expected nmea_udp = \"HOST:PORT\" and/or nmea_log = \"PATH\"");
        if (const toml::node* n = t.get("rate_hz")) {
            g.rate_hz = number(*n, "platform.gnss.rate_hz");
            if (!(g.rate_hz > 0 && g.rate_hz <= 50)) fail(*n, "platform.gnss.rate_hz", "expected a rate in (0, 50] Hz");
        }
        if (const toml::node* n = t.get("course_noise_deg"))
            g.course_noise_deg = number_at_least(*n, "platform.gnss.course_noise_deg", 0.0);
        return g;
    }

    // [platform.load] / [platform.temperature]: { file = "PATH" }.
    std::string input_file(const toml::table& t, const std::string& prefix) {
        check_keys(t, prefix, {"file"});
        const toml::node* n = t.get("file");
        if (!n) fail(t, prefix + ".file", "missing (expected the path of the file holding the number)");
        std::string f = string_of(*n, prefix + ".file");
        if (f.empty()) fail(*n, prefix + ".file", "expected a file path");
        return f;
    }

    // [[platform.event]] needs the sensors (parsed after [platform]): resolved at the end.
    void resolve_events(EmulationConfig& c) {
        std::vector<const EmulatedSensor*> all;
        for (const auto& b : c.buses)
            for (const auto& s : b.sensors) all.push_back(&s);
        for (const toml::table* tp : pending_events_) {
            const toml::table& t = *tp;
            check_keys(t, "platform.event", {"at_s", "until_s", "sensor", "b_uT", "A"});
            DistortionEvent e;
            const toml::node* at = t.get("at_s");
            if (!at) fail(t, "platform.event.at_s", "missing (expected the platform time of the step, s)");
            e.at_s = number_at_least(*at, "platform.event.at_s", 0.0);
            if (const toml::node* n = t.get("until_s")) {
                e.until_s = number(*n, "platform.event.until_s");
                if (!(*e.until_s > e.at_s)) fail(*n, "platform.event.until_s", "expected a time after at_s");
            }
            const toml::node* sn = t.get("sensor");
            if (!sn) fail(t, "platform.event.sensor", "missing (expected a sensor name)");
            const std::string name = string_of(*sn, "platform.event.sensor");
            bool found = false;
            for (std::size_t i = 0; i < all.size() && !found; ++i)
                if (all[i]->name == name) {
                    e.sensor = i;
                    found = true;
                }
            if (!found) fail(*sn, "platform.event.sensor", "no sensor named \"" + name + "\"");
            if (const toml::node* n = t.get("b_uT")) e.b_uT = vec3(*n, "platform.event.b_uT");
            if (const toml::node* n = t.get("A")) e.A = distortion(*n, "platform.event.A");
            if (!e.b_uT && !e.A) fail(t, "platform.event", "expected b_uT and/or A (the new distortion)");
            c.events.push_back(e);
        }
        std::stable_sort(c.events.begin(), c.events.end(),
                         [](const DistortionEvent& a, const DistortionEvent& b) { return a.at_s < b.at_s; });
    }

    // A distortion matrix: invertible, positive determinant, singular values in [0.2, 5].
    Mat3 distortion(const toml::node& n, const std::string& key) {
        const Mat3 a = mat3(n, key);
        if (!(a.determinant() > 1e-3)) fail(n, key, "expected an invertible matrix with a positive determinant");
        const Eigen::JacobiSVD<Mat3> svd(a);
        const auto sv = svd.singularValues();
        if (sv(0) > 5.0 || sv(2) < 0.2) fail(n, key, "expected singular values within [0.2, 5]");
        return a;
    }

    EmulationLocation parse_location(const toml::table& t) {
        check_keys(t, "platform.location", {"lat", "lon", "alt_m", "date"});
        EmulationLocation loc;
        auto need = [&](const char* key) -> const toml::node& {
            const toml::node* n = t.get(key);
            if (!n) fail(t, join("platform.location", key), "missing");
            return *n;
        };
        const toml::node& lat = need("lat");
        loc.lat_deg = number(lat, "platform.location.lat");
        if (std::abs(loc.lat_deg) > 90) fail(lat, "platform.location.lat", "expected degrees in [-90, 90]");
        const toml::node& lon = need("lon");
        loc.lon_deg = number(lon, "platform.location.lon");
        if (std::abs(loc.lon_deg) > 180) fail(lon, "platform.location.lon", "expected degrees in [-180, 180]");
        if (const toml::node* n = t.get("alt_m")) loc.alt_m = number(*n, "platform.location.alt_m");
        const toml::node& date = need("date");
        if (const toml::date* d = date.as_date() ? &date.as_date()->get() : nullptr) {
            char buf[16];
            std::snprintf(buf, sizeof buf, "%04d-%02d-%02d", d->year, d->month, d->day);
            loc.date = buf;
        } else {
            loc.date = string_of(date, "platform.location.date");
            int y = 0, m = 0, dd = 0;
            char tail = 0;
            if (loc.date.size() != 10 || std::sscanf(loc.date.c_str(), "%4d-%2d-%2d%c", &y, &m, &dd, &tail) != 3 ||
                m < 1 || m > 12 || dd < 1 || dd > 31)
                fail(date, "platform.location.date", "expected a date \"YYYY-MM-DD\"");
        }
        return loc;
    }

    EmulatedBus parse_bus(const toml::table& t, const EmulationConfig& c) {
        check_keys(t, "bus", {"number", "adapter", "muxes", "sensor"});
        EmulatedBus bus;
        const toml::node* num = t.get("number");
        if (!num) fail(t, "bus.number", "missing (expected the N of /dev/i2c-N)");
        bus.number = static_cast<int>(integer_in(*num, "bus.number", 0, 1023, "an integer in 0..1023 (the N of /dev/i2c-N)"));
        if (const toml::node* n = t.get("adapter")) {
            const std::string a = string_of(*n, "bus.adapter");
            if (a != "i2c" && a != "smbus") fail(*n, "bus.adapter", "expected \"i2c\" or \"smbus\" (got \"" + a + "\")");
            bus.smbus_only = a == "smbus";
        }
        if (const toml::node* n = t.get("muxes")) {
            const toml::array* a = n->as_array();
            if (!a) fail(*n, "bus.muxes", "expected an array of TCA9548A addresses (0x70..0x77)");
            std::set<int> seen;
            for (const toml::node& e : *a) {
                const auto addr = integer_in(e, "bus.muxes", 0x70, 0x77, "TCA9548A addresses in 0x70..0x77");
                if (!seen.insert(static_cast<int>(addr)).second) fail(e, "bus.muxes", "duplicate mux address " + hex(addr));
                bus.muxes.push_back(static_cast<std::uint8_t>(addr));
            }
        }
        if (const toml::node* n = t.get("sensor")) {
            const toml::array& arr = array_of_tables(*n, "bus.sensor", "[[bus.sensor]]");
            std::map<std::tuple<int, int, int>, int> slots;   // (mux or −1, channel or −1, address) -> line
            for (const toml::node& s : arr) {
                const toml::table& st = *s.as_table();
                EmulatedSensor sensor = parse_sensor(st, bus, count_sensors(c) + bus.sensors.size());
                const auto slot = std::make_tuple(sensor.mux ? *sensor.mux : -1, sensor.mux ? sensor.channel : -1,
                                                  static_cast<int>(sensor.address));
                if (auto [it, fresh] = slots.emplace(slot, st.source().begin.line); !fresh)
                    fail(st, "bus.sensor", "duplicate bus/mux/channel/address: " + describe(bus, sensor) +
                                               " is already used at line " + std::to_string(it->second));
                if (!names_.insert(sensor.name).second) fail(st, "bus.sensor.name", "duplicate sensor name \"" + sensor.name + "\"");
                bus.sensors.push_back(std::move(sensor));
            }
        }
        return bus;
    }

    static std::size_t count_sensors(const EmulationConfig& c) {
        std::size_t n = 0;
        for (const auto& b : c.buses) n += b.sensors.size();
        return n;
    }

    static std::string hex(std::int64_t v) {
        char buf[16];
        std::snprintf(buf, sizeof buf, "0x%02llx", static_cast<unsigned long long>(v));
        return buf;
    }

    static std::string describe(const EmulatedBus& bus, const EmulatedSensor& s) {
        std::string d = "bus " + std::to_string(bus.number);
        if (s.mux) d += " mux " + hex(*s.mux) + " channel " + std::to_string(s.channel);
        return d + " address " + hex(s.address);
    }

    EmulatedSensor parse_sensor(const toml::table& t, const EmulatedBus& bus, std::size_t global_index) {
        check_keys(t, "bus.sensor",
                   {"name", "chip", "mux", "channel", "address", "mounting", "mounting_rpy_deg", "A", "b_uT", "noise_uT", "faults",
                    "interference_uT_per_A", "tempco_uT_per_C", "t0_c"});
        EmulatedSensor s;
        char def[16];
        std::snprintf(def, sizeof def, "s%02zu", global_index);
        s.name = def;
        if (const toml::node* n = t.get("name")) {
            s.name = string_of(*n, "bus.sensor.name");
            if (s.name.empty()) fail(*n, "bus.sensor.name", "expected a non-empty string");
        }
        if (const toml::node* n = t.get("chip")) {
            s.chip = string_of(*n, "bus.sensor.chip");
            const io::ChipInfo* chip = io::find_chip(s.chip);
            if (!chip) fail(*n, "bus.sensor.chip", "expected one of " + io::chip_names_text() + ", got \"" + s.chip + "\"");
            s.address = chip->default_address;
        }
        if (const toml::node* n = t.get("mux")) {
            const auto m = integer_in(*n, "bus.sensor.mux", 0, 0x7f, "a mux address listed in bus.muxes");
            bool listed = false;
            for (auto a : bus.muxes) listed = listed || a == m;
            if (!listed) fail(*n, "bus.sensor.mux", hex(m) + " is not in this bus's muxes");
            s.mux = static_cast<std::uint8_t>(m);
            const toml::node* ch = t.get("channel");
            if (!ch) fail(t, "bus.sensor.channel", "missing (expected 0..7 for a chip behind a mux)");
            s.channel = static_cast<int>(integer_in(*ch, "bus.sensor.channel", 0, 7, "an integer in 0..7"));
        } else if (const toml::node* ch = t.get("channel")) {
            fail(*ch, "bus.sensor.channel", "a channel needs a mux (omit both for a chip directly on the bus)");
        }
        if (const toml::node* n = t.get("address")) {
            s.address = static_cast<std::uint8_t>(integer_in(*n, "bus.sensor.address", 0x03, 0x77, "a 7-bit address in 0x03..0x77"));
            for (auto a : bus.muxes)
                if (a == s.address) fail(*n, "bus.sensor.address", hex(a) + " is a mux address on this bus");
        }
        const toml::node* mounting = t.get("mounting");
        const toml::node* rpy = t.get("mounting_rpy_deg");
        if (mounting && rpy) fail(*rpy, "bus.sensor.mounting_rpy_deg", "give either mounting or mounting_rpy_deg, not both");
        if (mounting) s.mounting = rotation(*mounting, "bus.sensor.mounting");
        if (rpy) s.mounting = rpy_deg_to_quat(vec3(*rpy, "bus.sensor.mounting_rpy_deg")).toRotationMatrix();
        if (const toml::node* n = t.get("A")) s.A = distortion(*n, "bus.sensor.A");
        if (const toml::node* n = t.get("interference_uT_per_A")) s.interference_uT_per_A = vec3(*n, "bus.sensor.interference_uT_per_A");
        if (const toml::node* n = t.get("tempco_uT_per_C")) s.tempco_uT_per_C = vec3(*n, "bus.sensor.tempco_uT_per_C");
        if (const toml::node* n = t.get("t0_c")) s.t0_c = number(*n, "bus.sensor.t0_c");
        if (const toml::node* n = t.get("b_uT")) s.b_uT = vec3(*n, "bus.sensor.b_uT");
        if (const toml::node* n = t.get("noise_uT")) s.noise_uT = number_at_least(*n, "bus.sensor.noise_uT", 0.0);
        if (const toml::node* n = t.get("faults")) s.faults = parse_faults(table_of(*n, "bus.sensor.faults"));
        return s;
    }

    // A rotation: orthonormal within 1e-3 (hand-typed 0.7071 passes) and det +1, then re-orthonormalised.
    Mat3 rotation(const toml::node& n, const std::string& key) {
        const Mat3 m = mat3(n, key);
        if ((m.transpose() * m - Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-3)
            fail(n, key, "expected an orthonormal matrix (a rotation, sensor -> platform)");
        if (m.determinant() < 0) fail(n, key, "expected a rotation (determinant +1), got a reflection");
        const Eigen::JacobiSVD<Mat3> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
        return svd.matrixU() * svd.matrixV().transpose();
    }

    SensorFaults parse_faults(const toml::table& t) {
        check_keys(t, "bus.sensor.faults",
                   {"nack_probability", "disconnect_after_s", "reconnect_after_s", "stuck_after_s", "overflow_after_s"});
        SensorFaults f;
        if (const toml::node* n = t.get("nack_probability")) {
            f.nack_probability = number(*n, "bus.sensor.faults.nack_probability");
            if (f.nack_probability < 0 || f.nack_probability > 1)
                fail(*n, "bus.sensor.faults.nack_probability", "expected a probability in [0, 1]");
        }
        auto seconds = [&](const char* key, double& out) {
            if (const toml::node* n = t.get(key)) out = number_at_least(*n, join("bus.sensor.faults", key), 0.0);
        };
        seconds("disconnect_after_s", f.disconnect_after_s);
        seconds("reconnect_after_s", f.reconnect_after_s);
        seconds("stuck_after_s", f.stuck_after_s);
        seconds("overflow_after_s", f.overflow_after_s);
        if (f.reconnect_after_s > 0) {
            const toml::node& n = *t.get("reconnect_after_s");
            if (!(f.disconnect_after_s > 0))
                fail(n, "bus.sensor.faults.reconnect_after_s", "needs disconnect_after_s > 0");
            if (!(f.reconnect_after_s > f.disconnect_after_s))
                fail(n, "bus.sensor.faults.reconnect_after_s", "expected a time after disconnect_after_s");
        }
        return f;
    }

    void check_unique_buses(const toml::array& arr, const EmulationConfig& c) {
        for (std::size_t i = 0; i < c.buses.size(); ++i)
            for (std::size_t j = 0; j < i; ++j)
                if (c.buses[i].number == c.buses[j].number)
                    fail(*arr.get(i), "bus.number", "duplicate bus " + std::to_string(c.buses[i].number));
    }

    std::string source_;
    std::set<std::string> names_;
    std::vector<const toml::table*> pending_events_;
};

}  // namespace

Result<EmulationConfig> parse_emulation(const std::string& toml_text, const std::string& source_name) {
    toml::table root;
    try {
        root = toml::parse(toml_text, source_name);
    } catch (const toml::parse_error& e) {
        std::ostringstream m;
        m << source_name << ':' << e.source().begin.line << ": syntax: " << e.description() << " (column "
          << e.source().begin.column << ')';
        return Result<EmulationConfig>::fail("bad_emulation_file", m.str());
    }
    try {
        return Parser(source_name).parse(root);
    } catch (const ConfigError& e) {
        return Result<EmulationConfig>::fail("bad_emulation_file", e.message);
    }
}

}  // namespace magcal::emu
