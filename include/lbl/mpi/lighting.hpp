#pragma once
// A scene lit over MPI ranks: scene::light_scene's lighting, each rank holding
// its block of the lattice (decomposition.hpp) and the density two sites
// around it.
//
// The plan is one rank's (scene::detail::plan_lighting, with the whole
// lattice's extents and largest density); the sun is marched over the ranks
// (sun_march.hpp); the lattice is stepped to steady state over them
// (distributed_lattice.hpp), with the residual and the run-time guard summed
// over the ranks. Each rank's fields come on its local lattice, halos filled, as
// the renderer's part reads them (render.hpp). Time stepping only: the sweeps
// run along whole rows and planes of the lattice in order, so over ranks they
// would be a pipeline of one block at a time per direction; that is not built.
// The physical model only: the seed's runs on one rank.
#include <mpi.h>

#include <chrono>
#include <cstddef>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/block_mask.hpp"
#include "lbl/core/lattice.hpp"
#include "lbl/core/source.hpp"
#include "lbl/layout/soa.hpp"
#include "lbl/mpi/distributed_lattice.hpp"
#include "lbl/mpi/sun_march.hpp"
#include "lbl/scene/compiled_kernel.hpp"
#include "lbl/scene/lighting.hpp"

namespace lbl::mpi {

/// What the ranks' exchanges cost in a lighting.
struct Communication {
    std::array<int, 3> dims{1, 1, 1};  ///< blocks along x, y, z
    double halo_bytes_per_step = 0.0;  ///< sent by this rank, per step of the scattered light's lattice
    double seconds = 0.0;              ///< this rank's, in exchanges and halo fills
};

/// The density over a region, in its site order, cut from a part that holds it.
inline DensityField<float> cut(const DensityPart& from, const Region& to) {
    const Extents e = to.extents();
    std::vector<float> values(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x)
                values[e.site(x, y, z)] = float(from(x + to.begin[0], y + to.begin[1], z + to.begin[2]));
    return DensityField<float>(e, std::move(values));
}

/// One rank's owned values of a field on its local lattice, into a field on it with halos filled.
inline std::vector<float> on_local_lattice(const CartesianGrid& grid, const std::vector<float>& owned) {
    const Block& b = grid.block();
    const Extents l = b.local(), o = b.owned_extents();
    std::vector<float> field(l.sites(), 0.0f);
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y)
            for (long long x = 0; x < o.nx; ++x)
                field[l.site(x + b.begin[0] - b.origin(0), y + b.begin[1] - b.origin(1), z + b.begin[2] - b.origin(2))] =
                    owned[o.site(x, y, z)];
    FaceBuffers<float> buffers;
    exchange_halo(grid, l, std::span<float>(field), 1, buffers);
    return field;
}

namespace detail {

/// Calls f with the collision of a kernel key, for the keys stepped over ranks (the physical model's).
template <class F>
void with_collision(const scene::KernelKey& key, const scene::Scene& scene, const scene::Medium& medium, F&& f) {
    using scene::BackendKind, scene::CollisionKind, scene::DensityKind, scene::LatticeKind, scene::RestKind;
    constexpr scene::KernelKey iso19{BackendKind::cpu, LatticeKind::d3q19, CollisionKind::physical_isotropic,
                                     RestKind::norest, DensityKind::masked};
    constexpr scene::KernelKey hg19{BackendKind::cpu, LatticeKind::d3q19, CollisionKind::physical_henyey_greenstein,
                                    RestKind::norest, DensityKind::masked};
    constexpr scene::KernelKey iso27{BackendKind::cpu, LatticeKind::d3q27, CollisionKind::physical_isotropic,
                                     RestKind::norest, DensityKind::masked};
    constexpr scene::KernelKey hg27{BackendKind::cpu, LatticeKind::d3q27, CollisionKind::physical_henyey_greenstein,
                                    RestKind::norest, DensityKind::masked};
    if (key == iso19) return f(scene::make_collision<iso19>(scene, medium));
    if (key == hg19) return f(scene::make_collision<hg19>(scene, medium));
    if (key == iso27) return f(scene::make_collision<iso27>(scene, medium));
    if (key == hg27) return f(scene::make_collision<hg27>(scene, medium));
    throw std::invalid_argument("over MPI ranks lbl lights the physical model on the CPU; " +
                                scene::kernel_name(key) + " runs on one rank");
}

/// A lattice of collision C stepped over the ranks: to steady state, or `fixed_steps` steps.
struct SteppedLight {
    scene::SteadyStateReport report;
    std::vector<float> fluence;
    Buffer<float> directional;
    double halo_bytes_per_step = 0.0, seconds = 0.0;
};

template <class C>
SteppedLight step_over_ranks(const CartesianGrid& grid, const C& collision, const DensityField<float>& density,
                             std::span<const double> inflow, const Source* source,
                             const scene::SteadyStateSettings* steady, long long fixed_steps, bool by_direction,
                             std::span<const int> directions) {
    using D = typename C::descriptor;
    using Lat = Lattice<D, layout::SoA, float, streaming::two_buffer>;
    const Block& b = grid.block();
    DistributedLattice<Lat> lattice(grid.comm(), b.global, b.boundaries, b.dims);
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[std::size_t(i)]);
    const SparseDensity<float> sparse(density);
    const SourcedDensity<SparseDensity<float>> sourced(sparse, source, D::q);
    Stepper<Lat, C, SourcedDensity<SparseDensity<float>>> stepper(lattice, collision, sourced);
    SteppedLight out;
    if (steady) {
        out.report = scene::iterate_to_steady_state(stepper, *steady, "lighting");
    } else {
        const auto start = std::chrono::steady_clock::now();
        stepper.advance(fixed_steps);
        out.report.steps = fixed_steps;
        out.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    lattice.lattice().site_densities(out.fluence, fluence_weights<C>);
    lattice.exchange_field(out.fluence, 1);
    if (by_direction) {
        lattice.lattice().site_directions(out.directional, fluence_weights<C>, directions);
        const int n = directions.empty() ? D::q : int(directions.size());
        lattice.exchange_field(std::span<float>(out.directional.data(), out.directional.size()), n);
    }
    out.halo_bytes_per_step = lattice.halo_bytes_per_step();
    out.seconds = lattice.communication_seconds();
    return out;
}

}  // namespace detail

/// Lights `whole` over the ranks of `grid`: `whole` describes the scene (its extents the whole
/// lattice's, its density unset); `density` holds this rank's part, two sites around its block
/// (Block::grown(2)), or is nullptr for a homogeneous medium. The fields come on the rank's local
/// lattice (Block::local()), halos filled; the report is every rank's.
inline scene::Illumination light_scene(const CartesianGrid& grid, const scene::Scene& whole,
                                       const DensityPart* density, const scene::LightingSettings& settings,
                                       const scene::KernelTable& kernels, Communication* communication = nullptr) {
    const auto lighting_start = std::chrono::steady_clock::now();
    whole.validate();
    settings.steady.validate();
    if (whole.density) throw std::invalid_argument("over ranks the density is given per rank, not in the scene");
    if (settings.solver != scene::Solver::step)
        throw std::invalid_argument("over MPI ranks the lighting steps in time (--solver step): the sweeps are not "
                                    "distributed");
    if (settings.storage != scene::Storage::float32)
        throw std::invalid_argument("over MPI ranks the populations are stored as float");
    const Block& b = grid.block();
    if (b.global.nx != whole.extents.nx || b.global.ny != whole.extents.ny || b.global.nz != whole.extents.nz)
        throw std::invalid_argument("the ranks' grid is of another lattice than the scene's");

    // The rank's scene: its local lattice and density there; the plan from the whole lattice.
    scene::Scene local = whole;
    local.extents = b.local();
    if (density) local.density = cut(*density, b.grown(1));
    double largest = 0.0;
    if (density) {
        const Extents o = b.owned_extents();
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    largest = std::max(largest, (*density)(x + b.begin[0], y + b.begin[1], z + b.begin[2]));
        require_success(MPI_Allreduce(MPI_IN_PLACE, &largest, 1, MPI_DOUBLE, MPI_MAX, grid.comm()), "MPI_Allreduce");
    }
    const scene::Device cpu = scene::Device::cpu();
    scene::detail::LightingPlan plan =
        scene::detail::plan_lighting(local, settings, kernels, cpu, whole.extents, density ? largest : 1.0);
    scene::Illumination& result = plan.result;
    const scene::Medium& medium = result.lattice_medium.medium;
    const DensityField<float> ones(local.extents, std::vector<float>(local.extents.sites(), 1.0f));
    const DensityField<float>& field = local.density ? *local.density : ones;

    std::optional<scene::detail::MarchedSun> marched;
    if (plan.source) {
        const auto start = std::chrono::steady_clock::now();
        const std::vector<float> transmittance =
            on_local_lattice(grid, sun_transmittance(grid, density, medium, whole.sun, whole.voxel_size));
        marched = scene::detail::sun_first_collisions(local, medium, result.directions, transmittance,
                                                      density ? field.data() : nullptr);
        // The guard's inflow: the source's strength over the sites each rank owns.
        double strength = 0.0;
        const Extents o = b.owned_extents();
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    strength += double(marched->source.strength[local.extents.site(
                        x + b.begin[0] - b.origin(0), y + b.begin[1] - b.origin(1), z + b.begin[2] - b.origin(2))]);
        require_success(MPI_Allreduce(MPI_IN_PLACE, &strength, 1, MPI_DOUBLE, MPI_SUM, grid.comm()), "MPI_Allreduce");
        plan.steady.guard.inflow_per_step += strength;
        result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    const bool by_direction = settings.directional && !medium.isotropic();
    Communication exchanged;
    exchanged.dims = b.dims;
    detail::with_collision(plan.kernel->key(), local, medium, [&](const auto& collision) {
        detail::SteppedLight light =
            detail::step_over_ranks(grid, collision, field, plan.inflow, marched ? &marched->source : nullptr,
                                    &plan.steady, 0, by_direction, {});
        result.report = light.report;
        result.total = std::move(light.fluence);
        result.directional = std::move(light.directional);
        exchanged.halo_bytes_per_step = light.halo_bytes_per_step;
        exchanged.seconds += light.seconds;
    });
    if (marched) {
        scene::detail::add_marched_sun(result, *marched, plan.sun_inflow, plan.sun_directions);
    } else if (settings.uncollided) {
        // The sun along a lattice direction: its uncollided light stepped until exact.
        const auto start = std::chrono::steady_clock::now();
        const scene::Medium none = scene::uncollided_medium(medium);
        const auto uncollided = kernels.make(scene::choose_uncollided_kernel(local, cpu.backend), local, none, cpu);
        if (!result.directional.empty()) result.uncollided_directions = plan.sun_directions;
        result.uncollided_steps = scene::uncollided_steps(whole.extents);
        detail::with_collision(uncollided->key(), local, none, [&](const auto& collision) {
            detail::SteppedLight light = detail::step_over_ranks(
                grid, collision, field, uncollided->inflow(whole.sun, 0.0), nullptr, nullptr, result.uncollided_steps,
                !result.uncollided_directions.empty(), result.uncollided_directions);
            result.uncollided = std::move(light.fluence);
            result.uncollided_directional = std::move(light.directional);
            exchanged.seconds += light.seconds;
        });
        result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    if (communication) *communication = exchanged;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - lighting_start).count();
    return std::move(result);  // plan.result
}

}  // namespace lbl::mpi
