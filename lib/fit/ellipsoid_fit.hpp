#pragma once
// Ellipsoid (and sphere) fits of raw magnetometer samples from a MomentAccumulator, as als.md specifies:
//   als    ALS2, adjusted least squares with unknown noise variance (als.md §3): ŝ = first zero of
//          φ(s) = λ_min(Ψ0 + sΨ1 + s²Ψ2) on [0, λ_min(C)] (§3.4, root finder R1 = bisection, tested with a
//          Cholesky factorisation: Ψ(s) ≻ 0 ⇔ φ(s) > 0), β̂ = eigenvector of λ_min(Ψ(ŝ)) (§3.5).
//   ols    ordinary algebraic least squares, s = 0 (§6), in the same normalised frame.
//   sphere hard iron only: ‖x − b‖ = R, algebraic least squares (no soft iron, no noise correction);
//          for data that cannot support a full ellipsoid. The correction is (Hm/R)·I.
// From β̂ the sign-invariant route of §4.1 gives the centre b, E_x, and the symmetric root
// A⁻¹ = (Hm² E_x)^½ and A = (A⁻¹)⁻¹; σ̂ = ρ·√ŝ (§4.4).
// Field norm Hm: given, or estimated as the geometric mean radius of the ellipsoid, det(E_x)^(−1/6).
// Cost: O(1) in the number of samples (35 moments → 10×10 matrices → ~50 Cholesky tests + 2 eigen-solves).
#include <optional>
#include <string_view>

#include "common/result.hpp"
#include "common/types.hpp"
#include "fit/als_matrices.hpp"
#include "fit/moment_accumulator.hpp"
#include "model/calibration.hpp"

namespace magcal {

enum class FitMethod { als, ols, sphere };

std::string_view to_string(FitMethod m);
std::optional<FitMethod> fit_method_from_string(std::string_view s);

struct EllipsoidFit {
    FitMethod method = FitMethod::als;
    std::int64_t samples = 0;
    Vec3 bias_uT = Vec3::Zero();          // b (centre of the ellipsoid)
    Mat3 correction = Mat3::Identity();   // A⁻¹, symmetric positive definite
    Mat3 distortion = Mat3::Identity();   // A = (A⁻¹)⁻¹ (the symmetric polar factor, als.md §4.3)
    Mat3 shape = Mat3::Identity();        // E_x: (x − b)ᵀ E_x (x − b) = 1 (raw units, µT⁻²)
    double field_norm_uT = 0.0;           // Hm the correction is scaled to
    bool field_norm_estimated = false;    // true: Hm = geometric mean radius det(E_x)^(−1/6)
    double sigma_uT = 0.0;                // ALS: σ̂ = ρ√ŝ; ols/sphere: 0 (no noise model)
    double sigma_dof_corrected_uT = 0.0;  // σ̂·√(N/(N−9)) (als.md §4.4, empirical, ALS only)
    double s_hat = 0.0;                   // ŝ, noise variance in normalised units (ALS)
    double lambda_min_psi0 = 0.0;         // λ_min(Ψ(0)) (normalised, sums not averages)
    // Conditioning: λ2/λ_max of Ψ(ŝ) (als/ols, als.md §7 row 6: warn < 1e-3, reject < 1e-4);
    // for sphere: λ_min/λ_max of its 4×4 normal matrix.
    double conditioning = 0.0;
    bool root_fallback = false;           // als.md §7 row 4: no sign change in the bracket → OLS result
    Vec3 data_mean_uT = Vec3::Zero();     // x̄ of the normalisation (als.md §2)
    double data_rms_radius_uT = 0.0;      // ρ

    Calibration calibration() const;
};

// Fits the accumulated samples. Errors (code, sentence): too_few_samples (N < 10, sphere: N < 4),
// invalid_samples (moments overflowed), degenerate_samples (no spread: all samples equal),
// not_an_ellipsoid (hyperboloid, imaginary or
// degenerate quadric; sphere: R² ≤ 0), invalid_field_norm (given Hm not finite and > 0).
Result<EllipsoidFit> fit_ellipsoid(const MomentAccumulator& acc, FitMethod method = FitMethod::als,
                                   std::optional<double> field_norm_uT = std::nullopt);

// Building blocks, exposed for tests and diagnostics (normalised coordinates).
struct AlsRoot {
    double s = 0.0;            // ŝ
    double phi0 = 0.0;         // λ_min(Ψ0)
    bool below_resolution = false;  // fact 1 of als.md §3.4: φ(0) ≤ 1e-13‖Ψ0‖, ŝ = 0
    bool bracket_failed = false;    // φ(upper) > 0 (als.md §7 row 4)
};
// R1 bisection on [0, upper] until hi − lo ≤ 1e-12·hi.
AlsRoot find_als_root(const PsiMatrices& psi, double upper);
// φ(s) = λ_min(Ψ(s)).
double als_phi(const PsiMatrices& psi, double s);

}  // namespace magcal
