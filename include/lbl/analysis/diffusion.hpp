#pragma once
// The diffusion limit of a collision, three ways:
//   closed form   formulas (5) and (8) of the seed;
//   numeric       Green-Kubo sum over the direction Markov chain of Lambda,
//                 D_aa = <c_a^2>/2 + sum_{k>=1} <c_a(0) c_a(k)>, for any policy;
//   measured      variance growth of a pulse on a periodic lattice,
//                 D_aa = (Var_a(t2) - Var_a(t1)) / (2 (t2 - t1)).
// All in lattice units (lambda = tau = 1); multiply by lambda^2 / tau.
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "lbl/analysis/guard.hpp"
#include "lbl/collision/seed_isotropic.hpp"
#include "lbl/collision/two_stream.hpp"
#include "lbl/descriptor/d1q2.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/populations/population_lattice.hpp"

namespace lbl::analysis {

/// Formula (5): D = rho / (2 - 2 rho).
inline double diffusion_formula(const collision::TwoStream<D1Q2>& c) { return c.rho() / (2.0 - 2.0 * c.rho()); }

/// Formula (8): D = (2 / sigma_t - 1) / (4 (1 + sigma_a)).
inline double diffusion_formula(const collision::SeedIsotropic<D3Q19>& c) {
    const auto& s = c.coefficients();
    return (2.0 / s.sigma_t() - 1.0) / (4.0 * (1.0 + s.sigma_a));
}

/// Stationary direction distribution pi of a column-stochastic Lambda (Lambda pi = pi, sum pi = 1).
template <int Q>
Eigen::Matrix<double, Q, 1> equilibrium(const Eigen::Matrix<double, Q, Q>& lambda) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Identity(Q, Q) - lambda;
    a.row(Q - 1).setOnes();
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(Q);
    rhs(Q - 1) = 1.0;
    return a.fullPivLu().solve(rhs);
}

/// Green-Kubo D along `axis` for any column-stochastic Lambda on descriptor D.
template <Descriptor D>
double diffusion_green_kubo(const Matrix<D>& lambda, int axis) {
    constexpr int q = D::q;
    if (axis < 0 || axis >= D::d) throw std::invalid_argument("axis outside the descriptor's dimension");
    for (int j = 0; j < q; ++j)
        if (std::abs(lambda.col(j).sum() - 1.0) > 1e-12)
            throw std::invalid_argument("Green-Kubo needs a photon-conserving Lambda (columns summing to 1)");
    const Eigen::Matrix<double, q, 1> pi = equilibrium<q>(lambda);
    Eigen::Matrix<double, q, 1> v;
    for (int i = 0; i < q; ++i) v(i) = D::c[i][axis];
    const Eigen::Matrix<double, q, 1> y = pi.cwiseProduct(v);
    const double mean = y.sum();  // drift; zero for a symmetric model
    const Eigen::Matrix<double, q, 1> y0 = y - mean * pi;
    // sum_{k>=1} Lambda^k y0 = z with (I - Lambda) z = Lambda y0, 1^T z = 0; the
    // fundamental matrix I - Lambda + pi 1^T is invertible and gives it directly.
    Eigen::MatrixXd fundamental = Eigen::MatrixXd::Identity(q, q) - lambda;
    fundamental += pi * Eigen::RowVectorXd::Ones(q);
    const Eigen::VectorXd z = fundamental.fullPivLu().solve(Eigen::VectorXd(lambda * y0));
    // A chain close to pure reversal (D1Q2 at rho -> 0, sigma_t -> 2) has D = C(0)/2 + sum, two
    // nearly opposite terms: below a relative accuracy of 1e-6 the result is rounding, not D.
    const double local = 0.5 * (v.dot(y) - mean * mean), correlated = v.dot(z), d = local + correlated;
    const double rounding = 64 * std::numeric_limits<double>::epsilon() * (std::abs(local) + std::abs(correlated));
    if (!(rounding <= 1e-6 * std::abs(d))) {
        std::ostringstream s;
        s << "the Green-Kubo sum for D cancels to rounding (" << local << " + " << correlated << " = " << d
          << " +- " << rounding << "): Lambda is too close to a chain that only reverses directions";
        throw std::invalid_argument(s.str());
    }
    return d;
}

/// Green-Kubo D of a collision at a given medium density.
template <Collision C>
double diffusion_numeric(const C& collision, int axis = 0, double density = 1.0) {
    return diffusion_green_kubo<typename C::descriptor>(lambda_at_density(collision, density), axis);
}

struct PulseMeasurement {
    std::array<double, 3> diffusion{};  ///< per axis (0 along axes of one site)
    double mean_diffusion = 0.0;        ///< average over the axes longer than one site
    double mass_start = 0.0, mass_end = 0.0;
};

/// Variance of the site density along `axis` about `centre`, minimum-image on a periodic axis.
template <class Lat>
double pulse_variance(const Lat& lattice, int axis, long long centre) {
    const Extents e = lattice.extents();
    const long long n = e[axis];
    double mass = 0.0, m2 = 0.0;
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const long long pos[3] = {x, y, z};
                long long dx = pos[axis] - centre;
                if (lattice.boundaries().is_periodic(axis)) dx = detail::wrap(dx + n / 2, n) - n / 2;
                const double u = lattice.site_density(e.site(x, y, z));
                mass += u;
                m2 += u * static_cast<double>(dx) * static_cast<double>(dx);
            }
    return m2 / mass;
}

/// Starts a unit pulse in the collision's equilibrium at the lattice centre, runs to t1 and t2,
/// and measures D from the variance growth along every axis longer than one site. The lattice
/// should hold the pulse (sqrt(2 D t2) << n / 2) and t1 should outlast the flux correlations.
/// An N x 1 x 1 periodic lattice measures D_xx exactly as a cube does, at a fraction of the cost.
/// `advance(lattice, steps)` runs the steps on any backend (the CPU's: cpu::measure_diffusion,
/// backend/cpu/measure_diffusion.hpp).
template <Layout L, std::floating_point T, Collision C, class Advance>
PulseMeasurement measure_diffusion(const C& collision, Extents extents, long long t1, long long t2, Advance advance) {
    using D = typename C::descriptor;
    require_positive("t1", t1);
    if (t2 <= t1) throw std::invalid_argument("t2 = " + std::to_string(t2) + " must exceed t1 = " + std::to_string(t1));
    Lattice<D, L, T> lattice(extents, Boundaries::periodic());
    const Eigen::Matrix<double, D::q, 1> pi = equilibrium<D::q>(collision.lambda());
    const long long centre[3] = {extents.nx / 2, extents.ny / 2, extents.nz / 2};
    std::array<double, D::q> f{};
    for (int i = 0; i < D::q; ++i) f[i] = pi(i);
    lattice.set_site(extents.site(centre[0], centre[1], centre[2]), f);

    PulseMeasurement m;
    m.mass_start = lattice.total();
    RunGuard guard(extents, {.inflow_per_step = 0.0});  // periodic: the total may not grow
    guard.check(lattice.site_densities(), 0);
    std::array<double, 3> var1{};
    advance(lattice, t1);
    guard.check(lattice.site_densities(), t1);
    for (int a = 0; a < D::d; ++a) var1[a] = pulse_variance(lattice, a, centre[a]);
    advance(lattice, t2 - t1);
    guard.check(lattice.site_densities(), t2);
    int axes = 0;
    for (int a = 0; a < D::d; ++a) {
        if (extents[a] == 1) continue;
        m.diffusion[a] = (pulse_variance(lattice, a, centre[a]) - var1[a]) / (2.0 * static_cast<double>(t2 - t1));
        m.mean_diffusion += m.diffusion[a];
        ++axes;
    }
    if (axes > 0) m.mean_diffusion /= axes;
    m.mass_end = lattice.total();
    return m;
}

}  // namespace lbl::analysis
