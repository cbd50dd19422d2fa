// lbl-slab: reflectance and transmittance of a plane-parallel slab under
// collimated normal incidence, from the lattice's steady state
// (scene/slab.hpp; docs/theory.md, section 14; docs/validation.md).
//
// stdout, one line: R=<diffuse reflectance> T=<total transmittance> T_direct=<unscattered part>
// (--json: a JSON object with the same keys plus steps, seconds, cells, extrapolated and
// error). Exit status 2 on bad input.
//
// By default the result is the Richardson extrapolation of lattices of n and 2 n cells
// (n = max(32, 16 tau)), converged to about 1e-4; "error" estimates it. --res N runs
// that one lattice, whose error is first order in the cell optical thickness tau / N.
//
// --model physical (default): sigma_t = tau per unit thickness, true absorption, on
// D3Q27 (--lattice d3q19 for the smaller set). --model seed: the seed's per-step
// coefficients (scene::SlabProblem says what they mean).
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include <lbl/scene/slab.hpp>

#include "tool.hpp"

int main(int argc, char** argv) {
    CLI::App app{"Reflectance and transmittance of a plane-parallel slab under collimated normal incidence."};
    double tau = 1.0, albedo = 0.9, g = 0.0;
    std::optional<long long> res;
    std::string model = "physical", lattice = "d3q27";
    bool json = false;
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
    app.add_flag("--json", json, "print a JSON object with steps, seconds and the error estimate");
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-slab", [&] {
        lbl::require_in_range("--tau", tau, lbl::Range{0.0, lbl::infinity, lbl::Bound::open, lbl::Bound::open});
        lbl::require_in_range("--albedo", albedo, lbl::Range{0.0, 1.0});
        lbl::require_in_range("--g", g, lbl::Range{-1.0, 1.0, lbl::Bound::open, lbl::Bound::open});
        if (res) lbl::require_positive("--res", *res);
        lbl::scene::SlabProblem p{tau, albedo, g};
        p.model = model == "physical" ? lbl::scene::Model::physical : lbl::scene::Model::seed;
        p.lattice = lbl::scene::parse_lattice(lattice);
        if (res && p.model == lbl::scene::Model::physical)
            if (const auto w = lbl::resolution_warning(lbl::scene::slab_coefficients(p, *res)); !w.empty())
                std::fprintf(stderr, "lbl-slab: warning: %s\n", w.c_str());
        const lbl::scene::SlabSolution s = lbl::scene::solve_slab(p, res);
        if (!s.converged) std::fprintf(stderr, "lbl-slab: warning: a lattice did not reach its steady state\n");
        if (json) {
            std::printf(
                "{\"R\": %.9g, \"T\": %.9g, \"T_direct\": %.9g, \"steps\": %lld, \"seconds\": %.6g, "
                "\"cells\": %lld, \"extrapolated\": %s, \"error\": ",
                s.R, s.T, s.T_direct, s.steps, s.seconds, s.cells, s.extrapolated ? "true" : "false");
            if (std::isnan(s.error)) std::printf("null}\n");
            else std::printf("%.3g}\n", s.error);
        } else {
            std::printf("R=%.9g T=%.9g T_direct=%.9g\n", s.R, s.T, s.T_direct);
        }
        return 0;
    });
}
