#pragma once
// Cycle assembly: the events the bus workers queued, walked as acquisition cycles (the events of one
// deadline stamp: a bus's sensors are read together), and how far the cycles are whole (each worker's
// watermark), then the pieces of one cycle (from several buses, or from two drains) merged into one
// whole SampleBatch, held until the watermarks pass it. Loop thread only; the scratch vectors and the
// batches are reused, no allocation per sample.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "acquisition.hpp"
#include "sample_queue.hpp"
#include "service_types.hpp"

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

// Cycles being assembled for the stream: pieces of one stamp merged into one batch, released whole.
class CycleBuffer {
public:
    // The pending batch of cycle t_ns (created empty, its headings NaN, when it is the first piece).
    SampleBatch& piece(std::int64_t t_ns);
    // Moves every pending cycle stamped before complete_before_ns (whole), or before stale_before_ns (a
    // stalled bus: sent without its part), to the end of `out`, oldest first.
    void release(std::int64_t complete_before_ns, std::int64_t stale_before_ns, std::vector<SampleBatch>& out);
    // Takes back the batches of an earlier release (their memory is reused) and empties `out`.
    void recycle(std::vector<SampleBatch>& out);
    void clear();                               // nobody streams: drop what is pending
    bool empty() const { return pending_.empty(); }

private:
    std::vector<SampleBatch> pending_;          // by t_ns, ascending
    std::vector<SampleBatch> spare_;            // emptied batches that keep their entries' capacity
};

}  // namespace magcald
