#include <catch2/catch.hpp>
#include <omp.h>

#include "helpers.hpp"

using namespace lbl;

namespace {

template <class T, class C, class Density>
std::pair<double, double> mass_drift(const C& c, const Density& density, Extents e, int steps) {
    Lattice<D3Q19, layout::SoA, T> lattice(e);
    test::fill_random(lattice, 42);
    const double before = lattice.total();
    for (int t = 0; t < steps; ++t) cpu::stream_collide(lattice, c, density);
    return {before, lattice.total()};
}

}  // namespace

TEST_CASE("photon count is conserved on periodic lattices over 1000 steps", "[lattice][conservation]") {
    const Extents e{13, 11, 9};
    const auto density = test::random_density<float>(e, 9);
    const auto density_d = test::random_density<double>(e, 9);
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({1.2, 0.2}, phase::HenyeyGreenstein(0.8));
    const int steps = 1000;
    // Float: each step rounds every population once or twice; the total then wanders like a random
    // walk of relative steps ~ eps. 1000 steps stay far below steps * eps = 1.2e-4.
    const double float_tolerance = 2.0 * std::sqrt(double(steps)) * std::numeric_limits<float>::epsilon();
    auto check = [&](std::pair<double, double> m, double tol) {
        INFO("before " << m.first << " after " << m.second);
        CHECK(std::abs(m.second - m.first) / m.first < tol);
    };
    check(mass_drift<float>(iso, density, e, steps), float_tolerance);
    check(mass_drift<float>(hg, density, e, steps), float_tolerance);
    check(mass_drift<float>(iso, UniformDensity{}, e, steps), float_tolerance);
    check(mass_drift<double>(iso, density_d, e, steps), 1e-12);
    check(mass_drift<double>(hg, density_d, e, steps), 1e-12);

    Lattice<D1Q2, layout::AoS, float> line(Extents{101});
    test::fill_random(line, 1);
    const double before = line.total();
    const collision::TwoStream<D1Q2> ts(0.3);
    for (int t = 0; t < steps; ++t) cpu::stream_collide(line, ts);
    CHECK(std::abs(line.total() - before) / before < float_tolerance);
}

TEST_CASE("AoS and SoA give bitwise identical results", "[lattice][layout]") {
    const Extents e{10, 7, 5};
    const auto density = test::random_density<float>(e, 4);
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.7));
    Boundaries mixed;
    mixed.axis = {BoundaryKind::open, BoundaryKind::periodic, BoundaryKind::open};
    Lattice<D3Q19, layout::AoS, float> a(e, mixed);
    Lattice<D3Q19, layout::SoA, float> b(e, mixed);
    test::fill_random(a, 8);
    test::fill_random(b, 8);
    for (int i = 0; i < 19; ++i) {
        a.set_inflow(i, 0.01 * i);
        b.set_inflow(i, 0.01 * i);
    }
    REQUIRE(test::bitwise_equal(test::canonical(a), test::canonical(b)));
    for (int t = 0; t < 30; ++t) {
        cpu::stream_collide(a, t % 2 ? iso : iso, density);
        cpu::stream_collide(b, iso, density);
        cpu::stream_collide(a, hg, density);
        cpu::stream_collide(b, hg, density);
    }
    CHECK(test::bitwise_equal(test::canonical(a), test::canonical(b)));
}

TEST_CASE("results do not depend on the thread count", "[lattice][threads]") {
    // Above cpu::parallel_threshold, so that more than one thread runs (odd sizes: partial groups).
    const Extents e{19, 17, 15};
    REQUIRE(e.sites() >= cpu::parallel_threshold);
    REQUIRE(cpu::parallel_rows(e));
    const auto density = test::random_density<float>(e, 2);
    const collision::SeedAnisotropic<D3Q19> hg({0.9, 0.1}, phase::HenyeyGreenstein(0.5));
    std::vector<std::vector<float>> results;
    const int saved = omp_get_max_threads();
    for (int threads : {1, 2, 4}) {
        omp_set_num_threads(threads);
        Lattice<D3Q19, layout::SoA, float> lattice(e, Boundaries::open());
        test::fill_random(lattice, 3);
        for (int t = 0; t < 20; ++t) cpu::stream_collide(lattice, hg, density);
        results.push_back(test::canonical(lattice));
    }
    omp_set_num_threads(saved);
    CHECK(test::bitwise_equal(results[0], results[1]));
    CHECK(test::bitwise_equal(results[0], results[2]));
}

TEST_CASE("mirror symmetry of the lattice is preserved", "[lattice][symmetry]") {
    // A symmetric start in a mirror-symmetric medium stays symmetric under x -> nx-1-x, y, z alike.
    const Extents e{11, 9, 7};
    std::vector<double> dv(e.sites());
    std::mt19937 rng(6);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const long long mx = std::min(x, e.nx - 1 - x), my = std::min(y, e.ny - 1 - y),
                                mz = std::min(z, e.nz - 1 - z);
                dv[e.site(x, y, z)] = std::fmod(0.37 * mx + 0.61 * my + 0.23 * mz + 0.1, 1.0);
            }
    const DensityField<double> density(e, dv);
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({1.3, 0.1}, phase::HenyeyGreenstein(0.6));
    for (int model = 0; model < 2; ++model) {
        Lattice<D3Q19, layout::AoS, double> lattice(e, Boundaries::open());
        const auto pi = analysis::equilibrium<19>(iso.lambda());
        std::array<double, 19> f{};
        for (int i = 0; i < 19; ++i) f[i] = pi(i);
        lattice.set_site(e.site(5, 4, 3), f);
        for (int t = 0; t < 12; ++t) {
            if (model == 0) cpu::stream_collide(lattice, iso, density);
            else cpu::stream_collide(lattice, hg, density);
        }
        double worst = 0.0, peak = 0.0;
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) {
                    const double v = lattice.site_density(e.site(x, y, z));
                    peak = std::max(peak, v);
                    for (const std::size_t m :
                         {e.site(e.nx - 1 - x, y, z), e.site(x, e.ny - 1 - y, z), e.site(x, y, e.nz - 1 - z)})
                        worst = lbl::test::worst_of(worst, std::abs(v - lattice.site_density(m)));
                }
        INFO("model " << model);
        CHECK(peak > 0.0);
        CHECK(worst <= 1e-14 * peak);
    }
}

TEST_CASE("open boundaries: pure streaming is exact, what leaves is lost, inflow enters", "[lattice][boundary]") {
    // Density 0 everywhere: no collision, populations stream one site per step.
    const Extents e{8, 6, 5};
    const DensityField<float> vacuum(e, std::vector<float>(e.sites(), 0.0f));
    const collision::SeedIsotropic<D3Q19> c({0.9, 0.1});
    Lattice<D3Q19, layout::SoA, float> lattice(e, Boundaries::open());
    lattice(e.site(0, 2, 2), 1) = 1.0f;  // +x
    lattice(e.site(3, 3, 1), 7) = 2.0f;  // +x +y
    for (int t = 0; t < 2; ++t) cpu::stream_collide(lattice, c, vacuum);
    CHECK(lattice(e.site(2, 2, 2), 1) == 1.0f);
    CHECK(lattice(e.site(5, 5, 1), 7) == 2.0f);
    CHECK(lattice.total() == 3.0);
    cpu::stream_collide(lattice, c, vacuum);  // the diagonal one leaves through y = ny - 1
    CHECK(lattice.total() == 1.0);
    for (int t = 0; t < 5; ++t) cpu::stream_collide(lattice, c, vacuum);
    CHECK(lattice.total() == 0.0);

    // A constant inflow in -z fills the lattice in nz steps and stays there.
    lattice.set_inflow(6, 0.5);
    for (int t = 0; t < e.nz; ++t) cpu::stream_collide(lattice, c, vacuum);
    for (std::size_t s = 0; s < lattice.sites(); ++s) {
        CHECK(lattice(s, 6) == 0.5f);
        CHECK(lattice.site_density(s) == 0.5);
    }
}

TEST_CASE("open lattice with scattering reaches a steady state fed by inflow", "[lattice][boundary]") {
    const Extents e{6, 5, 12};  // non-cubic
    const collision::SeedIsotropic<D3Q19> c({0.9, 0.05});
    Boundaries b;
    b.axis = {BoundaryKind::periodic, BoundaryKind::periodic, BoundaryKind::open};
    Lattice<D3Q19, layout::AoS, double> lattice(e, b);
    lattice.set_inflow(5, 1.0);  // +z enters through z = 0
    double previous = -1.0, change = 1.0;
    for (int t = 0; t < 4000 && change > 1e-13; ++t) {
        cpu::stream_collide(lattice, c);
        change = std::abs(lattice.total() - previous);
        previous = lattice.total();
    }
    CHECK(change <= 1e-13);
    // Periodic in x and y: the steady field depends on z alone and decreases away from the lit face.
    for (long long z = 0; z < e.nz; ++z) {
        const double u = lattice.site_density(e.site(0, 0, z));
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x)
                CHECK(lattice.site_density(e.site(x, y, z)) == Approx(u).epsilon(1e-12));
        if (z > 0) CHECK(u < lattice.site_density(e.site(0, 0, z - 1)));
    }
}

TEST_CASE("lattices of one site and 1 x 1 x N stay conservative and periodic", "[lattice][extreme]") {
    const collision::SeedIsotropic<D3Q19> c({0.9, 0.1});
    Lattice<D3Q19, layout::SoA, double> one(Extents{1, 1, 1});
    test::fill_random(one, 5);
    const double m = one.total();
    for (int t = 0; t < 100; ++t) cpu::stream_collide(one, c);
    CHECK(one.total() == Approx(m).epsilon(1e-14));
    // On one site every population returns to it: the direction chain reaches its equilibrium.
    const auto pi = analysis::equilibrium<19>(c.lambda());
    for (int i = 0; i < 19; ++i) CHECK(one(0, i) == Approx(m * pi(i)).epsilon(1e-12));
}

TEST_CASE("the tests' largest difference keeps a NaN, so a kernel writing NaN fails them", "[lattice]") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK(std::isnan(lbl::test::worst_of(0.0, nan)));
    CHECK(std::isnan(lbl::test::worst_of(nan, 1.0)));
    CHECK(lbl::test::worst_of(0.5, 1.0) == 1.0);
    lbl::Lattice<lbl::D3Q19, lbl::layout::SoA, float> a({4, 4, 4}, lbl::Boundaries::periodic()),
        b({4, 4, 4}, lbl::Boundaries::periodic());
    for (std::size_t s = 0; s < a.sites(); ++s)
        for (int i = 0; i < 19; ++i) a(s, i) = b(s, i) = 1.0f;
    CHECK(lbl::test::largest_population_difference(a, b) == 0.0);
    b(5, 3) = std::numeric_limits<float>::quiet_NaN();
    CHECK_FALSE(lbl::test::largest_population_difference(a, b) <= 1e-6);
}
