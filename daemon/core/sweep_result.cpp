#include "sweep_result.hpp"

#include <cmath>

namespace magcald {

// Mode heading: against the given headings; mode level: against the turn's own fit. Empty when unknown.
DeviationCard deviation_card(const magcal::DeviationTable& t) {
    DeviationCard c;
    for (int i = 0; i < magcal::kDeviationBins; ++i) {
        const double h = t.heading_deg[std::size_t(i)];
        if (std::isfinite(t.after_deg[std::size_t(i)])) c.after.emplace_back(h, t.after_deg[std::size_t(i)]);
        if (std::isfinite(t.before_deg[std::size_t(i)])) c.before.emplace_back(h, t.before_deg[std::size_t(i)]);
    }
    if (t.after_coefficients.valid()) c.after_coefficients.assign(t.after_coefficients.abcde.begin(), t.after_coefficients.abcde.end());
    if (t.before_coefficients.valid())
        c.before_coefficients.assign(t.before_coefficients.abcde.begin(), t.before_coefficients.abcde.end());
    return c;
}

void fill_provenance(const SweepResult& r, Provenance& p) {
    p.field_norm_source = r.field_norm_source;
    p.field_norm_uT = r.calibration.field_norm_uT;
    copy_fit_figures(r, p);
    p.residual_rms_uT = std::isfinite(r.residual_rms_uT) ? r.residual_rms_uT : 0.0;
    p.coverage = std::isfinite(r.coverage) ? r.coverage : 0.0;
    p.conditioning = std::isfinite(r.conditioning) ? r.conditioning : 0.0;
    p.mode = r.mode;
    p.determined = r.determined;
    p.deviation = r.deviation ? deviation_card(*r.deviation) : DeviationCard{};
}

void show_provenance(const Provenance& p, SensorView& v) {
    v.verdict = p.verdict;
    v.reasons = reason_names(p.reasons);
    v.coverage = p.coverage;
    v.calibration_mode = p.mode;
    v.determined = p.determined;
    v.deviation = p.deviation;
}

}  // namespace magcald
