// lbl-slab: reflectance and transmittance of a plane-parallel slab under
// collimated normal incidence, from the lattice's steady state
// (scene/slab.hpp; docs/theory.md, section 14).
//
// stdout, one line: R=<diffuse reflectance> T=<total transmittance> T_direct=<unscattered part>
// (--json: a JSON object with the same keys plus steps and seconds). Exit
// status 2 on bad input.
//
// --model physical (default): sigma_t = tau per unit thickness, h = 1/N, true
// absorption. T_direct is the same slab with sigma_s = 0 (exp(-tau)).
// --model seed: the seed's per-step coefficients sigma_s = albedo tau/N,
// sigma_a = (1 - albedo) tau/N. The seed parks absorbed light in the rest
// direction and re-emits it, so nothing is removed: its R and T are the
// outflows through the lit and far faces and sum to 1 at any albedo; its
// T_direct is (1 - tau/N)^N.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include <lbl/collision/physical.hpp>
#include <lbl/collision/seed_anisotropic.hpp>
#include <lbl/collision/seed_isotropic.hpp>
#include <lbl/collision/uncollided.hpp>
#include <lbl/scene/slab.hpp>

#include "tool.hpp"

namespace {

/// Cells per unit optical thickness by default: the first-order error in the cell optical
/// thickness is below 1e-3 there (docs/theory.md, section 14).
constexpr double cells_per_optical_depth = 100.0;

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Reflectance and transmittance of a plane-parallel slab under collimated normal incidence."};
    double tau = 1.0, albedo = 0.9, g = 0.0;
    std::optional<long long> res;
    std::string model = "physical";
    bool json = false;
    app.add_option("--tau", tau, "optical thickness, > 0")->capture_default_str();
    app.add_option("--albedo", albedo, "single-scattering albedo, in [0, 1]")->capture_default_str();
    app.add_option("--g", g, "Henyey-Greenstein asymmetry, in (-1, 1)")->capture_default_str();
    app.add_option("--res", res, "cells across the slab [max(16, 100 tau)]");
    app.add_option("--model", model, "physical (calibrated) or seed (per-step coefficients)")
        ->check(CLI::IsMember({"physical", "seed"}))
        ->capture_default_str();
    app.add_flag("--json", json, "print a JSON object with steps and seconds");
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-slab", [&] {
        lbl::require_in_range("--tau", tau, lbl::Range{0.0, lbl::infinity, lbl::Bound::open, lbl::Bound::open});
        lbl::require_in_range("--albedo", albedo, lbl::Range{0.0, 1.0});
        lbl::require_in_range("--g", g, lbl::Range{-1.0, 1.0, lbl::Bound::open, lbl::Bound::open});
        const long long n = res.value_or(std::max(16LL, static_cast<long long>(std::ceil(cells_per_optical_depth * tau))));
        lbl::require_positive("--res", n);
        lbl::scene::SteadyStateSettings settings;
        settings.tolerance = 1e-10;
        settings.max_steps = 100000000;
        settings.check_interval = 100;
        const auto start = std::chrono::steady_clock::now();
        lbl::scene::SlabResult full, direct;
        if (model == "physical") {
            const lbl::PhysicalCoefficients c{albedo * tau, (1.0 - albedo) * tau, 1.0 / double(n)};
            if (const auto w = lbl::resolution_warning(c); !w.empty())
                std::fprintf(stderr, "lbl-slab: warning: %s\n", w.c_str());
            if (g == 0.0) full = lbl::scene::slab_steady_state(lbl::collision::Physical<>(c), n, settings);
            else
                full = lbl::scene::slab_steady_state(
                    lbl::collision::Physical<lbl::phase::HenyeyGreenstein>(c, lbl::phase::HenyeyGreenstein(g)), n,
                    settings);
            direct = lbl::scene::slab_steady_state(lbl::collision::Physical<>({0.0, tau, c.voxel_size}), n, settings);
        } else {
            const lbl::ScatteringCoefficients s{albedo * tau / double(n), (1.0 - albedo) * tau / double(n)};
            if (g == 0.0) full = lbl::scene::slab_steady_state(lbl::collision::SeedIsotropic<lbl::D3Q19>(s), n, settings);
            else
                full = lbl::scene::slab_steady_state(
                    lbl::collision::SeedAnisotropic<lbl::D3Q19>(s, lbl::phase::HenyeyGreenstein(g)), n, settings);
            direct = lbl::scene::slab_steady_state(lbl::collision::Uncollided<lbl::D3Q19>(s), n, settings);
        }
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (!full.report.converged)
            std::fprintf(stderr, "lbl-slab: warning: not converged after %lld steps (residual %.3g)\n",
                         full.report.steps, full.report.residual);
        if (json)
            std::printf("{\"R\": %.9g, \"T\": %.9g, \"T_direct\": %.9g, \"steps\": %lld, \"seconds\": %.6g}\n",
                        full.reflectance, full.transmittance, direct.transmittance, full.report.steps, seconds);
        else
            std::printf("R=%.9g T=%.9g T_direct=%.9g\n", full.reflectance, full.transmittance, direct.transmittance);
        return 0;
    });
}
