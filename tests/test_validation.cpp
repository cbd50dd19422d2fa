#include <catch2/catch.hpp>

#include <lbl/lattice.hpp>

using namespace lbl;
using Catch::Matchers::Contains;

TEST_CASE("bad parameters throw invalid_argument naming parameter, value and range", "[validation]") {
    using TS = collision::TwoStream<D1Q2>;
    using SI = collision::SeedIsotropic<D3Q19>;
    const double nan = std::nan("");
    CHECK_THROWS_WITH(TS(0.0), Contains("rho = 0") && Contains("(0, 1)"));
    CHECK_THROWS_WITH(TS(1.0), Contains("rho = 1") && Contains("(0, 1)"));
    CHECK_THROWS_WITH(TS(nan), Contains("rho = nan is not a number"));
    CHECK_THROWS_AS(TS(-0.5), std::invalid_argument);

    CHECK_THROWS_WITH(SI({-0.1, 0.1}), Contains("sigma_s = -0.1") && Contains("[0, 2)"));
    CHECK_THROWS_WITH(SI({0.5, -0.2}), Contains("sigma_a = -0.2"));
    CHECK_THROWS_WITH(SI({1.5, 0.5}), Contains("sigma_t = sigma_s + sigma_a = 2") && Contains("(0, 2)"));
    CHECK_THROWS_WITH(SI({0.0, 0.0}), Contains("sigma_t = sigma_s + sigma_a = 0"));
    CHECK_THROWS_WITH(SI({nan, 0.1}), Contains("sigma_s = nan"));
    CHECK_THROWS_WITH(SI({0.5, HUGE_VAL}), Contains("sigma_a = inf"));
    CHECK_THROWS_WITH(SI({0.2, 1.2}), Contains("sigma_a = 1.2 is outside the valid range [0, 1)"));
    using HG = collision::SeedAnisotropic<D3Q19>;
    CHECK_THROWS_WITH(HG({1.5, 0.1}, phase::HenyeyGreenstein(-0.9)),
                      Contains("sigma_s = 1.5, sigma_a = 0.1, g = -0.9") && Contains("unstable"));
    CHECK_NOTHROW(HG({1.5, 0.1}, phase::HenyeyGreenstein(0.9)));
    CHECK_NOTHROW(HG({0.9, 0.1}, phase::HenyeyGreenstein(-0.9)));
    CHECK_NOTHROW(SI({1.9, 0.0}));

    CHECK_THROWS_WITH(phase::HenyeyGreenstein(1.0), Contains("g = 1") && Contains("(-1, 1)"));
    CHECK_THROWS_WITH(phase::HenyeyGreenstein(-1.0), Contains("g = -1"));
    CHECK_THROWS_WITH(phase::HenyeyGreenstein(nan), Contains("g = nan"));
    CHECK_NOTHROW(phase::HenyeyGreenstein(0.999));
}

TEST_CASE("bad sizes and fields are refused before anything is allocated", "[validation]") {
    using Lat = Lattice<D3Q19, layout::SoA, float>;
    CHECK_THROWS_WITH(Lat(Extents{0, 4, 4}), Contains("nx = 0 must be positive"));
    CHECK_THROWS_WITH(Lat(Extents{4, -3, 4}), Contains("ny = -3 must be positive"));
    CHECK_THROWS_WITH(Lat(Extents{1 << 20, 1 << 20, 1 << 20}), Contains("more than 2^40 sites"));
    CHECK_THROWS_WITH((Lattice<D1Q2, layout::SoA, float>(Extents{8, 2, 1}, Boundaries::open())),
                      Contains("axis 1, so that axis must be periodic"));

    Lat lattice(Extents{4, 4, 4});
    CHECK_THROWS_WITH(lattice.set_inflow(3, -1.0), Contains("inflow[3] = -1"));
    CHECK_THROWS_WITH(lattice.set_inflow(3, std::nan("")), Contains("inflow[3] = nan"));

    std::vector<float> v(64, 0.5f);
    v[4 * 4 * 2 + 4 * 1 + 3] = 1.5f;
    CHECK_THROWS_WITH(DensityField<float>(Extents{4, 4, 4}, v),
                      Contains("density at site (3, 1, 2) = 1.5 is outside the valid range [0, 1]"));
    v[4 * 4 * 2 + 4 * 1 + 3] = std::nanf("");
    CHECK_THROWS_WITH(DensityField<float>(Extents{4, 4, 4}, v), Contains("is not a number"));
    CHECK_THROWS_WITH(DensityField<float>(Extents{4, 4, 3}, std::vector<float>(64, 0.5f)),
                      Contains("64 values for a lattice of 4 x 4 x 3 = 48 sites"));

    const DensityField<float> wrong_size(Extents{4, 4, 3}, std::vector<float>(48, 0.5f));
    const collision::SeedIsotropic<D3Q19> c({0.9, 0.1});
    CHECK_THROWS_WITH(cpu::stream_collide(lattice, c, wrong_size), Contains("does not match the lattice size"));
    CHECK(lattice.steps() == 0);
}
