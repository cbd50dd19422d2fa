#pragma once
// The seed's per-step scattering and absorption coefficients (lattice units),
// and the update matrix Lambda of equations (6)-(7) generalised to any phase:
//   Lambda_00 = 0,   Lambda_0j = sigma_a,   Lambda_i0 = w_i,
//   Lambda_ij = sigma_s P_ij + delta_ij (1 - sigma_t)   (i, j moving),
//   P_ij = w_i p(n_i.n_j) / sum_k w_k p(n_k.n_j)   (columns of P sum to 1).
// Every column of Lambda sums to one: photons are conserved; absorbed light is
// parked in the rest direction and re-emitted isotropically next step.
//
// In the site update the rest direction is written last as
//   f_0' = f_0 + (S - S'),   S, S' = sum of the moving populations before and after,
// which is the rest row of Lambda in exact arithmetic. It removes the bias of
// rounded coefficients (in float 12 fl(1/12) = 1 + 2^-25, a drift of the total
// by that much each step). The sums carry their own rounding error (TwoSum), so
// what remains is one rounding of f_0' per step: over 100,000 float steps the
// total drifts by ~3e-8 instead of ~7e-6. At density 0 the moving populations
// are unchanged, and so is f_0.
#include <array>

#include "lbl/collision/collision.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/core/value.hpp"

namespace lbl {

struct ScatteringCoefficients {
    double sigma_s = 0.0;
    double sigma_a = 0.0;

    [[nodiscard]] double sigma_t() const { return sigma_s + sigma_a; }

    void validate() const {
        require_in_range("sigma_s", sigma_s, Range{0.0, 2.0, Bound::closed, Bound::open});
        // The exchange between rest and moving populations decays by -sigma_a per step.
        require_in_range("sigma_a", sigma_a, Range{0.0, 1.0, Bound::closed, Bound::open});
        require_in_range("sigma_t = sigma_s + sigma_a", sigma_t(), Range{0.0, 2.0, Bound::open, Bound::open});
    }
};

/// A sum with the rounding error it made: sum + error is the exact sum to O(eps^2).
template <class V>
struct CompensatedSum {
    V sum;
    V error;
    /// The difference of two sums, rounded once more.
    LBL_INLINE friend V operator-(const CompensatedSum& a, const CompensatedSum& b) {
        return (a.sum - b.sum) + (a.error - b.error);
    }
};

namespace detail {

/// f[lo] + ... + f[lo + n - 1] as a pairwise tree of TwoSums, each node's error carried up: the
/// additions of one level are independent, so the sum takes log2(n) additions' latency, not n.
template <std::size_t lo, std::size_t n, class V, std::size_t Q>
LBL_INLINE CompensatedSum<V> pairwise_sum(const std::array<V, Q>& f) {
    if constexpr (n == 1) {
        return {f[lo], constant<V>(0.0)};
    } else {
        const auto a = pairwise_sum<lo, n / 2>(f);
        const auto c = pairwise_sum<lo + n / 2, n - n / 2>(f);
        const V t = a.sum + c.sum;
        const V b = t - a.sum;
        return {t, (a.error + c.error) + ((a.sum - (t - b)) + (c.sum - b))};
    }
}

}  // namespace detail

/// Sum of the moving populations f_1 .. f_{q-1}, in a fixed order (a pairwise tree), with its
/// rounding error (Knuth's TwoSum per addition: no branch, exact for any magnitudes).
template <class V, std::size_t Q>
LBL_INLINE CompensatedSum<V> moving_sum(const std::array<V, Q>& f) {
    return detail::pairwise_sum<1, Q - 1>(f);
}

/// Column-normalised redistribution matrix P over the moving directions (rest row/column zero).
template <Descriptor D, class Phase>
Matrix<D> phase_redistribution(const Phase& phase) {
    Matrix<D> p = Matrix<D>::Zero();
    for (int j = 0; j < D::q; ++j) {
        if (direction_class<D>[j] == DirectionClass::rest) continue;
        if constexpr (Phase::isotropic) {
            for (int i = 0; i < D::q; ++i) p(i, j) = D::weight[i];
        } else {
            double norm = 0.0;
            for (int k = 0; k < D::q; ++k)
                if (D::weight[k] > 0.0) norm += D::weight[k] * phase(cosine<D>(k, j));
            for (int i = 0; i < D::q; ++i)
                if (D::weight[i] > 0.0) p(i, j) = D::weight[i] * phase(cosine<D>(i, j)) / norm;
        }
    }
    return p;
}

template <Descriptor D, class Phase>
requires has_rest<D> Matrix<D> seed_lambda(const ScatteringCoefficients& s, const Phase& phase) {
    Matrix<D> m = s.sigma_s * phase_redistribution<D>(phase);
    for (int i = 1; i < D::q; ++i) {
        m(0, i) = s.sigma_a;
        m(i, 0) = D::weight[i];
        m(i, i) += 1.0 - s.sigma_t();
    }
    m(0, 0) = 0.0;
    return m;
}

}  // namespace lbl
