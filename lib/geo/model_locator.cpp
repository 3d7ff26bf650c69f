#include "geo/model_locator.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace magcal::geo {

ModelSearch default_model_search(const std::string& explicit_dir) {
    ModelSearch s;
    s.explicit_dir = explicit_dir;
    if (const char* env = std::getenv("GEOGRAPHICLIB_MAGNETIC_PATH"); env != nullptr && *env != '\0')
        s.env_dir = env;
    s.built_in_dirs = {MAGCAL_GEO_INSTALLED_DIR, MAGCAL_GEO_BUILD_DIR, MAGCAL_GEO_SOURCE_DIR};
    return s;
}

std::vector<std::string> candidate_dirs(const ModelSearch& search) {
    if (!search.explicit_dir.empty()) return {search.explicit_dir};
    std::vector<std::string> dirs;
    if (search.env_dir) dirs.push_back(*search.env_dir);
    dirs.insert(dirs.end(), search.built_in_dirs.begin(), search.built_in_dirs.end());
    return dirs;
}

Result<std::string> locate_model_dir(const std::string& name, const ModelSearch& search) {
    // A name is a file stem: no separators, no "..", so it cannot escape the directory.
    if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
        return Error{"bad_model_name", "magnetic model name '" + name + "' is not a plain name such as wmm2025"};
    std::string tried;
    for (const auto& dir : candidate_dirs(search)) {
        std::error_code ec;
        const auto base = std::filesystem::path(dir) / name;
        const bool meta = std::filesystem::is_regular_file(base.string() + ".wmm", ec);
        const bool coef = std::filesystem::is_regular_file(base.string() + ".wmm.cof", ec);
        if (meta && coef) return dir;
        tried += (tried.empty() ? "" : ", ") + dir;
    }
    return Error{"model_not_found", "magnetic model '" + name + "' (" + name + ".wmm and " + name +
                                        ".wmm.cof) not found in: " + (tried.empty() ? "(no directory)" : tried)};
}

}  // namespace magcal::geo
