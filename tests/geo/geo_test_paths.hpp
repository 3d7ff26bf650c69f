#pragma once
// The shipped model directory in the source tree (data/magnetic), used explicitly by the tests so that
// an installed copy or $GEOGRAPHICLIB_MAGNETIC_PATH on the test machine cannot change what is tested.
#include <string>

inline std::string shipped_model_dir() { return std::string(MAGCAL_SOURCE_DIR) + "/data/magnetic"; }
