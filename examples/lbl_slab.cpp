// lbl-slab: reflectance and transmittance of a plane-parallel slab under
// collimated normal incidence, from the lattice's steady state
// (problems/slab.hpp; docs/theory.md, section 14; docs/validation.md).
//
// stdout, one line: R=<diffuse reflectance> T=<total transmittance> T_direct=<unscattered part>
// (--json: a JSON object with the same keys plus steps, seconds, cells, extrapolated and
// error). Exit status 2 on bad input.
//
// By default the result is the Richardson extrapolation of lattices of n and 2 n cells
// (n = max(32, 16 tau)), converged to about 1e-4; "error" estimates it. --res N runs
// that one lattice, whose error is first order in the cell optical thickness tau / N.
// The time grows about as the square of the cells across: --progress shows it, and a
// slab whose lattice would not fit in memory is refused before anything is allocated.
//
// --model physical (default): sigma_t = tau per unit thickness, true absorption, on
// D3Q27 (--lattice d3q19 for the smaller set). --model seed: the seed's per-step
// coefficients (scene::SlabProblem says what they mean).
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include <lbl/core/system_memory.hpp>
#include <lbl/problems/slab.hpp>

#include "tool.hpp"

namespace {

/// Refuses a slab whose largest lattice would not fit in the memory available, before allocating it.
void require_memory(const lbl::scene::SlabProblem& p, std::optional<long long> res) {
    const long long cells = res ? *res : 2 * lbl::scene::default_slab_cells(p.tau);
    lbl::require_memory((res ? "--res " + std::to_string(*res) : "--tau " + lbl::format_value(p.tau)) +
                            ": a lattice of " + std::to_string(cells) + " cells",
                        lbl::scene::slab_memory_bytes(p, res), res ? "use a smaller --res" : "use a smaller --tau, or --res for one coarser lattice");
}

/// The resolution warning in this tool's terms: the --res that resolves the mean free path.
void warn_if_coarse(const lbl::scene::SlabProblem& p, long long res) {
    const lbl::PhysicalCoefficients c = lbl::scene::slab_coefficients(p, res);
    const double per_cell = c.cell_optical_thickness();
    if (!(per_cell > lbl::max_cell_optical_thickness)) return;
    const auto needed = static_cast<long long>(std::ceil(double(res) * per_cell / lbl::max_cell_optical_thickness));
    std::fprintf(stderr,
                 "lbl-slab: warning: optical thickness per cell sigma_t h = %g > %g: the lattice does not resolve the "
                 "mean free path; use --res %lld or more\n",
                 per_cell, lbl::max_cell_optical_thickness, needed);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Reflectance and transmittance of a plane-parallel slab under collimated normal incidence."};
    double tau = 1.0, albedo = 0.9, g = 0.0;
    std::optional<long long> res;
    std::string model = "physical", lattice = "d3q27";
    bool json = false;
    std::string progress = "auto", solver = "step";
    app.add_option("--tau", tau, "optical thickness, > 0")->capture_default_str();
    app.add_option("--albedo", albedo, "single-scattering albedo, in [0, 1]")->capture_default_str();
    app.add_option("--g", g, "Henyey-Greenstein asymmetry, in (-1, 1)")->capture_default_str();
    app.add_option(
        "--res", res,
        "cells across the slab: one lattice, no extrapolation [extrapolated from max(32, 16 tau) and twice that]");
    app.add_option("--model", model, "physical (calibrated) or seed (per-step coefficients)")
        ->check(CLI::IsMember({"physical", "seed"}))
        ->capture_default_str();
    app.add_option("--lattice", lattice, "velocity set of the physical model: d3q27 or d3q19")
        ->check(CLI::IsMember({"d3q27", "d3q19"}))
        ->capture_default_str();
    app.add_option("--solver", solver,
                   "step (time stepping) or sweep (transport sweeps with a coarse balance: the same fixed point, "
                   "far fewer iterations in thick, nearly conservative slabs)")
        ->check(CLI::IsMember({"step", "sweep"}))
        ->capture_default_str();
    app.add_flag("--json", json, "print a JSON object with steps, seconds and the error estimate");
    app.add_option("--progress", progress, "progress bar on stderr: auto (when a terminal), on, off")
        ->check(CLI::IsMember({"auto", "on", "off"}))
        ->capture_default_str();
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-slab", [&] {
        lbl::require_in_range("--tau", tau, lbl::Range{0.0, lbl::infinity, lbl::Bound::open, lbl::Bound::open});
        lbl::require_in_range("--albedo", albedo, lbl::Range{0.0, 1.0});
        lbl::require_in_range("--g", g, lbl::Range{-1.0, 1.0, lbl::Bound::open, lbl::Bound::open});
        if (res) lbl::require_positive("--res", *res);
        lbl::scene::SlabProblem p{tau, albedo, g};
        p.model = model == "physical" ? lbl::scene::Model::physical : lbl::scene::Model::seed;
        p.lattice = lbl::scene::parse_lattice(lattice);
        if (res && p.model == lbl::scene::Model::physical) warn_if_coarse(p, *res);
        require_memory(p, res);
        lbl::scene::SlabSettings settings;
        settings.solver = lbl::scene::parse_solver(solver);
        settings.steady.progress = progress == "auto" ? -1 : progress == "on" ? 1 : 0;
        settings.sweep.progress = settings.steady.progress;
        // Time stepping grows with the square of the cells across; say so before a run that takes long.
        if (const double work = lbl::scene::slab_min_site_updates(p, res);
            settings.solver == lbl::scene::Solver::step && work > 1e7 && settings.steady.progress != 1)
            std::fprintf(stderr,
                         "lbl-slab: note: this slab takes at least %.2g site updates, more where it scatters much "
                         "(the time grows with the square of the cells across); --progress on shows each "
                         "lattice's progress and remaining time\n",
                         work);
        const lbl::scene::SlabSolution s = lbl::scene::solve_slab(p, res, settings);
        if (!s.converged) std::fprintf(stderr, "lbl-slab: warning: a lattice did not reach its steady state\n");
        if (json) {
            std::printf(
                "{\"R\": %.9g, \"T\": %.9g, \"T_direct\": %.9g, \"steps\": %lld, \"sweeps\": %lld, "
                "\"seconds\": %.6g, \"cells\": %lld, \"extrapolated\": %s, \"error\": ",
                s.R, s.T, s.T_direct, s.steps, s.sweeps, s.seconds, s.cells, s.extrapolated ? "true" : "false");
            if (std::isnan(s.error)) std::printf("null}\n");
            else std::printf("%.3g}\n", s.error);
        } else {
            std::printf("R=%.9g T=%.9g T_direct=%.9g\n", s.R, s.T, s.T_direct);
        }
        return 0;
    });
}
