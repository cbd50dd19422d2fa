// The cloud generated over ranks (scene::generate_cloud_part over an mpi::RankDomain) is one rank's
// cloud bit for bit.
#include <catch2/catch.hpp>

#include <mpi.h>

#include <vector>

#include <lbl/mpi/rank_domain.hpp>
#include <lbl/scene/cloud_generator.hpp>

using namespace lbl;

TEST_CASE("mpi: each rank generates its block of one rank's cloud", "[mpi]") {
    // Uneven blocks, a wide smoothing and a narrow one, lattices split along every axis.
    for (const Extents e : {Extents{37, 29, 31}, Extents{20, 48, 26}, Extents{24, 22, 53}}) {
        for (int radius : {0, 1, 3}) {
            scene::CloudParameters p = scene::cumulus(e, 11);
            p.smoothing_radius = radius;
            p.steps = 24;
            const auto alone = scene::generate_cloud(p);
            const mpi::CartesianGrid grid(MPI_COMM_WORLD, e, Boundaries::open());
            const Region region = grid.block().grown(2);
            const std::vector<float> mine = scene::generate_cloud_part(p, mpi::RankDomain(grid), 2);
            REQUIRE(mine.size() == region.extents().sites());
            long long differing = 0, dense = 0;
            for (long long z = region.begin[2]; z < region.end[2]; ++z)
                for (long long y = region.begin[1]; y < region.end[1]; ++y)
                    for (long long x = region.begin[0]; x < region.end[0]; ++x) {
                        const float v = mine[region.site(x, y, z)];
                        differing += v != alone[e.site(x, y, z)];
                        dense += v > 0.5f;
                    }
            long long totals[2] = {differing, dense};
            MPI_Allreduce(MPI_IN_PLACE, totals, 2, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
            INFO(e.nx << " x " << e.ny << " x " << e.nz << ", smoothing radius " << radius << ", blocks "
                      << grid.block().dims[0] << " x " << grid.block().dims[1] << " x " << grid.block().dims[2]);
            CHECK(totals[0] == 0);
            CHECK(totals[1] > 0);  // a cloud, not an empty lattice compared with another
        }
    }
}

TEST_CASE("mpi: blocks thinner than the automaton's reach are refused", "[mpi]") {
    int ranks = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    if (ranks < 2) return;
    // 3 sites along z only, split over every rank: blocks of one site, where the rules read two.
    const Extents e{1, 1, ranks};
    const mpi::CartesianGrid grid(MPI_COMM_WORLD, e, Boundaries::open());
    CHECK_THROWS_WITH(scene::generate_cloud_part(scene::cumulus(e, 1), mpi::RankDomain(grid), 2),
                      Catch::Matchers::Contains("thinner than a halo of 2"));
}
