#pragma once
// A plane-parallel slab on the lattice: 1 x 1 x n sites, periodic in x and y,
// open in z. Periodic across with one site per row is exactly a slab infinite
// in x and y: every direction's neighbour across is the site itself, so only
// the z column matters. Collimated light enters through z = 0 along +z (unit
// inflow per step); at steady state the outflow through each z face over the
// inflow is the slab's reflectance and transmittance (analysis/flux.hpp).
//
// It steps the CPU lattice itself (cpu::LatticeStepper, cpu::Sweeper) in double, on a
// periodic and open lattice no scene kernel has, so it stands above the
// backends; its names are the scene's, whose Model and settings it takes.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "lbl/analysis/flux.hpp"
#include "lbl/analysis/guard.hpp"
#include "lbl/backend/cpu/stepper.hpp"
#include "lbl/backend/cpu/sweep.hpp"
#include "lbl/collision/physical.hpp"
#include "lbl/collision/seed_anisotropic.hpp"
#include "lbl/collision/seed_isotropic.hpp"
#include "lbl/collision/uncollided.hpp"
#include "lbl/descriptor/d3q27.hpp"
#include "lbl/populations/population_lattice.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/steady_state.hpp"
#include "lbl/scene/sweep_solver.hpp"

namespace lbl::scene {

struct SlabResult {
    double reflectance = 0.0;    ///< outflow through z = 0 / inflow
    double transmittance = 0.0;  ///< outflow through z = n / inflow
    double absorbed = 0.0;       ///< removed by the collision / inflow
    SteadyStateReport report;
};

/// Bytes a slab lattice of `cells` sites on D holds while it runs: the populations in two buffers
/// of doubles (as the layout pads its rows) and the two density fields the steady state compares.
template <Descriptor D>
double slab_lattice_bytes(long long cells) {
    const auto populations = layout::SoA::mapping<D::q>(Extents{1, 1, cells}).size();
    return 2.0 * double(populations) * sizeof(double) + 2.0 * double(cells) * sizeof(float);
}

/// The slab's faces: x and y periodic over one site, z open.
inline Boundaries slab_boundaries() {
    Boundaries b;
    b.axis[2] = BoundaryKind::open;
    return b;
}

/// The slab's inflow: a unit of light per step on the +z direction.
template <Descriptor D>
std::array<double, D::q> slab_inflow() {
    std::array<double, D::q> inflow{};
    for (int i = 0; i < D::q; ++i)
        if (D::c[i][0] == 0 && D::c[i][1] == 0 && D::c[i][2] == 1) inflow[std::size_t(i)] = 1.0;
    return inflow;
}

/// Adds `weight` times a slab lattice's R, T and absorption (outflow and absorption over inflow).
template <class Lat, Collision C>
void add_slab_fluxes(SlabResult& r, const Lat& lattice, const C& collision, double weight = 1.0) {
    const auto flux = analysis::flux_balance(lattice, collision);
    r.reflectance += weight * flux.outflow_face[analysis::face_index(2, false)] / flux.inflow;
    r.transmittance += weight * flux.outflow_face[analysis::face_index(2, true)] / flux.inflow;
    r.absorbed += weight * flux.absorbed / flux.inflow;
}

/// The slab's steady state for a 3-D collision over `cells` sites in z, its populations stored in T
/// (double by default; float and half to measure what storage costs in accuracy).
template <Collision C, PopulationType T = double>
SlabResult slab_steady_state(const C& collision, long long cells, SteadyStateSettings settings = {}) {
    using D = typename C::descriptor;
    require_positive("cells", cells);
    const Boundaries b = slab_boundaries();
    const Extents e{1, 1, cells};
    using SlabLattice = Lattice<D, layout::SoA, T>;
    std::optional<SlabLattice> allocated;
    try {
        allocated.emplace(e, b);
    } catch (const std::bad_alloc&) {
        std::ostringstream s;
        s << std::setprecision(3) << "out of memory: a slab lattice of " << cells << " cells needs "
          << slab_lattice_bytes<D>(cells) / double(1 << 30) << " GiB";
        throw std::runtime_error(s.str());
    }
    SlabLattice& lattice = *allocated;
    const auto inflow = slab_inflow<D>();
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[std::size_t(i)]);
    settings.guard.inflow_per_step = analysis::inflow_per_step<D>(e, b, inflow);
    // Nothing reaches the far face before one crossing.
    settings.min_steps = std::max(settings.min_steps, std::min(settings.max_steps, 2 * cells + 2));
    cpu::LatticeStepper<cpu::scalar, SlabLattice, C> stepper(lattice, collision);
    SlabResult r;
    r.report = iterate_to_steady_state(stepper, settings, "slab of " + std::to_string(cells) + " cells");
    // Stochastically rounded storage fluctuates about the steady state by its noise: R, T and the
    // absorption are then the mean of `samples` states 2 steps apart, which averages most of it out.
    const int samples = stepper.rounds_stochastically() && r.report.converged ? 128 : 1;
    for (int k = 0; k < samples; ++k) {
        if (k > 0) stepper.advance(2);
        add_slab_fluxes(r, lattice, collision, 1.0 / samples);
    }
    return r;
}

/// The slab's steady state by sweeps (scene/sweep_solver.hpp), in double: the same fixed point.
template <Collision C>
SlabResult slab_by_sweeps(const C& collision, long long cells, SweepSettings settings = {}) {
    using D = typename C::descriptor;
    require_positive("cells", cells);
    const Extents e{1, 1, cells};
    const auto inflow = slab_inflow<D>();
    cpu::Sweeper<D, C, UniformDensity, cpu::scalar, double> sweeper(e, slab_boundaries(), collision, UniformDensity{},
                                                                    inflow, nullptr, settings.block);
    SlabResult r;
    r.report = solve_by_sweeps(sweeper, settings, "slab of " + std::to_string(cells) + " cells");
    add_slab_fluxes(r, sweeper.lattice(), collision);
    return r;
}

// ---------------------------------------------------------------- a slab problem, solved

/// A plane-parallel slab of optical thickness tau under collimated normal incidence.
///   physical: sigma_t = tau per unit thickness, h = 1 / cells, true absorption.
///   seed: the seed's per-step coefficients sigma_s = albedo tau / cells, sigma_a = (1 - albedo)
///         tau / cells; it parks absorbed light in the rest direction and re-emits it, so R + T = 1
///         at any albedo, and its unscattered part is (1 - tau / cells)^cells.
struct SlabProblem {
    double tau = 1.0;
    double albedo = 0.9;
    double g = 0.0;
    Model model = Model::physical;
    LatticeKind lattice = LatticeKind::d3q27;  ///< the physical model's (the seed's is D3Q19)

    void validate() const {
        require_in_range("tau", tau, Range{0.0, infinity, Bound::open, Bound::open});
        require_in_range("albedo", albedo, Range{0.0, 1.0});
        require_in_range("g", g, Range{-1.0, 1.0, Bound::open, Bound::open});
    }
};

/// R, T and the unscattered T of one lattice of `cells` sites across.
struct SlabRun {
    double R = 0.0, T = 0.0, T_direct = 0.0;
    long long steps = 0;   ///< lattice steps (with sweeps: one per sweep)
    long long sweeps = 0;  ///< with Solver::sweep
    bool converged = true;
};

/// The steady-state settings slab runs use: residual 1e-10, far below the 1e-3 asked of R and T.
inline SteadyStateSettings slab_settings() {
    SteadyStateSettings s;
    s.tolerance = 1e-10;
    s.max_steps = 100000000;
    s.check_interval = 100;
    s.progress = 0;
    return s;
}

/// How slab runs reach their steady state: time stepping (`steady`), or sweeps (`sweep`: residual
/// 1e-11 per sweep, in double).
struct SlabSettings {
    SteadyStateSettings steady = slab_settings();
    Solver solver = Solver::step;
    SweepSettings sweep = [] {
        SweepSettings s;
        s.tolerance = 1e-11;
        s.progress = 0;
        return s;
    }();

    SlabSettings() = default;
    SlabSettings(const SteadyStateSettings& stepping) : steady(stepping) {}  // NOLINT: time stepping as before
};

/// The slab's steady state by the settings' solver.
template <Collision C>
SlabResult slab_state(const C& collision, long long cells, const SlabSettings& settings) {
    if (settings.solver == Solver::sweep) return slab_by_sweeps(collision, cells, settings.sweep);
    return slab_steady_state(collision, cells, settings.steady);
}

// The collisions slab_run solves with. A file compiled with LBL_SLAB_EXTERN leaves their
// slab_state, which takes tens of seconds to compile, to the one file that instantiates them
// (the lbl_slab library of kernels/slab, which sets the macro for everything that links it).
#define LBL_SLAB_STATE(prefix, ...) \
    prefix template SlabResult slab_state<__VA_ARGS__>(const __VA_ARGS__&, long long, const SlabSettings&);
#define LBL_SLAB_STATES(prefix)                                                   \
    LBL_SLAB_STATE(prefix, collision::Physical<phase::Isotropic, D3Q27>)          \
    LBL_SLAB_STATE(prefix, collision::Physical<phase::HenyeyGreenstein, D3Q27>)   \
    LBL_SLAB_STATE(prefix, collision::Physical<phase::Isotropic, D3Q19>)          \
    LBL_SLAB_STATE(prefix, collision::Physical<phase::HenyeyGreenstein, D3Q19>)   \
    LBL_SLAB_STATE(prefix, collision::Uncollided<D3Q19>)                          \
    LBL_SLAB_STATE(prefix, collision::SeedIsotropic<D3Q19>)                       \
    LBL_SLAB_STATE(prefix, collision::SeedAnisotropic<D3Q19>)
#ifdef LBL_SLAB_EXTERN
LBL_SLAB_STATES(extern)
#endif

/// The physical model's coefficients for the problem on `cells` sites (h = 1 / cells).
inline PhysicalCoefficients slab_coefficients(const SlabProblem& p, long long cells) {
    return {p.albedo * p.tau, (1.0 - p.albedo) * p.tau, 1.0 / double(cells)};
}

inline SlabRun slab_run(const SlabProblem& p, long long cells, const SlabSettings& settings = {}) {
    p.validate();
    require_positive("cells", cells);
    SlabRun r;
    auto take = [&](const SlabResult& full, const SlabResult& direct) {
        r.R = full.reflectance;
        r.T = full.transmittance;
        r.T_direct = direct.transmittance;
        r.steps = full.report.steps;
        r.sweeps = full.report.sweeps;
        r.converged = full.report.converged && direct.report.converged;
    };
    if (p.model == Model::physical) {
        const PhysicalCoefficients c = slab_coefficients(p, cells);
        auto run = [&]<class D>(D) {
            const auto direct = slab_state(collision::Physical<phase::Isotropic, D>({0.0, p.tau, c.voxel_size}),
                                                  cells, settings);
            if (p.g == 0.0)
                return take(slab_state(collision::Physical<phase::Isotropic, D>(c), cells, settings), direct);
            const collision::Physical<phase::HenyeyGreenstein, D> hg(c, phase::HenyeyGreenstein(p.g));
            take(slab_state(hg, cells, settings), direct);
        };
        if (p.lattice == LatticeKind::d3q27) run(D3Q27{});
        else run(D3Q19{});
    } else {
        const ScatteringCoefficients s{p.albedo * p.tau / double(cells), (1.0 - p.albedo) * p.tau / double(cells)};
        const auto direct = slab_state(collision::Uncollided<D3Q19>(s), cells, settings);
        if (p.g == 0.0) take(slab_state(collision::SeedIsotropic<D3Q19>(s), cells, settings), direct);
        else
            take(slab_state(collision::SeedAnisotropic<D3Q19>(s, phase::HenyeyGreenstein(p.g)), cells, settings),
                 direct);
    }
    return r;
}

/// Cells across the slab by default: 16 per unit optical thickness, at least 32 (even, so that
/// the half-resolution run of solve_slab's error estimate exists).
inline long long default_slab_cells(double tau) {
    require_in_range("tau", tau, Range{0.0, infinity, Bound::open, Bound::open});
    // 2^50 cells would need petabytes; beyond it the count would not even fit the integer.
    if (!(16.0 * tau <= 0x1p50)) throw std::invalid_argument("tau = " + format_value(tau) + " needs more than 2^50 cells");
    const auto n = std::max(32LL, static_cast<long long>(std::ceil(16.0 * tau)));
    return n + n % 2;
}

/// Bytes the largest lattice solve_slab(p, cells) runs holds at once (one lattice runs at a time).
inline double slab_memory_bytes(const SlabProblem& p, std::optional<long long> cells = {}) {
    const long long n = cells ? *cells : 2 * default_slab_cells(p.tau);
    if (p.model == Model::physical && p.lattice == LatticeKind::d3q27) return slab_lattice_bytes<D3Q27>(n);
    return slab_lattice_bytes<D3Q19>(n);
}

/// The least work solve_slab(p, cells) does, in site updates: each lattice runs at least two
/// crossings (2 cells + 2 steps), twice (with and without scattering). A lower bound: slabs that
/// scatter much take many crossings more.
inline double slab_min_site_updates(const SlabProblem& p, std::optional<long long> cells = {}) {
    auto lattice = [](double n) { return 2.0 * n * (2.0 * n + 2.0); };
    if (cells) return lattice(double(*cells));
    const double n = double(default_slab_cells(p.tau));
    return lattice(n / 2) + lattice(n) + lattice(2 * n);
}

struct SlabSolution {
    double R = 0.0, T = 0.0, T_direct = 0.0;
    long long cells = 0;  ///< the coarser of the two extrapolated lattices, or the one run
    bool extrapolated = false;
    /// Estimated |error| of R and T against the model's converged (cells -> infinity) value: the
    /// change of the extrapolation from (cells / 2, cells) to (cells, 2 cells); NaN for one run.
    double error = std::numeric_limits<double>::quiet_NaN();
    long long steps = 0;   ///< all runs together
    long long sweeps = 0;  ///< all runs together, with Solver::sweep
    double seconds = 0.0;
    bool converged = true;
};

/// The slab's R, T and T_direct. The lattice converges first order in the cell optical thickness
/// (docs/validation.md), so by default three lattices, n / 2, n and 2 n cells (n =
/// default_slab_cells), are combined by Richardson extrapolation, 2 X(2n) - X(n), and the error is
/// estimated from the same extrapolation one level coarser. With `cells` given: that lattice alone.
inline SlabSolution solve_slab(const SlabProblem& p, std::optional<long long> cells = {},
                               const SlabSettings& settings = {}) {
    p.validate();
    const auto start = std::chrono::steady_clock::now();
    SlabSolution s;
    auto account = [&](const SlabRun& r) {
        s.steps += r.steps;
        s.sweeps += r.sweeps;
        s.converged = s.converged && r.converged;
        return r;
    };
    if (cells) {
        const SlabRun r = account(slab_run(p, *cells, settings));
        s.R = r.R;
        s.T = r.T;
        s.T_direct = r.T_direct;
        s.cells = *cells;
    } else {
        const long long n = default_slab_cells(p.tau);
        const SlabRun half = account(slab_run(p, n / 2, settings));
        const SlabRun one = account(slab_run(p, n, settings));
        const SlabRun two = account(slab_run(p, 2 * n, settings));
        auto extrapolate = [](double coarse, double fine) { return 2.0 * fine - coarse; };
        s.R = extrapolate(one.R, two.R);
        s.T = extrapolate(one.T, two.T);
        s.T_direct = extrapolate(one.T_direct, two.T_direct);
        s.error = std::max(std::abs(s.R - extrapolate(half.R, one.R)), std::abs(s.T - extrapolate(half.T, one.T)));
        s.cells = n;
        s.extrapolated = true;
    }
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return s;
}

}  // namespace lbl::scene
