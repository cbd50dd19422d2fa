// A lattice stepped over ranks (lbl/mpi/distributed_lattice.hpp) equals the
// same lattice stepped on one rank bit for bit, for uneven splits along every
// axis, open and periodic faces, inflow, a density field with empty blocks and
// a source. Every rank steps the whole lattice itself as the reference.
#include <catch2/catch.hpp>

#include <mpi.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <lbl/backend/cpu/stepper.hpp>
#include <lbl/collision/physical.hpp>
#include <lbl/core/source.hpp>
#include <lbl/descriptor/d3q19.hpp>
#include <lbl/descriptor/d3q27.hpp>
#include <lbl/layout/block_mask.hpp>
#include <lbl/mpi/distributed_lattice.hpp>
#include <lbl/phase/henyey_greenstein.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/steady_state.hpp>

using namespace lbl;

namespace {

int world_size() {
    int n = 0;
    MPI_Comm_size(MPI_COMM_WORLD, &n);
    return n;
}

/// The part of a global per-site field on a block's local lattice (halos included).
template <class T>
std::vector<T> local_part(const std::vector<T>& global, const Block& b) {
    const Extents l = b.local();
    std::vector<T> part(l.sites());
    for (long long z = 0; z < l.nz; ++z)
        for (long long y = 0; y < l.ny; ++y)
            for (long long x = 0; x < l.nx; ++x)
                part[l.site(x, y, z)] = global[b.global.site(x + b.origin(0), y + b.origin(1), z + b.origin(2))];
    return part;
}

/// Inflow per direction: a sky of 0.05 and a sun along the direction nearest (0.3, -0.2, -1).
template <Descriptor D>
std::vector<double> inflow() {
    std::vector<double> in(std::size_t(D::q), 0.05);
    for (int i = 0; i < D::q; ++i)
        if (D::c[i][0] == 0 && D::c[i][1] == 0 && D::c[i][2] == -1) in[std::size_t(i)] = 1.0;
    return in;
}

/// How many owned populations differ in their bits from the reference's; every rank's count summed.
template <class Lat>
long long differing(const mpi::DistributedLattice<Lat>& distributed, const Lat& reference) {
    const Block& b = distributed.block();
    long long differ = 0;
    for (long long z = b.begin[2]; z < b.end[2]; ++z)
        for (long long y = b.begin[1]; y < b.end[1]; ++y)
            for (long long x = b.begin[0]; x < b.end[0]; ++x) {
                const std::size_t mine = distributed.local_site(x, y, z), theirs = reference.site(x, y, z);
                for (int i = 0; i < Lat::q; ++i) {
                    const auto a = distributed.lattice()(mine, i), r = reference(theirs, i);
                    if (std::memcmp(&a, &r, sizeof a) != 0) ++differ;
                }
            }
    long long total = 0;
    MPI_Allreduce(&differ, &total, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
    return total;
}

/// `steps` steps of a cumulus in extents e, on one rank and over all, with blocks `dims` (0: chosen).
template <Descriptor D, class T = float>
void compare(const Extents& e, const Boundaries& boundaries, std::array<int, 3> dims, bool with_source, int steps) {
    using Lat = Lattice<D, layout::SoA, T, streaming::two_buffer>;
    const collision::Physical<phase::HenyeyGreenstein, D> collision({0.9, 0.01, 1.0}, phase::HenyeyGreenstein(0.7));
    const DensityField<float> field = scene::generate_cloud(scene::cumulus(e, 5));
    Source source;
    if (with_source) {
        source.strength.resize(e.sites());
        for (std::size_t s = 0; s < e.sites(); ++s) source.strength[s] = 0.1f * field[s];
        source.share.assign(std::size_t(D::q), 1.0 / D::q);
    }
    const auto in = inflow<D>();

    Lat reference(e, boundaries);
    for (int i = 0; i < D::q; ++i) reference.set_inflow(i, in[std::size_t(i)]);
    const SparseDensity<float> sparse(field);
    const SourcedDensity<SparseDensity<float>> whole(sparse, with_source ? &source : nullptr, D::q);

    mpi::DistributedLattice<Lat> distributed(MPI_COMM_WORLD, e, boundaries, dims);
    const Block& b = distributed.block();
    for (int i = 0; i < D::q; ++i) distributed.set_inflow(i, in[std::size_t(i)]);
    const DensityField<float> local_field(b.local(), local_part(field.values(), b));
    Source local_source;
    if (with_source) local_source = {local_part(source.strength, b), source.share};
    const SparseDensity<float> local_sparse(local_field);
    const SourcedDensity<SparseDensity<float>> part(local_sparse, with_source ? &local_source : nullptr, D::q);

    for (int t = 0; t < steps; ++t) {
        cpu::stream_collide(reference, collision, whole);
        distributed.step(collision, part);
    }
    INFO(D::name << (sizeof(T) == 8 ? " double " : " float ") << e.nx << " x " << e.ny << " x " << e.nz << " over "
                 << b.dims[0] << " x " << b.dims[1] << " x " << b.dims[2] << " blocks, " << steps << " steps");
    CHECK(differing(distributed, reference) == 0);
    CHECK(reference.total() > 0.0);
}

}  // namespace

TEST_CASE("mpi: the blocks tile the lattice, differing by one site at most along an axis", "[mpi]") {
    const Extents e{13, 11, 10};
    const auto b = Boundaries::open();
    CHECK(choose_dims(1, e, b) == std::array<int, 3>{1, 1, 1});
    CHECK(choose_dims(2, e, b) == std::array<int, 3>{2, 1, 1});             // the smallest cut: 11 x 10 sites
    CHECK(choose_dims(2, {12, 12, 12}, b) == std::array<int, 3>{1, 1, 2});  // a tie: z first
    CHECK(choose_dims(4, {64, 64, 64}, b) == std::array<int, 3>{1, 2, 2});
    CHECK_THROWS_WITH(choose_dims(2, e, Boundaries::periodic()), Catch::Contains("no block decomposition"));
    CHECK_THROWS_WITH(choose_dims(3, e, b, {3, 3, 0}), Catch::Contains("no block decomposition"));
    CHECK_THROWS_WITH(
        choose_dims(2, e, Boundaries{{BoundaryKind::periodic, BoundaryKind::open, BoundaryKind::open}}, {2, 0, 0}),
        Catch::Contains("axis 0 is periodic"));
    long long sites = 0;
    for (int k = 0; k < 3; ++k) {
        const Block block(e, b, {1, 1, 3}, {0, 0, k});
        sites += static_cast<long long>(block.owned_extents().sites());
        CHECK(block.owned(2) >= 3);
        CHECK(block.owned(2) <= 4);
        CHECK(block.local().nz == block.owned(2) + (k == 1 ? 2 : 1));
    }
    CHECK(sites == static_cast<long long>(e.sites()));
}

TEST_CASE("mpi: stepped over ranks, the populations equal one rank's bit for bit", "[mpi]") {
    const int ranks = world_size();
    const Extents e{13, 11, 10};
    const auto open = Boundaries::open();
    // Every axis split on its own, then the split that the halo chooses.
    for (int a = 0; a < 3; ++a) {
        std::array<int, 3> dims{1, 1, 1};
        dims[std::size_t(a)] = ranks;
        compare<D3Q19>(e, open, dims, false, 12);
        compare<D3Q27>(e, open, dims, a == 2, 12);
    }
    compare<D3Q19>(e, open, {0, 0, 0}, true, 12);
    compare<D3Q19, double>(e, open, {0, 0, 0}, true, 12);  // double populations
    // Periodic along x, which stays whole: split along y.
    const Boundaries periodic_x{{BoundaryKind::periodic, BoundaryKind::open, BoundaryKind::open}};
    compare<D3Q19>(e, periodic_x, {1, ranks, 1}, false, 12);
    if (ranks == 4) {  // two axes split: populations that cross edges and corners go through the halos
        compare<D3Q19>(e, open, {2, 2, 1}, false, 12);
        compare<D3Q27>(e, open, {1, 2, 2}, true, 12);
        compare<D3Q27>(e, open, {2, 1, 2}, false, 12);
    }
    if (ranks == 8) compare<D3Q27>(e, open, {2, 2, 2}, true, 12);  // and corners
}

namespace {

int world_rank() {
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return r;
}

}  // namespace

TEST_CASE("mpi: the steady state over ranks is one rank's, with the residual summed over them", "[mpi]") {
    using Lat = Lattice<D3Q19, layout::SoA, float, streaming::two_buffer>;
    const Extents e{14, 12, 11};
    const auto open = Boundaries::open();
    const collision::Physical<phase::HenyeyGreenstein, D3Q19> collision({0.9, 0.01, 1.0}, phase::HenyeyGreenstein(0.6));
    const DensityField<float> field = scene::generate_cloud(scene::cumulus(e, 2));
    const SparseDensity<float> sparse(field);
    const auto in = inflow<D3Q19>();
    scene::SteadyStateSettings settings;
    settings.tolerance = 1e-6;
    settings.progress = 0;
    settings.guard.inflow_per_step = 1e9;

    Lat whole(e, open);
    for (int i = 0; i < D3Q19::q; ++i) whole.set_inflow(i, in[std::size_t(i)]);
    cpu::LatticeStepper<cpu::simd, Lat, std::remove_const_t<decltype(collision)>, SparseDensity<float>> one(
        whole, collision, sparse);
    const auto alone = scene::iterate_to_steady_state(one, settings);

    mpi::DistributedLattice<Lat> split(MPI_COMM_WORLD, e, open);
    for (int i = 0; i < D3Q19::q; ++i) split.set_inflow(i, in[std::size_t(i)]);
    const DensityField<float> local_field(split.block().local(), local_part(field.values(), split.block()));
    const SparseDensity<float> local_sparse(local_field);
    mpi::DistributedLatticeStepper stepper(split, collision, local_sparse);
    const auto over_ranks = scene::iterate_to_steady_state(stepper, settings);

    INFO(alone.steps << " steps alone, " << over_ranks.steps << " over " << world_size() << " ranks");
    REQUIRE(alone.converged);
    CHECK(over_ranks.converged);
    CHECK(over_ranks.steps == alone.steps);
    CHECK(std::abs(over_ranks.residual - alone.residual) <= 1e-9 * alone.residual);
    CHECK(over_ranks.site_updates == alone.site_updates);
    CHECK(differing(split, whole) == 0);
}

TEST_CASE("mpi: a rank that fails ends every rank, with its message", "[mpi]") {
    const int last = world_size() - 1;
    CHECK_NOTHROW(mpi::agree(MPI_COMM_WORLD, [] {}));
    CHECK_THROWS_WITH(mpi::agree(MPI_COMM_WORLD,
                                 [&] {
                                     if (world_rank() == last) throw std::runtime_error("cannot read its part");
                                 }),
                      "rank " + std::to_string(last) + ": cannot read its part");
    // Bad input stays bad input (a tool's exit status 2) on every rank.
    CHECK_THROWS_AS(mpi::agree(MPI_COMM_WORLD,
                               [&] {
                                   if (world_rank() == last) throw std::invalid_argument("no such grid");
                               }),
                    std::invalid_argument);
    // A non-finite population in the last rank's part: the guard stops every rank.
    using Lat = Lattice<D3Q19, layout::SoA, float, streaming::two_buffer>;
    const Extents e{10, 9, 8};
    const collision::Physical<phase::HenyeyGreenstein, D3Q19> collision({0.5, 0.1, 1.0}, phase::HenyeyGreenstein(0.5));
    mpi::DistributedLattice<Lat> split(MPI_COMM_WORLD, e, Boundaries::open());
    for (int i = 0; i < D3Q19::q; ++i) split.set_inflow(i, 0.1);
    if (world_rank() == last) {
        const auto& b = split.block();
        split.lattice()(split.local_site(b.begin[0], b.begin[1], b.begin[2]),
                        3) = std::numeric_limits<float>::quiet_NaN();
    }
    mpi::DistributedLatticeStepper stepper(split, collision);
    scene::SteadyStateSettings settings;
    settings.progress = 0;
    CHECK_THROWS_AS(scene::iterate_to_steady_state(stepper, settings), analysis::NumericalFailure);
}
