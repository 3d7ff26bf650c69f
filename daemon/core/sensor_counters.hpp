#pragma once
// Counters of one sensor's acquisition, monotonically increasing for the sensor's lifetime in the
// process (the Service carries them over when the bus workers are replaced).
#include <cstdint>

namespace magcald {

struct SensorCounters {
    std::uint64_t samples = 0;           // good samples delivered
    std::uint64_t errors = 0;            // failed transfers/reads, all kinds
    std::uint64_t no_ack = 0;            // of which: no acknowledge
    std::uint64_t timeouts = 0;          // of which: bus timeouts
    std::uint64_t other_errors = 0;      // of which: anything else (io, busy, arbitration, identity, config)
    std::uint64_t overflows = 0;         // samples with the overflow code (dropped)
    std::uint64_t not_ready = 0;         // deadline came but the chip had no new data
    std::uint64_t stuck = 0;             // times the data stopped changing
    std::uint64_t missed_deadlines = 0;  // a deadline passed before its read could start
    std::uint64_t late_wakeups = 0;      // of which: already passed when the kernel woke the worker (the machine's load)
    std::uint64_t faults = 0;            // transitions to faulted
    std::uint64_t recoveries = 0;        // transitions faulted -> ok

    SensorCounters& operator+=(const SensorCounters& o) {
        samples += o.samples;
        errors += o.errors;
        no_ack += o.no_ack;
        timeouts += o.timeouts;
        other_errors += o.other_errors;
        overflows += o.overflows;
        not_ready += o.not_ready;
        stuck += o.stuck;
        missed_deadlines += o.missed_deadlines;
        late_wakeups += o.late_wakeups;
        faults += o.faults;
        recoveries += o.recoveries;
        return *this;
    }
};

}  // namespace magcald
