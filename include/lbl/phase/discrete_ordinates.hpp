#pragma once
// D3Q19's 18 moving directions as discrete ordinates of the sphere, and a
// phase matrix on them that conserves energy and the mean cosine g.
//
// Weights: with n_i = c_i/|c_i|, any split 6 w_axial + 12 w_diagonal = 1
// integrates the isotropic averages of the second moments (<n_a n_b> =
// delta_ab / 3); w_axial = 1/30, w_diagonal = 1/15 also integrates every
// fourth moment (<n_x^4> = 1/5, <n_x^2 n_y^2> = 1/15), odd moments vanish by
// symmetry, so the quadrature is exact to degree 5 (not 6: <n_x^6> = 2/15,
// not 1/7). The seed's 1/12, 1/24 integrate the second moments only.
//
// Phase: column j of P is P_ij = w_i p_g'(n_i.n_j) / sum_k w_k p_g'(n_k.n_j),
// so it sums to 1 (energy). Its discrete mean cosine sum_i P_ij n_i.n_j is not
// g at g' = g (the 18 directions are 45 degrees apart), so g' is solved for
// per column, by bisection: the discrete mean cosine rises monotonically from
// -1 (g' -> -1: all weight on the opposite direction) to 1 (g' -> 1: all on
// n_j itself), so every g in (-1, 1) has a g' in principle; in double the
// bracket ends at 1 - 1e-12 (p evaluated without cancellation), and a g the bisection cannot meet to 1e-12 is an
// error. This is the energy-and-asymmetry-conserving correction of McHardy,
// Horneber & Rauh (2016) applied to the HG family itself.
#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "lbl/collision/collision.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/phase/henyey_greenstein.hpp"
#include "lbl/phase/isotropic.hpp"

namespace lbl::phase {

/// Quadrature weights of D3Q19's moving directions, exact for polynomials of degree <= 5 on the sphere.
inline constexpr std::array<double, 19> ordinate_weights = [] {
    std::array<double, 19> w{};
    for (int i = 1; i < 19; ++i) w[i] = direction_class<D3Q19>[i] == DirectionClass::axial ? 1.0 / 30.0 : 1.0 / 15.0;
    return w;
}();

/// HG at parameter g near +-1: the denominator 1 - 2 g mu + g^2 written as a sum of two
/// non-negative terms, (1 - g)^2 + 2 g (1 - mu) for g >= 0 and (1 + g)^2 - 2 g (1 + mu) for g < 0,
/// which does not cancel; mu clamped to [-1, 1] (n_i.n_i rounds to 1 + 2^-52).
inline double hg_stable(double g, double mu) {
    const double m = std::clamp(mu, -1.0, 1.0);
    const double denom = g >= 0.0 ? (1.0 - g) * (1.0 - g) + 2.0 * g * (1.0 - m)
                                  : (1.0 + g) * (1.0 + g) - 2.0 * g * (1.0 + m);
    return (1.0 - g * g) / (denom * std::sqrt(denom));
}

/// Discrete mean cosine of column j of the phase matrix built with HG parameter gp.
inline double discrete_mean_cosine(int j, double gp) {
    double norm = 0.0, first = 0.0;
    for (int i = 1; i < D3Q19::q; ++i) {
        const double mu = std::clamp(cosine<D3Q19>(i, j), -1.0, 1.0);
        const double v = ordinate_weights[i] * hg_stable(gp, mu);
        norm += v;
        first += v * mu;
    }
    return first / norm;
}

/// The HG parameter g' whose column j has discrete mean cosine g.
inline double effective_g(int j, double g) {
    constexpr double edge = 1e-12;
    double lo = -1.0 + edge, hi = 1.0 - edge;
    const double m_lo = discrete_mean_cosine(j, lo), m_hi = discrete_mean_cosine(j, hi);
    if (!(m_lo <= g && g <= m_hi)) {
        std::ostringstream s;
        s << "g = " << g << ": the D3Q19 ordinates reach mean cosines in [" << m_lo << ", " << m_hi
          << "] only (column " << j << ")";
        throw std::invalid_argument(s.str());
    }
    for (int k = 0; k < 200 && hi - lo > 1e-16; ++k) {
        const double mid = 0.5 * (lo + hi);
        (discrete_mean_cosine(j, mid) < g ? lo : hi) = mid;
    }
    const double gp = 0.5 * (lo + hi);
    if (std::abs(discrete_mean_cosine(j, gp) - g) > 1e-12) {
        std::ostringstream s;
        s << "g = " << g << ": no HG parameter gives that discrete mean cosine on the D3Q19 ordinates to 1e-12"
          << " (column " << j << ", best g' = " << gp << ")";
        throw std::invalid_argument(s.str());
    }
    return gp;
}

/// The phase matrix over the moving directions (rest row and column 0): columns sum to 1 and,
/// for HG, have discrete mean cosine g.
inline Matrix<D3Q19> ordinate_phase_matrix(const Isotropic&) {
    Matrix<D3Q19> p = Matrix<D3Q19>::Zero();
    for (int j = 1; j < D3Q19::q; ++j)
        for (int i = 1; i < D3Q19::q; ++i) p(i, j) = ordinate_weights[i];
    return p;
}

inline Matrix<D3Q19> ordinate_phase_matrix(const HenyeyGreenstein& phase) {
    Matrix<D3Q19> p = Matrix<D3Q19>::Zero();
    for (int j = 1; j < D3Q19::q; ++j) {
        const double gp = effective_g(j, phase.g());
        double norm = 0.0;
        for (int i = 1; i < D3Q19::q; ++i) norm += ordinate_weights[i] * hg_stable(gp, cosine<D3Q19>(i, j));
        for (int i = 1; i < D3Q19::q; ++i) p(i, j) = ordinate_weights[i] * hg_stable(gp, cosine<D3Q19>(i, j)) / norm;
    }
    return p;
}

}  // namespace lbl::phase
