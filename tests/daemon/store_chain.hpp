#pragma once
// Checks of the store's save chain for the store tests that kill, fill and abuse it: each test's
// records carry their save counter k as bias x, so a file's current k and history k-1, k-2, ... show
// whether a save was lost or half-applied.
#include <sys/mount.h>

#include <filesystem>
#include <string>

#include "core/store.hpp"

namespace magcald::test {

// A record whose bias x is its save counter k. padding > 0 adds a reason of about that many characters
// (bigger files: more syscalls per save, more places for a kill to land).
inline CalibrationRecord chain_record(int k, const std::string& sensor, std::size_t padding = 0) {
    CalibrationRecord r;
    r.calibration.bias_uT = magcal::Vec3(k, 44.15, -27.86);
    r.calibration.correction << 1.02, 0.01, -0.02, 0.01, 0.99, 0.005, -0.02, 0.005, 1.01;
    r.calibration.field_norm_uT = 56.3;
    r.calibration.sigma_uT = 0.39;
    Provenance& p = r.provenance;
    p.time_utc = "2026-12-12T12:00:00Z";
    p.time_unix_s = 1796990400 + k;
    p.model = "wmm2025";
    p.field_norm_source = magcal::FieldNormSource::model;
    p.field_norm_uT = 56.3;
    p.samples = 1000 + k;
    p.used_samples = 990;
    p.verdict = magcal::Verdict::good;
    if (padding > 0) p.reasons = {ReasonCode{std::string(padding, 'r') + "_" + std::to_string(k)}};
    p.software_version = "0.1.0";
    p.sensor = {sensor, "/dev/i2c-1", "hmc5843", 0x70, 0, 0x1e, 1};
    return r;
}

// A small tmpfs at `where` for the duration of a test (root only: ok() is false otherwise); unmounted
// on destruction.
class TmpfsMount {
public:
    TmpfsMount(const std::filesystem::path& where, const char* size) : where_(where) {
        std::filesystem::create_directories(where);
        mounted_ = ::mount("tmpfs", where.c_str(), "tmpfs", 0, (std::string("size=") + size).c_str()) == 0;
    }
    ~TmpfsMount() {
        if (mounted_) ::umount2(where_.c_str(), MNT_DETACH);
    }
    TmpfsMount(const TmpfsMount&) = delete;
    TmpfsMount& operator=(const TmpfsMount&) = delete;
    bool ok() const { return mounted_; }
    bool remount_read_only() { return ::mount("tmpfs", where_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, nullptr) == 0; }
    bool remount_read_write() { return ::mount("tmpfs", where_.c_str(), "tmpfs", MS_REMOUNT, nullptr) == 0; }

private:
    std::filesystem::path where_;
    bool mounted_ = false;
};

// The chain property; returns the current counter k (0 = no file yet), or -1 when broken.
inline int chain_of(const SensorFile& f) {
    if (!f.current) return f.history.empty() ? 0 : -1;
    const int k = static_cast<int>(f.current->calibration.bias_uT.x());
    for (std::size_t i = 0; i < f.history.size(); ++i)
        if (static_cast<int>(f.history[i].calibration.bias_uT.x()) != k - 1 - static_cast<int>(i)) return -1;
    return k;
}

// Files in dir whose name contains part (temporaries, journals).
inline int count_files(const std::filesystem::path& dir, const std::string& part) {
    int n = 0;
    for (auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().filename().string().find(part) != std::string::npos) ++n;
    return n;
}

}  // namespace magcald::test
