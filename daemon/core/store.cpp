// Calibration files: JSON text <-> structs, atomic replacement, history, corrupt files moved aside.
#include "store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include "log/log.hpp"

#include "common/json_scan.hpp"
#include "errc.hpp"
#include "limits.hpp"

namespace magcald {
namespace {

using json = nlohmann::json;
using magcal::Error;
using magcal::Result;
using magcal::Status;

constexpr const char* kFormat = "magcald-calibration";
constexpr int kFormatVersion = 1;
constexpr std::size_t kMaxFileBytes = limits::kCalibrationFileBytes;
constexpr const char* kJournal = ".transaction";   // a multi-file commit in progress (Store::save_all)

json vec_json(const magcal::Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json mat_json(const magcal::Mat3& m) {
    json rows = json::array();
    for (int i = 0; i < 3; ++i) rows.push_back(json::array({m(i, 0), m(i, 1), m(i, 2)}));
    return rows;
}

json record_json(const CalibrationRecord& r) {
    const Provenance& p = r.provenance;
    json prov = {
        {"time_utc", p.time_utc},
        {"time_unix_s", p.time_unix_s},
        {"model", p.model},
        {"field_norm_source", std::string(to_string(p.field_norm_source))},
        {"field_norm_uT", p.field_norm_uT},
        {"declination_deg", p.declination_deg},
        {"samples", p.samples},
        {"used_samples", p.used_samples},
        {"verdict", std::string(magcal::to_string(p.verdict))},
        {"reasons", reason_names(p.reasons)},
        {"sigma_uT", p.sigma_uT},
        {"residual_rms_uT", p.residual_rms_uT},
        {"coverage", p.coverage},
        {"conditioning", p.conditioning},
        {"forced", p.forced},
        {"software_version", p.software_version},
        {"sensor",
         {{"name", p.sensor.name},
          {"device", p.sensor.device},
          {"chip", p.sensor.chip},
          {"mux_address", p.sensor.mux_address},
          {"mux_channel", p.sensor.mux_channel},
          {"address", p.sensor.address},
          {"gain", p.sensor.gain}}},
        {"origin", p.origin},
    };
    if (p.sensor.range_gauss != 0) prov["sensor"]["range_gauss"] = p.sensor.range_gauss;
    if (!p.import_source.empty()) prov["import_source"] = p.import_source;
    prov["mode"] = std::string(to_string(p.mode));
    if (std::isfinite(p.temperature_c)) prov["temperature_c"] = p.temperature_c;
    if (!p.determined.empty()) prov["determined"] = p.determined;
    if (!p.deviation.after.empty() || !p.deviation.before.empty())
        prov["deviation"] = {{"after", p.deviation.after},
                             {"before", p.deviation.before},
                             {"coefficients", p.deviation.after_coefficients},
                             {"coefficients_before", p.deviation.before_coefficients}};
    if (p.lat_deg && p.lon_deg) {
        prov["location"] = {{"lat_deg", *p.lat_deg}, {"lon_deg", *p.lon_deg}, {"alt_m", p.alt_m.value_or(0.0)}};
    } else {
        prov["location"] = nullptr;
    }
    json out = {
        {"bias_uT", vec_json(r.calibration.bias_uT)},
        {"correction", mat_json(r.calibration.correction)},
        {"field_norm_uT", r.calibration.field_norm_uT},
        {"sigma_uT", r.calibration.sigma_uT},
        {"provenance", prov},
    };
    if (r.alignment)
        out["alignment"] = {{"rotation", mat_json(r.alignment->rotation)}, {"angle_deg", r.alignment->angle_deg},
                            {"applied", r.alignment->applied}};
    if (r.covariance) {
        json rows = json::array();
        for (int i = 0; i < 9; ++i) {
            json row = json::array();
            for (int k = 0; k < 9; ++k) row.push_back((*r.covariance)(i, k));
            rows.push_back(std::move(row));
        }
        out["covariance"] = std::move(rows);
    }
    if (r.interference) {
        const Interference& i = *r.interference;
        out["interference"] = {{"k_uT_per_A", vec_json(i.k_uT_per_A)},
                               {"k_sigma_uT_per_A", vec_json(i.k_sigma)},
                               {"load_min_a", i.load_min_a},
                               {"load_max_a", i.load_max_a},
                               {"samples", i.samples},
                               {"residual_rms_uT", i.residual_rms_uT},
                               {"verdict", std::string(magcal::to_string(i.verdict))},
                               {"forced", i.forced},
                               {"time_utc", i.time_utc},
                               {"time_unix_s", i.time_unix_s},
                               {"software_version", i.software_version}};
    }
    return out;
}

// Strict readers: a wrong type or a missing key throws Bad with the path, caught in parse_calibration_file.
struct Bad {
    std::string what;
};

const json& member(const json& o, const char* key, const std::string& where) {
    if (!o.is_object()) throw Bad{where + " is not an object"};
    auto it = o.find(key);
    if (it == o.end()) throw Bad{where + "." + key + " is missing"};
    return *it;
}
double num(const json& o, const char* key, const std::string& where) {
    const json& v = member(o, key, where);
    if (!v.is_number()) throw Bad{where + "." + key + " is not a number"};
    double d = v.get<double>();
    if (!std::isfinite(d)) throw Bad{where + "." + key + " is not finite"};
    return d;
}
std::int64_t integer(const json& o, const char* key, const std::string& where) {
    const json& v = member(o, key, where);
    if (!v.is_number_integer()) throw Bad{where + "." + key + " is not an integer"};
    return v.get<std::int64_t>();
}
std::string str(const json& o, const char* key, const std::string& where) {
    const json& v = member(o, key, where);
    if (!v.is_string()) throw Bad{where + "." + key + " is not a string"};
    return v.get<std::string>();
}
bool boolean(const json& o, const char* key, const std::string& where) {
    const json& v = member(o, key, where);
    if (!v.is_boolean()) throw Bad{where + "." + key + " is not a boolean"};
    return v.get<bool>();
}
magcal::Vec3 vec(const json& v, const std::string& where) {
    if (!v.is_array() || v.size() != 3) throw Bad{where + " is not an array of 3 numbers"};
    magcal::Vec3 out;
    for (int i = 0; i < 3; ++i) {
        const json& e = v[static_cast<std::size_t>(i)];
        if (!e.is_number() || !std::isfinite(e.get<double>())) throw Bad{where + " has a non-finite element"};
        out[i] = e.get<double>();
    }
    return out;
}
magcal::Mat3 mat(const json& v, const std::string& where) {
    if (!v.is_array() || v.size() != 3) throw Bad{where + " is not a 3x3 array"};
    magcal::Mat3 m;
    for (int i = 0; i < 3; ++i) m.row(i) = vec(v[static_cast<std::size_t>(i)], where).transpose();
    return m;
}

// The optional keys of the calibration modes: mode, determined, deviation {after, before, coefficients,
// coefficients_before}.
void read_mode_keys(const json& pj, const std::string& pw, Provenance& p) {
    if (pj.contains("mode")) {
        const auto mode = magcal::parse_calibration_mode(str(pj, "mode", pw));
        if (!mode) throw Bad{pw + ".mode is not sphere, level, heading or interference"};
        p.mode = *mode;
    }
    if (auto it = pj.find("determined"); it != pj.end()) {
        if (!it->is_array()) throw Bad{pw + ".determined is not an array"};
        for (const json& s : *it) {
            if (!s.is_string()) throw Bad{pw + ".determined has a non-string"};
            p.determined.push_back(s.get<std::string>());
        }
    }
    auto it = pj.find("deviation");
    if (it == pj.end()) return;
    const std::string dw = pw + ".deviation";
    auto card = [&](const char* key, std::vector<std::pair<double, double>>& out) {
        const json& a = member(*it, key, dw);
        if (!a.is_array() || a.size() > 24) throw Bad{dw + "." + key + " is not an array of at most 24 pairs"};
        for (const json& e : a) {
            if (!e.is_array() || e.size() != 2 || !e[0].is_number() || !e[1].is_number() ||
                !std::isfinite(e[0].get<double>()) || !std::isfinite(e[1].get<double>()))
                throw Bad{dw + "." + key + " has an entry that is not [heading, deviation]"};
            out.emplace_back(e[0].get<double>(), e[1].get<double>());
        }
    };
    auto coefficients = [&](const char* key, std::vector<double>& out) {
        const json& a = member(*it, key, dw);
        if (!a.is_array() || (a.size() != 0 && a.size() != 5)) throw Bad{dw + "." + key + " is not 0 or 5 numbers"};
        for (const json& e : a) {
            if (!e.is_number() || !std::isfinite(e.get<double>())) throw Bad{dw + "." + key + " has a non-finite element"};
            out.push_back(e.get<double>());
        }
    };
    card("after", p.deviation.after);
    card("before", p.deviation.before);
    coefficients("coefficients", p.deviation.after_coefficients);
    coefficients("coefficients_before", p.deviation.before_coefficients);
}

CalibrationRecord record_from(const json& j, const std::string& where) {
    CalibrationRecord r;
    r.calibration.bias_uT = vec(member(j, "bias_uT", where), where + ".bias_uT");
    r.calibration.correction = mat(member(j, "correction", where), where + ".correction");
    r.calibration.field_norm_uT = num(j, "field_norm_uT", where);
    r.calibration.sigma_uT = num(j, "sigma_uT", where);
    // The one rule (lib/model/validate.hpp) the service applied before storing; and a stored calibration
    // always has its Hm (an import without one took the daemon's).
    if (magcal::Status st = magcal::validate(r.calibration); !st) throw Bad{where + ": " + st.error().message};
    if (!(r.calibration.field_norm_uT > 0)) throw Bad{where + ".field_norm_uT is not positive"};

    const std::string pw = where + ".provenance";
    const json& pj = member(j, "provenance", where);
    Provenance& p = r.provenance;
    p.time_utc = str(pj, "time_utc", pw);
    p.time_unix_s = integer(pj, "time_unix_s", pw);
    p.model = str(pj, "model", pw);
    const std::string source = str(pj, "field_norm_source", pw);
    if (auto s = magcal::parse_field_norm_source(source)) p.field_norm_source = *s;
    else throw Bad{pw + ".field_norm_source is not given, model or estimated"};
    p.field_norm_uT = num(pj, "field_norm_uT", pw);
    p.declination_deg = num(pj, "declination_deg", pw);
    p.samples = static_cast<int>(integer(pj, "samples", pw));
    p.used_samples = static_cast<int>(integer(pj, "used_samples", pw));
    const std::string verdict = str(pj, "verdict", pw);
    if (verdict == "good") p.verdict = magcal::Verdict::good;
    else if (verdict == "poor") p.verdict = magcal::Verdict::poor;
    else if (verdict == "rejected") p.verdict = magcal::Verdict::rejected;
    else throw Bad{pw + ".verdict is not good, poor or rejected"};
    const json& reasons = member(pj, "reasons", pw);
    if (!reasons.is_array()) throw Bad{pw + ".reasons is not an array"};
    for (const json& s : reasons) {
        if (!s.is_string()) throw Bad{pw + ".reasons has a non-string"};
        p.reasons.emplace_back(s.get<std::string>());   // an unknown name is kept as it is
    }
    p.sigma_uT = num(pj, "sigma_uT", pw);
    p.residual_rms_uT = num(pj, "residual_rms_uT", pw);
    p.coverage = num(pj, "coverage", pw);
    p.conditioning = num(pj, "conditioning", pw);
    p.forced = boolean(pj, "forced", pw);
    p.software_version = str(pj, "software_version", pw);
    const json& loc = member(pj, "location", pw);
    if (!loc.is_null()) {
        p.lat_deg = num(loc, "lat_deg", pw + ".location");
        p.lon_deg = num(loc, "lon_deg", pw + ".location");
        p.alt_m = num(loc, "alt_m", pw + ".location");
    }
    const std::string sw = pw + ".sensor";
    const json& sj = member(pj, "sensor", pw);
    p.sensor.name = str(sj, "name", sw);
    p.sensor.device = str(sj, "device", sw);
    p.sensor.chip = str(sj, "chip", sw);
    p.sensor.mux_address = static_cast<int>(integer(sj, "mux_address", sw));
    p.sensor.mux_channel = static_cast<int>(integer(sj, "mux_channel", sw));
    p.sensor.address = static_cast<int>(integer(sj, "address", sw));
    p.sensor.gain = static_cast<int>(integer(sj, "gain", sw));
    if (sj.contains("range_gauss")) p.sensor.range_gauss = static_cast<int>(integer(sj, "range_gauss", sw));
    if (pj.contains("origin")) {
        p.origin = str(pj, "origin", pw);
        if (p.origin != "sweep" && p.origin != "import" && p.origin != "learned" && p.origin != "gnss")
            throw Bad{pw + ".origin is not sweep, import, learned or gnss"};
    }
    if (pj.contains("import_source")) p.import_source = str(pj, "import_source", pw);
    read_mode_keys(pj, pw, p);
    if (pj.contains("temperature_c")) {   // optional: older files and chips without a thermometer have none
        p.temperature_c = num(pj, "temperature_c", pw);
        if (!(p.temperature_c >= -100 && p.temperature_c <= 200)) throw Bad{pw + ".temperature_c is not in [-100, 200] degC"};
    }

    if (auto it = j.find("alignment"); it != j.end() && !it->is_null()) {
        Alignment a;
        a.rotation = mat(member(*it, "rotation", where + ".alignment"), where + ".alignment.rotation");
        a.angle_deg = num(*it, "angle_deg", where + ".alignment");
        a.applied = boolean(*it, "applied", where + ".alignment");
        if ((a.rotation * a.rotation.transpose() - magcal::Mat3::Identity()).cwiseAbs().maxCoeff() > 1e-6 || a.rotation.determinant() < 0)
            throw Bad{where + ".alignment.rotation is not a rotation"};
        r.alignment = a;
    }
    if (auto it = j.find("covariance"); it != j.end() && !it->is_null()) {
        const std::string cw = where + ".covariance";
        if (!it->is_array() || it->size() != 9) throw Bad{cw + " is not a 9x9 array"};
        FitCovariance c;
        for (std::size_t i = 0; i < 9; ++i) {
            const json& row = (*it)[i];
            if (!row.is_array() || row.size() != 9) throw Bad{cw + " is not a 9x9 array"};
            for (std::size_t k = 0; k < 9; ++k) {
                if (!row[k].is_number() || !std::isfinite(row[k].get<double>())) throw Bad{cw + " has a non-finite element"};
                c(static_cast<int>(i), static_cast<int>(k)) = row[k].get<double>();
            }
        }
        for (int i = 0; i < 9; ++i)
            if (!(c(i, i) >= 0)) throw Bad{cw + " has a negative variance"};
        r.covariance = c;
    }
    if (auto it = j.find("interference"); it != j.end() && !it->is_null()) {
        const std::string iw = where + ".interference";
        Interference i;
        i.k_uT_per_A = vec(member(*it, "k_uT_per_A", iw), iw + ".k_uT_per_A");
        i.k_sigma = vec(member(*it, "k_sigma_uT_per_A", iw), iw + ".k_sigma_uT_per_A");
        i.load_min_a = num(*it, "load_min_a", iw);
        i.load_max_a = num(*it, "load_max_a", iw);
        i.samples = static_cast<int>(integer(*it, "samples", iw));
        i.residual_rms_uT = num(*it, "residual_rms_uT", iw);
        const std::string v = str(*it, "verdict", iw);
        if (v == "good") i.verdict = magcal::Verdict::good;
        else if (v == "poor") i.verdict = magcal::Verdict::poor;
        else throw Bad{iw + ".verdict is not good or poor"};
        i.forced = boolean(*it, "forced", iw);
        i.time_utc = str(*it, "time_utc", iw);
        i.time_unix_s = integer(*it, "time_unix_s", iw);
        i.software_version = str(*it, "software_version", iw);
        if (i.k_uT_per_A.cwiseAbs().maxCoeff() > limits::kInterferenceMaxUTPerA)
            throw Bad{iw + ".k_uT_per_A has a component beyond " + fmt::format("{:g}", limits::kInterferenceMaxUTPerA) + " µT/A"};
        r.interference = i;
    }
    return r;
}

// The configuration's rule (lib/model/validate.hpp): a name is also this directory's file name.
bool valid_sensor_name(const std::string& s) { return magcal::valid_sensor_name(s); }

std::string errno_text(int e) { return std::strerror(e); }

std::string utc_stamp(std::time_t t) {
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
    return buf;
}

// Reads a whole state file; nullopt + errno when it cannot be read. A file is trusted only when it is a
// regular file (not a link: O_NOFOLLOW, not a FIFO or device), owned by the user the daemon runs as and
// writable by nobody else: otherwise err = EPERM and `untrusted` says why (the file is not read).
std::optional<std::string> slurp(const std::filesystem::path& p, int& err, std::string* untrusted = nullptr) {
    int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK | O_NOCTTY);
    if (fd < 0) {
        err = errno;
        if (err == ELOOP && untrusted) {
            *untrusted = "is a symbolic link (state files are never followed through links)";
            err = EPERM;
        }
        return std::nullopt;
    }
    struct stat st{};
    std::string why;
    if (::fstat(fd, &st) != 0) why = fmt::format("cannot be examined ({})", errno_text(errno));
    else if (!S_ISREG(st.st_mode)) why = "is not a regular file";
    else if (st.st_uid != ::geteuid())
        why = fmt::format("is owned by uid {}, not by uid {} that magcald runs as", st.st_uid, ::geteuid());
    else if (st.st_mode & (S_IWGRP | S_IWOTH))
        why = fmt::format("is writable by {} (mode {:04o}); only magcald's user may write it", (st.st_mode & S_IWOTH) ? "every user" : "its group",
                          st.st_mode & 07777);
    if (!why.empty() && untrusted) {
        ::close(fd);
        *untrusted = why;
        err = EPERM;
        return std::nullopt;
    }
    std::string out;
    char buf[65536];
    for (;;) {
        ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            err = errno;
            ::close(fd);
            return std::nullopt;
        }
        if (n == 0) break;
        out.append(buf, static_cast<std::size_t>(n));
        if (out.size() > kMaxFileBytes) {
            err = EFBIG;
            ::close(fd);
            return std::nullopt;
        }
    }
    ::close(fd);
    return out;
}

}  // namespace

std::string serialize_calibration_file(const SensorFile& file) {
    json history = json::array();
    for (const CalibrationRecord& r : file.history) history.push_back(record_json(r));
    json j = {
        {"format", kFormat},
        {"version", kFormatVersion},
        {"sensor", file.sensor},
        {"current", file.current ? record_json(*file.current) : json(nullptr)},
        {"history", history},
    };
    return j.dump(2) + "\n";
}

Result<SensorFile> parse_calibration_file(std::string_view text) {
    auto corrupt = [](const std::string& why) { return Error{"corrupt", why}; };
    if (text.size() > kMaxFileBytes) return corrupt(fmt::format("file too large ({} bytes)", text.size()));
    // Bounded like magcalctl's calibration files before a DOM is built: 4 MiB of "[[[…" is no record.
    if (const magcal::JsonScan scan = magcal::scan_json(text, {limits::kCalibrationJsonDepth, limits::kCalibrationJsonValues});
        !scan.error.empty())
        return corrupt(fmt::format("line {}: {}", scan.error_line, scan.error));
    json j = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) return corrupt("not valid JSON");
    try {
        if (!j.is_object()) throw Bad{"the top level is not an object"};
        if (str(j, "format", "file") != kFormat) throw Bad{"file.format is not \"magcald-calibration\""};
        if (integer(j, "version", "file") != kFormatVersion) throw Bad{fmt::format("file.version is not {}", kFormatVersion)};
        SensorFile f;
        f.sensor = str(j, "sensor", "file");
        if (!valid_sensor_name(f.sensor)) throw Bad{"file.sensor is not a valid sensor name"};
        const json& cur = member(j, "current", "file");
        if (!cur.is_null()) f.current = record_from(cur, "current");
        const json& hist = member(j, "history", "file");
        if (!hist.is_array()) throw Bad{"file.history is not an array"};
        for (std::size_t i = 0; i < hist.size(); ++i) f.history.push_back(record_from(hist[i], fmt::format("history[{}]", i)));
        return f;
    } catch (const Bad& b) {
        return corrupt(b.what);
    } catch (const std::exception& e) {   // nlohmann type/range errors: still just a corrupt file
        return corrupt(e.what());
    }
}

namespace {

Status storage_failed(const std::filesystem::path& path, const std::string& what) {
    return fail(Errc::storage_failed, fmt::format("cannot write {}: {}; the previous file is unchanged", path.string(), what));
}

// Writes `text` to a new temporary file beside `path` and syncs it; its name in `tmp`. Nothing else
// changes; on failure the temporary file is gone again.
Status stage_file(const std::filesystem::path& path, std::string_view text, std::filesystem::path& tmp) {
    static std::atomic<unsigned> counter{0};
    tmp = path.parent_path() / fmt::format(".{}.tmp-{}-{}", path.filename().string(), ::getpid(), counter.fetch_add(1));
    auto fail = [&](const char* step, int e) {
        ::unlink(tmp.c_str());   // our own incomplete temp file, never the data
        return storage_failed(path, fmt::format("{} failed: {}", step, errno_text(e)));
    };
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) return storage_failed(path, fmt::format("creating a temporary file failed: {}", errno_text(errno)));
    const char* p = text.data();
    std::size_t left = text.size();
    while (left > 0) {
        ssize_t n = ::write(fd, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            int e = n < 0 ? errno : ENOSPC;
            ::close(fd);
            return fail("write", e);
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) {
        int e = errno;
        ::close(fd);
        return fail("fsync", e);
    }
    if (::close(fd) != 0) return fail("close", errno);
    return {};
}

// The rename is durable only once the directory entry is on disk.
Status sync_dir(const std::filesystem::path& dir, const std::string& what) {
    int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd < 0) return {};
    int rc = ::fsync(dfd);
    int e = errno;
    ::close(dfd);
    if (rc != 0 && e != EINVAL) return fail(Errc::storage_failed, fmt::format("{} written, but syncing its directory failed: {}", what, errno_text(e)));
    return {};
}

// Undoes an interrupted Store::save_all: every file it had replaced gets its old version back (the
// journal lists "FILE EXISTED BACKUP" per line; a file that did not exist before is removed).
void recover_transaction(const std::filesystem::path& dir) {
    const std::filesystem::path journal = dir / kJournal;
    std::ifstream in(journal);
    if (!in) return;
    std::string line;
    int undone = 0;
    while (std::getline(in, line)) {
        std::istringstream fields(line);
        std::string file, backup;
        int existed = 0;
        if (!(fields >> file >> existed >> backup) || file.find('/') != std::string::npos || backup.find('/') != std::string::npos) continue;
        const std::filesystem::path f = dir / file, b = dir / backup;
        if (existed) {
            if (::rename(b.c_str(), f.c_str()) == 0) ++undone;   // no backup yet: f is still the old file
        } else if (::unlink(f.c_str()) == 0) {
            ++undone;
        }
    }
    (void)sync_dir(dir, dir.string());
    ::unlink(journal.c_str());
    magcald::log::warn("an interrupted multi-sensor store in {} was rolled back ({} file(s) restored to their previous version)", dir.string(), undone);
}

}  // namespace

Status write_file_atomically(const std::filesystem::path& path, std::string_view text) {
    std::filesystem::path tmp;
    if (Status s = stage_file(path, text, tmp); !s) return s;
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        int e = errno;
        ::unlink(tmp.c_str());
        return storage_failed(path, fmt::format("rename failed: {}", errno_text(e)));
    }
    return sync_dir(path.parent_path(), path.string());
}

Store::Store(std::filesystem::path state_dir, int history_length)
    : dir_(std::move(state_dir)), history_length_(std::max(0, history_length)) {}

std::filesystem::path Store::file_of(const std::string& sensor) const { return dir_ / (sensor + ".json"); }

Status Store::prepare() const {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec) return fail(Errc::storage_failed, fmt::format("cannot create the state directory {}: {}", dir_.string(), ec.message()));
    if (!std::filesystem::is_directory(dir_, ec))
        return fail(Errc::storage_failed, fmt::format("the state directory {} is not a directory", dir_.string()));
    if (std::filesystem::exists(dir_ / kJournal, ec)) recover_transaction(dir_);
    // Temporary files left by a crash in the middle of a write: never the data in force, so removed.
    for (auto it = std::filesystem::directory_iterator(dir_, ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
        const std::string n = it->path().filename().string();
        // (and old versions kept by a transaction that was committed or has just been rolled back)
        if (n.size() > 1 && n[0] == '.' && (n.find(".tmp-") != std::string::npos || n.find(".json.bak-") != std::string::npos)) {
            std::error_code rm;
            std::filesystem::remove(it->path(), rm);
        }
    }
    return {};
}

Result<SensorFile> Store::load(const std::string& sensor) const {
    if (!valid_sensor_name(sensor)) return command_error(Errc::invalid_argument, fmt::format("\"{}\" is not a valid sensor name", sensor));
    const auto path = file_of(sensor);
    int err = 0;
    std::string untrusted;
    auto text = slurp(path, err, &untrusted);
    if (!text) {
        if (!untrusted.empty()) {
            std::string msg = fmt::format("calibration file {} {}; it is not used and left as it is: remove it, or fix its "
                                          "owner and mode (chown to magcald's user, chmod 0644)", path.string(), untrusted);
            magcald::log::error("{}", msg);
            return Error{"untrusted", msg};
        }
        if (err == ENOENT) {
            SensorFile empty;
            empty.sensor = sensor;
            return empty;
        }
        if (err != EFBIG)
            return command_error(Errc::storage_failed, fmt::format("cannot read {}: {}", path.string(), errno_text(err)));
    }
    Result<SensorFile> parsed = text ? parse_calibration_file(*text) : Result<SensorFile>(Error{"corrupt", "file too large"});
    if (parsed && parsed->sensor != sensor)
        parsed = Error{"corrupt", fmt::format("it belongs to sensor \"{}\"", parsed->sensor)};
    if (parsed) return parsed;

    // Never used, never deleted: moved aside for a person to look at.
    std::filesystem::path aside = path;
    aside += ".corrupt-" + utc_stamp(std::time(nullptr));
    for (int i = 1; std::filesystem::exists(aside); ++i) {
        aside = path;
        aside += fmt::format(".corrupt-{}-{}", utc_stamp(std::time(nullptr)), i);
    }
    std::string moved;
    if (::rename(path.c_str(), aside.c_str()) == 0) {
        moved = fmt::format("moved to {}", aside.string());
    } else {
        moved = fmt::format("could not be moved aside ({}), left in place", errno_text(errno));
    }
    std::string msg = fmt::format("calibration file {} is corrupt ({}); it is not used and was {}", path.string(),
                                  parsed.error().message, moved);
    magcald::log::error("{}", msg);
    return Error{"corrupt", msg};
}

// The text of `file` as it will be stored, refused when the reader would refuse it (too large, or not
// parsing back to a valid file): the writer never writes what the reader moves aside.
Result<std::string> Store::text_for(const SensorFile& file) const {
    if (!valid_sensor_name(file.sensor)) return command_error(Errc::invalid_argument, fmt::format("\"{}\" is not a valid sensor name", file.sensor));
    std::string text = serialize_calibration_file(file);
    if (text.size() > kMaxFileBytes)
        return command_error(Errc::storage_failed, fmt::format("not writing {}: it would be {} bytes, more than the {} bytes a calibration "
                                                               "file may have; the previous file is unchanged",
                                                               file_of(file.sensor).string(), text.size(), kMaxFileBytes));
    if (auto back = parse_calibration_file(text); !back)
        return command_error(Errc::storage_failed, fmt::format("not writing {}: it would not read back ({}); the previous file is unchanged",
                                                               file_of(file.sensor).string(), back.error().message));
    return text;
}

Status Store::write(const SensorFile& file) const {
    auto text = text_for(file);
    if (!text) return text.error();
    if (Status s = prepare(); !s) return s;
    return write_file_atomically(file_of(file.sensor), *text);
}

namespace {
// A corrupt file was moved aside by load(): start afresh. Anything else (unreadable) stops the write.
Result<SensorFile> load_for_update(const Store& store, const std::string& sensor) {
    auto f = store.load(sensor);
    if (f || f.error().code != "corrupt") return f;
    SensorFile fresh;
    fresh.sensor = sensor;
    return fresh;
}
}  // namespace

Result<SensorFile> Store::with_new_current(const std::string& sensor, const CalibrationRecord& record) const {
    auto f = load_for_update(*this, sensor);
    if (!f) return command_error(load_errc(f.error()), f.error().message);
    SensorFile file = std::move(f.value());
    if (file.current) file.history.insert(file.history.begin(), *file.current);
    if (static_cast<int>(file.history.size()) > history_length_) file.history.resize(static_cast<std::size_t>(history_length_));
    file.current = record;
    return file;
}

Status Store::save(const std::string& sensor, const CalibrationRecord& record) const {
    auto file = with_new_current(sensor, record);
    if (!file) return file.error();
    return write(*file);
}

Status Store::save_all(const std::vector<std::pair<std::string, CalibrationRecord>>& records) const {
    if (records.empty()) return {};
    if (records.size() == 1) return save(records.front().first, records.front().second);
    if (Status s = prepare(); !s) return s;
    struct Staged {
        std::string sensor;
        std::filesystem::path path, tmp, backup;
        bool existed = false, committed = false;
    };
    std::vector<Staged> staged;
    auto discard = [&] {
        for (const Staged& st : staged) ::unlink(st.tmp.c_str());
    };
    auto nothing_stored = [&](const std::string& sensor, const std::string& why) {
        discard();
        return fail(Errc::storage_failed, fmt::format("nothing was stored: the calibration of {} could not be written ({}); "
                                                  "every calibration file and the calibrations in force are unchanged", sensor, why));
    };
    // 1. Stage: every new file complete and synced beside the old one.
    for (const auto& [sensor, record] : records) {
        auto file = with_new_current(sensor, record);
        if (!file) return nothing_stored(sensor, file.error().message);
        auto text = text_for(*file);
        if (!text) return nothing_stored(sensor, text.error().message);
        Staged st;
        st.sensor = sensor;
        st.path = file_of(sensor);
        st.existed = std::filesystem::exists(std::filesystem::symlink_status(st.path));
        if (Status s = stage_file(st.path, *text, st.tmp); !s) return nothing_stored(sensor, s.error().message);
        st.backup = dir_ / fmt::format(".{}.bak-{}", st.path.filename().string(), st.tmp.filename().string().substr(st.tmp.filename().string().rfind('-') + 1));
        staged.push_back(std::move(st));
    }
    // 2. The journal: a crash from here until it is removed rolls every file back at the next start.
    std::string journal;
    for (const Staged& st : staged) journal += fmt::format("{} {} {}\n", st.path.filename().string(), st.existed ? 1 : 0, st.backup.filename().string());
    if (Status s = write_file_atomically(dir_ / kJournal, journal); !s) return nothing_stored(staged.front().sensor, s.error().message);
    // 3. Commit: keep each old file as a hard link (no data copied, so no space needed), rename the new over it.
    auto roll_back = [&](const Staged& failed, const std::string& why) {
        for (const Staged& st : staged) {
            if (st.committed) {
                if (st.existed) ::rename(st.backup.c_str(), st.path.c_str());
                else ::unlink(st.path.c_str());
            } else {
                ::unlink(st.backup.c_str());
            }
        }
        discard();
        (void)sync_dir(dir_, dir_.string());
        ::unlink((dir_ / kJournal).c_str());
        return fail(Errc::storage_failed, fmt::format("nothing was stored: replacing the file of {} failed ({}); every calibration file "
                                                  "was rolled back and the calibrations in force are unchanged", failed.sensor, why));
    };
    for (Staged& st : staged) {
        if (st.existed && ::link(st.path.c_str(), st.backup.c_str()) != 0) return roll_back(st, fmt::format("link: {}", errno_text(errno)));
        if (::rename(st.tmp.c_str(), st.path.c_str()) != 0) return roll_back(st, fmt::format("rename: {}", errno_text(errno)));
        st.committed = true;
    }
    if (Status s = sync_dir(dir_, dir_.string()); !s) return roll_back(staged.back(), s.error().message);
    // 4. The commit point: the journal goes; then the old versions.
    ::unlink((dir_ / kJournal).c_str());
    for (const Staged& st : staged)
        if (st.existed) ::unlink(st.backup.c_str());
    (void)sync_dir(dir_, dir_.string());
    return {};
}

Status Store::reset(const std::string& sensor) const {
    auto f = load_for_update(*this, sensor);
    if (!f) return fail(load_errc(f.error()), f.error().message);
    SensorFile file = std::move(f.value());
    if (!file.current) return {};
    file.history.insert(file.history.begin(), *file.current);
    if (static_cast<int>(file.history.size()) > history_length_) file.history.resize(static_cast<std::size_t>(history_length_));
    file.current.reset();
    return write(file);
}

Result<CalibrationRecord> Store::rollback(const std::string& sensor, std::int64_t n) const {
    auto f = load_for_update(*this, sensor);
    if (!f) return command_error(load_errc(f.error()), f.error().message);
    SensorFile file = std::move(f.value());
    if (file.history.empty())
        return command_error(Errc::invalid_argument, fmt::format("sensor {} has no earlier calibration to roll back to (got n = {})", sensor, n));
    if (n < 1 || n > static_cast<std::int64_t>(file.history.size()))
        return command_error(Errc::invalid_argument, fmt::format("sensor {} has {} earlier calibration(s); expected n from 1 to {} (got {})",
                                                                 sensor, file.history.size(), file.history.size(), n));
    CalibrationRecord chosen = file.history[static_cast<std::size_t>(n - 1)];
    file.history.erase(file.history.begin() + (n - 1));
    if (file.current) file.history.insert(file.history.begin(), *file.current);
    file.current = chosen;
    if (Status s = write(file); !s) return s.error();
    return chosen;
}

}  // namespace magcald
