#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include <lbl/analysis/flux.hpp>
#include <lbl/backend/cpu/stepper.hpp>
#include <lbl/collision/uncollided.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/sun.hpp>

#include "helpers.hpp"

using namespace lbl;
using D = D3Q19;

namespace {

int direction_of(int x, int y, int z) {
    for (int i = 0; i < D::q; ++i)
        if (D::c[i][0] == x && D::c[i][1] == y && D::c[i][2] == z) return i;
    return -1;
}

template <class C, class Density>
analysis::FluxBalance steady_budget(Extents e, const C& collision, const Density& density,
                                    const std::array<double, D::q>& inflow, double tolerance,
                                    scene::SteadyStateReport* report = nullptr) {
    Lattice<D, layout::SoA, double> lattice(e, Boundaries::open());
    for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[i]);
    cpu::Stepper<cpu::simd, decltype(lattice), C, Density> stepper(lattice, collision, density);
    scene::SteadyStateSettings s;
    s.tolerance = tolerance;
    s.max_steps = 100000;
    s.progress = 0;
    const auto r = scene::iterate_to_steady_state(stepper, s);
    REQUIRE(r.converged);
    if (report) *report = r;
    return analysis::flux_balance(lattice, collision, density);
}

}  // namespace

TEST_CASE("the sun is split over the tightest cone of lattice velocities, flux exact", "[scene]") {
    auto flux = [](const scene::SunSplit<D>& s) {
        std::array<double, 3> j{};
        for (int i = 0; i < D::q; ++i)
            for (int a = 0; a < 3; ++a) j[a] += s.inflow[i] * D::c[i][a];
        return j;
    };
    SECTION("along an axis: one velocity, the full irradiance") {
        const auto s = scene::split_sun<D>(scene::Sun{{0, 0, -2}, 1});
        CHECK(s.inflow[direction_of(0, 0, -1)] == 1.0);
        double sum = 0;
        for (double f : s.inflow) sum += f;
        CHECK(sum == 1.0);
        CHECK(s.spread_degrees == 0.0);
    }
    SECTION("along a diagonal: one diagonal velocity carrying E / sqrt 2") {
        const auto s = scene::split_sun<D>(scene::Sun{{1, 0, -1}, 1});
        CHECK(s.inflow[direction_of(1, 0, -1)] == Approx(1 / std::numbers::sqrt2).epsilon(1e-14));
        CHECK(s.spread_degrees == Approx(0.0).margin(1e-6));
    }
    SECTION("any direction: non-negative, at most three velocities, flux vector = s") {
        for (const std::array<double, 3> d :
             {std::array<double, 3>{0.3, 0.2, -1}, {-0.7, 0.1, -0.4}, {0.1, -0.9, 0.2}, {0.577, 0.577, 0.577}}) {
            const auto s = scene::split_sun<D>(scene::Sun{d, 1});
            const auto u = scene::Sun{d, 1}.unit_direction();
            int used = 0;
            for (double f : s.inflow) {
                CHECK(f >= 0.0);
                used += f > 0.0;
            }
            CHECK(used <= 3);
            const auto j = flux(s);
            for (int a = 0; a < 3; ++a) CHECK(j[a] == Approx(u[a]).margin(1e-12));
            CHECK(s.spread_degrees <= 60.0);  // no D3Q19 cone is wider: its edges are 45 and 60 degrees
            CHECK(s.mean_deviation_degrees <= s.spread_degrees);
        }
    }
    CHECK_THROWS_WITH(scene::split_sun<D>(scene::Sun{{0, 0, 0}, 1}), "sun direction is zero");
    CHECK_THROWS_WITH(scene::split_sun<D>(scene::Sun{{NAN, 0, 1}, 1}), Catch::Matchers::Contains("non-finite"));
}

TEST_CASE("a sun direction of huge or tiny components is made unit without overflow", "[scene]") {
    for (const double scale : {1e308, 1e-300, 1.0}) {
        const scene::Sun sun{{scale, 0.5 * scale, -scale}, 1.0};
        const Eigen::Vector3d u = sun.unit_vector();
        const auto a = sun.unit_direction();
        CHECK(u.norm() == Approx(1.0).epsilon(1e-15));
        for (int k = 0; k < 3; ++k) CHECK(u[k] == Approx(a[std::size_t(k)]).epsilon(1e-15));
        CHECK(u.x() == Approx(1.0 / 1.5));
    }
}

TEST_CASE("the sun along an axis crosses an empty lattice unchanged", "[scene]") {
    const Extents e{6, 5, 9};
    scene::Scene sc;
    sc.extents = e;
    sc.density = test::density_field(e, [](auto, auto, auto) { return 0.0; });
    sc.sun = scene::Sun{{0, 0, -1}, 2.5};
    scene::LightingSettings ls;
    ls.steady.progress = 0;
    const auto light = scene::light_scene(sc, ls, kernels::lbl_kernels());
    CHECK(light.report.converged);
    // Every site, the far face included, holds exactly the inflow, all on the sun's velocity.
    for (float u : light.total) CHECK(u == 2.5f);
    CHECK(light.uncollided == light.total);

    Lattice<D, layout::SoA, float> lattice(e, Boundaries::open());
    lattice.set_inflow(direction_of(0, 0, -1), 2.5);
    for (long long t = 0; t < e.nz; ++t) cpu::stream_collide(lattice, collision::Vacuum<D>{});
    const auto b = analysis::flux_balance(lattice, collision::Vacuum<D>{});
    CHECK(b.inflow == 2.5 * e.nx * e.ny);
    CHECK(b.outflow == b.inflow);
    CHECK(b.absorbed == 0.0);
}

TEST_CASE("at steady state inflow = outflow + absorbed", "[scene]") {
    const Extents e{10, 9, 12};
    const auto density = test::density_field(e, [](long long x, long long y, long long z) {
        const double r2 = (x - 4.5) * (x - 4.5) + (y - 4) * (y - 4) + (z - 6) * (z - 6);
        return r2 < 16 ? 1.0 - r2 / 16 : 0.0;
    });
    const ScatteringCoefficients coeffs{0.9, 0.1};
    const auto inflow = scene::sun_and_sky_inflow<D>(scene::Sun{{0.3, 0.2, -1}, 1}, 0.05);
    constexpr double tolerance = 1e-9;
    auto check = [&](const analysis::FluxBalance& b, bool absorbs) {
        INFO("inflow " << b.inflow << " outflow " << b.outflow << " absorbed " << b.absorbed << " total " << b.total);
        CHECK(std::abs(b.imbalance()) <= tolerance * b.total);
        CHECK(std::abs(b.imbalance()) <= 1e-6 * b.inflow);
        if (absorbs) CHECK(b.absorbed > 0.01 * b.inflow);
        else CHECK(std::abs(b.absorbed) <= 1e-12 * b.inflow);
    };
    SECTION("isotropic, density field") {
        check(steady_budget(e, collision::SeedIsotropic<D>(coeffs), density, inflow, tolerance), false);
    }
    SECTION("Henyey-Greenstein g = 0.7, density field") {
        check(steady_budget(e, collision::SeedAnisotropic<D>(coeffs, phase::HenyeyGreenstein(0.7)), density, inflow,
                            tolerance),
              false);
    }
    SECTION("isotropic, homogeneous") {
        check(steady_budget(e, collision::SeedIsotropic<D>(ScatteringCoefficients{0.3, 0.1}), UniformDensity{}, inflow,
                            tolerance),
              false);
    }
    SECTION("a collision that absorbs: the uncollided light") {
        check(steady_budget(e, collision::Uncollided<D>(coeffs), density, inflow, tolerance), true);
    }
}

TEST_CASE("the steady-state report: converged, its error estimate close to the true error", "[scene]") {
    const Extents e{12, 12, 12};
    const auto density = test::density_field(e, [](auto, auto, auto) { return 0.6; });
    const collision::SeedIsotropic<D> c(ScatteringCoefficients{0.9, 0.1});
    const auto inflow = scene::sun_and_sky_inflow<D>(scene::Sun{{0, 0, -1}, 1}, 0.0);
    auto solve = [&](double tolerance, scene::SteadyStateReport& r) {
        Lattice<D, layout::SoA, double> lattice(e, Boundaries::open());
        for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[i]);
        cpu::Stepper<cpu::simd, decltype(lattice), decltype(c), DensityField<float>> st(lattice, c, density);
        scene::SteadyStateSettings s;
        s.tolerance = tolerance;
        s.progress = 0;
        r = scene::iterate_to_steady_state(st, s);
        std::vector<float> rho;
        st.density(rho);
        return rho;
    };
    scene::SteadyStateReport loose, tight;
    const auto a = solve(1e-4, loose);
    const auto b = solve(1e-9, tight);
    REQUIRE(loose.converged);
    REQUIRE(tight.converged);
    CHECK(loose.residual <= 1e-4);
    CHECK(loose.history.back().residual == loose.residual);
    CHECK(loose.rate > 0.0);
    CHECK(loose.rate < 1.0);
    double diff = 0, total = 0;
    for (std::size_t s = 0; s < a.size(); ++s) {
        diff += std::abs(double(a[s]) - double(b[s]));
        total += b[s];
    }
    const double error = diff / total;
    INFO("true error " << error << ", estimated " << loose.estimated_error);
    CHECK(loose.estimated_error > error / 3);
    CHECK(loose.estimated_error < error * 3);
}

TEST_CASE("a thick slab casts a shadow; forward scattering lets more light through", "[scene]") {
    const Extents e{16, 8, 20};
    scene::Scene sc;
    sc.extents = e;
    sc.sun = scene::Sun{{0, 0, -1}, 1};
    scene::LightingSettings ls;
    ls.steady.progress = 0;
    ls.steady.tolerance = 1e-7;
    auto below = [&](const scene::Illumination& l, long long x0, long long x1) {
        double sum = 0;
        for (long long z = 1; z < 4; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = x0; x < x1; ++x) sum += l.total[e.site(x, y, z)];
        return sum / double((x1 - x0) * e.ny * 3);
    };
    SECTION("a slab over half of the lattice") {
        sc.density = test::density_field(
            e, [](long long x, auto, long long z) { return x < 8 && z >= 10 && z < 16 ? 1.0 : 0.0; });
        const auto l = scene::light_scene(sc, ls, kernels::lbl_kernels());
        const double shadow = below(l, 1, 5), lit = below(l, 11, 15);
        INFO("shadow " << shadow << ", lit " << lit);
        CHECK(shadow < 0.3 * lit);
        // The uncollided sun does not reach under the slab at all after a crossing at sigma_t = 1.
        CHECK(l.uncollided[e.site(2, 4, 2)] == 0.0f);
        CHECK(l.uncollided[e.site(13, 4, 2)] == 1.0f);
    }
    SECTION("g = +0.7 against g = -0.7 through a full slab") {
        sc.density = test::density_field(e, [](auto, auto, long long z) { return z >= 10 && z < 16 ? 1.0 : 0.0; });
        sc.medium = scene::Medium{0.9, 0.1, 0.7};
        const double forward = below(scene::light_scene(sc, ls, kernels::lbl_kernels()), 0, e.nx);
        sc.medium.g = -0.7;
        const double backward = below(scene::light_scene(sc, ls, kernels::lbl_kernels()), 0, e.nx);
        INFO("forward " << forward << ", backward " << backward);
        CHECK(forward > 1.2 * backward);
    }
}

TEST_CASE("scene settings are validated", "[scene][validation]") {
    scene::Scene sc;
    sc.extents = Extents{4, 4, 4};
    scene::LightingSettings ls;
    sc.sun.direction = {0, 0, 0};
    CHECK_THROWS_WITH(scene::light_scene(sc, ls, kernels::lbl_kernels()), "sun direction is zero");
    sc.sun = {};
    sc.medium.g = 1.0;
    CHECK_THROWS_WITH(scene::light_scene(sc, ls, kernels::lbl_kernels()), Catch::Matchers::Contains("g = 1"));
    sc.medium = {};
    sc.sky = -1;
    CHECK_THROWS_WITH(scene::light_scene(sc, ls, kernels::lbl_kernels()),
                      Catch::Matchers::Contains("sky radiance = -1"));
    sc.sky = 0;
    ls.steady.tolerance = 0;
    CHECK_THROWS_WITH(scene::light_scene(sc, ls, kernels::lbl_kernels()),
                      Catch::Matchers::Contains("tolerance = 0"));
}
