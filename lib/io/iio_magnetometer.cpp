#include "io/iio_magnetometer.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/hmc58xx_variant.hpp"

namespace magcal::io {
namespace {

namespace fs = std::filesystem;

bool read_text(const fs::path& p, std::string& out) {
    std::ifstream in(p);
    if (!in) return false;
    std::ostringstream ss;
    ss << in.rdbuf();
    out = ss.str();
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    return true;
}

Result<double> read_number(const fs::path& p) {
    std::string text;
    if (!read_text(p, text)) return Error{"no_device", "cannot read " + p.string()};
    try {
        std::size_t used = 0;
        const double v = std::stod(text, &used);
        if (used != text.size()) throw std::invalid_argument(text);
        return v;
    } catch (const std::exception&) {
        return Error{"io", p.string() + ": expected a number, read \"" + text + "\""};
    }
}

}  // namespace

Result<IioMagnetometer> IioMagnetometer::open(const std::string& devices_root, const std::string& device,
                                              double scale_correction) {
    IioMagnetometer m;
    m.dir_ = (fs::path(devices_root) / device).string();
    m.scale_correction_ = scale_correction;
    if (!read_text(fs::path(m.dir_) / "name", m.name_)) return Error{"no_device", "no IIO device at " + m.dir_};
    if (!fs::exists(fs::path(m.dir_) / "in_magn_x_raw"))
        return Error{"invalid", m.dir_ + " (" + m.name_ + ") has no in_magn_x_raw: not a magnetometer"};
    return m;
}

Result<std::string> IioMagnetometer::find_by_name(const std::string& devices_root, const std::string& name) {
    std::error_code ec;
    std::string best;
    for (const auto& entry : fs::directory_iterator(devices_root, ec)) {
        const std::string dev = entry.path().filename().string();
        if (dev.rfind("iio:device", 0) != 0) continue;
        std::string n;
        if (read_text(entry.path() / "name", n) && n == name && (best.empty() || dev < best)) best = dev;
    }
    if (best.empty()) return Error{"no_device", "no IIO device named \"" + name + "\" under " + devices_root};
    return best;
}

Result<Vec3> IioMagnetometer::read_uT(std::array<std::int32_t, 3>* raw_out) const {
    const fs::path dir(dir_);
    Vec3 v;
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
        auto raw = read_number(dir / ("in_magn_" + std::string(axes[i]) + "_raw"));
        if (!raw) return raw.error();
        if (raw_out) (*raw_out)[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(raw.value());
        // Shared scale for this driver; other drivers have per-axis scales (support both names).
        const fs::path per_axis = dir / ("in_magn_" + std::string(axes[i]) + "_scale");
        auto scale = read_number(fs::exists(per_axis) ? per_axis : dir / "in_magn_scale");
        if (!scale) return scale.error();
        v[i] = raw.value() * scale.value() * scale_correction_ * kMicroteslaPerGauss;
    }
    return v;
}

Status IioMagnetometer::set_sampling_frequency(double hz) const {
    const fs::path dir(dir_);
    std::string available;
    if (!read_text(dir / "sampling_frequency_available", available))
        return Status::fail("invalid", dir_ + " lists no sampling_frequency_available");
    std::istringstream ss(available);
    std::string token;
    while (ss >> token) {
        double v = 0;
        try { v = std::stod(token); } catch (const std::exception&) { continue; }
        if (std::abs(v - hz) < 1e-6 * std::max(1.0, hz)) {
            const fs::path target =
                fs::exists(dir / "in_magn_sampling_frequency") ? dir / "in_magn_sampling_frequency" : dir / "sampling_frequency";
            std::ofstream out(target);
            out << token << '\n';
            if (!out) return Status::fail("permission", "cannot write " + target.string());
            return {};
        }
    }
    return Status::fail("invalid", "rate not offered by " + dir_ + " (available: " + available + ")");
}

}  // namespace magcal::io
