#pragma once
// The life of a calibration sweep as one transition table: every state change of a sweep is an event
// looked up here (Sweep::transition, calibration_session.hpp), and every command the sweep's state may
// refuse asks the same table first (CalibrationController::allow).
//
//   from                 event     to          what
//   idle|fitted|accepted start     collecting  StartCalibration (a new sweep replaces a finished one)
//   |failed|cancelled
//   collecting           record    collecting  a command's input for the collector (NextHeading's hold)
//   collecting           complete  fitted      thresholds met, or ended (AcceptCalibration in mode heading)
//                                              with at least one sensor fitted
//   collecting           fail      failed      timed out, no sensor fitted, or no sensor selected
//   collecting|fitted    cancel    cancelled   CancelCalibration: the calibrations in force stay
//   fitted|accepted      accept    accepted    AcceptCalibration of some results (again: of the others)
#include <array>
#include <optional>

namespace magcald {

enum class SweepState { idle, collecting, fitted, accepted, failed, cancelled };
const char* to_string(SweepState state);   // "idle", "collecting", ...

enum class SweepEvent { start, record, complete, fail, cancel, accept };

struct SweepTransition {
    SweepState from;
    SweepEvent event;
    SweepState to;
};

inline constexpr std::array<SweepTransition, 12> kSweepTransitions{{
    {SweepState::idle, SweepEvent::start, SweepState::collecting},
    {SweepState::fitted, SweepEvent::start, SweepState::collecting},
    {SweepState::accepted, SweepEvent::start, SweepState::collecting},
    {SweepState::failed, SweepEvent::start, SweepState::collecting},
    {SweepState::cancelled, SweepEvent::start, SweepState::collecting},
    {SweepState::collecting, SweepEvent::record, SweepState::collecting},
    {SweepState::collecting, SweepEvent::complete, SweepState::fitted},
    {SweepState::collecting, SweepEvent::fail, SweepState::failed},
    {SweepState::collecting, SweepEvent::cancel, SweepState::cancelled},
    {SweepState::fitted, SweepEvent::cancel, SweepState::cancelled},
    {SweepState::fitted, SweepEvent::accept, SweepState::accepted},
    {SweepState::accepted, SweepEvent::accept, SweepState::accepted},
}};

// The state `event` leads to from `from`; none when the table has no such transition.
constexpr std::optional<SweepState> next_state(SweepState from, SweepEvent event) {
    for (const SweepTransition& t : kSweepTransitions)
        if (t.from == from && t.event == event) return t.to;
    return std::nullopt;
}

}  // namespace magcald
