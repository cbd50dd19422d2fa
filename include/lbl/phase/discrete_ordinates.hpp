#pragma once
// A 3-D descriptor's moving directions as discrete ordinates of the sphere,
// and a phase matrix on them that conserves energy and the mean cosine g.
//
// Weights: a descriptor's `ordinate_weight` table where it has one, its
// `weight` otherwise. With n_i = c_i/|c_i|, D3Q19's 1/30 (axial) and 1/15
// (diagonal) integrate every moment up to degree 5 (<n_a n_b> = delta_ab / 3,
// <n_x^4> = 1/5, <n_x^2 n_y^2> = 1/15; odd moments vanish by symmetry), not 6
// (<n_x^6> = 2/15, not 1/7); D3Q27's Lebedev weights are exact to degree 7.
//
// Phase: column j of P is P_ij = w_i p_g'(n_i.n_j) / sum_k w_k p_g'(n_k.n_j),
// so it sums to 1 (energy). Its discrete mean cosine sum_i P_ij n_i.n_j is not
// g at g' = g (the directions are 35 to 45 degrees apart), so g' is solved for
// per column, by bisection: the discrete mean cosine rises monotonically from
// -1 (g' -> -1: all weight on the opposite direction) to 1 (g' -> 1: all on
// n_j itself), so every g in (-1, 1) has a g' in principle; in double the
// bracket ends at 1 - 1e-12 (p evaluated without cancellation), and a g the
// bisection cannot meet to 1e-12 is an error. This is the energy-and-asymmetry-
// conserving correction of McHardy, Horneber & Rauh (2016) applied to the HG
// family itself.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "lbl/descriptor/matrix.hpp"
#include "lbl/phase/henyey_greenstein.hpp"
#include "lbl/phase/isotropic.hpp"

namespace lbl::phase {

/// Quadrature weights of D's moving directions on the sphere (0 for the rest direction).
template <Descriptor D>
inline constexpr std::array<double, D::q> ordinate_weights = [] {
    if constexpr (requires { D::ordinate_weight; }) return D::ordinate_weight;
    else return D::weight;
}();

/// Discrete mean cosine towards one direction of HG of parameter gp over directions of quadrature
/// weights w at cosines mu to it, sum_i w_i p(mu_i) mu_i / sum_i w_i p(mu_i) (weight 0: left out).
inline double discrete_mean_cosine(std::span<const double> w, std::span<const double> mu, double gp) {
    double norm = 0.0, first = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i) {
        if (w[i] == 0.0) continue;
        const double v = w[i] * hg_stable(gp, mu[i]);
        norm += v;
        first += v * mu[i];
    }
    return first / norm;
}

/// The HG parameter in [-1 + edge, 1 - edge] whose discrete mean cosine over (w, mu) is g,
/// bisected to a bracket narrower than `width` (it rises monotonically with the parameter); a g
/// beyond what an end reaches gives that end.
inline double hg_parameter(std::span<const double> w, std::span<const double> mu, double g, double edge, double width) {
    double lo = -1.0 + edge, hi = 1.0 - edge;
    if (g < discrete_mean_cosine(w, mu, lo)) return lo;
    if (g > discrete_mean_cosine(w, mu, hi)) return hi;
    for (int k = 0; k < 200 && hi - lo > width; ++k) {
        const double mid = 0.5 * (lo + hi);
        (discrete_mean_cosine(w, mu, mid) < g ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

/// How light scattered from one direction shares out over directions of quadrature weights w at
/// cosines mu to it: w_i p'(mu_i) / sum_k w_k p'(mu_k), p' HG of the parameter whose discrete mean
/// cosine is g (hg_parameter, clamped to what the directions reach), as the lattice's phase
/// matrix builds its columns. The shares sum to 1; a direction of weight 0 (the rest) gets none.
inline std::vector<double> discrete_shares(std::span<const double> w, std::span<const double> mu, double g) {
    const double gp = hg_parameter(w, mu, g, 1e-9, 1e-12);
    std::vector<double> share(w.size(), 0.0);
    double norm = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i)
        if (w[i] > 0.0) norm += share[i] = w[i] * hg_stable(gp, mu[i]);
    for (double& s : share) s /= norm;
    return share;
}

/// The cosines of D's directions to direction j, clamped to [-1, 1] (n_i.n_i rounds to 1 + 2^-52).
template <Descriptor D>
std::array<double, D::q> column_cosines(int j) {
    std::array<double, D::q> mu{};
    for (int i = 0; i < D::q; ++i) mu[i] = std::clamp(cosine<D>(i, j), -1.0, 1.0);
    return mu;
}

/// Discrete mean cosine of column j of the phase matrix built with HG parameter gp.
template <Descriptor D>
double discrete_mean_cosine(int j, double gp) {
    return discrete_mean_cosine(ordinate_weights<D>, column_cosines<D>(j), gp);
}

/// The HG parameter g' whose column j has discrete mean cosine g.
template <Descriptor D>
double effective_g(int j, double g) {
    constexpr double edge = 1e-12;
    const auto mu = column_cosines<D>(j);
    const double m_lo = discrete_mean_cosine(ordinate_weights<D>, mu, -1.0 + edge),
                 m_hi = discrete_mean_cosine(ordinate_weights<D>, mu, 1.0 - edge);
    if (!(m_lo <= g && g <= m_hi)) {
        std::ostringstream s;
        s << "g = " << g << ": the " << D::name << " ordinates reach mean cosines in [" << m_lo << ", " << m_hi
          << "] only (column " << j << ")";
        throw std::invalid_argument(s.str());
    }
    const double gp = hg_parameter(ordinate_weights<D>, mu, g, edge, 1e-16);
    if (std::abs(discrete_mean_cosine(ordinate_weights<D>, mu, gp) - g) > 1e-12) {
        std::ostringstream s;
        s << "g = " << g << ": no HG parameter gives that discrete mean cosine on the " << D::name
          << " ordinates to 1e-12 (column " << j << ", best g' = " << gp << ")";
        throw std::invalid_argument(s.str());
    }
    return gp;
}

/// The phase matrix over the moving directions (rest row and column 0): columns sum to 1 and,
/// for HG, have discrete mean cosine g.
template <Descriptor D>
Matrix<D> ordinate_phase_matrix(const Isotropic&) {
    Matrix<D> p = Matrix<D>::Zero();
    for (int j = 0; j < D::q; ++j)
        if (ordinate_weights<D>[j] > 0.0)
            for (int i = 0; i < D::q; ++i) p(i, j) = ordinate_weights<D>[i];
    return p;
}

template <Descriptor D>
Matrix<D> ordinate_phase_matrix(const HenyeyGreenstein& phase) {
    Matrix<D> p = Matrix<D>::Zero();
    for (int j = 0; j < D::q; ++j) {
        if (ordinate_weights<D>[j] == 0.0) continue;
        const double gp = effective_g<D>(j, phase.g());
        double norm = 0.0;
        for (int i = 0; i < D::q; ++i) norm += ordinate_weights<D>[i] * hg_stable(gp, cosine<D>(i, j));
        for (int i = 0; i < D::q; ++i) p(i, j) = ordinate_weights<D>[i] * hg_stable(gp, cosine<D>(i, j)) / norm;
    }
    return p;
}

}  // namespace lbl::phase
