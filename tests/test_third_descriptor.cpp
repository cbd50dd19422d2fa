// A velocity set the library does not ship, written in this file as one type,
// runs through the same collisions, kernel, layouts and analysis.
#include <catch2/catch.hpp>

#include "helpers.hpp"

using namespace lbl;

namespace {

struct D3Q7 {
    static constexpr std::string_view name = "D3Q7";
    static constexpr int d = 3;
    static constexpr int q = 7;
    static constexpr std::array<std::array<int, 3>, 7> c{
        {{0, 0, 0}, {+1, 0, 0}, {-1, 0, 0}, {0, +1, 0}, {0, -1, 0}, {0, 0, +1}, {0, 0, -1}}};
    static constexpr std::array<int, 7> opposite{0, 2, 1, 4, 3, 6, 5};
    static constexpr double w = 1.0 / 6.0;
    static constexpr std::array<double, 7> weight{0.0, w, w, w, w, w, w};
};

struct D2Q9 {
    static constexpr std::string_view name = "D2Q9";
    static constexpr int d = 2;
    static constexpr int q = 9;
    static constexpr std::array<std::array<int, 2>, 9> c{
        {{0, 0}, {+1, 0}, {-1, 0}, {0, +1}, {0, -1}, {+1, +1}, {-1, -1}, {+1, -1}, {-1, +1}}};
    static constexpr std::array<int, 9> opposite{0, 2, 1, 4, 3, 6, 5, 8, 7};
    static constexpr std::array<double, 9> weight{0.0, 0.2, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05, 0.05};
};

}  // namespace

TEST_CASE("a test-defined D3Q7 conserves photons through the seed collisions", "[descriptor][third]") {
    STATIC_REQUIRE(Descriptor<D3Q7>);
    const Extents e{9, 7, 5};
    const auto density = test::random_density<double>(e, 3);
    const collision::SeedIsotropic<D3Q7> iso({0.8, 0.15});
    const collision::SeedAnisotropic<D3Q7> hg({0.8, 0.15}, phase::HenyeyGreenstein(0.6));
    Lattice<D3Q7, layout::AoS, double> a(e);
    Lattice<D3Q7, layout::SoA, double> b(e);
    test::fill_random(a, 11);
    test::fill_random(b, 11);
    const double mass = a.total();
    for (int t = 0; t < 300; ++t) {
        cpu::stream_collide(a, iso, density);
        cpu::stream_collide(b, hg, density);
    }
    CHECK(std::abs(a.total() - mass) / mass < 1e-12);
    CHECK(std::abs(b.total() - mass) / mass < 1e-12);
}

TEST_CASE("a test-defined D3Q7: pulse diffusion equals the Green-Kubo D of its Lambda", "[descriptor][third]") {
    const collision::SeedIsotropic<D3Q7> c({1.0, 0.0});
    // Seed model on D3Q7: flux decays by (1 - sigma_t); D = <c_x^2> (2 - sigma_t) / (2 sigma_t) = 1/6.
    CHECK(analysis::diffusion_numeric(c, 0) == Approx(1.0 / 6.0).epsilon(1e-12));
    const auto m = cpu::measure_diffusion<layout::SoA, double>(c, Extents{40, 40, 40}, 10, 40);
    for (int a = 0; a < 3; ++a) CHECK(m.diffusion[a] == Approx(1.0 / 6.0).epsilon(1e-6));
}

TEST_CASE("a test-defined D2Q9 runs the seed models", "[descriptor][third]") {
    STATIC_REQUIRE(Descriptor<D2Q9>);
    const collision::SeedIsotropic<D2Q9> iso({1.2, 0.1});
    const collision::SeedAnisotropic<D2Q9> hg({0.9, 0.05}, phase::HenyeyGreenstein(0.4));
    const auto cube = cpu::measure_diffusion<layout::AoS, double>(iso, Extents{64, 64, 1}, 30, 80);
    for (int axis = 0; axis < 2; ++axis) {
        CHECK(cube.diffusion[axis] == Approx(analysis::diffusion_numeric(iso, axis)).epsilon(1e-6));
        const Extents line = axis == 0 ? Extents{800, 1, 1} : Extents{1, 800, 1};
        const auto m2 = cpu::measure_diffusion<layout::SoA, double>(hg, line, 200, 600);
        CHECK(m2.diffusion[axis] == Approx(analysis::diffusion_numeric(hg, axis)).epsilon(1e-6));
        CHECK(std::abs(m2.mass_end - m2.mass_start) < 1e-12);
    }
}
