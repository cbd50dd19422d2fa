// A scene lit over ranks (scene::light_scene over an mpi::RankDomain) is the scene lit on one rank:
// the sun's march, the light field and the image.
#include <catch2/catch.hpp>

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/mpi/rank_domain.hpp>
#include <lbl/render/camera.hpp>
#include <lbl/render/lit_scene.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>

using namespace lbl;

namespace {

/// A global field's values over a region, in the region's site order.
std::vector<float> region_part(const DensityField<float>& global, const Region& r) {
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
double largest_difference(const Block& b, const std::vector<float>& owned, const std::vector<float>& global) {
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

/// The largest difference between a rank's owned values of a field on its local lattice (k per
/// site) and the same sites of a global field, over all ranks, relative to the global field's largest.
template <class A, class B>
double relative_difference(const Block& b, const A& local, const B& global, std::size_t k = 1) {
    const Extents o = b.owned_extents(), l = b.local();
    double worst = 0.0, largest = 0.0;
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y)
            for (long long x = 0; x < o.nx; ++x) {
                const std::size_t mine = l.site(x + b.begin[0] - b.origin(0), y + b.begin[1] - b.origin(1),
                                                z + b.begin[2] - b.origin(2));
                const std::size_t theirs = b.global.site(x + b.begin[0], y + b.begin[1], z + b.begin[2]);
                for (std::size_t i = 0; i < k; ++i) {
                    worst = std::max(worst, std::abs(double(local[mine * k + i]) - double(global[theirs * k + i])));
                    largest = std::max(largest, std::abs(double(global[theirs * k + i])));
                }
            }
    double both[2] = {worst, largest};
    MPI_Allreduce(MPI_IN_PLACE, both, 2, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return both[1] > 0 ? both[0] / both[1] : both[0];
}

}  // namespace

TEST_CASE("mpi: the sun's march over ranks is one rank's", "[mpi]") {
    const Extents e{26, 21, 23};
    const auto cloud = scene::generate_cloud(scene::cumulus(e, 5));
    scene::Medium medium{0.999, 0.001, 0.0, scene::Model::physical};
    // Oblique suns from every side (the march runs along each axis and both ways), and one along an axis.
    const std::vector<std::array<double, 3>> suns{{0.3, -0.2, -1.0}, {-1.0, 0.45, 0.2}, {0.2, 1.0, -0.7},
                                                  {0.0, 0.0, 1.0}, {-0.6, -0.6, 0.55}};
    for (const auto& d : suns) {
        const scene::Sun sun{{d[0], d[1], d[2]}, 1.0};
        const std::vector<float> alone = scene::sun_transmittance(e, cloud.data(), medium, sun, 1.0);
        mpi::CartesianGrid grid(MPI_COMM_WORLD, e, Boundaries::open());
        const mpi::RankDomain domain(grid);
        const Region region = grid.block().grown(2);
        const std::vector<float> values = region_part(cloud, region);
        const DensityPart part{region, values.data()};
        const std::vector<float> over_ranks = scene::sun_transmittance(domain, &part, medium, sun, 1.0);
        INFO("sun " << d[0] << ", " << d[1] << ", " << d[2]);
        CHECK(largest_difference(grid.block(), over_ranks, alone) < 1e-6);
        const std::vector<float> homogeneous = scene::sun_transmittance(domain, nullptr, medium, sun, 1.0);
        CHECK(largest_difference(grid.block(), homogeneous, scene::sun_transmittance(e, nullptr, medium, sun, 1.0)) <
              1e-6);
    }
}

TEST_CASE("mpi: the default cloud lit and rendered over ranks is one rank's", "[mpi]") {
    const Extents e{30, 26, 24};
    scene::Scene whole;
    whole.extents = e;
    whole.medium = scene::Medium{0.999, 0.001, 0.0, scene::Model::physical};
    whole.medium.phase = phase::PhaseKind::cloud;
    whole.sky = 0.15;
    scene::LightingSettings settings;
    settings.solver = scene::Solver::step;
    settings.steady.tolerance = 1e-5;
    settings.steady.progress = 0;
    const auto kernels = kernels::lbl_kernels();
    // lbl-cloud's sun (marched: a source), and one along a lattice direction (its inflow).
    for (const auto& d : std::vector<std::array<double, 3>>{{1.0, 0.0, -1.0}, {0.0, 0.0, -1.0}}) {
        whole.sun = scene::Sun{{d[0], d[1], d[2]}, 10.0};
        scene::Scene alone = whole;
        alone.density = scene::generate_cloud(scene::cumulus(e, 1));
        const scene::Illumination reference = scene::light_scene(alone, settings, kernels);

        mpi::CartesianGrid grid(MPI_COMM_WORLD, e, Boundaries::open());
        const mpi::RankDomain domain(grid);
        const Region region = grid.block().grown(2);
        const std::vector<float> values = region_part(*alone.density, region);
        const DensityPart part{region, values.data()};
        const scene::Scene local = scene::part_scene(grid.block(), whole, &part);
        scene::Communication exchanged;
        const scene::Illumination light = scene::light_scene(domain, local, &part, settings, kernels,
                                                             scene::Device::cpu(), &exchanged);
        INFO("sun " << d[0] << ", " << d[1] << ", " << d[2]);
        CHECK(light.report.steps == reference.report.steps);
        CHECK(light.report.converged);
        CHECK(relative_difference(grid.block(), light.total, reference.total) < 1e-6);
        CHECK(relative_difference(grid.block(), light.uncollided, reference.uncollided) < 1e-6);
        REQUIRE(light.directional.size() == light.extents.sites() * light.directions.velocities.size());
        CHECK(relative_difference(grid.block(), light.directional, reference.directional,
                                  light.directions.velocities.size()) < 1e-6);
        if (grid.ranks() > 1) CHECK(exchanged.halo_bytes_per_step > 0);

        // The image: sort-last over the ranks against one rank's.
        const render::Camera camera = render::framing_camera(*alone.density, 1.0, 48, 36);
        const render::LitScene lit_alone(alone, reference, render::InScattering::single_plus_multiple);
        const render::Image expected = lit_alone.render(camera, render::Sky{}, 0.5);
        const render::LitScene lit(local, light, render::InScattering::single_plus_multiple);
        render::Volume volume = lit.volume();
        const std::vector<float> sun_t = on_local_lattice(
            domain, scene::sun_transmittance(domain, &part, light.lattice_medium.medium, whole.sun, 1.0, true));
        volume.sun_transmittance = sun_t.data();
        const render::Image image = render::render(domain, camera, volume, whole.medium, whole.sun, render::Sky{},
                                                   lit.settings(0.5));
        if (grid.rank() == 0) {
            REQUIRE(image.rgb.size() == expected.rgb.size());
            double worst = 0.0, largest = 0.0;
            for (std::size_t i = 0; i < image.rgb.size(); ++i) {
                worst = std::max(worst, std::abs(double(image.rgb[i]) - double(expected.rgb[i])));
                largest = std::max(largest, std::abs(double(expected.rgb[i])));
            }
            CHECK(worst / largest < 1e-6);
        }
    }
}
