#pragma once
// Lighting a scene: the lattice iterated to steady state under the sun and
// sky inflow, and the sun's uncollided light, from which the renderer takes
// the exactly computed single scattering's place (render/renderer.hpp).
//
// The scene's kernel comes from a KernelTable by the key choose_kernel() gives
// (scene/kernel.hpp): its model, lattice, the isotropic O(q) update or the
// anisotropic product by its phase, the rest direction only where the seed's
// model absorbs, the empty blocks of its density only streamed. The steps run
// on the Device's backend; the rest is the same for all.
#include <algorithm>
#include <array>
#include <chrono>
#include <span>
#include <string>
#include <vector>

#include "lbl/analysis/guard.hpp"
#include "lbl/analysis/stability.hpp"
#include "lbl/collision/physical_coefficients.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/scene/kernel.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/steady_state.hpp"

namespace lbl::scene {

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
    std::string kernel;                   ///< the kernel the scene chose
    analysis::StabilityReport stability;  ///< von Neumann analysis of the kernel at the scene's largest density
    std::string warning;                  ///< non-empty for stable but oscillating settings: the decay factor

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

/// Steps after which the uncollided field is exact: no lattice path is longer.
inline long long uncollided_steps(const Extents& e) {
    const long long n = std::max({e.nx, e.ny, e.nz});
    return n + n % 2;
}

/// Photons entering a kernel's open lattice per step with `inflow` (what the run-time guard allows).
inline double kernel_inflow_per_step(const SceneKernel& kernel, const Extents& e, const std::vector<double>& inflow) {
    const LatticeInfo info = kernel.lattice();
    return analysis::inflow_per_step(e, Boundaries::open(), std::span<const std::array<int, 3>>(info.velocities),
                                     inflow);
}

/// Lights the scene with a kernel of `kernels` on `device`.
inline Illumination light_scene(const Scene& scene, const LightingSettings& settings, const KernelTable& kernels,
                                const Device& device = Device::cpu()) {
    scene.validate();
    settings.steady.validate();
    Illumination result;
    result.extents = scene.extents;
    SteadyStateSettings steady = settings.steady;
    // Light needs about one crossing to reach the far side; no residual before that means much.
    steady.min_steps = std::max(steady.min_steps, std::min(steady.max_steps, uncollided_steps(scene.extents)));

    const auto kernel = kernels.make(choose_kernel(scene, device.backend), scene, scene.medium, device);
    result.kernel = kernel->name();
    const std::vector<double> inflow = kernel->inflow(scene.sun, scene.sky);
    // Light enters only through the faces: the run-time guard refuses any faster growth of the total.
    steady.guard.inflow_per_step = kernel_inflow_per_step(*kernel, scene.extents, inflow);
    const std::string parameters = scene.medium.describe();
    result.stability = analysis::require_stable(kernels.stability(*kernel, scene.max_density()), parameters);
    result.warning = analysis::stability_warning(result.stability, parameters);
    if (scene.medium.model == Model::physical) {
        const std::string coarse = resolution_warning(scene.medium.per_length(scene.voxel_size));
        if (!coarse.empty()) result.warning += (result.warning.empty() ? "" : "; ") + coarse;
    }
    {
        const auto stepper = kernel->stepper(inflow);
        result.report = iterate_to_steady_state(*stepper, steady, "lighting");
        stepper->fluence(result.total);
    }
    if (!settings.uncollided) return result;

    const auto start = std::chrono::steady_clock::now();
    const auto uncollided = kernels.make(choose_uncollided_kernel(scene, device.backend), scene,
                                         uncollided_medium(scene.medium), device);
    result.uncollided_steps = uncollided_steps(scene.extents);
    const auto stepper = uncollided->stepper(uncollided->inflow(scene.sun, 0.0));
    stepper->advance(result.uncollided_steps);
    stepper->fluence(result.uncollided);
    result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
}

}  // namespace lbl::scene
