// Cycle assembly: watermarks of the bus workers and the stamp before which every cycle is whole.
#include "cycle_assembly.hpp"

#include <algorithm>
#include <limits>

namespace magcald {

void CycleAssembly::note_watermark(const AcqEvent& e) {
    for (auto& [bus, t] : watermarks_)
        if (bus == e.sensor_id) {
            t = e.t_ns;
            return;
        }
    watermarks_.emplace_back(e.sensor_id, e.t_ns);
}

std::int64_t CycleAssembly::complete_before(const Acquisition* acquisition) {
    if (!acquisition) return std::numeric_limits<std::int64_t>::max();
    acquisition->bus_ids(live_buses_);
    std::erase_if(watermarks_, [&](const auto& w) { return std::find(live_buses_.begin(), live_buses_.end(), w.first) == live_buses_.end(); });
    std::int64_t before = std::numeric_limits<std::int64_t>::max();
    for (std::uint32_t bus : live_buses_) {
        auto w = std::find_if(watermarks_.begin(), watermarks_.end(), [&](const auto& x) { return x.first == bus; });
        before = std::min(before, w == watermarks_.end() ? std::int64_t{0} : w->second);
    }
    return before;
}

}  // namespace magcald
