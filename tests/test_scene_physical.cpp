// A scene lit with the physical model: its fluence and sky inflow in the
// radiative-transfer units the renderer and the Monte Carlo reference use.
#include <catch2/catch.hpp>

#include "helpers.hpp"

#include <cmath>
#include <numbers>

#include <lbl/backend/cpu/stepper.hpp>
#include <lbl/collision/physical.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/reference/monte_carlo.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/sun.hpp>

using namespace lbl;

namespace {

scene::LightingSettings tight() {
    scene::LightingSettings s;
    s.steady.tolerance = 1e-9;
    s.steady.max_steps = 200000;
    s.steady.progress = 0;
    return s;
}

}  // namespace

TEST_CASE("physical scene: a non-absorbing medium under the sky alone has fluence 4 pi L", "[scene][physical]") {
    // Isotropic radiance L everywhere is the exact steady state of the transport equation when
    // nothing is absorbed, so the fluence must be 4 pi L at every site. The lattice keeps it to
    // first order in sigma_t h: a link of length l interacts with 1 - exp(-sigma_t l), not in
    // proportion to l (measured, g = 0: 3.3e-3 at sigma_t h = 0.65, 1.4e-3 at 0.325, 5.2e-4 at
    // 0.1625; the box is fixed in sites, so it also thins optically: ratios 2.4 to 2.6).
    auto deviation = [](double g, double voxel) {
        scene::Scene sc;
        sc.extents = {6, 5, 7};
        sc.voxel_size = voxel;
        sc.medium = scene::Medium{1.3, 0.0, g, scene::Model::physical};
        sc.lattice = scene::LatticeKind::d3q19;  // the numbers above are D3Q19's
        sc.sun.intensity = 0.0;
        sc.sky = 0.2;
        const auto light = scene::light_scene(sc, tight(), kernels::lbl_kernels());
        CHECK_THAT(light.kernel, Catch::Matchers::Contains("D3Q19 physical"));
        const double expected = 4 * std::numbers::pi * 0.2;
        double worst = 0;
        for (float v : light.total) worst = lbl::test::worst_of(worst, std::abs(v / expected - 1));
        return worst;
    };
    for (double g : {0.0, 0.6}) {
        const double coarse = deviation(g, 0.5), fine = deviation(g, 0.25), finer = deviation(g, 0.125);
        INFO("g = " << g << ": largest relative deviation from 4 pi L " << coarse << ", " << fine << ", " << finer);
        CHECK(coarse < 5e-3);
        CHECK(coarse / fine > 1.9);  // at least first order
        CHECK(fine / finer > 1.9);
    }
}

TEST_CASE("physical scene: the sun's uncollided fluence is exp(-tau) of its irradiance", "[scene][physical]") {
    // The sun straight down through a homogeneous column: the uncollided light at depth z (the
    // centre of site z from the top) is E exp(-sigma_t h (z + 1)) up to the linearised density
    // (density 1 here, so exact).
    scene::Scene sc;
    sc.extents = {3, 3, 10};
    sc.voxel_size = 0.25;
    sc.medium = scene::Medium{0.6, 0.2, 0.0, scene::Model::physical};
    sc.sun = scene::Sun{{0, 0, -1}, 2.0};
    for (const auto lattice : {scene::LatticeKind::d3q19, scene::LatticeKind::d3q27}) {
        sc.lattice = lattice;
        const auto light = scene::light_scene(sc, tight(), kernels::lbl_kernels());
        for (long long z = 0; z < sc.extents.nz; ++z) {
            const double depth = double(sc.extents.nz - z) * sc.voxel_size;  // links crossed to reach site z
            const double expected = 2.0 * std::exp(-0.8 * depth);
            CHECK(light.uncollided[sc.extents.site(1, 1, z)] == Approx(expected).epsilon(1e-5));
        }
    }
}

TEST_CASE("physical scene: a sun between the lattice's directions enters as its beam's first collisions",
          "[scene][physical]") {
    scene::Scene sc;
    sc.extents = {4, 5, 8};
    sc.voxel_size = 0.5;
    sc.medium = scene::Medium{0.6, 0.2, 0.6, scene::Model::physical};
    const double tau = 0.8 * 0.5, albedo = 0.75;
    const auto kernels = kernels::lbl_kernels();
    const auto kernel = kernels.make(scene::choose_kernel(sc, scene::BackendKind::cpu), sc, sc.medium,
                                     scene::Device::cpu());
    const scene::LatticeInfo info = kernel->lattice();
    SECTION("the source is what the beam loses, shared out with the lattice's phase") {
        // Straight down, each column's first collisions sum to E (1 - exp(-tau n)): the beam's
        // loss across a layer of tau is E T 2 sinh(tau / 2), T at its centre, telescoping.
        sc.sun = scene::Sun{{0, 0, -1}, 2.0};
        const auto m = scene::march_sun(sc, sc.medium, info);
        for (long long y = 0; y < sc.extents.ny; ++y)
            for (long long x = 0; x < sc.extents.nx; ++x) {
                double column = 0;
                for (long long z = 0; z < sc.extents.nz; ++z) column += m.source.strength[sc.extents.site(x, y, z)];
                CHECK(column == Approx(albedo * 2.0 * (1 - std::exp(-tau * 8))).epsilon(1e-6));
            }
        CHECK(m.fluence[sc.extents.site(1, 1, 7)] == Approx(2.0 * std::exp(-tau / 2)).epsilon(1e-6));
        // Off the lattice's directions the shares keep energy and the lattice's mean cosine.
        sc.sun = scene::Sun{{0.4, 0.3, -1}, 2.0};
        const auto between = scene::march_sun(sc, sc.medium, info);
        const auto s = sc.sun.unit_direction();
        double sum = 0, first = 0;
        for (std::size_t i = 0; i < info.velocities.size(); ++i) {
            const auto& c = info.velocities[i];
            const double n = std::sqrt(double(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]));
            CHECK(between.source.share[i] >= 0.0);
            sum += between.source.share[i];
            if (n > 0) first += between.source.share[i] * (c[0] * s[0] + c[1] * s[1] + c[2] * s[2]) / n;
        }
        CHECK(sum == Approx(1.0).epsilon(1e-12));
        CHECK(first == Approx(0.6).margin(1e-9));
    }
    SECTION("lighting takes the source only for a sun between directions") {
        const std::vector<double> down = kernel->inflow(scene::Sun{{0, 0, -1}, 1.0}, 0.0);
        const std::vector<double> oblique = kernel->inflow(scene::Sun{{0.4, 0.3, -1}, 1.0}, 0.0);
        sc.sun = scene::Sun{{0, 0, -1}, 1.0};
        CHECK_FALSE(scene::sun_as_source(sc, down));
        sc.sun = scene::Sun{{0.4, 0.3, -1}, 1.0};
        CHECK(scene::sun_as_source(sc, oblique));
        scene::Scene seed = sc;
        seed.medium.model = scene::Model::seed;
        CHECK_FALSE(scene::sun_as_source(seed, oblique));  // the paper's model keeps its inflow
        sc.sun.intensity = 2.0;
        const auto light = scene::light_scene(sc, tight(), kernels);
        REQUIRE(light.report.converged);
        CHECK(light.uncollided_steps == 0);
        const auto m = scene::march_sun(sc, light.lattice_medium.medium, info);
        for (std::size_t i = 0; i < sc.extents.sites(); ++i) {
            CHECK(light.uncollided[i] == m.fluence[i]);
            CHECK(light.total[i] > light.uncollided[i]);
        }
        // By direction, the beam is on the directions its inflow would have used, all of it.
        REQUIRE(light.uncollided_directions.size() == 3);
        const std::size_t q = info.velocities.size(), site = sc.extents.site(2, 2, 4);
        double beam = 0, all = 0;
        for (std::size_t k = 0; k < 3; ++k) beam += light.uncollided_directional[site * 3 + k];
        for (std::size_t i = 0; i < q; ++i) all += light.directional[site * q + i];
        CHECK(beam == Approx(light.uncollided[site]).epsilon(1e-5));
        CHECK(all == Approx(light.total[site]).epsilon(1e-5));
    }
    SECTION("a source that does not fit the lattice is refused") {
        Source wrong{std::vector<float>(5, 0.0f), std::vector<double>(19, 1.0 / 19)};
        CHECK_THROWS_WITH(kernel->stepper(std::vector<double>(19, 0.0), &wrong),
                          Catch::Matchers::Contains("a source of 5 sites"));
        wrong.strength.assign(sc.extents.sites(), 1.0f);
        wrong.share.assign(19, 0.1);
        CHECK_THROWS_WITH(kernel->stepper(std::vector<double>(19, 0.0), &wrong),
                          Catch::Matchers::Contains("sum to 1"));
    }
}

TEST_CASE("physical scene: the rendered image agrees with the Monte Carlo reference",
          "[scene][physical][monte_carlo]") {
    // A homogeneous optically thin box (tau 2.4 across) lit by the sun along a lattice diagonal
    // and the sky, seen by the same camera. Measured relative MSE over the box's pixels: 1.3e-3
    // lattice-only, 4.3e-3 single + multiple (the renderer's single scattering samples a trilinear
    // density, the lattice and Monte Carlo a piecewise constant one); Monte Carlo noise 1.3e-4.
    scene::Scene sc;
    sc.extents = {12, 12, 12};
    sc.medium = scene::Medium{0.15, 0.05, 0.0, scene::Model::physical};
    sc.sun = scene::Sun{{1, 0, -1}, 3.0};
    sc.sky = 0.1;
    render::Camera camera;
    camera.position = {-10.0, -22.0, 2.0};
    camera.target = {6.0, 6.0, 6.0};
    camera.width = 24;
    camera.height = 18;
    camera.fov_y_degrees = 40;
    render::Sky sky;
    sky.zenith = sky.horizon = Eigen::Vector3d::Constant(0.1);
    reference::ImageSettings mc_settings;
    mc_settings.samples_per_pixel = 4000;
    const auto mc = reference::render_image(reference::volume_of(sc), reference::lighting_of(sc), camera, mc_settings);
    for (const auto lattice : {scene::LatticeKind::d3q19, scene::LatticeKind::d3q27})
        for (const auto mode : {render::InScattering::lattice, render::InScattering::single_plus_multiple}) {
            sc.lattice = lattice;
            const auto light = scene::light_scene(sc, tight(), kernels::lbl_kernels());
            const std::vector<float> scattered = light.scattered();
            const bool lattice_only = mode == render::InScattering::lattice;
            const render::Volume volume{sc.extents, sc.voxel_size, nullptr,
                                        lattice_only ? light.total.data() : scattered.data(), nullptr};
            const auto image = render::render(camera, volume, sc.medium, sc.sun, sky, {mode, 0.25});
            double mse = 0, noise = 0;
            int n = 0;
            for (std::size_t i = 0; i < std::size_t(camera.width * camera.height); ++i) {
                const double r = mc.radiance.rgb[3 * i];
                if (std::abs(r - 0.1) < 1e-6) continue;  // the sky
                const double d = image.rgb[3 * i] - r, se = mc.standard_error.rgb[3 * i];
                mse += d * d / (r * r);
                noise += se * se / (r * r);
                ++n;
            }
            REQUIRE(n > 100);
            mse /= n;
            noise /= n;
            INFO(light.kernel << ", " << (lattice_only ? "lattice" : "single + multiple") << ": relative MSE " << mse
                              << ", Monte Carlo noise " << noise);
            CHECK(noise < 1e-3);
            CHECK(mse < (lattice_only ? 3e-3 : 8e-3));
        }
}

TEST_CASE("a medium's coefficients per voxel and per unit length", "[scene][physical]") {
    // The seed's are per lattice step, one voxel: per voxel as they are, per length divided by h.
    const scene::Medium seed{0.6, 0.2, 0.3};
    CHECK(seed.per_voxel(0.5).sigma_s == 0.6);
    CHECK(seed.per_voxel(0.5).sigma_t == 0.6 + 0.2);
    CHECK(seed.per_length(0.5).sigma_s == 0.6 / 0.5);
    CHECK(seed.per_length(0.5).sigma_a == 0.2 / 0.5);
    CHECK(seed.per_length(0.5).voxel_size == 0.5);
    // The physical model's are per unit length: per voxel times h, per length as they are.
    const scene::Medium physical{0.6, 0.2, 0.3, scene::Model::physical};
    CHECK(physical.per_voxel(0.5).sigma_s == 0.6 * 0.5);
    CHECK(physical.per_voxel(0.5).sigma_t == (0.6 + 0.2) * 0.5);
    CHECK(physical.per_length(0.5).sigma_s == 0.6);
    CHECK(physical.per_length(0.5).sigma_a == 0.2);
    // Times a huge voxel size they can overflow, and say so.
    const scene::Medium dense{1e300, 0.0, 0.0, scene::Model::physical};
    CHECK_THROWS_WITH(dense.per_voxel(1e10).validate(), Catch::Matchers::Contains("sigma_t per voxel = inf"));
}

TEST_CASE("physical scene: bad coefficients are refused, a coarse voxel warned about",
          "[scene][physical][validation]") {
    scene::Scene sc;
    sc.extents = {4, 4, 4};
    sc.medium = scene::Medium{-0.1, 0.0, 0.0, scene::Model::physical};
    CHECK_THROWS_WITH(sc.validate(), Catch::Matchers::Contains("sigma_s = -0.1"));
    sc.medium = scene::Medium{0.5, std::nan(""), 0.0, scene::Model::physical};
    CHECK_THROWS_WITH(sc.validate(), Catch::Matchers::Contains("sigma_a = nan"));
    // Physical coefficients are per length: sigma_t = 3 is valid, and at voxel size 1 too coarse.
    sc.medium = scene::Medium{2.5, 0.5, 0.0, scene::Model::physical};
    auto settings = tight();
    settings.steady.tolerance = 1e-4;
    const auto light = scene::light_scene(sc, settings, kernels::lbl_kernels());
    CHECK_THAT(light.warning,
               Catch::Matchers::Contains("sigma_t h = 3 > 1") && Catch::Matchers::Contains("voxel size <= 0.333"));
}
