#pragma once
// A scene lit over MPI ranks: scene::light_scene's lighting, each rank holding
// its block of the lattice (decomposition.hpp) and the density two sites
// around it.
//
// The plan is one rank's (scene::detail::plan_lighting, with the whole
// lattice's extents and largest density); the sun is marched over the ranks
// (sun_march.hpp); each rank steps its local lattice with the scene kernel's
// own stepper (its instruction set, in place), the halos exchanged after every
// step (SceneStepperOverRanks), the residual and the run-time guard summed over
// the ranks. Each rank's fields come on its local lattice, halos filled, as the
// renderer's part reads them (render.hpp). Time stepping only: the sweeps run
// along whole rows and planes in order, so over ranks they would be a pipeline
// of one block at a time per direction; that is not built.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/buffer.hpp"
#include "lbl/core/source.hpp"
#include "lbl/mpi/distributed_lattice.hpp"
#include "lbl/mpi/sun_march.hpp"
#include "lbl/scene/kernel.hpp"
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

/// The scene of a rank's local lattice: the whole scene's settings, its extents and density the
/// block's with its halo (no density: homogeneous).
inline scene::Scene local_scene(const Block& b, const scene::Scene& whole, const DensityPart* density) {
    scene::Scene local = whole;
    local.extents = b.local();
    if (density) local.density = cut(*density, b.grown(1));
    return local;
}

/// One rank's owned values of a field on its local lattice, into a field on it with halos filled.
inline std::vector<float> on_local_lattice(const CartesianGrid& grid, const std::vector<float>& owned) {
    const Block& b = grid.block();
    const Extents l = b.local(), o = b.owned_extents();
    std::vector<float> field(l.sites(), 0.0f);
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y)
            for (long long x = 0; x < o.nx; ++x)
                field[b.local_site(x + b.begin[0], y + b.begin[1], z + b.begin[2])] = owned[o.site(x, y, z)];
    FaceBuffers<float> buffers;
    exchange_halo(grid, std::span<float>(field), 1, buffers);
    return field;
}

/// A scene kernel's stepper on a rank's local lattice (Block::local()), its halos exchanged after
/// every step, as scene::iterate_to_steady_state drives it over the ranks (scene::DistributedStepper).
///
/// Two-buffer lattices get, after each step, the populations crossing into the block copied into
/// their halos (as DistributedLattice). In place (the AA pattern, streaming.hpp) the steps
/// alternate. After a local step (even count) the next step reads f_i of a halo site from its
/// slot opp(i): the owned sites along each face send those slots of the directions crossing to the
/// neighbour. After a neighbour step (odd count) each site has written f_i into slot i of the site
/// at r + c_i, some of them in the halo: those go back to the neighbour that owns the site, into
/// its owned sites' slots (the halo sites' own writes there, from halo values, are overwritten).
/// Axes go x, y, z in turn both ways, so edges and corners travel through the halos.
class SceneStepperOverRanks {
public:
    SceneStepperOverRanks(const CartesianGrid& grid, std::unique_ptr<scene::SceneStepper> stepper,
                          const scene::LatticeInfo& lattice)
        : grid_(grid), stepper_(std::move(stepper)), crossing_(crossing_directions(lattice.velocities)) {
        const Extents l = grid.block().local(), e = stepper_->extents();
        if (e.nx != l.nx || e.ny != l.ny || e.nz != l.nz)
            throw std::invalid_argument("a stepper over ranks steps the rank's local lattice");
        const auto& c = lattice.velocities;
        opposite_.resize(c.size());
        for (std::size_t i = 0; i < c.size(); ++i)
            for (std::size_t j = 0; j < c.size(); ++j)
                if (c[j][0] == -c[i][0] && c[j][1] == -c[i][1] && c[j][2] == -c[i][2]) opposite_[i] = int(j);
    }

    void advance(long long steps) {
        for (long long t = 0; t < steps; ++t) {
            stepper_->advance(1);
            exchange();
        }
    }
    /// The population count of the sites this rank owns (the residual's and the guard's field).
    void density(std::vector<float>& rho) const {
        stepper_->density(local_);
        owned_part(grid_.block(), local_, rho);
    }
    /// The fluence on the local lattice, halos filled.
    void fluence(std::vector<float>& out) {
        stepper_->fluence(out);
        fill_halo(std::span<float>(out), 1);
    }
    /// The fluence by direction on the local lattice (of `directions` only, where not empty), halos filled.
    void directional_fluence(Buffer<float>& out, std::span<const int> directions) {
        stepper_->directional_fluence(out, directions);
        const int n = directions.empty() ? int(opposite_.size()) : int(directions.size());
        fill_halo(std::span<float>(out.data(), out.size()), n);
    }
    [[nodiscard]] std::size_t sites() const { return grid_.block().owned_extents().sites(); }
    [[nodiscard]] Extents extents() const { return grid_.block().owned_extents(); }
    [[nodiscard]] std::array<long long, 3> origin() const { return grid_.block().begin; }
    void sum_over_ranks(std::span<double> values) const { mpi::sum_over_ranks(grid_.comm(), values); }
    /// Bytes this rank sent per step, on average; seconds spent exchanging in all.
    [[nodiscard]] double halo_bytes_per_step() const { return steps_ ? bytes_ / double(steps_) : 0.0; }
    [[nodiscard]] double communication_seconds() const { return seconds_; }

private:
    void exchange() {
        const double start = MPI_Wtime();
        const Extents e = stepper_->extents();
        const bool in_place = stepper_->stored_in_place();
        const bool odd = stepper_->steps_taken() % 2 != 0;
        const bool back = in_place && odd;      // a neighbour step: halo slots back to their owners
        const bool swapped = in_place && !odd;  // a local step: f_i in slot opp(i)
        auto slots = [&](int a, int side) {
            slots_ = crossing_[std::size_t(a)][std::size_t(side)];
            if (swapped)
                for (int& k : slots_) k = opposite_[std::size_t(k)];
            return std::span<const int>(slots_);
        };
        auto halo_plane = [&](int a, int side) { return side == 0 ? 0LL : e[a] - 1; };
        auto owned_plane = [&](int a, int side) { return side == 0 ? 1LL : e[a] - 2; };
        bytes_ += exchange_faces<float>(
            grid_, buffers_,
            [&](int a, int side, std::vector<float>& out) {
                stepper_->read_plane(a, back ? halo_plane(a, side) : owned_plane(a, side), slots(a, side), out);
            },
            [&](int a, int side, const std::vector<float>& in) {
                // What comes from the neighbour at `side` crosses towards the other side.
                stepper_->write_plane(a, back ? owned_plane(a, side) : halo_plane(a, side), slots(a, 1 - side), in);
            });
        ++steps_;
        seconds_ += MPI_Wtime() - start;
    }
    void fill_halo(std::span<float> field, int components) {
        const double start = MPI_Wtime();
        exchange_halo(grid_, field, components, buffers_);
        seconds_ += MPI_Wtime() - start;
    }
    const CartesianGrid& grid_;
    std::unique_ptr<scene::SceneStepper> stepper_;
    std::vector<int> opposite_;
    CrossingDirections crossing_;
    std::vector<int> slots_;
    FaceBuffers<float> buffers_;
    mutable std::vector<float> local_;
    double bytes_ = 0.0, seconds_ = 0.0;
    long long steps_ = 0;
};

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
    const scene::Scene local = local_scene(b, whole, density);
    double largest = 0.0;
    if (density) {
        const Extents o = b.owned_extents();
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    largest = std::max(largest, (*density)(x + b.begin[0], y + b.begin[1], z + b.begin[2]));
        largest = largest_over_ranks(grid.comm(), largest);
    }
    const scene::Device cpu = scene::Device::cpu();
    scene::detail::LightingPlan plan =
        scene::detail::plan_lighting(local, settings, kernels, cpu, whole.extents, density ? largest : 1.0);
    scene::Illumination& result = plan.result;
    const scene::Medium& medium = result.lattice_medium.medium;

    std::optional<scene::detail::MarchedSun> marched;
    if (plan.source) {
        const auto start = std::chrono::steady_clock::now();
        const std::vector<float> transmittance =
            on_local_lattice(grid, sun_transmittance(grid, density, medium, whole.sun, whole.voxel_size));
        marched = scene::detail::sun_first_collisions(local, medium, result.directions, transmittance,
                                                      local.density ? local.density->data() : nullptr);
        // The guard's inflow: the source's strength over the sites each rank owns.
        double strength = 0.0;
        const Extents o = b.owned_extents();
        for (long long z = 0; z < o.nz; ++z)
            for (long long y = 0; y < o.ny; ++y)
                for (long long x = 0; x < o.nx; ++x)
                    strength += double(
                        marched->source.strength[b.local_site(x + b.begin[0], y + b.begin[1], z + b.begin[2])]);
        require_success(MPI_Allreduce(MPI_IN_PLACE, &strength, 1, MPI_DOUBLE, MPI_SUM, grid.comm()), "MPI_Allreduce");
        plan.steady.guard.inflow_per_step += strength;
        result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    const bool by_direction = settings.directional && !medium.isotropic();
    Communication exchanged;
    exchanged.dims = b.dims;
    {
        SceneStepperOverRanks stepper(
            grid, plan.kernel->stepper(plan.inflow, marched ? &marched->source : nullptr, settings.storage),
            result.directions);
        result.report = scene::iterate_to_steady_state(stepper, plan.steady, "lighting");
        stepper.fluence(result.total);
        if (by_direction) stepper.directional_fluence(result.directional, {});
        exchanged.halo_bytes_per_step = stepper.halo_bytes_per_step();
        exchanged.seconds += stepper.communication_seconds();
    }
    if (marched) {
        scene::detail::add_marched_sun(result, *marched, plan.sun_inflow, plan.sun_directions);
    } else if (settings.uncollided) {
        // The sun along a lattice direction: its uncollided light stepped until exact.
        const auto start = std::chrono::steady_clock::now();
        const scene::Medium none = scene::uncollided_medium(medium);
        const auto uncollided = kernels.make(scene::choose_uncollided_kernel(local, cpu.backend), local, none, cpu);
        if (!result.directional.empty()) result.uncollided_directions = plan.sun_directions;
        result.uncollided_steps = scene::uncollided_steps(whole.extents);
        SceneStepperOverRanks stepper(grid, uncollided->stepper(uncollided->inflow(whole.sun, 0.0)),
                                      uncollided->lattice());
        stepper.advance(result.uncollided_steps);
        stepper.fluence(result.uncollided);
        if (!result.uncollided_directions.empty())
            stepper.directional_fluence(result.uncollided_directional, result.uncollided_directions);
        exchanged.seconds += stepper.communication_seconds();
        result.uncollided_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    if (communication) *communication = exchanged;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - lighting_start).count();
    return std::move(result);  // plan.result
}

}  // namespace lbl::mpi
