// Cycle assembly: watermarks of the bus workers and the stamp before which every cycle is whole.
#include "cycle_assembly.hpp"

#include <algorithm>
#include <cmath>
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

SampleBatch& CycleBuffer::piece(std::int64_t t_ns) {
    // Pending cycles are few (one, two while a bus lags): from the newest, where a new piece belongs.
    auto it = pending_.end();
    while (it != pending_.begin() && std::prev(it)->t_ns > t_ns) --it;
    if (it != pending_.begin() && std::prev(it)->t_ns == t_ns) return *std::prev(it);
    SampleBatch b;
    if (!spare_.empty()) {
        b = std::move(spare_.back());
        spare_.pop_back();
    }
    b.t_ns = t_ns;
    b.entries.clear();
    b.array_heading_deg = b.true_heading_deg = b.heading_accuracy_deg = std::numeric_limits<double>::quiet_NaN();
    return *pending_.insert(it, std::move(b));
}

void CycleBuffer::release(std::int64_t complete_before_ns, std::int64_t stale_before_ns, std::vector<SampleBatch>& out) {
    const std::int64_t before = std::max(complete_before_ns, stale_before_ns);
    std::size_t n = 0;
    while (n < pending_.size() && pending_[n].t_ns < before) out.push_back(std::move(pending_[n++]));
    pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
}

void CycleBuffer::recycle(std::vector<SampleBatch>& out) {
    for (SampleBatch& b : out) spare_.push_back(std::move(b));
    out.clear();
}

void CycleBuffer::clear() { recycle(pending_); }

}  // namespace magcald
