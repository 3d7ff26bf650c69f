#pragma once
// Checks of the store's save chain for the store tests that kill, fill and abuse it: each test's
// records carry their save counter k as bias x, so a file's current k and history k-1, k-2, ... show
// whether a save was lost or half-applied.
#include <filesystem>
#include <string>

#include "core/store.hpp"

namespace magcald::test {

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
