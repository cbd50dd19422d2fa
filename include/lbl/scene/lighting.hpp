#pragma once
// Lighting a scene: the lattice iterated to steady state under the sun and
// sky inflow, and the sun's uncollided light, from which the renderer takes
// the exactly computed single scattering's place (render/renderer.hpp).
//
// The scene picks the kernel, leaving out what it does not need: its model
// (the seed's or the physical one); the isotropic O(q) update or the
// anisotropic product by its phase; the rest direction when nothing is
// absorbed (always, for the physical model: it removes absorbed light); the density buffer of a homogeneous
// medium; the collisions of empty blocks of a density field. Backends (CPU here, GL in
// backend/gl/lighting.hpp) provide a Stepper for a collision, a density and an
// inflow; the rest is shared.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "lbl/analysis/guard.hpp"
#include "lbl/analysis/stability.hpp"
#include "lbl/backend/cpu/stepper.hpp"
#include "lbl/collision/physical.hpp"
#include "lbl/collision/seed_anisotropic.hpp"
#include "lbl/collision/seed_isotropic.hpp"
#include "lbl/collision/uncollided.hpp"
#include "lbl/core/block_mask.hpp"
#include "lbl/core/lattice.hpp"
#include "lbl/descriptor/d3q19.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/steady_state.hpp"
#include "lbl/scene/sun.hpp"

namespace lbl::scene {

using LightingDescriptor = D3Q19;
inline constexpr int lighting_q = LightingDescriptor::q;

struct LightingSettings {
    SteadyStateSettings steady;
    bool uncollided = true;  ///< also solve for the sun's uncollided light
};

struct Illumination {
    Extents extents;
    std::vector<float> total;       ///< steady-state site density, sun and sky
    std::vector<float> uncollided;  ///< the sun's light that reached each site without a collision
    SteadyStateReport report;
    long long uncollided_steps = 0;
    double uncollided_seconds = 0.0;
    std::string kernel;             ///< the kernel the scene chose
    analysis::StabilityReport stability;  ///< von Neumann analysis of the kernel at the scene's largest density
    std::string warning;            ///< non-empty for stable but oscillating settings: the decay factor

    /// Light that has scattered at least once: total - uncollided (total if no uncollided field).
    [[nodiscard]] std::vector<float> scattered() const {
        std::vector<float> s = total;
        if (uncollided.size() == s.size())
            for (std::size_t i = 0; i < s.size(); ++i) s[i] -= uncollided[i];
        return s;
    }
    [[nodiscard]] double mlups() const {
        const double seconds = report.seconds + uncollided_seconds;
        return seconds > 0 ? double(extents.sites()) * double(report.steps + uncollided_steps) / seconds / 1e6 : 0.0;
    }
};

/// Whether the scene's kernel leaves the rest direction out: nothing is absorbed, or the physical
/// model, which never uses it.
inline bool leaves_rest_out(const Scene& scene) {
    return scene.medium.model == Model::physical || scene.medium.sigma_a == 0.0;
}

/// The physical model's coefficients for the scene: the medium's per unit length, the voxel size.
inline PhysicalCoefficients physical_coefficients(const Scene& scene) {
    return {scene.medium.sigma_s, scene.medium.sigma_a, scene.voxel_size};
}

/// Calls fn(collision, density) with the kernel the scene needs (see the top of this file); the
/// block mask is computed once here and lives through the call.
template <class Fn>
decltype(auto) with_scene_kernel(const Scene& scene, Fn&& fn) {
    using D = LightingDescriptor;
    const ScatteringCoefficients s = scene.medium.coefficients();
    auto with_density = [&](const auto& collision) -> decltype(auto) {
        if (!scene.density) return fn(collision, UniformDensity{});
        const SparseDensity<float> sparse(*scene.density);
        if (sparse.mask().empty_blocks() > 0) return fn(collision, sparse);
        return fn(collision, *scene.density);
    };
    if (scene.medium.model == Model::physical) {
        const PhysicalCoefficients c = physical_coefficients(scene);
        if (scene.medium.isotropic()) return with_density(collision::Physical<phase::Isotropic, D>(c));
        return with_density(collision::Physical<phase::HenyeyGreenstein, D>(c, phase::HenyeyGreenstein(scene.medium.g)));
    }
    auto with_absorption = [&]<class A>(A) -> decltype(auto) {
        if (scene.medium.isotropic()) return with_density(collision::SeedIsotropic<D, A>(s));
        const phase::HenyeyGreenstein hg(scene.medium.g);
        return with_density(collision::SeedAnisotropic<D, phase::HenyeyGreenstein, A>(s, hg));
    };
    if (leaves_rest_out(scene)) return with_absorption(collision::non_absorbing{});
    return with_absorption(collision::absorbing{});
}

/// What with_scene_kernel chose, e.g. "D3Q19 isotropic, density field, no absorption, empty blocks
/// skipped (61% of blocks)".
inline std::string kernel_name(const Scene& scene) {
    std::string k = std::string(LightingDescriptor::name);
    if (scene.medium.model == Model::physical) k += " physical";
    k += scene.medium.isotropic() ? " isotropic" : " Henyey-Greenstein";
    k += scene.density ? ", density field" : ", homogeneous";
    if (scene.medium.model == Model::seed && leaves_rest_out(scene)) k += ", no absorption";
    if (scene.density) {
        const BlockMask mask(*scene.density);
        if (mask.empty_blocks() > 0)
            k += ", empty blocks skipped (" + std::to_string(std::lround(100 * mask.empty_fraction())) + "% of blocks)";
    }
    return k;
}

/// Steps after which the uncollided field is exact: no lattice path is longer.
inline long long uncollided_steps(const Extents& e) {
    const long long n = std::max({e.nx, e.ny, e.nz});
    return n + n % 2;
}

/// Calls fn(collision) with the scene's collision for the sun's uncollided light: every interaction
/// removes it (the seed's per-step or the physical per-length extinction).
template <class Fn>
decltype(auto) with_uncollided_kernel(const Scene& scene, Fn&& fn) {
    if (scene.medium.model == Model::physical) {
        const PhysicalCoefficients c = physical_coefficients(scene);
        return fn(collision::Physical<phase::Isotropic, LightingDescriptor>({0.0, c.sigma_t(), c.voxel_size}));
    }
    return fn(collision::Uncollided<LightingDescriptor>(scene.medium.coefficients()));
}

/// The CPU backend: SoA, in-place streaming, SIMD, OpenMP over rows, the scene's pruned kernel.
struct CpuBackend {
    template <class C, class Density, class Run>
    decltype(auto) with_stepper(const Scene& scene, const C& collision, const Density& density,
                                const std::array<double, lighting_q>& inflow, Run&& run) const {
        Lattice<LightingDescriptor, layout::SoA, float, streaming::in_place> lattice(scene.extents, Boundaries::open());
        for (int i = 0; i < lighting_q; ++i) lattice.set_inflow(i, inflow[i]);
        cpu::Stepper<cpu::simd, decltype(lattice), C, Density> stepper(lattice, collision, density);
        return run(stepper);
    }
    [[nodiscard]] static std::string name() { return "cpu"; }
};

template <class Backend>
Illumination light_scene(const Scene& scene, const LightingSettings& settings, const Backend& backend) {
    scene.validate();
    settings.steady.validate();
    Illumination result;
    result.extents = scene.extents;
    result.kernel = kernel_name(scene);
    SteadyStateSettings steady = settings.steady;
    // Light needs about one crossing to reach the far side; no residual before that means much.
    steady.min_steps = std::max(steady.min_steps, std::min(steady.max_steps, uncollided_steps(scene.extents)));
    with_scene_kernel(scene, [&](const auto& collision, const auto& density) {
        using C = std::remove_cvref_t<decltype(collision)>;
        const auto inflow = sun_and_sky_inflow<LightingDescriptor>(scene.sun, scene.sky, sky_weights<C>);
        // Light enters only through the faces: the run-time guard refuses any faster growth of the total.
        steady.guard.inflow_per_step = analysis::inflow_per_step<LightingDescriptor>(scene.extents, Boundaries::open(), inflow);
        const std::string parameters = scene.medium.describe();
        result.stability = analysis::require_stable(collision, parameters, scene.max_density());
        result.warning = analysis::stability_warning(result.stability, parameters);
        if (scene.medium.model == Model::physical) {
            const std::string coarse = resolution_warning(physical_coefficients(scene));
            if (!coarse.empty()) result.warning += (result.warning.empty() ? "" : "; ") + coarse;
        }
        result.report = backend.with_stepper(scene, collision, density, inflow, [&](auto& stepper) {
            SteadyStateReport r = iterate_to_steady_state(stepper, steady, "lighting");
            stepper.fluence(result.total);
            return r;
        });
        if (!settings.uncollided) return 0;
        const auto sun_inflow = sun_and_sky_inflow<LightingDescriptor>(scene.sun, 0.0);
        const auto start = std::chrono::steady_clock::now();
        result.uncollided_steps = uncollided_steps(scene.extents);
        with_uncollided_kernel(scene, [&](const auto& uncollided) {
            return backend.with_stepper(scene, uncollided, density, sun_inflow, [&](auto& stepper) {
                stepper.advance(result.uncollided_steps);
                stepper.fluence(result.uncollided);
                return 0;
            });
        });
        result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return 0;
    });
    return result;
}

}  // namespace lbl::scene
