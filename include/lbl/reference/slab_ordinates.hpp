#pragma once
// The plane-parallel slab of reference/monte_carlo.hpp's slab(), solved
// without noise: optical thickness tau, albedo a, Henyey-Greenstein phase g,
// a collimated beam of unit flux at normal incidence, no diffuse light
// entering. Normal incidence makes the diffuse intensity independent of
// azimuth, so only the m = 0 equation is solved:
//   mu dI/dtau = -I + (a/2) Int p0(mu, mu') I(mu') dmu' + (a / 4 pi) p(mu, 1) e^{-tau},
// with p0 and p the Legendre series of HG truncated at the same order L, so
// the discrete phase matrix conserves energy exactly.
//
// Discrete ordinates, eigenvalue method: double-Gauss quadrature (N
// Gauss-Legendre nodes per hemisphere, L = 2N - 1, which the quadrature
// integrates exactly) turns the equation into dI/dtau = A I + b e^{-tau}. Its
// solution is a sum of eigenmodes of A plus a particular solution; each mode
// is written as decaying away from the face it is anchored to, so no
// exponential exceeds 1 and thick slabs do not overflow. The two boundary
// conditions fix the modes' coefficients. The error is the quadrature's and
// the truncated HG tail's, both falling fast with N. Measured with N = 64
// (tests/test_slab_ordinates.cpp): Chandrasekhar's semi-infinite reflectance
// to 1e-11, R + T = 1 at albedo 1 to 1e-11 (4e-10 up to tau = 1e4), N = 128
// within 1e-11 for g <= 0.85; at g = 0.95 N = 64 is good to 2e-7, at g = 0.99
// only to 7e-5 (raise N there). One solve takes about 10 ms (N = 64).
//
// Albedo 1 makes A defective (a double zero eigenvalue, the diffusion mode);
// R and T are analytic in a, so they are solved at 1 - eps and 1 - 2 eps and
// extrapolated linearly, for every a > 1 - eps.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "lbl/analysis/chandrasekhar.hpp"
#include "lbl/core/eigen.hpp"
#include "lbl/core/validate.hpp"

namespace lbl::reference {

struct SlabSolution {
    double R;         ///< diffuse reflectance
    double T;         ///< total transmittance, direct included
    double T_direct;  ///< unscattered transmittance e^{-tau}
};

namespace detail {

/// One solve for a in (0, 1): no special cases.
inline SlabSolution slab_ordinates_solve(double tau, double a, double g, int n) {
    const int m = 2 * n, lmax = m - 1;
    const analysis::GaussLegendre gauss(n);
    // Directions 0..n-1 point into the slab (mu > 0), n..2n-1 out of the lit face.
    Eigen::VectorXd mu(m), weight(m);
    for (int i = 0; i < n; ++i) {
        mu[i] = gauss.x[std::size_t(i)];
        mu[n + i] = -gauss.x[std::size_t(i)];
        weight[i] = weight[n + i] = 0.5 * gauss.w[std::size_t(i)];
    }
    // legendre(l, i) = P_l(mu_i) by the three-term recurrence; moment[l] = (2l + 1) g^l.
    Eigen::MatrixXd legendre(lmax + 1, m);
    legendre.row(0).setOnes();
    legendre.row(1) = mu.transpose();
    for (int l = 1; l < lmax; ++l)
        legendre.row(l + 1) = ((2.0 * l + 1) * mu.transpose().cwiseProduct(legendre.row(l)) - l * legendre.row(l - 1)) /
                              (l + 1.0);
    Eigen::VectorXd moment(lmax + 1);
    double gl = 1;
    for (int l = 0; l <= lmax; ++l, gl *= g) moment[l] = (2.0 * l + 1) * gl;
    // lazyProduct and a QR below, not Eigen's blocked products: those go
    // multithreaded under OpenMP and ran 30-100 times slower on a busy machine.
    const Eigen::MatrixXd weighted = moment.asDiagonal() * legendre;
    const Eigen::MatrixXd phase = legendre.transpose().lazyProduct(weighted);
    // P_l(1) = 1, so the beam's phase p(mu_i, 1) is the moments' sum.
    const Eigen::VectorXd beam = legendre.transpose() * moment;

    // A = M^{-1} (-Id + a P W), b = M^{-1} q.
    Eigen::MatrixXd A = a * phase * weight.asDiagonal();
    A.diagonal().array() -= 1.0;
    A = mu.cwiseInverse().asDiagonal() * A;
    const Eigen::VectorXd b = (a / (4 * std::numbers::pi)) * beam.cwiseQuotient(mu);

    const auto eigen = eigen_decomposition(A, true);
    if (eigen.info() != Eigen::Success)
        throw std::runtime_error("slab_ordinates: the eigenvalue solver did not converge");
    Eigen::VectorXd lambda(m);
    for (int k = 0; k < m; ++k) {
        const std::complex<double> z = eigen.eigenvalues()[k];
        // The spectrum is real (pairs +-k) while Id - a P W is positive
        // definite. The truncated HG series at |g| near 1 on few nodes has
        // discrete moments above 1 (1.6 at g = 0.99, N = 16), and then the
        // modes oscillate: refuse rather than keep half of each complex pair.
        if (std::abs(z.imag()) > 1e-9 * (1 + std::abs(z.real())))
            throw std::runtime_error("slab_ordinates: complex eigenvalue " + format_value(z.real()) + " + " +
                                     format_value(z.imag()) + "i at tau = " + format_value(tau) +
                                     ", albedo = " + format_value(a) + ", g = " + format_value(g) +
                                     ": the phase function truncated to " + std::to_string(n) +
                                     " nodes per hemisphere amplifies some modes; use more nodes");
        lambda[k] = z.real();
    }
    const Eigen::MatrixXd V = eigen.eigenvectors().real();

    // Particular solution in the eigenbasis, beta = V^{-1} b: mode k obeys
    // y' = lambda y + e^{-tau}. For lambda > 0, y = -e^{-tau} / (lambda + 1).
    // For lambda < 0, y = (e^{lambda tau} - e^{-tau}) / (lambda + 1), which
    // adds a homogeneous part so that it stays finite (-> tau e^{-tau}) where
    // lambda = -1 and the plain form divides by zero: that resonance occurs at
    // one albedo for every eigenvalue that passes -1.
    const Eigen::VectorXd beta = V.colPivHouseholderQr().solve(b);
    const auto particular = [&](int k, double t) {
        const double l = lambda[k], e = l + 1;
        if (l > 0) return -std::exp(-t) / e;
        if (std::abs(e * t) < 1) return t == 0 ? 0.0 : std::exp(-t) * std::expm1(e * t) / e;
        return (std::exp(l * t) - std::exp(-t)) / e;
    };
    // Homogeneous mode k relative to its anchor: tau* for growing modes, 0 for decaying ones.
    const auto homogeneous = [&](int k, double t) { return std::exp(lambda[k] * (t - (lambda[k] > 0 ? tau : 0.0))); };

    // Boundary conditions: I(0, mu > 0) = 0 (rows 0..n-1), I(tau*, mu < 0) = 0 (rows n..2n-1).
    Eigen::MatrixXd S(m, m);
    Eigen::VectorXd rhs(m);
    Eigen::VectorXd p0(m), p1(m), h0(m), h1(m);
    for (int k = 0; k < m; ++k) {
        p0[k] = beta[k] * particular(k, 0.0);
        p1[k] = beta[k] * particular(k, tau);
        h0[k] = homogeneous(k, 0.0);
        h1[k] = homogeneous(k, tau);
    }
    S.topRows(n) = V.topRows(n) * h0.asDiagonal();
    S.bottomRows(n) = V.bottomRows(n) * h1.asDiagonal();
    rhs.head(n) = -V.topRows(n) * p0;
    rhs.tail(n) = -V.bottomRows(n) * p1;
    const Eigen::VectorXd c = S.colPivHouseholderQr().solve(rhs);

    // Exiting intensities, then the fluxes 2 pi Int mu I dmu = 4 pi sum W |mu| I.
    const Eigen::VectorXd top = V.bottomRows(n) * (c.cwiseProduct(h0) + p0);
    const Eigen::VectorXd bottom = V.topRows(n) * (c.cwiseProduct(h1) + p1);
    const double flux = 4 * std::numbers::pi;
    const double R = flux * (weight.head(n).cwiseProduct(mu.head(n))).dot(top);
    const double T_diffuse = flux * (weight.head(n).cwiseProduct(mu.head(n))).dot(bottom);
    const double T_direct = std::exp(-tau);
    return {R, T_direct + T_diffuse, T_direct};
}

}  // namespace detail

/// Exact (to the quadrature) R and T of the slab; nodes_per_hemisphere = N.
inline SlabSolution slab_ordinates(double tau, double albedo, double g, int nodes_per_hemisphere = 64) {
    require_in_range("tau", tau, Range{0.0, infinity, Bound::open, Bound::open});
    require_in_range("albedo", albedo, Range{0.0, 1.0});
    require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    require_in_range("nodes_per_hemisphere", nodes_per_hemisphere, Range{2.0, infinity, Bound::closed, Bound::open});
    const double T_direct = std::exp(-tau);
    if (albedo == 0) return {0.0, T_direct, T_direct};
    // Near and at a = 1: the line through a1 = 1 - eps and a2 = 1 - 2 eps.
    // Its error, measured as 1 - R - T, is about 1.3 tau^3 eps^2 (R'' grows as
    // the slab nears the diffusion length), the round-off of the solves about
    // 1e-10 down to eps = 1e-12; this eps keeps the first near 1e-14 up to
    // tau ~ 2000 and below 1e-9 up to tau ~ 1e5.
    const double eps = std::clamp(1e-7 / (tau * std::sqrt(tau)), 1e-12, 1e-7);
    if (albedo <= 1 - eps) return detail::slab_ordinates_solve(tau, albedo, g, nodes_per_hemisphere);
    const SlabSolution s1 = detail::slab_ordinates_solve(tau, 1 - eps, g, nodes_per_hemisphere);
    const SlabSolution s2 = detail::slab_ordinates_solve(tau, 1 - 2 * eps, g, nodes_per_hemisphere);
    const double t = (albedo - (1 - eps)) / eps;
    return {s1.R + t * (s1.R - s2.R), s1.T + t * (s1.T - s2.T), T_direct};
}

}  // namespace lbl::reference
