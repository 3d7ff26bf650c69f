#pragma once
// What is stored and shown of a sweep result, derived in one place: the result's fields of the
// provenance it is stored with (fill_provenance), and from a provenance the calibration fields of a
// sensor's view (show_provenance). The view of a finished, not yet accepted result is the view of the
// provenance it would be stored with; the deviation table becomes a card only here (deviation_card).
#include "heading/deviation.hpp"
#include "service_types.hpp"
#include "store.hpp"
#include "sweep_types.hpp"

namespace magcald {

// (heading, deviation) of the bins with data and Smith's A–E when valid, after and before.
DeviationCard deviation_card(const magcal::DeviationTable& table);

// The reasons as the provenance keeps them (codes) and as the SweepReport shows them (names).
inline void copy_reasons(const std::vector<ReasonCode>& from, std::vector<ReasonCode>& to) { to = from; }
inline void copy_reasons(const std::vector<ReasonCode>& from, std::vector<std::string>& to) { to = reason_names(from); }

// The fit's figures that the stored provenance and the pending SweepReport both carry, copied in one
// place: verdict, reasons, σ̂, samples kept and used (the rest differs: the provenance stores non-finite
// figures as 0, the report shows them as they are).
template <class Out>
void copy_fit_figures(const SweepResult& r, Out& out) {
    out.verdict = r.verdict;
    copy_reasons(r.reasons, out.reasons);
    out.sigma_uT = r.sigma_uT;
    out.samples = r.samples;
    out.used_samples = r.used_samples;
}

// The provenance's fields that come from the result: the field norm and its source, samples, verdict,
// reasons, σ̂ and the other figures (non-finite ones as 0: the file holds numbers), mode, the parameters
// determined and the deviation card. When, where, who and forced are the caller's.
void fill_provenance(const SweepResult& result, Provenance& provenance);

// The view's fields that come from the calibration's provenance: verdict, reasons, coverage, mode,
// the parameters determined and the deviation card.
void show_provenance(const Provenance& provenance, SensorView& view);

}  // namespace magcald
