#pragma once
// Quantiles of the normal and χ² distributions, for the refusal thresholds of the
// checks that test a fit against its σ (health/rest_attitude.h).
//   NormalQuantile(q) = Φ⁻¹(q): Acklam's rational approximation, relative error
//     < 1.2e-9 over 0 < q < 1.
//   ChiSquareUpperQuantile(n, α): the x with P(χ²ₙ > x) = α. n = 2 is exact,
//     −2 ln α (χ²₂ is an exponential of mean 2); otherwise Wilson–Hilferty's cube-root
//     normal approximation χ²ₙ(1 − α) ≈ n (1 − 2/(9n) + z √(2/(9n)))³, z = Φ⁻¹(1 − α):
//     relative error < 1 % of the quantile for n ≥ 10 and α ≥ 1e-6, a few % for n ≥ 3
//     (far below what a stated tolerance is known to).
// (tests/support/consistency.h builds the tests' two-sided σ bands on them.)
//
// Example usage:
//   if (chi2 > ChiSquareUpperQuantile(dof, 1e-4)) ... refuse ...

namespace shct {

// Φ⁻¹(q), 0 < q < 1 (NaN outside).
double NormalQuantile(double q);

// P(χ²ₙ > x) = alpha, n ≥ 1, 0 < alpha < 1 (NaN outside).
double ChiSquareUpperQuantile(double n, double alpha);

}  // namespace shct
