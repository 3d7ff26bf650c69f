#pragma once
// Inter-sensor alignment and array boresight by Wahba's problem.
//
// WHY: a magnitude-only (symmetric-root) calibration returns h = U·h_true with an unknown rotation U per
// sensor (als.md §4.3: for the paper's Table 3, U is 1.116° about −z). The configured mountings are also
// only as good as the hand that typed them.
//
// WAHBA (Wahba 1965; SVD solution, Markley 1988): given pairs (v_t, r_t), the rotation R minimising
// Σ w_t |r_t − R v_t|² is  R = U diag(1, 1, det U · det V) Vᵀ  with  B = Σ w_t r_t v_tᵀ = U S Vᵀ.
// It is unique when s₂ + d·s₃ > 0 (d = det U det V); we call the problem observable when
// (s₂ + d·s₃)/s₁ ≥ min_condition — a single direction (a platform that did not move) is not.
//
// INTER-SENSOR ALIGNMENT (estimate_alignment): from simultaneous calibrated samples of all sensors,
// already in the platform frame by their configured mountings, find each sensor's rotation Q_i so that
// Q_i·v_i,t agree with the array: reference r_t = coordinate-wise median over sensors (first pass, robust
// to one wrong mounting), then the mean of the aligned non-gross sensors (iterated). Finally the common
// part (chordal mean of the Q_i over the non-gross sensors) is removed, so the array frame is the mean of
// the configured mountings: only RELATIVE rotations are observable from the sensors themselves.
// A sensor whose |Q_i| exceeds gross_error_deg has a wrong mounting in its config: it is reported
// (gross_error, with the rotation found) and apply_alignment() refuses to fold it in.
//
// BORESIGHT (estimate_boresight): the common rotation of the whole array against the platform's true
// axes needs an attitude reference (GNSS/INS headings, a surveyed turn): Wahba between the consensus
// vectors and R_tᵀ·f_ned. This is what removes the symmetric-root rotation U that all sensors share.
#include <string>
#include <vector>

#include "common/types.hpp"

namespace magcal {

struct WahbaResult {
    Mat3 rotation = Mat3::Identity();   // R: R·v ≈ r
    double angle_deg = 0.0;             // rotation angle of R
    Vec3 axis = Vec3::UnitZ();          // unit rotation axis (arbitrary for angle 0)
    double rms_residual_uT = 0.0;       // √(Σ w |r − R v|² / Σ w)
    double condition = 0.0;             // (s₂ + d·s₃)/s₁
    bool observable = false;            // condition ≥ min_condition and ≥ 2 pairs
};

WahbaResult solve_wahba(const std::vector<Vec3>& v, const std::vector<Vec3>& r,
                        const std::vector<double>* weights = nullptr, double min_condition = 1e-3);

struct AlignmentOptions {
    double gross_error_deg = 10.0;   // |Q_i| above this: the configured mounting is wrong, not refined
    double min_condition = 1e-3;
    int iterations = 5;
};

struct SensorAlignment {
    Mat3 rotation = Mat3::Identity();   // Q_i, platform frame: v_aligned = Q_i · mounting_i · h_i
    double angle_deg = 0.0;
    Vec3 axis = Vec3::UnitZ();
    double rms_residual_uT = 0.0;       // against the array reference after alignment
    bool observable = false;
    bool gross_error = false;           // angle_deg > gross_error_deg
    std::string message;                // for a person: what was found, what to do
};

struct AlignmentResult {
    bool ok = false;                    // at least two sensors aligned, none unobservable among them
    std::vector<SensorAlignment> sensors;
    int reference_sensors = 0;          // non-gross sensors defining the array frame
    std::string message;
};

// samples[t][i]: sensor i's calibrated field at time t in the platform frame (configured mounting applied,
// no alignment), µT; valid[t][i] (optional, same shape) marks samples to use.
AlignmentResult estimate_alignment(const std::vector<std::vector<Vec3>>& samples,
                                   const std::vector<std::vector<char>>* valid = nullptr,
                                   const AlignmentOptions& options = {});

// The new alignment of a sensor: Q_i (composed with nothing else), or the identity (unchanged mounting)
// when the result is gross or unobservable. Returns false when it refused.
bool apply_alignment(const SensorAlignment& a, Mat3& alignment_out);

// Boresight: rotation B with B·consensus_t ≈ attitude_tᵀ·field_ned (attitude: platform -> NED). Apply it to
// every sensor: alignment_i ← B·alignment_i.
WahbaResult estimate_boresight(const std::vector<Vec3>& consensus_platform_uT,
                               const std::vector<Quat>& attitude_platform_to_ned, const Vec3& field_ned_uT,
                               double min_condition = 1e-3);

}  // namespace magcal
