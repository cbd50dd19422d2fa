#pragma once
// The linear solve of the sweep solver's coarse balance (sweep_solver.hpp):
// a 27-point system A x = b on the coarse grid, one unknown per cell, solved
// by BiCGSTAB preconditioned with one V-cycle of additive-correction
// multigrid (Hutchinson and Raithby 1986): each coarser level sums the
// equations of 2 x 2 x 2 cells and corrects them by one value, which keeps a
// 27-point stencil on every level; Gauss-Seidel smooths, forward before the
// correction and backward after (in slabs, in parallel); the coarsest level (at most 64 cells) is
// solved exactly. Cells marked fixed keep x = 0 and take no part.
//
// Grids are stored with one ghost cell on every side, so that a stencil never
// needs a bounds check: ghosts hold 0.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <deque>
#include <vector>

#include <Eigen/Dense>

#include "lbl/core/extents.hpp"
#include "lbl/scene/coarse_balance.hpp"

namespace lbl::scene {

class CoarseMultigrid {
public:
    static constexpr int points = 27;

    /// A level: its cells' extents, the stencil of each padded cell (points coefficients, by
    /// CoarseGrid::offset_slot), and which cells are free.
    struct Level {
        Extents cells;
        long long px = 0, py = 0, pz = 0;  // padded extents
        std::vector<double> a;
        std::vector<char> free;
        std::array<long long, points> offset{};

        void shape(const Extents& e) {
            cells = e;
            px = e.nx + 2;
            py = e.ny + 2;
            pz = e.nz + 2;
            const auto n = static_cast<std::size_t>(px * py * pz);
            a.assign(n * points, 0.0);
            free.assign(n, 0);
            for (int s = 0; s < points; ++s)
                offset[std::size_t(s)] = CoarseGrid::offset_of(s, 2) * px * py + CoarseGrid::offset_of(s, 1) * px +
                                         CoarseGrid::offset_of(s, 0);
        }
        [[nodiscard]] std::size_t size() const { return std::size_t(px * py * pz); }
        [[nodiscard]] std::size_t index(long long x, long long y, long long z) const {
            return std::size_t(((z + 1) * py + (y + 1)) * px + (x + 1));
        }
    };

    /// The finest level, to be filled by the caller (Level::shape, then a and free), and built;
    /// the reference stays valid through build().
    Level& finest() {
        levels_.resize(1);
        return levels_[0];
    }

    /// Makes the coarser levels from the finest.
    void build() {
        levels_.resize(1);
        while (levels_.back().cells.sites() > 64) {
            const Level& fine = levels_.back();
            Level coarse;
            const Extents& f = fine.cells;
            coarse.shape(Extents{(f.nx + 1) / 2, (f.ny + 1) / 2, (f.nz + 1) / 2});
            for (long long z = 0; z < f.nz; ++z)
                for (long long y = 0; y < f.ny; ++y)
                    for (long long x = 0; x < f.nx; ++x) {
                        const std::size_t i = fine.index(x, y, z);
                        if (!fine.free[i]) continue;
                        const std::size_t c = coarse.index(x / 2, y / 2, z / 2);
                        coarse.free[c] = 1;
                        for (int s = 0; s < points; ++s) {
                            const double v = fine.a[i * points + std::size_t(s)];
                            if (v == 0.0) continue;
                            const long long nx = x + CoarseGrid::offset_of(s, 0), ny = y + CoarseGrid::offset_of(s, 1),
                                            nz = z + CoarseGrid::offset_of(s, 2);
                            // (v != 0 only towards free cells of the grid: nx, ny, nz >= 0)
                            const int cs = CoarseGrid::offset_slot(int(nx / 2 - x / 2), int(ny / 2 - y / 2),
                                                                   int(nz / 2 - z / 2));
                            coarse.a[c * points + std::size_t(cs)] += v;
                        }
                    }
            levels_.push_back(std::move(coarse));
        }
        // The coarsest level's dense factorisation.
        const Level& last = levels_.back();
        coarsest_cells_.clear();
        for (std::size_t i = 0; i < last.size(); ++i)
            if (last.free[i]) coarsest_cells_.push_back(i);
        const auto m = static_cast<Eigen::Index>(coarsest_cells_.size());
        Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(m, m);
        std::vector<Eigen::Index> position(last.size(), -1);
        for (Eigen::Index k = 0; k < m; ++k) position[coarsest_cells_[std::size_t(k)]] = k;
        for (Eigen::Index k = 0; k < m; ++k) {
            const std::size_t i = coarsest_cells_[std::size_t(k)];
            for (int s = 0; s < points; ++s) {
                const double v = last.a[i * points + std::size_t(s)];
                if (v == 0.0) continue;
                const auto j = static_cast<std::size_t>(static_cast<long long>(i) + last.offset[std::size_t(s)]);
                if (position[j] >= 0) dense(k, position[j]) += v;
            }
        }
        lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(dense);
        scratch_.resize(levels_.size());
    }

    /// y = A x on the finest level (padded vectors).
    void multiply(const std::vector<double>& x, std::vector<double>& y) const { apply(levels_[0], x, y); }

    /// z ~ A^-1 r by one V-cycle from z = 0 (padded vectors).
    void precondition(const std::vector<double>& r, std::vector<double>& z) { cycle(0, r, z); }

    /// Solves A x = b (padded; x starts at 0) to a relative residual of `tolerance`; the residual reached.
    double solve(const std::vector<double>& b, std::vector<double>& x, double tolerance, int max_iterations) {
        const Level& l = levels_[0];
        const std::size_t n = l.size();
        x.assign(n, 0.0);
        std::vector<double> r = b, r0 = b, p(n, 0.0), v(n, 0.0), s(n), t(n), y(n), z(n);
        const double norm_b = norm(b);
        if (norm_b == 0.0) return 0.0;
        double rho = 1.0, alpha = 1.0, omega = 1.0, residual = 1.0;
        iterations_ = 0;
        for (int it = 0; it < max_iterations; ++it) {
            ++iterations_;
            const double rho_next = dot(r0, r);
            if (rho_next == 0.0 || !std::isfinite(rho_next)) break;
            const double beta = (rho_next / rho) * (alpha / omega);
            rho = rho_next;
            for (std::size_t i = 0; i < n; ++i) p[i] = r[i] + beta * (p[i] - omega * v[i]);
            precondition(p, y);
            multiply(y, v);
            const double r0v = dot(r0, v);
            if (r0v == 0.0 || !std::isfinite(r0v)) break;
            alpha = rho / r0v;
            for (std::size_t i = 0; i < n; ++i) s[i] = r[i] - alpha * v[i];
            if (norm(s) <= tolerance * norm_b) {
                for (std::size_t i = 0; i < n; ++i) x[i] += alpha * y[i];
                return norm(s) / norm_b;
            }
            precondition(s, z);
            multiply(z, t);
            const double tt = dot(t, t);
            if (tt == 0.0 || !std::isfinite(tt)) break;
            omega = dot(t, s) / tt;
            for (std::size_t i = 0; i < n; ++i) {
                x[i] += alpha * y[i] + omega * z[i];
                r[i] = s[i] - omega * t[i];
            }
            residual = norm(r) / norm_b;
            if (residual <= tolerance || omega == 0.0) break;
        }
        std::vector<double> check(n);
        multiply(x, check);
        for (std::size_t i = 0; i < n; ++i) check[i] = b[i] - check[i];
        return std::isfinite(norm(check)) ? norm(check) / norm_b : INFINITY;
    }

    [[nodiscard]] std::size_t levels() const { return levels_.size(); }
    /// BiCGSTAB iterations of the last solve.
    [[nodiscard]] int iterations() const { return iterations_; }

private:
    struct Scratch {
        std::vector<double> r, b, x;
    };

    static double dot(const std::vector<double>& a, const std::vector<double>& b) {
        double s = 0.0;
        for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
        return s;
    }
    static double norm(const std::vector<double>& a) { return std::sqrt(dot(a, a)); }

    /// Whether a level is large enough for its loops to pay for a parallel region.
    static bool parallel(const Level& l) { return l.cells.sites() >= 16384; }

    static void apply(const Level& l, const std::vector<double>& x, std::vector<double>& y) {
        y.assign(l.size(), 0.0);
#pragma omp parallel for schedule(static) if (parallel(l))
        for (long long z = 0; z < l.cells.nz; ++z)
            for (long long yy = 0; yy < l.cells.ny; ++yy)
                for (long long xx = 0; xx < l.cells.nx; ++xx) {
                    const std::size_t i = l.index(xx, yy, z);
                    if (!l.free[i]) continue;
                    const double* a = l.a.data() + i * points;
                    double sum = 0.0;
                    for (int s = 0; s < points; ++s)
                        sum += a[s] * x[std::size_t(static_cast<long long>(i) + l.offset[std::size_t(s)])];
                    y[i] = sum;
                }
    }

    /// One Gauss-Seidel pass over the free cells, forward or backward, in slabs of planes along z:
    /// the even slabs in parallel, then the odd ones (the reverse backward), each slab in order.
    /// A stencil reaches one plane, so slabs of one parity share none; the slabs depend on the level
    /// alone, so the result is the same on any number of threads.
    static void smooth(const Level& l, const std::vector<double>& b, std::vector<double>& x, bool forward) {
        const long long nz = l.cells.nz, ny = l.cells.ny, nx = l.cells.nx;
        const long long thickness = std::max<long long>(1, nz / 16), slabs = (nz + thickness - 1) / thickness;
        for (int k = 0; k < 2; ++k) {
            const long long parity = forward ? k : 1 - k;
#pragma omp parallel for schedule(dynamic, 1) if (parallel(l))
            for (long long slab = parity; slab < slabs; slab += 2) {
                const long long z0 = slab * thickness, z1 = std::min(nz, z0 + thickness);
                for (long long kz = z0; kz < z1; ++kz)
                    for (long long ky = 0; ky < ny; ++ky)
                        for (long long kx = 0; kx < nx; ++kx) {
                            const long long z = forward ? kz : z0 + z1 - 1 - kz, y = forward ? ky : ny - 1 - ky,
                                            xx = forward ? kx : nx - 1 - kx;
                            const std::size_t i = l.index(xx, y, z);
                            if (!l.free[i]) continue;
                            const double* a = l.a.data() + i * points;
                            double sum = b[i];
                            for (int s = 0; s < points; ++s)
                                if (s != 13)
                                    sum -= a[s] * x[std::size_t(static_cast<long long>(i) + l.offset[std::size_t(s)])];
                            x[i] = a[13] != 0.0 ? sum / a[13] : 0.0;
                        }
            }
        }
    }

    void cycle(std::size_t level, const std::vector<double>& b, std::vector<double>& x) {
        const Level& l = levels_[level];
        x.assign(l.size(), 0.0);
        if (level + 1 == levels_.size()) {
            Eigen::VectorXd rhs(static_cast<Eigen::Index>(coarsest_cells_.size()));
            for (std::size_t k = 0; k < coarsest_cells_.size(); ++k) rhs[Eigen::Index(k)] = b[coarsest_cells_[k]];
            const Eigen::VectorXd solution = lu_.solve(rhs);
            for (std::size_t k = 0; k < coarsest_cells_.size(); ++k) x[coarsest_cells_[k]] = solution[Eigen::Index(k)];
            return;
        }
        smooth(l, b, x, true);
        Scratch& s = scratch_[level];
        apply(l, x, s.r);
        const Level& c = levels_[level + 1];
        s.b.assign(c.size(), 0.0);
#pragma omp parallel for schedule(static) if (parallel(l))
        for (long long cz = 0; cz < c.cells.nz; ++cz)  // a coarse plane per thread: its two fine ones
            for (long long z = 2 * cz; z < std::min(l.cells.nz, 2 * cz + 2); ++z)
                for (long long y = 0; y < l.cells.ny; ++y)
                    for (long long xx = 0; xx < l.cells.nx; ++xx) {
                        const std::size_t i = l.index(xx, y, z);
                        if (l.free[i]) s.b[c.index(xx / 2, y / 2, cz)] += b[i] - s.r[i];
                    }
        cycle(level + 1, s.b, s.x);
#pragma omp parallel for schedule(static) if (parallel(l))
        for (long long z = 0; z < l.cells.nz; ++z)
            for (long long y = 0; y < l.cells.ny; ++y)
                for (long long xx = 0; xx < l.cells.nx; ++xx) {
                    const std::size_t i = l.index(xx, y, z);
                    if (l.free[i]) x[i] += s.x[c.index(xx / 2, y / 2, z / 2)];
                }
        smooth(l, b, x, false);
    }

    std::deque<Level> levels_;  // a deque: build() adds levels without moving the finest
    std::vector<Scratch> scratch_;
    std::vector<std::size_t> coarsest_cells_;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
    int iterations_ = 0;
};

}  // namespace lbl::scene
