#pragma once
// Reference solvers for the diffusion equation u_t = D lap u on a periodic
// grid, to measure the lattice against: explicit FTCS in 1-D (3-point) and 3-D
// (7-point), and Crank-Nicolson in 1-D. All in double, in physical units (dx,
// dt, D); the field holds a density, not a count per site. Both schemes are
// second order in dx; FTCS is first order in dt, so at a fixed r = D dt / dx^2
// it is second order overall, and CN is second order in dt too, so dt ~ dx
// keeps it second order with far fewer steps.
//
// The exact solution of a Gaussian pulse on a periodic domain is a Gaussian
// whose variance grows by 2 D t, summed over its periodic images.
#include <cmath>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lbl/core/validate.hpp"

namespace lbl::analysis {

/// r = D dt / dx^2, the number that bounds an explicit scheme.
inline double diffusion_number(double diffusion, double dt, double dx) { return diffusion * dt / (dx * dx); }

namespace fd_detail {

inline void check_diffusion_parameters(double diffusion, double dx, double dt) {
    require_in_range("D", diffusion, Range{0.0, infinity, Bound::open, Bound::open});
    require_in_range("dx", dx, Range{0.0, infinity, Bound::open, Bound::open});
    require_in_range("dt", dt, Range{0.0, infinity, Bound::open, Bound::open});
}

}  // namespace fd_detail

/// Explicit FTCS, 1-D, periodic: u_i += r (u_{i-1} - 2 u_i + u_{i+1}). Stable for r <= 1/2.
class Ftcs1D {
public:
    Ftcs1D(long long n, double diffusion, double dx, double dt) : n_(n), scratch_(std::size_t(n > 0 ? n : 0)) {
        require_positive("n", n);
        fd_detail::check_diffusion_parameters(diffusion, dx, dt);
        r_ = diffusion_number(diffusion, dt, dx);
        // Above 1/2 the highest mode (-1)^i is amplified by |1 - 4 r| > 1.
        require_in_range("D dt / dx^2 (1-D FTCS stability limit 1/2)", r_, Range{0.0, 0.5, Bound::open});
    }

    [[nodiscard]] double r() const { return r_; }

    void advance(std::vector<double>& u, long long steps) {
        if (static_cast<long long>(u.size()) != n_) throw std::invalid_argument("FTCS: field size differs from n");
        const std::size_t n = std::size_t(n_);
        for (long long t = 0; t < steps; ++t) {
            for (std::size_t i = 0; i < n; ++i) {
                const double left = u[i == 0 ? n - 1 : i - 1], right = u[i + 1 == n ? 0 : i + 1];
                scratch_[i] = u[i] + r_ * (left - 2.0 * u[i] + right);
            }
            u.swap(scratch_);
        }
    }

private:
    long long n_;
    double r_ = 0.0;
    std::vector<double> scratch_;
};

/// Explicit FTCS, 3-D, 7-point, periodic, equal spacing. Stable for r <= 1/6. Field in x-fastest order.
class Ftcs3D {
public:
    Ftcs3D(long long nx, long long ny, long long nz, double diffusion, double dx, double dt)
        : nx_(nx), ny_(ny), nz_(nz) {
        require_positive("nx", nx);
        require_positive("ny", ny);
        require_positive("nz", nz);
        fd_detail::check_diffusion_parameters(diffusion, dx, dt);
        r_ = diffusion_number(diffusion, dt, dx);
        // Above 1/6 the checkerboard mode is amplified by |1 - 12 r| > 1.
        require_in_range("D dt / dx^2 (3-D FTCS stability limit 1/6)", r_, Range{0.0, 1.0 / 6.0, Bound::open});
        scratch_.resize(std::size_t(nx * ny * nz));
    }

    [[nodiscard]] double r() const { return r_; }

    void advance(std::vector<double>& u, long long steps) {
        if (u.size() != scratch_.size()) throw std::invalid_argument("FTCS: field size differs from nx ny nz");
        const long long nx = nx_, ny = ny_, nz = nz_;
        const double r = r_;
        for (long long t = 0; t < steps; ++t) {
            const double* in = u.data();
            double* out = scratch_.data();
#pragma omp parallel for schedule(static) if (nx * ny * nz >= 32768)
            for (long long z = 0; z < nz; ++z) {
                const long long zm = (z == 0 ? nz - 1 : z - 1) * ny, zp = (z + 1 == nz ? 0 : z + 1) * ny;
                for (long long y = 0; y < ny; ++y) {
                    const long long ym = y == 0 ? ny - 1 : y - 1, yp = y + 1 == ny ? 0 : y + 1;
                    const double* c = in + (z * ny + y) * nx;
                    const double* s = in + (z * ny + ym) * nx;
                    const double* n = in + (z * ny + yp) * nx;
                    const double* b = in + (zm + y) * nx;
                    const double* f = in + (zp + y) * nx;
                    double* o = out + (z * ny + y) * nx;
                    // The x wrap only at the two ends, so the inner loop vectorises.
                    auto site = [&](long long x, long long xm, long long xp) {
                        o[x] = c[x] + r * (c[xm] + c[xp] + s[x] + n[x] + b[x] + f[x] - 6.0 * c[x]);
                    };
                    site(0, nx - 1, nx > 1 ? 1 : 0);
                    for (long long x = 1; x + 1 < nx; ++x)
                        o[x] = c[x] + r * (c[x - 1] + c[x + 1] + s[x] + n[x] + b[x] + f[x] - 6.0 * c[x]);
                    if (nx > 1) site(nx - 1, nx - 2, 0);
                }
            }
            u.swap(scratch_);
        }
    }

private:
    long long nx_, ny_, nz_;
    double r_ = 0.0;
    std::vector<double> scratch_;
};

/// Crank-Nicolson, 1-D, periodic: (1 + r) u'_i - r/2 (u'_{i-1} + u'_{i+1}) = (1 - r) u_i + r/2 (u_{i-1} + u_{i+1}).
/// Unconditionally stable. The periodic tridiagonal matrix is a tridiagonal one plus a rank-one corner
/// correction (Sherman-Morrison); both are factored once, so a step is two O(n) sweeps.
class CrankNicolson1D {
public:
    CrankNicolson1D(long long n, double diffusion, double dx, double dt) : n_(n) {
        if (n < 3) throw std::invalid_argument("Crank-Nicolson: n = " + std::to_string(n) + " must be at least 3");
        fd_detail::check_diffusion_parameters(diffusion, dx, dt);
        r_ = diffusion_number(diffusion, dt, dx);
        const double diagonal = 1.0 + r_, off = -0.5 * r_;
        // A = B + w v^T with w = (gamma, 0, .., 0, off), v = (1, 0, .., 0, off / gamma): B is A with
        // the corners removed and its first and last diagonal entries corrected.
        gamma_ = -diagonal;
        off_ = off;
        const std::size_t m = std::size_t(n);
        Eigen::VectorXd b = Eigen::VectorXd::Constant(long(m), diagonal);
        b(0) -= gamma_;
        b(long(m) - 1) -= off * off / gamma_;
        // Thomas factorisation of B (sub- and super-diagonal both `off`): pivots and scaled super-diagonal.
        pivot_.resize(long(m));
        upper_.resize(long(m));
        pivot_(0) = b(0);
        for (std::size_t i = 1; i < m; ++i) {
            upper_(long(i) - 1) = off / pivot_(long(i) - 1);
            pivot_(long(i)) = b(long(i)) - off * upper_(long(i) - 1);
        }
        Eigen::VectorXd w = Eigen::VectorXd::Zero(long(m));
        w(0) = gamma_;
        w(long(m) - 1) = off;
        correction_ = w;
        solve_tridiagonal(correction_);
        denominator_ = 1.0 + correction_(0) + off / gamma_ * correction_(long(m) - 1);
        rhs_.resize(long(m));
    }

    [[nodiscard]] double r() const { return r_; }

    /// Solves A x = y in place, the periodic system.
    void solve(Eigen::VectorXd& y) const {
        solve_tridiagonal(y);
        const double factor = (y(0) + off_ / gamma_ * y(long(n_) - 1)) / denominator_;
        y -= factor * correction_;
    }

    void advance(std::vector<double>& u, long long steps) {
        if (static_cast<long long>(u.size()) != n_)
            throw std::invalid_argument("Crank-Nicolson: field size differs from n");
        const std::size_t n = std::size_t(n_);
        for (long long t = 0; t < steps; ++t) {
            for (std::size_t i = 0; i < n; ++i) {
                const double left = u[i == 0 ? n - 1 : i - 1], right = u[i + 1 == n ? 0 : i + 1];
                rhs_(long(i)) = (1.0 - r_) * u[i] + 0.5 * r_ * (left + right);
            }
            solve(rhs_);
            for (std::size_t i = 0; i < n; ++i) u[i] = rhs_(long(i));
        }
    }

private:
    void solve_tridiagonal(Eigen::VectorXd& y) const {
        const long m = long(n_);
        y(0) /= pivot_(0);
        for (long i = 1; i < m; ++i) y(i) = (y(i) - off_ * y(i - 1)) / pivot_(i);
        for (long i = m - 2; i >= 0; --i) y(i) -= upper_(i) * y(i + 1);
    }

    long long n_;
    double r_ = 0.0, gamma_ = 0.0, off_ = 0.0, denominator_ = 1.0;
    Eigen::VectorXd pivot_, upper_, correction_, rhs_;
};

/// Density of a unit-mass Gaussian of the given variance centred at `centre` on the periodic
/// interval [0, length), as the sum of its periodic images: the exact solution of u_t = D u_xx
/// from a Gaussian of variance s0^2 is this with variance s0^2 + 2 D t. Images are summed out to
/// 10 standard deviations beyond the domain, so the truncation is below double rounding.
inline double periodic_gaussian(double x, double centre, double variance, double length) {
    require_in_range("variance", variance, Range{0.0, infinity, Bound::open, Bound::open});
    require_in_range("length", length, Range{0.0, infinity, Bound::open, Bound::open});
    const double sigma = std::sqrt(variance);
    double d = std::remainder(x - centre, length);  // in [-L/2, L/2]
    const long long images = static_cast<long long>(std::ceil(10.0 * sigma / length)) + 1;
    double sum = 0.0;
    for (long long k = -images; k <= images; ++k) {
        const double e = d + double(k) * length;
        sum += std::exp(-0.5 * e * e / variance);
    }
    return sum / std::sqrt(2.0 * std::numbers::pi * variance);
}

/// The 3-D periodic heat kernel factorises: the product of three 1-D periodic Gaussians.
inline double periodic_gaussian_3d(double x, double y, double z, double centre, double variance, double length) {
    return periodic_gaussian(x, centre, variance, length) * periodic_gaussian(y, centre, variance, length) *
           periodic_gaussian(z, centre, variance, length);
}

}  // namespace lbl::analysis
