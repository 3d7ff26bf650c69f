#pragma once
// Adjusted least squares for a planar ellipse: the 2-D analogue of the ALS2 ellipsoid fit of als.md
// (Markovsky–Kukush–Van Huffel), for level turns where the field direction stays on a cone and only the
// horizontal components trace a closed curve.
//   Quadric  yᵀQ̃y + ũᵀy + k̃ = 0,  β = [q11, q12, q22, u1, u2, k],  z(y) = [y1², 2y1y2, y2², y1, y2, 1]
//   (als.md §1.2 restricted to two axes). Ψ(s) = Ψ0 + sΨ1 + s²Ψ2 replaces every monomial y1^a y2^b of
//   z zᵀ by t_a(y1;s)·t_b(y2;s) (als.md §3.1–3.3), ŝ = first zero of φ(s) = λ_min(Ψ(s)) on
//   [0, λ_min(C)] by bisection with a Cholesky test (als.md §3.4), β̂ = eigenvector of λ_min(Ψ(ŝ)) (§3.5),
//   the centre and shape by the sign-invariant route of als.md §4.1, σ̂ = ρ√ŝ (§4.4). Data are centred
//   and scaled first (als.md §2), so the estimate is invariant to translation, rotation and scale.
// Cost: one pass over the samples (15 moments), then 6×6 matrices.
#include <Eigen/Core>
#include <span>

#include "common/result.hpp"

namespace magcal {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

struct EllipseFit {
    std::int64_t samples = 0;
    Vec2 centre = Vec2::Zero();        // c: (p − c)ᵀ E (p − c) = 1
    Mat2 shape = Mat2::Identity();     // E (raw units⁻²)
    double sigma = 0.0;                // σ̂ = ρ√ŝ, per-axis noise (raw units)
    double s_hat = 0.0;                // ŝ (normalised units)
    double conditioning = 0.0;         // λ2/λ_max of Ψ(ŝ)
    bool root_fallback = false;        // no sign change in the bracket: the ordinary LS solution (s = 0)
    double mean_radius = 0.0;          // geometric mean radius det(E)^(−1/4)

    // The symmetric root M = (R² E)^½ mapping the ellipse onto the circle of radius R: ‖M(p − c)‖ = R.
    Mat2 circle_map(double radius) const;
};

// Errors: too_few_samples (N < 6), degenerate_samples (no spread), not_an_ellipse (hyperbola, parabola,
// imaginary or degenerate conic).
Result<EllipseFit> fit_ellipse(std::span<const Vec2> points);

}  // namespace magcal
