#pragma once
// Where the geomagnetic model files (<dir>/<name>.wmm + <dir>/<name>.wmm.cof, GeographicLib's format)
// are looked for, first match wins:
//   1. an explicit directory (config `[magnetic_model] path`, `magcalctl field --model-dir`);
//      when given, it is the only candidate: a wrong explicit path is an error, not a silent fallback;
//   2. $GEOGRAPHICLIB_MAGNETIC_PATH (GeographicLib's own variable); it is shared with other GeographicLib
//      programs and may point at a directory with other models only, so a miss there falls through to 3.
//      (the directory actually used is reported: GeomagneticField::model_dir);
//   3. the installed data directory, ${MAGCAL_DATA_INSTALL_DIR}/magnetic;
//   4. the build tree copy (<build>/data/magnetic), then the source tree (data/magnetic).
#include <optional>
#include <string>
#include <vector>

#include "common/result.hpp"

namespace magcal::geo {

struct ModelSearch {
    std::string explicit_dir;                 // empty = not given
    std::optional<std::string> env_dir;       // value of $GEOGRAPHICLIB_MAGNETIC_PATH; nullopt = unset
    std::vector<std::string> built_in_dirs;   // 3. and 4. above
};

// The compiled-in candidates and the process environment.
ModelSearch default_model_search(const std::string& explicit_dir = "");

// The ordered list of directories the search will try.
std::vector<std::string> candidate_dirs(const ModelSearch& search);

// First directory holding both files of model `name`. Error code "model_not_found" lists every
// directory tried; "bad_model_name" for names that are not a plain file stem.
Result<std::string> locate_model_dir(const std::string& name, const ModelSearch& search);

}  // namespace magcal::geo
