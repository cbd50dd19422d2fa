#pragma once
// Lighting a scene: the lattice iterated to steady state under the sun and
// sky inflow, and the sun's uncollided light, from which the renderer takes
// the exactly computed single scattering's place (render/renderer.hpp).
//
// A sun along one of the lattice's directions enters as inflow and the lattice
// carries its beam exactly. A sun between directions would enter fanned out over
// up to three of them, and its first collisions would start from that fanned
// beam; so for the physical model the beam is marched to every site instead
// (render::sun_transmittance_grid, as the renderer's single scattering) and its
// first collisions are a source in the lattice (core/source.hpp): at a site of
// optical thickness tau = rho sigma_t h the beam of fluence E T (T at the site's
// centre) loses E T 2 sinh(tau / 2) across it (exact for a layer of that
// thickness), of which the share sigma_s / sigma_t scatters, over the lattice's
// directions as its phase matrix would scatter a population moving along the
// sun (phase::discrete_shares). The lattice then carries only scattered light.
//
// The scene's kernel comes from a KernelTable by the key choose_kernel() gives
// (scene/kernel.hpp): its model, lattice, the isotropic O(q) update or the
// anisotropic product by its phase, the rest direction only where the seed's
// model absorbs, the empty blocks of its density only streamed. The steps run
// on the Device's backend; the rest is the same for all.
#include <algorithm>
#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <cmath>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lbl/analysis/guard.hpp"
#include "lbl/analysis/stability.hpp"
#include "lbl/collision/physical_coefficients.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/source.hpp"
#include "lbl/phase/discrete_ordinates.hpp"
#include "lbl/render/renderer.hpp"
#include "lbl/scene/kernel.hpp"
#include "lbl/scene/memory.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/steady_state.hpp"
#include "lbl/scene/sweep_solver.hpp"
#include "lbl/scene/truncation.hpp"

namespace lbl::scene {

struct LightingSettings {
    SteadyStateSettings steady;  ///< time stepping's
    SweepSettings sweep;         ///< the sweeps'
    Solver solver = Solver::step;
    bool uncollided = true;   ///< also solve for the sun's uncollided light
    bool directional = true;  ///< keep the light by direction, for the renderer's directional in-scattering
    /// What the scattered light's populations are stored in (the uncollided light's: float, for its
    /// exponential decay).
    Storage storage = Storage::float32;

    [[nodiscard]] LightingParts parts() const {
        const bool sweeps = solver == Solver::sweep;
        // By the medium the cells are 8 or 4 sites: counted as 4.
        const int cells = !sweeps ? 0 : sweep.block == SweepSettings::by_medium ? 4 : sweep.block;
        return {uncollided, directional, storage, sweeps, cells};
    }
};

/// The faster solver a lighting can run: sweeps where they run (the CPU backend, float storage),
/// time stepping elsewhere. Sweeps won on every scene measured (docs/solvers.md); they hold about
/// 1.5 times stepping's memory, which a caller short of it may weigh (lighting_memory).
inline Solver fastest_solver(BackendKind backend, Storage storage) {
    return backend == BackendKind::cpu && storage == Storage::float32 ? Solver::sweep : Solver::step;
}

struct Illumination {
    Extents extents;
    std::vector<float> total;       ///< steady-state site density, sun and sky
    std::vector<float> uncollided;  ///< the sun's light that reached each site without a collision
    SteadyStateReport report;
    long long uncollided_steps = 0;
    double uncollided_seconds = 0.0;
    double seconds = 0.0;  ///< all of light_scene: setup, steady state, uncollided light, the fields handed out
    std::string kernel;                   ///< the kernel the scene chose
    analysis::StabilityReport stability;  ///< von Neumann analysis of the kernel at the scene's largest density
    std::string warning;                  ///< non-empty for stable but oscillating settings: the decay factor
    LatticeMedium lattice_medium;         ///< what the lattice ran (truncation.hpp) and the share f moved into the beam
    LatticeInfo directions;               ///< the lattice's directions and their weights
    /// The fluence by direction, site-major (q per site, summing to total), with LightingSettings::directional.
    Buffer<float> directional;
    /// The uncollided light's, for the directions that carry any (the sun's: up to three), site-major.
    std::vector<int> uncollided_directions;
    Buffer<float> uncollided_directional;

    /// Light that has scattered at least once: total - uncollided (total if no uncollided field).
    [[nodiscard]] std::vector<float> scattered() const {
        std::vector<float> s = total;
        if (uncollided.size() == s.size())
            for (std::size_t i = 0; i < s.size(); ++i) s[i] -= uncollided[i];
        return s;
    }
    /// The scattered light by direction: directional - uncollided_directional (directional if none).
    [[nodiscard]] Buffer<float> scattered_directional() const {
        Buffer<float> s = directional;
        const std::size_t q = directions.velocities.size(), n = uncollided_directions.size();
        if (n == 0 || s.size() != q * extents.sites() || uncollided_directional.size() != n * extents.sites()) return s;
        for (std::size_t site = 0; site < extents.sites(); ++site)
            for (std::size_t k = 0; k < n; ++k)
                s[site * q + std::size_t(uncollided_directions[k])] -= uncollided_directional[site * n + k];
        return s;
    }
    /// The scattered light's net flux per site, sum_i a_i n_i (a_i the scattered light by
    /// direction, n_i = c_i / |c_i|): with the light density E it is the first-order angular field
    /// a renderer elsewhere scatters towards w as (E + 3 g F.w) / (4 pi), g the lattice's phase
    /// asymmetry. Empty without the light by direction.
    [[nodiscard]] std::array<std::vector<float>, 3> scattered_flux() const {
        std::array<std::vector<float>, 3> flux;
        const std::size_t q = directions.velocities.size(), sites = extents.sites();
        if (directional.size() != q * sites || q == 0) return flux;
        const Buffer<float> a = scattered_directional();
        std::vector<std::array<double, 3>> n(q, {0.0, 0.0, 0.0});
        for (std::size_t i = 0; i < q; ++i) {
            const auto& c = directions.velocities[i];
            const double norm = directions.speed(i);
            if (norm > 0)
                for (int k = 0; k < 3; ++k) n[i][std::size_t(k)] = c[std::size_t(k)] / norm;
        }
        for (auto& f : flux) f.assign(sites, 0.0f);
        for (std::size_t s = 0; s < sites; ++s)
            for (std::size_t k = 0; k < 3; ++k) {
                double v = 0;
                for (std::size_t i = 0; i < q; ++i) v += n[i][k] * a[s * q + i];
                flux[k][s] = static_cast<float>(v);
            }
        return flux;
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

/// Whether the physical model's lattice takes the sun as a first-collision source (the file's
/// header): the sun shines and enters on more than one of the lattice's directions.
inline bool sun_as_source(const Scene& scene, const std::vector<double>& sun_inflow) {
    if (scene.medium.model != Model::physical || !(scene.sun.intensity > 0.0)) return false;
    return std::count_if(sun_inflow.begin(), sun_inflow.end(), [](double f) { return f != 0.0; }) > 1;
}

namespace detail {

/// The sun's beam marched to every site of the lattice's medium: its fluence (E T) there, and its
/// first collisions as a Source over the lattice's directions.
struct MarchedSun {
    std::vector<float> fluence;
    Source source;
};

/// The sun's fluence E T at sites of transmittance T and density `density` (nullptr: 1), and
/// its first collisions there as a Source over the lattice's directions.
inline MarchedSun sun_first_collisions(const Scene& scene, const Medium& medium, const LatticeInfo& lattice,
                                       std::span<const float> transmittance, const float* density) {
    const VoxelCoefficients c = medium.per_voxel(scene.voxel_size);
    const double albedo = c.sigma_t > 0.0 ? c.sigma_s / c.sigma_t : 0.0;
    MarchedSun m;
    const std::size_t sites = transmittance.size();
    m.fluence.resize(sites);
    m.source.strength.resize(sites);
    for (std::size_t s = 0; s < sites; ++s) {
        const double fluence = scene.sun.intensity * double(transmittance[s]);
        const double tau = (density ? double(density[s]) : 1.0) * c.sigma_t;
        m.fluence[s] = static_cast<float>(fluence);
        m.source.strength[s] = static_cast<float>(albedo * fluence * 2.0 * std::sinh(0.5 * tau));
    }
    const auto u = scene.sun.unit_direction();
    std::vector<double> mu(lattice.velocities.size(), 0.0);
    for (std::size_t i = 0; i < mu.size(); ++i) {
        const auto& v = lattice.velocities[i];
        const double n = lattice.speed(i);
        if (n > 0) mu[i] = std::clamp((v[0] * u[0] + v[1] * u[1] + v[2] * u[2]) / n, -1.0, 1.0);
    }
    m.source.share = phase::discrete_shares(lattice.weights, mu, medium.g);  // the lattice's medium: HG (g 0 isotropic)
    return m;
}

inline MarchedSun march_sun(const Scene& scene, const Medium& medium, const LatticeInfo& lattice) {
    render::Volume volume;
    volume.extents = scene.extents;
    volume.voxel_size = scene.voxel_size;
    volume.density = scene.density ? scene.density->data() : nullptr;
    const std::vector<float> transmittance = render::sun_transmittance_grid(volume, medium, scene.sun);
    return sun_first_collisions(scene, medium, lattice, transmittance, volume.density);
}

/// The marched beam as the uncollided light; by direction it is given the directions the sun's
/// inflow would have used, by their share of its fluence (what lattice-only rendering scatters,
/// as it would scatter the inflow's beam).
inline void add_marched_sun(Illumination& result, MarchedSun& marched, const std::vector<double>& sun_inflow,
                            const std::vector<int>& sun_directions) {
    result.uncollided = std::move(marched.fluence);
    for (std::size_t s = 0; s < result.total.size(); ++s) result.total[s] += result.uncollided[s];
    if (result.directional.empty()) return;
    const std::size_t q = result.directions.velocities.size(), sites = result.extents.sites();
    result.uncollided_directions = sun_directions;
    std::vector<double> share;
    double sum = 0.0;
    for (const int i : sun_directions) {
        share.push_back(sun_inflow[std::size_t(i)] * result.directions.speed(std::size_t(i)));
        sum += share.back();
    }
    const std::size_t n = share.size();
    result.uncollided_directional.resize(n * sites);
    for (std::size_t s = 0; s < sites; ++s)
        for (std::size_t k = 0; k < n; ++k) {
            const float a = static_cast<float>(double(result.uncollided[s]) * share[k] / sum);
            result.uncollided_directional[s * n + k] = a;
            result.directional[s * q + std::size_t(result.uncollided_directions[k])] += a;
        }
}

}  // namespace detail

namespace detail {

/// What a lighting settles before it iterates: the kernel, the inflows, whether the sun is a
/// source, the steady state's settings and guard, the stability verdict.
struct LightingPlan {
    Illumination result;
    SteadyStateSettings steady;
    std::unique_ptr<SceneKernel> kernel;
    std::vector<double> sun_inflow, inflow;  ///< the sun's alone, and what enters the lattice
    std::vector<int> sun_directions;         ///< those the sun enters on: the uncollided light's, by direction
    bool source = false;                     ///< the sun marched, a first-collision source
};

/// The plan of a lighting of `scene` (its kernel is made for it) in a lattice of `whole`
/// extents of largest density `max_density` (the scene's own, or the whole of which it is a part).
inline LightingPlan plan_lighting(const Scene& scene, const LightingSettings& settings, const KernelTable& kernels,
                                  const Device& device, const Extents& whole, double max_density) {
    LightingPlan plan;
    Illumination& result = plan.result;
    result.extents = scene.extents;
    plan.steady = settings.steady;
    // Light needs about one crossing to reach the far side; no residual before that means much.
    plan.steady.min_steps = std::max(plan.steady.min_steps, std::min(plan.steady.max_steps, uncollided_steps(whole)));
    result.lattice_medium = lattice_medium(scene);
    const Medium& medium = result.lattice_medium.medium;
    plan.kernel = kernels.make(choose_kernel(scene, device.backend), scene, medium, device);
    result.kernel = plan.kernel->name();
    result.directions = plan.kernel->lattice();
    plan.sun_inflow = plan.kernel->inflow(scene.sun, 0.0);
    for (std::size_t i = 0; i < plan.sun_inflow.size(); ++i)
        if (plan.sun_inflow[i] != 0.0) plan.sun_directions.push_back(int(i));
    plan.source = sun_as_source(scene, plan.sun_inflow);
    plan.inflow = plan.kernel->inflow(Sun{scene.sun.direction, plan.source ? 0.0 : scene.sun.intensity}, scene.sky);
    // Light enters only through the faces and the source (its strength added by the caller): the
    // run-time guard refuses any faster growth of the total.
    plan.steady.guard.inflow_per_step = kernel_inflow_per_step(*plan.kernel, whole, plan.inflow);
    const std::string parameters = medium.describe();
    result.stability = analysis::require_stable(kernels.stability(*plan.kernel, max_density), parameters);
    result.warning = analysis::stability_warning(result.stability, parameters);
    if (scene.medium.model == Model::physical) {
        const std::string coarse = resolution_warning(medium.per_length(scene.voxel_size));
        if (!coarse.empty()) result.warning += (result.warning.empty() ? "" : "; ") + coarse;
    }
    return plan;
}

}  // namespace detail

/// Lights the scene with a kernel of `kernels` on `device`.
inline Illumination light_scene(const Scene& scene, const LightingSettings& settings, const KernelTable& kernels,
                                const Device& device = Device::cpu()) {
    const auto lighting_start = std::chrono::steady_clock::now();
    auto since_start = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - lighting_start).count();
    };
    scene.validate();
    settings.steady.validate();
    const bool sweeps = settings.solver == Solver::sweep;
    if (sweeps) {
        settings.sweep.validate();
        if (device.backend != BackendKind::cpu)
            throw std::invalid_argument("the sweep solver runs on the CPU backend; on " +
                                        std::string(token(device.backend)) + " the lighting steps in time");
        if (settings.storage != Storage::float32)
            throw std::invalid_argument("the sweep solver stores float; half storage is for time stepping");
    }
    require_lighting_memory(scene, settings.parts(), device.backend);
    detail::LightingPlan plan = detail::plan_lighting(scene, settings, kernels, device, scene.extents, scene.max_density());
    Illumination& result = plan.result;
    SteadyStateSettings& steady = plan.steady;
    const Medium& medium = result.lattice_medium.medium;
    const auto& kernel = plan.kernel;
    const std::vector<double>& sun_inflow = plan.sun_inflow;
    const std::vector<double>& inflow = plan.inflow;
    const std::vector<int>& sun_directions = plan.sun_directions;
    std::optional<detail::MarchedSun> marched;
    if (plan.source) {
        const auto start = std::chrono::steady_clock::now();
        marched = detail::march_sun(scene, medium, result.directions);
        for (float s : marched->source.strength) steady.guard.inflow_per_step += double(s);
        result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    // The renderer scatters the light by direction only for an anisotropic lattice phase.
    const bool by_direction = settings.directional && !medium.isotropic();
    if (sweeps) {
        const auto sweeper = kernel->sweeper(inflow, marched ? &marched->source : nullptr, settings.sweep.block);
        SweepSettings s = settings.sweep;
        if (s.progress < 0) s.progress = settings.steady.progress;
        result.report = solve_by_sweeps(*sweeper, s, "lighting");
        sweeper->fluence(result.total);
        if (by_direction) sweeper->directional_fluence(result.directional, {});
    } else {
        const auto stepper = kernel->stepper(inflow, marched ? &marched->source : nullptr, settings.storage);
        result.report = iterate_to_steady_state(*stepper, steady, "lighting");
        stepper->fluence(result.total);
        if (by_direction) stepper->directional_fluence(result.directional, {});
    }
    if (marched) {
        detail::add_marched_sun(result, *marched, sun_inflow, sun_directions);
        result.seconds = since_start();
        return std::move(result);  // plan.result
    }
    if (!settings.uncollided) {
        result.seconds = since_start();
        return std::move(result);  // plan.result
    }

    const auto start = std::chrono::steady_clock::now();
    const auto uncollided = kernels.make(choose_uncollided_kernel(scene, device.backend), scene,
                                         uncollided_medium(medium), device);
    // Nothing scatters the uncollided light: only the directions the sun enters on carry it.
    if (!result.directional.empty()) result.uncollided_directions = sun_directions;
    const bool by_sun_direction = !result.uncollided_directions.empty();
    if (sweeps) {
        // One sweep carries it through the lattice exactly.
        const auto sweeper = uncollided->sweeper(uncollided->inflow(scene.sun, 0.0), nullptr, 0);
        sweeper->iterate(nullptr);
        result.uncollided_steps = 1;
        sweeper->fluence(result.uncollided);
        if (by_sun_direction) sweeper->directional_fluence(result.uncollided_directional, result.uncollided_directions);
    } else {
        result.uncollided_steps = uncollided_steps(scene.extents);
        const auto stepper = uncollided->stepper(uncollided->inflow(scene.sun, 0.0));
        stepper->advance(result.uncollided_steps);
        stepper->fluence(result.uncollided);
        if (by_sun_direction) stepper->directional_fluence(result.uncollided_directional, result.uncollided_directions);
    }
    result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.seconds = since_start();
    return std::move(result);  // plan.result
}

}  // namespace lbl::scene
