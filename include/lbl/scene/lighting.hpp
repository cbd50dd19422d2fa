#pragma once
// Lighting a scene: the lattice iterated to steady state under the sun and
// sky inflow, and the sun's uncollided light, from which the renderer takes
// the exactly computed single scattering's place (render/renderer.hpp).
//
// A sun along one of the lattice's directions enters as inflow and the lattice
// carries its beam exactly. A sun between directions would enter fanned out over
// up to three of them, and its first collisions would start from that fanned
// beam; so for the physical model the beam is marched to every site instead
// (sun_march.hpp, as for the renderer's single scattering) and its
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
// on the Device's backend; the rest is the same for all. The same lighting runs
// on one part of a lattice split over a Domain's parts (core/domain.hpp: MPI
// ranks), the steps' halos exchanged (domain_stepper.hpp), its sums and maxima
// taken over the parts, the sun marched over them.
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
#include "lbl/core/domain.hpp"
#include "lbl/core/extents.hpp"
#include "lbl/core/sampling.hpp"
#include "lbl/core/source.hpp"
#include "lbl/phase/discrete_ordinates.hpp"
#include "lbl/scene/domain_stepper.hpp"
#include "lbl/scene/kernel.hpp"
#include "lbl/scene/memory.hpp"
#include "lbl/scene/scene.hpp"
#include "lbl/scene/steady_state.hpp"
#include "lbl/scene/sun_march.hpp"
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

/// The sun's beam marched to every site of the lattice's medium: its fluence (E T) there, and its
/// first collisions as a Source over the lattice's directions.
struct MarchedSun {
    std::vector<float> fluence;
    Source source;
};

/// The sun marched to the sites of one part of `domain`, on its local lattice (halos filled):
/// `scene` is the part's (its extents Block::local(), its density there), `density` the density
/// two sites around the block (nullptr: homogeneous). At a site of transmittance T the beam's
/// fluence is E T, and its first collisions the Source over the lattice's directions (the file's
/// header).
inline MarchedSun march_sun(const Domain& domain, const Scene& scene, const DensityPart* density, const Medium& medium,
                            const LatticeInfo& lattice) {
    const std::vector<float> transmittance = on_local_lattice(
        domain, sun_transmittance(domain, density, medium, scene.sun, scene.voxel_size));
    const float* rho = scene.density ? scene.density->data() : nullptr;
    const VoxelCoefficients c = medium.per_voxel(scene.voxel_size);
    const double albedo = c.sigma_t > 0.0 ? c.sigma_s / c.sigma_t : 0.0;
    MarchedSun m;
    const std::size_t sites = transmittance.size();
    m.fluence.resize(sites);
    m.source.strength.resize(sites);
    for (std::size_t s = 0; s < sites; ++s) {
        const double fluence = scene.sun.intensity * double(transmittance[s]);
        const double tau = (rho ? double(rho[s]) : 1.0) * c.sigma_t;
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

/// The sun marched to every site of a scene in one process.
inline MarchedSun march_sun(const Scene& scene, const Medium& medium, const LatticeInfo& lattice) {
    const float* rho = scene.density ? scene.density->data() : nullptr;
    require_lattice_box(scene.extents, scene.voxel_size);
    require_unit_density(scene.extents, rho);
    const DensityPart whole{Region::whole(scene.extents), rho};
    return march_sun(OneProcess(scene.extents), scene, rho ? &whole : nullptr, medium, lattice);
}

namespace detail {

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

/// The scene of one part's local lattice (Block::local()): the whole scene's settings, its
/// extents the local lattice's and its density cut there from `density` (nullptr: homogeneous).
inline Scene part_scene(const Block& b, const Scene& whole, const DensityPart* density) {
    Scene local = whole;
    local.extents = b.local();
    local.density.reset();
    if (density) {
        const Region to = b.grown(1);
        const Extents e = to.extents();
        std::vector<float> values(e.sites());
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x)
                    values[e.site(x, y, z)] = float((*density)(x + to.begin[0], y + to.begin[1], z + to.begin[2]));
        local.density = DensityField<float>(e, std::move(values));
    }
    return local;
}

/// What the exchanges between a domain's parts cost a lighting (nothing in one process).
struct Communication {
    std::array<int, 3> dims{1, 1, 1};  ///< blocks along x, y, z
    double halo_bytes_per_step = 0.0;  ///< sent by this part, per step of the scattered light's lattice
    double seconds = 0.0;              ///< this part's, in exchanges and halo fills
};

/// Lights one part of a scene over `domain` with a kernel of `kernels` on `device`. `scene` is the
/// part's: its extents the block's local lattice (Block::local()), its density there; `density`
/// the density two sites around the block (Block::grown(2), for the sun's march), nullptr for a
/// homogeneous medium. The fields come on the local lattice, halos filled; the report is every
/// part's. In one process the part is the whole scene.
inline Illumination light_scene(const Domain& domain, const Scene& scene, const DensityPart* density,
                                const LightingSettings& settings, const KernelTable& kernels,
                                const Device& device = Device::cpu(), Communication* communication = nullptr) {
    const auto lighting_start = std::chrono::steady_clock::now();
    auto since = [](auto start) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    scene.validate();
    settings.steady.validate();
    const Block& block = domain.block();
    const Extents local = block.local(), whole = block.global;
    if (scene.extents.nx != local.nx || scene.extents.ny != local.ny || scene.extents.nz != local.nz)
        throw std::invalid_argument("a part's scene is of its block's local lattice");
    if (bool(density) != bool(scene.density))
        throw std::invalid_argument("a part's scene and the density around its block: both or neither");
    const bool sweeps = settings.solver == Solver::sweep;
    if (sweeps) {
        settings.sweep.validate();
        if (device.backend != BackendKind::cpu)
            throw std::invalid_argument("the sweep solver runs on the CPU backend; on " +
                                        std::string(token(device.backend)) + " the lighting steps in time");
        if (settings.storage != Storage::float32)
            throw std::invalid_argument("the sweep solver stores float; half storage is for time stepping");
        if (!domain.whole())
            throw std::invalid_argument(
                "over several parts (MPI ranks) the lighting steps in time (--solver step): "
                "the sweeps run in one process");
    }
    if (!domain.whole() && (settings.storage != Storage::float32 || device.backend != BackendKind::cpu))
        throw std::invalid_argument(
            "over several parts (MPI ranks) the lighting runs on the CPU backend with float "
            "populations");
    require_lighting_memory(scene, settings.parts(), device.backend);
    // The plan is the whole lattice's: its crossing time, its largest density.
    double largest = 1.0;
    if (density) {
        const Extents o = block.owned_extents();
        double owned = 0.0;
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    owned = std::max(owned, (*density)(x + block.begin[0], y + block.begin[1], z + block.begin[2]));
        largest = domain.largest(owned);
    }
    detail::LightingPlan plan = detail::plan_lighting(scene, settings, kernels, device, whole, largest);
    Illumination& result = plan.result;
    SteadyStateSettings& steady = plan.steady;
    const Medium& medium = result.lattice_medium.medium;
    const auto& kernel = plan.kernel;
    std::optional<MarchedSun> marched;
    if (plan.source) {
        const auto start = std::chrono::steady_clock::now();
        marched = march_sun(domain, scene, density, medium, result.directions);
        // The guard's inflow: the source's strength over the sites each part owns.
        double strength = 0.0;
        const Extents o = block.owned_extents();
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    strength += double(marched->source.strength[block.local_site(x + block.begin[0], y + block.begin[1],
                                                                                 z + block.begin[2])]);
        steady.guard.inflow_per_step += domain.sum(strength);
        result.uncollided_seconds = since(start);
    }
    // The renderer scatters the light by direction only for an anisotropic lattice phase.
    const bool by_direction = settings.directional && !medium.isotropic();
    Communication exchanged;
    exchanged.dims = block.dims;
    if (sweeps) {
        const auto sweeper = kernel->sweeper(plan.inflow, marched ? &marched->source : nullptr, settings.sweep.block);
        SweepSettings s = settings.sweep;
        if (s.progress < 0) s.progress = settings.steady.progress;
        result.report = solve_by_sweeps(*sweeper, s, "lighting");
        sweeper->fluence(result.total);
        if (by_direction) sweeper->directional_fluence(result.directional, {});
    } else {
        DomainStepper stepper(domain,
                              kernel->stepper(plan.inflow, marched ? &marched->source : nullptr, settings.storage),
                              result.directions);
        result.report = iterate_to_steady_state(stepper, steady, "lighting");
        stepper.fluence(result.total);
        if (by_direction) stepper.directional_fluence(result.directional, {});
        exchanged.halo_bytes_per_step = stepper.halo_bytes_per_step();
        exchanged.seconds += stepper.communication_seconds();
    }
    if (marched) {
        detail::add_marched_sun(result, *marched, plan.sun_inflow, plan.sun_directions);
    } else if (settings.uncollided) {
        // The sun along a lattice direction: its uncollided light carried through the lattice
        // until exact. Nothing scatters it: only the directions the sun enters on carry it.
        const auto start = std::chrono::steady_clock::now();
        const auto uncollided = kernels.make(choose_uncollided_kernel(scene, device.backend), scene,
                                             uncollided_medium(medium), device);
        if (!result.directional.empty()) result.uncollided_directions = plan.sun_directions;
        const bool by_sun_direction = !result.uncollided_directions.empty();
        if (sweeps) {
            // One sweep carries it through the lattice exactly.
            const auto sweeper = uncollided->sweeper(uncollided->inflow(scene.sun, 0.0), nullptr, 0);
            sweeper->iterate(nullptr);
            result.uncollided_steps = 1;
            sweeper->fluence(result.uncollided);
            if (by_sun_direction)
                sweeper->directional_fluence(result.uncollided_directional, result.uncollided_directions);
        } else {
            result.uncollided_steps = uncollided_steps(whole);
            DomainStepper stepper(domain, uncollided->stepper(uncollided->inflow(scene.sun, 0.0)),
                                  uncollided->lattice());
            stepper.advance(result.uncollided_steps);
            stepper.fluence(result.uncollided);
            if (by_sun_direction)
                stepper.directional_fluence(result.uncollided_directional, result.uncollided_directions);
            exchanged.seconds += stepper.communication_seconds();
        }
        result.uncollided_seconds = since(start);
    }
    if (communication) *communication = exchanged;
    result.seconds = since(lighting_start);
    return std::move(result);  // plan.result
}

/// Lights the scene in one process with a kernel of `kernels` on `device`.
inline Illumination light_scene(const Scene& scene, const LightingSettings& settings, const KernelTable& kernels,
                                const Device& device = Device::cpu()) {
    const float* rho = scene.density ? scene.density->data() : nullptr;
    const DensityPart whole{Region::whole(scene.extents), rho};
    return light_scene(OneProcess(scene.extents), scene, rho ? &whole : nullptr, settings, kernels, device);
}

}  // namespace lbl::scene
