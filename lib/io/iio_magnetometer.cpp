#include "io/iio_magnetometer.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "io/hmc58xx_variant.hpp"
#include "io/sysfs_attribute.hpp"

namespace magcal::io {
namespace {

namespace fs = std::filesystem;

bool present(const fs::path& p) {
    std::error_code ec;
    return fs::exists(fs::symlink_status(p, ec)) && !ec;   // a dangling or hostile symlink counts: reading it says why
}

std::string number_text(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

}  // namespace

Result<IioMagnetometer> IioMagnetometer::open(const std::string& devices_root, const std::string& device,
                                              std::optional<double> scale_uT_per_count) {
    IioMagnetometer m;
    m.dir_ = (fs::path(devices_root) / device).string();
    if (scale_uT_per_count && !(*scale_uT_per_count >= kMinMicroteslaPerCount && *scale_uT_per_count <= kMaxMicroteslaPerCount))
        return Error{"invalid", "scale " + number_text(*scale_uT_per_count) + " µT per count is outside " +
                                    number_text(kMinMicroteslaPerCount) + ".." + number_text(kMaxMicroteslaPerCount)};
    m.override_uT_per_count_ = scale_uT_per_count;
    const std::string name_file = (fs::path(m.dir_) / "name").string();
    if (!present(name_file)) return Error{"no_device", "no IIO device at " + m.dir_};
    auto name = read_sysfs_attribute(name_file);
    if (!name) return name.error();
    m.name_ = std::move(name.value());
    m.quirk_ = find_iio_quirk(m.name_);
    if (!present(fs::path(m.dir_) / "in_magn_x_raw"))
        return Error{"invalid", m.dir_ + " (" + m.name_ + ") has no in_magn_x_raw: not a magnetometer"};
    return m;
}

Result<std::string> IioMagnetometer::find_by_name(const std::string& devices_root, const std::string& name) {
    std::error_code ec;
    std::string best;
    for (const auto& entry : fs::directory_iterator(devices_root, ec)) {
        const std::string dev = entry.path().filename().string();
        if (dev.rfind("iio:device", 0) != 0) continue;
        auto n = read_sysfs_attribute((entry.path() / "name").string());
        if (n && n.value() == name && (best.empty() || dev < best)) best = dev;
    }
    if (best.empty()) return Error{"no_device", "no IIO device named \"" + name + "\" under " + devices_root};
    return best;
}

std::string IioMagnetometer::scale_source() const {
    if (override_uT_per_count_) return "iio_scale " + number_text(*override_uT_per_count_) + " µT per count (configured)";
    if (quirk_ && quirk_->scale_factor != 1.0)
        return "in_magn_scale × " + number_text(quirk_->scale_factor) + " while below " + number_text(quirk_->applies_below_gauss_per_count) +
               " G per count (" + std::string(quirk_->why) + ")";
    return "in_magn_scale (gauss per count)";
}

Result<double> IioMagnetometer::uT_per_count(const std::string& scale_file) const {
    if (override_uT_per_count_) return *override_uT_per_count_;
    auto text = read_sysfs_attribute(scale_file);
    if (!text) return text.error();
    auto scale = parse_iio_scale(text.value(), scale_file);
    if (!scale) return scale.error();
    double gauss = scale.value();
    if (quirk_ && gauss < quirk_->applies_below_gauss_per_count) gauss *= quirk_->scale_factor;
    const double uT = gauss * kMicroteslaPerGauss;
    if (!(uT >= kMinMicroteslaPerCount && uT <= kMaxMicroteslaPerCount))
        return Error{"io", scale_file + ": scale " + text.value() + " gives " + number_text(uT) + " µT per count, outside the " +
                               number_text(kMinMicroteslaPerCount) + ".." + number_text(kMaxMicroteslaPerCount) +
                               " of any magnetometer (set iio_scale if the driver is wrong)"};
    return uT;
}

Result<Vec3> IioMagnetometer::read_uT(std::array<std::int32_t, 3>* raw_out) const {
    const fs::path dir(dir_);
    const std::int32_t limit = quirk_ ? quirk_->raw_limit : kDefaultIioRawLimit;
    Vec3 v;
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
        const std::string raw_file = (dir / ("in_magn_" + std::string(axes[i]) + "_raw")).string();
        auto text = read_sysfs_attribute(raw_file);
        if (!text) return text.error();
        auto raw = parse_iio_raw(text.value(), limit, raw_file);
        if (!raw) return raw.error();
        if (raw_out) (*raw_out)[static_cast<std::size_t>(i)] = raw.value();
        // Shared scale for this driver; other drivers have per-axis scales (support both names).
        const fs::path per_axis = dir / ("in_magn_" + std::string(axes[i]) + "_scale");
        auto scale = uT_per_count((present(per_axis) ? per_axis : dir / "in_magn_scale").string());
        if (!scale) return scale.error();
        v[i] = raw.value() * scale.value();
    }
    return v;
}

Status IioMagnetometer::set_sampling_frequency(double hz) const {
    const fs::path dir(dir_);
    auto available = read_sysfs_attribute((dir / "sampling_frequency_available").string());
    if (!available) return Status::fail("invalid", dir_ + " lists no sampling_frequency_available");
    std::istringstream ss(available.value());
    std::string token;
    while (ss >> token) {
        char* end = nullptr;
        const double v = std::strtod(token.c_str(), &end);
        if (end == token.c_str() || *end != '\0' || !std::isfinite(v)) continue;
        if (std::abs(v - hz) < 1e-6 * std::max(1.0, hz)) {
            const fs::path target =
                present(dir / "in_magn_sampling_frequency") ? dir / "in_magn_sampling_frequency" : dir / "sampling_frequency";
            if (auto st = write_sysfs_attribute(target.string(), token + "\n"); !st)
                return Status::fail("permission", st.error().message);
            return {};
        }
    }
    return Status::fail("invalid", "rate not offered by " + dir_ + " (available: " + available.value() + ")");
}

}  // namespace magcal::io
