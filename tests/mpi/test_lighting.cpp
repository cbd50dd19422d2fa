// A scene lit over ranks (lbl/mpi/lighting.hpp) is the scene lit on one rank:
// the sun's march, the light field and the image.
#include <catch2/catch.hpp>

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <lbl/mpi/sun_march.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/cloud_generator.hpp>

using namespace lbl;

namespace {

/// A global field's values over a region, in the region's site order.
std::vector<float> region_part(const DensityField<float>& global, const mpi::Region& r) {
    const Extents e = r.extents();
    std::vector<float> part(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x)
                part[e.site(x, y, z)] = global[global.extents().site(x + r.begin[0], y + r.begin[1], z + r.begin[2])];
    return part;
}

/// The largest difference between a rank's owned values and the same sites of a global field,
/// over all ranks.
double largest_difference(const mpi::Block& b, const std::vector<float>& owned, const std::vector<float>& global) {
    const Extents o = b.owned_extents();
    double worst = 0.0;
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y)
            for (long long x = 0; x < o.nx; ++x)
                worst = std::max(worst, std::abs(double(owned[o.site(x, y, z)]) -
                                                 double(global[b.global.site(x + b.begin[0], y + b.begin[1],
                                                                             z + b.begin[2])])));
    double all = 0.0;
    MPI_Allreduce(&worst, &all, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return all;
}

}  // namespace

TEST_CASE("mpi: the sun's march over ranks is one rank's", "[mpi]") {
    const Extents e{26, 21, 23};
    const auto cloud = scene::generate_cloud(scene::cumulus(e, 5));
    scene::Medium medium{0.999, 0.001, 0.0, scene::Model::physical};
    render::Volume whole{e, 1.0, cloud.data(), nullptr, nullptr};
    // Oblique suns from every side (the march runs along each axis and both ways), and one along an axis.
    const std::vector<std::array<double, 3>> suns{{0.3, -0.2, -1.0}, {-1.0, 0.45, 0.2}, {0.2, 1.0, -0.7},
                                                  {0.0, 0.0, 1.0}, {-0.6, -0.6, 0.55}};
    for (const auto& d : suns) {
        const scene::Sun sun{{d[0], d[1], d[2]}, 1.0};
        const std::vector<float> alone = render::sun_transmittance_grid(whole, medium, sun);
        mpi::CartesianGrid grid(MPI_COMM_WORLD, e, Boundaries::open());
        const mpi::Region region = grid.block().grown(2);
        const std::vector<float> values = region_part(cloud, region);
        const mpi::DensityPart part{region, values.data()};
        const std::vector<float> over_ranks = mpi::sun_transmittance(grid, &part, medium, sun, 1.0);
        INFO("sun " << d[0] << ", " << d[1] << ", " << d[2]);
        CHECK(largest_difference(grid.block(), over_ranks, alone) < 1e-6);
        const std::vector<float> homogeneous = mpi::sun_transmittance(grid, nullptr, medium, sun, 1.0);
        render::Volume uniform{e, 1.0, nullptr, nullptr, nullptr};
        CHECK(largest_difference(grid.block(), homogeneous, render::sun_transmittance_grid(uniform, medium, sun)) <
              1e-6);
    }
}
