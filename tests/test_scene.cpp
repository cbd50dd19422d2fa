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
    cpu::LatticeStepper<cpu::simd, decltype(lattice), C, Density> stepper(lattice, collision, density);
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
        cpu::LatticeStepper<cpu::simd, decltype(lattice), decltype(c), DensityField<float>> st(lattice, c, density);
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

namespace {

// Site densities rho_t(x) = 1 + b_x a^t after t steps: the residual over the last k steps has the
// closed form r_t = B a^(t-k) (1 - a^k) / (k (N + B a^t)), B = sum_x b_x, N the number of sites.
struct GeometricDecay {
    static constexpr double rate = 0.9;
    static constexpr std::array<double, 6> offsets{0.5, 1.0, 2.0, 0.25, 3.0, 1.5};
    long long steps = 0;
    void advance(long long n) { steps += n; }
    void density(std::vector<float>& rho) const {
        rho.resize(offsets.size());
        for (std::size_t s = 0; s < offsets.size(); ++s)
            rho[s] = static_cast<float>(1.0 + offsets[s] * std::pow(rate, double(steps)));
    }
    [[nodiscard]] std::size_t sites() const { return offsets.size(); }

    static double residual(long long t, long long k) {
        double b = 0;
        for (double o : offsets) b += o;
        const double n = double(offsets.size());
        return b * std::pow(rate, double(t - k)) * (1 - std::pow(rate, double(k))) /
               (double(k) * (n + b * std::pow(rate, double(t))));
    }
    /// The first check, every k steps and from min_steps on, whose closed-form residual is at most tolerance.
    static long long converged_at(long long k, double tolerance, long long min_steps = 0) {
        for (long long t = k;; t += k)
            if (t >= min_steps && residual(t, k) <= tolerance) return t;
    }
};

}  // namespace

TEST_CASE("steady state: checked every check_interval steps, converged at the first check below the tolerance",
          "[scene][steady]") {
    constexpr double tolerance = 1e-4;
    const long long at_every_step = GeometricDecay::converged_at(1, tolerance);
    for (const int k : {1, 2, 3, 7, 10, 16}) {
        INFO("check_interval " << k);
        GeometricDecay stepper;
        scene::SteadyStateSettings s;
        s.tolerance = tolerance;
        s.check_interval = k;
        s.progress = 0;
        const auto r = scene::iterate_to_steady_state(stepper, s);
        REQUIRE(r.converged);
        CHECK(r.steps == GeometricDecay::converged_at(k, tolerance));
        CHECK(r.steps % k == 0);
        CHECK(stepper.steps == r.steps);
        // The residual over k steps is at least the one-step residual: no check converges earlier.
        CHECK(r.steps >= at_every_step);
        CHECK(r.steps < at_every_step + 2 * k);
        REQUIRE(r.history.size() == std::size_t(r.steps / k));
        for (std::size_t i = 0; i < r.history.size(); ++i) {
            const long long t = (static_cast<long long>(i) + 1) * k;
            CHECK(r.history[i].step == t);
            CHECK(r.history[i].residual == Approx(GeometricDecay::residual(t, k)).epsilon(2e-3));  // float densities
        }
        CHECK(r.residual <= tolerance);
        CHECK(r.rate == Approx(GeometricDecay::rate).epsilon(1e-3));
    }
}

TEST_CASE("steady state: min_steps holds off convergence to the first check at or after it", "[scene][steady]") {
    constexpr double tolerance = 1e-4;
    const long long unforced = GeometricDecay::converged_at(10, tolerance);
    for (const long long min_steps : {unforced + 1, unforced + 10, unforced + 37}) {
        INFO("min_steps " << min_steps);
        GeometricDecay stepper;
        scene::SteadyStateSettings s;
        s.tolerance = tolerance;
        s.min_steps = min_steps;
        s.progress = 0;
        const auto r = scene::iterate_to_steady_state(stepper, s);
        CHECK(r.converged);
        CHECK(r.steps == (min_steps + 9) / 10 * 10);
        CHECK(r.steps == GeometricDecay::converged_at(10, tolerance, min_steps));
    }
    // A field that never changes has converged at the first check, unless held off.
    struct Constant {
        void advance(long long n) { steps += n; }
        void density(std::vector<float>& rho) const { rho.assign(4, 2.0f); }
        [[nodiscard]] std::size_t sites() const { return 4; }
        long long steps = 0;
    };
    for (const long long min_steps : {0LL, 10LL, 11LL, 95LL, 100LL}) {
        Constant stepper;
        scene::SteadyStateSettings s;
        s.min_steps = min_steps;
        s.progress = 0;
        const auto r = scene::iterate_to_steady_state(stepper, s);
        CHECK(r.converged);
        CHECK(r.residual == 0.0);
        CHECK(r.steps == std::max(10LL, (min_steps + 9) / 10 * 10));
    }
}

TEST_CASE("steady state: a run that reaches max_steps stops there, not converged", "[scene][steady]") {
    constexpr double tolerance = 1e-4;
    REQUIRE(GeometricDecay::converged_at(10, tolerance) > 40);
    for (const long long max_steps : {40LL, 25LL, 3LL, 1LL}) {
        INFO("max_steps " << max_steps);
        GeometricDecay stepper;
        scene::SteadyStateSettings s;
        s.tolerance = tolerance;
        s.max_steps = max_steps;
        s.progress = 0;
        const auto r = scene::iterate_to_steady_state(stepper, s);
        CHECK_FALSE(r.converged);
        CHECK(r.steps == max_steps);
        CHECK(stepper.steps == max_steps);
        REQUIRE(r.history.size() == std::size_t((max_steps + 9) / 10));
        // The last check covers what was left, max_steps mod 10 steps where that is not 0.
        const long long last = max_steps % 10 == 0 ? 10 : max_steps % 10;
        CHECK(r.history.back().step == max_steps);
        CHECK(r.residual == Approx(GeometricDecay::residual(max_steps, last)).epsilon(2e-3));
        CHECK(r.residual > tolerance);
    }
    // Converged exactly at the step limit is converged; min_steps = max_steps is allowed.
    GeometricDecay stepper;
    scene::SteadyStateSettings s;
    s.tolerance = tolerance;
    s.max_steps = GeometricDecay::converged_at(10, tolerance);
    s.min_steps = s.max_steps;
    s.progress = 0;
    const auto r = scene::iterate_to_steady_state(stepper, s);
    CHECK(r.converged);
    CHECK(r.steps == s.max_steps);
    s.min_steps = s.max_steps + 1;
    CHECK_THROWS_WITH(scene::iterate_to_steady_state(stepper, s), Catch::Matchers::Contains("min_steps"));
}

TEST_CASE("steady state of a lattice: every check interval gives the same answer within its error",
          "[scene][steady]") {
    const Extents e{12, 12, 12};
    const auto density = test::density_field(e, [](auto, auto, auto) { return 0.6; });
    const collision::SeedIsotropic<D> c(ScatteringCoefficients{0.9, 0.1});
    const auto inflow = scene::sun_and_sky_inflow<D>(scene::Sun{{0, 0, -1}, 1}, 0.0);
    auto solve = [&](double tolerance, int interval, scene::SteadyStateReport& r) {
        Lattice<D, layout::SoA, double> lattice(e, Boundaries::open());
        for (int i = 0; i < D::q; ++i) lattice.set_inflow(i, inflow[i]);
        cpu::LatticeStepper<cpu::simd, decltype(lattice), decltype(c), DensityField<float>> st(lattice, c, density);
        scene::SteadyStateSettings s;
        s.tolerance = tolerance;
        s.check_interval = interval;
        s.progress = 0;
        r = scene::iterate_to_steady_state(st, s);
        std::vector<float> rho;
        st.density(rho);
        return rho;
    };
    auto relative_l1 = [](const std::vector<float>& a, const std::vector<float>& b) {
        double diff = 0, total = 0;
        for (std::size_t s = 0; s < a.size(); ++s) {
            diff += std::abs(double(a[s]) - double(b[s]));
            total += b[s];
        }
        return diff / total;
    };
    scene::SteadyStateReport exact_report;
    const auto exact = solve(1e-10, 10, exact_report);
    REQUIRE(exact_report.converged);
    constexpr double tolerance = 1e-5;
    scene::SteadyStateReport every_step;
    const auto a = solve(tolerance, 1, every_step);
    REQUIRE(every_step.converged);
    for (const int k : {2, 4, 10, 16}) {
        INFO("check_interval " << k);
        scene::SteadyStateReport r;
        const auto b = solve(tolerance, k, r);
        REQUIRE(r.converged);
        CHECK(r.steps % k == 0);
        CHECK(r.steps >= every_step.steps);
        CHECK(r.steps < every_step.steps + 2 * k);
        const double error = relative_l1(b, exact);
        INFO("error " << error << ", estimated " << r.estimated_error << ", every step's " << relative_l1(a, exact));
        CHECK(error <= 3 * r.estimated_error);
        CHECK(relative_l1(b, a) <= 3 * every_step.estimated_error);
    }
}

TEST_CASE("lighting a scene: at least one crossing of steps, the step limit, the check interval", "[scene][steady]") {
    SECTION("no light at all: converged at the first check after the longest crossing") {
        scene::Scene sc;
        sc.extents = {5, 5, 23};  // a crossing takes 24 steps (uncollided_steps: even)
        sc.sun.intensity = 0.0;
        REQUIRE(scene::uncollided_steps(sc.extents) == 24);
        struct Case {
            int interval;
            long long min_steps, max_steps, expected;
        };
        for (const Case c : {Case{10, 0, 20000, 30}, Case{4, 0, 20000, 24}, Case{1, 0, 20000, 24},
                             Case{10, 0, 12, 12}, Case{10, 50, 20000, 50}, Case{7, 0, 20000, 28}}) {
            INFO("interval " << c.interval << ", min_steps " << c.min_steps << ", max_steps " << c.max_steps);
            scene::LightingSettings ls;
            ls.steady.progress = 0;
            ls.steady.check_interval = c.interval;
            ls.steady.min_steps = c.min_steps;
            ls.steady.max_steps = c.max_steps;
            const auto light = scene::light_scene(sc, ls, kernels::lbl_kernels());
            CHECK(light.report.converged);
            CHECK(light.report.residual == 0.0);
            CHECK(light.report.steps == c.expected);
        }
    }
    SECTION("a scattering box: stopped at the step limit, or converged at a multiple of the interval") {
        scene::Scene sc;
        sc.extents = {8, 8, 12};
        sc.sun = scene::Sun{{0.2, 0.1, -1}, 1.0};
        scene::LightingSettings ls;
        ls.steady.progress = 0;
        ls.steady.max_steps = 25;
        const auto stopped = scene::light_scene(sc, ls, kernels::lbl_kernels());
        CHECK_FALSE(stopped.report.converged);
        CHECK(stopped.report.steps == 25);
        CHECK(stopped.report.residual > ls.steady.tolerance);
        REQUIRE(stopped.report.history.size() == 3);
        CHECK(stopped.report.history.back().step == 25);

        ls.steady.max_steps = 20000;
        ls.steady.tolerance = 1e-6;
        const auto by_ten = scene::light_scene(sc, ls, kernels::lbl_kernels());
        ls.steady.check_interval = 6;
        const auto by_six = scene::light_scene(sc, ls, kernels::lbl_kernels());
        REQUIRE(by_ten.report.converged);
        REQUIRE(by_six.report.converged);
        CHECK(by_ten.report.steps % 10 == 0);
        CHECK(by_six.report.steps % 6 == 0);
        double diff = 0, total = 0;
        for (std::size_t s = 0; s < by_ten.total.size(); ++s) {
            diff += std::abs(double(by_ten.total[s]) - double(by_six.total[s]));
            total += by_ten.total[s];
        }
        INFO("estimated errors " << by_ten.report.estimated_error << ", " << by_six.report.estimated_error);
        CHECK(diff / total <= 3 * std::max(by_ten.report.estimated_error, by_six.report.estimated_error));
        // Both stop near the same step.
        CHECK(std::abs(by_ten.report.steps - by_six.report.steps) < 2 * 10);
    }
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
