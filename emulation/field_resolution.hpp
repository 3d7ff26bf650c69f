#pragma once
// The Earth field an emulation file asks for: `platform.location` (with its date) is evaluated with the
// geomagnetic model (WMM2025 by default, found as lib/geo's locator finds it), so the emulated sensors see
// the same field the daemon's [location] predicts. `field_ned_uT`, when also given, is the fallback used
// only if the model cannot be found; with neither a model nor a fallback the file is refused.
#include "common/result.hpp"
#include "emulation/emulation_config.hpp"

namespace magcal::emu {

// Sets config.field_ned_uT from config.location when a location is given. Error code: "field_unresolved".
Status resolve_field(EmulationConfig& config);

}  // namespace magcal::emu
