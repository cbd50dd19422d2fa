#pragma once
// The steady state by sweeps: source iteration with transport sweeps
// (SceneSweeper::iterate, backend/cpu/sweep.hpp), accelerated by a coarse
// balance of the light, to the same fixed point as time stepping.
//
// A sweep carries light along each direction through the whole lattice, so the
// iterations no longer grow with its size; but what changes direction waits
// for the next iteration, and in a thick, nearly conservative medium light
// scatters many times before it leaves: plain source iteration then removes
// only a factor of about the albedo of the error per iteration. The slow error
// is smooth, nearly isotropic and of the light's total: the coarse balance
// corrects it, as diffusion synthetic acceleration does.
//
// Coarse balance. The steady state holds on any set of sites: the light in a
// coarse cell C after a step is what the step brings into C and keeps (of the
// light U_{B->C} of the cells B around it and of the inflow I_C, the share s_C
// that is not absorbed) plus the source S_C. After a sweep the field misses
// this by the residual r_C = s_C (I_C + sum_B U_{B->C}) + S_C - M_C. The
// correction adds light D_C to each cell, spread evenly and isotropically,
// that closes every cell's balance at once:
//   D_C - s_C (1 - l_C (1 - t_CC)) D_C - sum_{B != C} s_B l_B t_{B->C} D_B = r_C,
// where t_{B->C} is what one step moves of isotropic light spread over B into
// C, and l_B scales those hops to the lattice's own diffusion: l = D / D_hop,
// D the Green-Kubo coefficient of the collision at the cell's mean density
// (analysis/diffusion.hpp), D_hop the hops' own (SceneSweeper::diffusion_scale). Without
// l the coarse light would spread as if it hopped once and forgot its
// direction, up to a mean free path per cell too slowly, and the corrections
// overshoot. s_C = (M'_C - S_C) / A_C, from what arrived in C in the step just
// taken and what it left there (M'_C), is the lattice's own absorption, and at
// the lattice's fixed point r = 0, so D = 0: the correction changes nothing
// there, whatever l is (it is consistent with the lattice by construction). Light
// added in B meets B's survival, capped at 1, wherever it goes, so that no
// column of the system loses more than it holds: an M-matrix, for any noise in
// the measured s (survival taken at the arrival instead made the system
// indefinite at albedo 0.999 and the multigrid diverge). The
// 27-point system is solved by multigrid-preconditioned BiCGSTAB
// (coarse_multigrid.hpp); a correction never takes more than half a cell's light,
// and the corrections are weighted down (to 1/16 at most) while they overshoot.
//
// Empty space. Where there is no medium light only streams, which a balance of
// isotropic light cannot describe: there the coarse light would diffuse, and the
// wide empty space around a cloud would hold light that in truth leaves, and
// send part of it back. A cell with no medium in it or in the 26 around it is
// left out of the balance, as if outside the lattice (the sweeps stream its
// light exactly; it gets no correction). The shell of empty cells around the
// medium stays in it: the light the step moves out of the medium's cells meets
// the hops there as on the lattice (without the shell the 112^3 isotropic
// cumulus took 48 sweeps, not 21; docs/solvers.md).
//
// The residual is the relative L1 change of the site density per iteration,
// and as for time stepping its decay rate a turns it into an estimate of the
// remaining error, r a / (1 - a). A run that stops falling (the round-off of
// float storage, a tolerance below it) ends unconverged and says so; a run
// whose residual grows far beyond its best is stopped as diverging.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "lbl/analysis/guard.hpp"
#include "lbl/core/progress.hpp"
#include "lbl/core/validate.hpp"
#include "lbl/scene/coarse_balance.hpp"
#include "lbl/scene/coarse_multigrid.hpp"
#include "lbl/scene/steady_state.hpp"

namespace lbl::scene {

/// How a lattice reaches its steady state: time stepping (every backend), or sweeps with the
/// coarse balance (the CPU's), to the same fixed point.
enum class Solver { step, sweep };

inline constexpr std::string_view token(Solver s) { return s == Solver::step ? "step" : "sweep"; }

inline Solver parse_solver(std::string_view s) {
    if (s == "step") return Solver::step;
    if (s == "sweep") return Solver::sweep;
    throw std::invalid_argument("solver '" + std::string(s) + "': expected step or sweep");
}

struct SweepSettings {
    double tolerance = 1e-6;     ///< relative L1 change of the site density per iteration to stop at
    int max_iterations = 1000;   ///< iteration limit
    static constexpr int by_medium = -1;
    /// Coarse cell edge in sites; by_medium: 8, or 4 where 8 sites of the densest medium span more
    /// than 3 diffusion lengths (cpu::Sweeper::coarse_cells_for); 0: plain source iteration.
    int block = by_medium;
    int stall_iterations = 30;   ///< iterations without a 10% better residual that end the run
    int progress = -1;           ///< progress bar: -1 when stderr is a terminal, 0 off, 1 on

    void validate() const {
        require_in_range("tolerance", tolerance, Range{0.0, 1.0, Bound::open, Bound::open});
        require_positive("max_iterations", max_iterations);
        if (block != by_medium) require_in_range("block", double(block), Range{0.0, 1024.0});
        require_positive("stall_iterations", stall_iterations);
    }
};

namespace detail {

/// The light to add to each coarse cell, isotropically, that balances every cell at once; false
/// if its linear solve failed.
inline bool balance_correction(const SceneSweeper& sweeper, const std::vector<char>& balanced, const CoarseBalance& now,
                               const CoarseBalance& stepped_from, const std::vector<double>& stepped_mass,
                               CoarseMultigrid& solver, double weight, std::vector<double>& added) {
    const CoarseGrid& grid = sweeper.grid();
    const std::vector<double>& inflow = sweeper.inflow_per_cell();
    const std::vector<double>& source = sweeper.source_per_cell();
    const std::vector<double>& isotropic = sweeper.isotropic_transfer();
    const std::vector<double>& lambda = sweeper.diffusion_scale();
    const std::size_t n = grid.size();
    constexpr int K = CoarseGrid::neighbours;
    const Extents c = grid.cells;
    double largest = 0.0;
    for (double m : now.mass) largest = std::max(largest, m);
    if (!(largest > 0.0)) return false;
    CoarseMultigrid::Level& level = solver.finest();
    level.shape(c);
    std::vector<double> survival(n, 0.0);
    std::vector<char> free(n, 0);  // cells with a balance to close
    auto cell_of = [&](long long x, long long y, long long z) { return std::size_t((z * c.ny + y) * c.nx + x); };
    auto upstream = [&](long long x, long long y, long long z, int k, std::size_t& from) {  // B = C - offset(k)
        const long long fx = x - CoarseGrid::offset_of(k, 0), fy = y - CoarseGrid::offset_of(k, 1),
                        fz = z - CoarseGrid::offset_of(k, 2);
        if (fx < 0 || fy < 0 || fz < 0 || fx >= c.nx || fy >= c.ny || fz >= c.nz) return false;
        from = cell_of(fx, fy, fz);
        return true;
    };
#pragma omp parallel for schedule(static) if (n >= 16384)
    for (long long z = 0; z < c.nz; ++z)
        for (long long y = 0; y < c.ny; ++y)
            for (long long x = 0; x < c.nx; ++x) {
                const std::size_t cell = cell_of(x, y, z);
                double arrived = inflow[cell];
                std::size_t from = 0;
                for (int k = 0; k < K; ++k)
                    if (upstream(x, y, z, k, from)) arrived += stepped_from.transfer[from * K + std::size_t(k)];
                const double kept = stepped_mass[cell] - source[cell];
                if (!(arrived > 0.0) || !(kept >= 0.0)) continue;
                survival[cell] = kept / arrived;
                // More light kept than arrived is not a balance of this lattice's light: leave the cell.
                free[cell] = balanced[cell] && survival[cell] <= 1.0 + 1e-3;
                level.free[level.index(x, y, z)] = free[cell];
            }
    // Unknown D_C / M (M the largest cell's light). What one step does to light added in B is
    // taken at B's survival s_B, capped at 1, wherever the light goes: each column then sums to
    // (1 - s_B) plus what leaves the lattice, >= 0, and the matrix is an M-matrix, as are its
    // aggregates in the multigrid. The right-hand side is the measured residual, so the
    // correction stays 0 at the lattice's fixed point whatever the matrix approximates.
    //   (1 - s_C k_C) D_C - sum_{B != C} s_B l_B t_{B->C} D_B = r_C,
    // k_C = 1 - l_C (1 - t_CC) what a step keeps in the cell.
    std::vector<double> rhs(level.size(), 0.0);
    auto capped = [&](std::size_t cell) { return std::min(survival[cell], 1.0); };
#pragma omp parallel for schedule(static) if (n >= 16384)
    for (long long z = 0; z < c.nz; ++z)
        for (long long y = 0; y < c.ny; ++y)
            for (long long x = 0; x < c.nx; ++x) {
                const std::size_t cell = cell_of(x, y, z), row = level.index(x, y, z);
                if (!level.free[row]) continue;
                double arriving = inflow[cell];
                double* a = level.a.data() + row * CoarseMultigrid::points;
                // What a step keeps in the cell, when the light leaves it as fast as it diffuses.
                const double kept_in_cell = 1.0 - lambda[cell] * (1.0 - isotropic[cell * K + 13]);
                a[13] = 1.0 - capped(cell) * kept_in_cell;
                std::size_t from = 0;
                for (int k = 0; k < K; ++k) {
                    if (!upstream(x, y, z, k, from)) continue;
                    arriving += now.transfer[from * K + std::size_t(k)];
                    if (!free[from]) continue;
                    // B's slot seen from C is that of -offset(k).
                    if (from == cell) continue;  // the cell's own: above
                    a[CoarseMultigrid::points - 1 - k] -=
                        capped(from) * lambda[from] * isotropic[from * K + std::size_t(k)];
                }
                rhs[row] = (survival[cell] * arriving + source[cell] - now.mass[cell]) / largest;
            }
    solver.build();
    std::vector<double> e;
    // To 1e-3: every sweep count measured was the same as at 1e-5 (5 iterations, not 7); at
    // 1e-2 the tau 200 slab took 91 sweeps, not 35.
    const double residual = solver.solve(rhs, e, 1e-3, 200);
    if (!(residual <= 0.1)) return false;
    added.assign(n, 0.0);
    bool finite = true;
#pragma omp parallel for schedule(static) reduction(&& : finite) if (n >= 16384)
    for (long long z = 0; z < c.nz; ++z)
        for (long long y = 0; y < c.ny; ++y)
            for (long long x = 0; x < c.nx; ++x) {
                const std::size_t cell = cell_of(x, y, z);
                const double d = e[level.index(x, y, z)] * largest;
                finite = finite && std::isfinite(d);
                // Never more taken than a cell holds: half of it at most.
                added[cell] = std::max(weight * d, -0.5 * now.mass[cell]);
            }
    return finite;
}

}  // namespace detail

/// Per coarse cell, 1 where it takes part in the balance: where it or one of the 26 around it
/// holds medium.
inline std::vector<char> balanced_cells(const SceneSweeper& sweeper) {
    const Extents c = sweeper.grid().cells;
    const std::vector<char>& empty = sweeper.empty_cells();
    std::vector<char> balanced(c.sites(), 0);
    for (long long z = 0; z < c.nz; ++z)
        for (long long y = 0; y < c.ny; ++y)
            for (long long x = 0; x < c.nx; ++x) {
                if (empty[c.site(x, y, z)]) continue;
                for (long long bz = std::max(0LL, z - 1); bz <= std::min(c.nz - 1, z + 1); ++bz)
                    for (long long by = std::max(0LL, y - 1); by <= std::min(c.ny - 1, y + 1); ++by)
                        for (long long bx = std::max(0LL, x - 1); bx <= std::min(c.nx - 1, x + 1); ++bx)
                            balanced[c.site(bx, by, bz)] = 1;
            }
    return balanced;
}

/// Iterates `sweeper` to its steady state (its populations must start at 0).
inline SteadyStateReport solve_by_sweeps(SceneSweeper& sweeper, const SweepSettings& settings,
                                         const std::string& label = "sweeps") {
    settings.validate();
    SteadyStateReport report;
    ProgressBar bar(stderr, settings.progress);
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    const bool accelerate = settings.block != 0;
    const CoarseGrid& grid = sweeper.grid();
    const long long sites = static_cast<long long>(sweeper.sites());

    CoarseBalance now, stepped_from;  // of the field after the sweep, and of the one the step started from
    std::vector<double> stepped_mass, added;
    CoarseMultigrid multigrid;
    const std::vector<char> balanced = accelerate ? balanced_cells(sweeper) : std::vector<char>{};
    double weight = 1.0;  // of the coarse corrections
    int falling = 0;
    std::vector<float> before, density;
    double previous = std::numeric_limits<double>::quiet_NaN(), best = std::numeric_limits<double>::infinity();
    int best_at = 0;
    for (int iteration = 1; iteration <= settings.max_iterations; ++iteration) {
        const bool balance = accelerate && iteration > 1;
        sweeper.iterate(balance ? &stepped_mass : nullptr);
        sweeper.balance(now);
        ++report.sweeps;
        ++report.steps;
        const auto coarse_start = std::chrono::steady_clock::now();
        const bool solved = balance && detail::balance_correction(sweeper, balanced, now, stepped_from, stepped_mass,
                                                                  multigrid, weight, added);
        report.coarse_seconds +=
            std::chrono::duration<double>(std::chrono::steady_clock::now() - coarse_start).count();
        if (balance && !solved) ++report.unbalanced;
        sweeper.finish(solved ? &added : nullptr, density);
        if (solved) {  // the corrected field's transfers, for the next step's balance
            const std::vector<double>& isotropic = sweeper.isotropic_transfer();
            for (std::size_t cell = 0; cell < grid.size(); ++cell)
                for (int k = 0; k < CoarseGrid::neighbours; ++k) {
                    const std::size_t slot = cell * CoarseGrid::neighbours + std::size_t(k);
                    now.transfer[slot] += added[cell] * isotropic[slot];
                }
        }
        std::swap(stepped_from, now);
        if (before.empty()) before.assign(density.size(), 0.0f);
        report.residual = relative_change(density, before, 1);
        std::swap(before, density);
        report.history.push_back({iteration, report.residual, elapsed()});
        if (!std::isfinite(report.residual)) {
            std::ostringstream s;
            s << label << ": the light turned non-finite in sweep " << iteration << "; the last finite residual was "
              << (std::isfinite(previous) ? previous : best);
            throw analysis::NumericalFailure(s.str(), iteration, {0, 0, 0});
        }
        // Where the corrections overshoot (the residual rises after one), they are weighted down, and
        // back up while the residual falls fast, or after three sweeps of slow fall: a weight kept
        // low while the residual crawls held a 72^3 ball at 0.98 a sweep for 673 sweeps.
        if (solved && previous > 0.0) {
            if (report.residual > previous) {
                weight = std::max(weight / 2, 1.0 / 16);
                falling = 0;
            } else if (report.residual < 0.7 * previous) {
                weight = std::min(1.0, weight * 1.25);
                falling = 0;
            } else if (++falling >= 3) {
                weight = std::min(1.0, weight * 2);
                falling = 0;
            }
        }
        if (previous > 0.0 && report.residual > 0.0 && report.residual < previous) {
            report.rate = report.residual / previous;
            report.estimated_error = report.residual * report.rate / (1.0 - report.rate);
        }
        if (report.residual == 0.0) report.estimated_error = 0.0;  // a sweep that changes nothing: exact
        previous = report.residual;
        if (report.residual <= settings.tolerance && iteration > 1) {
            report.converged = true;
            break;
        }
        if (report.residual < 0.9 * best) {
            best = report.residual;
            best_at = iteration;
        } else if (iteration > 2 && report.residual > 1e3 * best) {
            std::ostringstream s;
            s << label << ": the sweeps diverge: residual " << report.residual << " in sweep " << iteration
              << ", the best was " << best << " in sweep " << best_at;
            throw std::runtime_error(s.str());
        } else if (iteration - best_at >= settings.stall_iterations) {
            std::ostringstream s;
            s << "the residual stopped falling at " << best << " (sweep " << best_at << ", tolerance "
              << settings.tolerance << "): the round-off of the stored light, or a tolerance below it";
            report.stopped_because = s.str();
            break;
        }
        if (bar.enabled()) {
            double remaining = std::numeric_limits<double>::quiet_NaN();
            if (report.rate > 0.0 && report.rate < 1.0)
                remaining = std::max(0.0, std::log(settings.tolerance / report.residual) / std::log(report.rate));
            const double per_iteration = elapsed() / double(iteration);
            const double fraction = std::isfinite(remaining) ? iteration / (iteration + remaining) : NAN;
            char text[160];
            std::snprintf(text, sizeof text, "%s: sweep %d, residual %.2e (to %.0e), ETA %s", label.c_str(), iteration,
                          report.residual, settings.tolerance, format_duration(remaining * per_iteration).c_str());
            bar.update(fraction, text);
        }
    }
    bar.finish();
    if (!report.converged && report.stopped_because.empty()) {
        std::ostringstream s;
        s << "no convergence in " << settings.max_iterations << " sweeps: residual " << report.residual
          << " (tolerance " << settings.tolerance << ")";
        report.stopped_because = s.str();
    }
    report.seconds = elapsed();
    report.site_updates = 2 * report.sweeps * sites;  // a step and a sweep each
    report.coarse_cells = accelerate ? grid.block : 0;
    return report;
}

}  // namespace lbl::scene
