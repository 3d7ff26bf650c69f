#pragma once
// Cycle assembly: the events the bus workers queued, walked as acquisition cycles (the events of one
// deadline stamp: a bus's sensors are read together), and how far the cycles are whole (each worker's
// watermark). Loop thread only; the scratch vectors are reused, no allocation per sample.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "acquisition.hpp"
#include "sample_queue.hpp"

namespace magcald {

class CycleAssembly {
public:
    // Drains `queue` and walks its events in order: on_event(event) for every event but a watermark
    // (returns true for a usable sample), then on_cycle(t_ns, the cycle's events) once per cycle that had
    // a usable sample. Watermarks are noted here. A cycle straddling two drains comes as two cycles with
    // the same t_ns.
    template <typename OnEvent, typename OnCycle>
    void drain(SampleQueue& queue, OnEvent&& on_event, OnCycle&& on_cycle) {
        events_.clear();
        queue.drain(events_);
        std::size_t i = 0;
        while (i < events_.size()) {
            if (events_[i].kind == AcqEventKind::watermark) {
                note_watermark(events_[i++]);
                continue;
            }
            std::size_t j = i;
            const std::int64_t t = events_[i].t_ns;
            bool any_sample = false;
            for (; j < events_.size() && (events_[j].t_ns == t || events_[j].kind == AcqEventKind::watermark); ++j) {
                if (events_[j].kind == AcqEventKind::watermark) note_watermark(events_[j]);
                else any_sample |= on_event(events_[j]);
            }
            if (any_sample) on_cycle(t, std::span<const AcqEvent>(events_.data() + i, j - i));
            i = j;
        }
    }

    // Every cycle stamped before this is whole: the earliest watermark of the running bus workers (a
    // worker not heard from yet holds everything back). Without acquisition: everything is.
    std::int64_t complete_before(const Acquisition* acquisition);

private:
    void note_watermark(const AcqEvent& e);

    std::vector<AcqEvent> events_;                                     // scratch of drain()
    std::vector<std::pair<std::uint32_t, std::int64_t>> watermarks_;   // bus worker id -> its latest watermark
    std::vector<std::uint32_t> live_buses_;                            // scratch of complete_before()
};

}  // namespace magcald
