#include <catch2/catch.hpp>

#include <array>
#include <cmath>

#include <lbl/scene/cloud_generator.hpp>

using namespace lbl;

TEST_CASE("the automaton's transitions spread sideways and up, never down", "[cloud]") {
    scene::CloudAutomaton a(Extents{16, 16, 16});
    std::fill(a.hum.begin(), a.hum.end(), 1);
    a.act[a.extents.site(8, 8, 8)] = 1;
    for (int t = 0; t < 10; ++t) a.step();
    bool below = false, above = false, side = false;
    for (long long z = 0; z < 16; ++z)
        for (long long y = 0; y < 16; ++y)
            for (long long x = 0; x < 16; ++x) {
                if (!a.cld[a.extents.site(x, y, z)]) continue;
                below = below || z < 8;
                above = above || z > 8;
                side = side || (z == 8 && x != 8);
            }
    CHECK_FALSE(below);
    CHECK(above);
    CHECK(side);
    // hum is used up where the transition passed, cld keeps it.
    CHECK_FALSE(a.hum[a.extents.site(8, 8, 8)]);
    CHECK(a.cld[a.extents.site(8, 8, 8)]);
}

TEST_CASE("generated clouds are deterministic, in [0, 1], and shaped by the ellipsoids", "[cloud]") {
    scene::CloudParameters p;
    p.extents = Extents{32, 32, 24};
    p.p_act = 0.01;
    const auto a = scene::generate_cloud(p);
    const auto b = scene::generate_cloud(p);
    CHECK(a.values() == b.values());
    p.seed = 2;
    CHECK(scene::generate_cloud(p).values() != a.values());
    const auto [lo, hi] = std::minmax_element(a.values().begin(), a.values().end());
    CHECK(*lo >= 0.0f);
    CHECK(*hi == 1.0f);
    // Dense near the ellipsoid's centre, empty in the corners far outside it.
    double centre = 0.0, corner = 0.0;
    for (long long z = 10; z < 14; ++z)
        for (long long y = 14; y < 18; ++y)
            for (long long x = 14; x < 18; ++x) centre += a[p.extents.site(x, y, z)];
    for (long long z = 0; z < 3; ++z)
        for (long long y = 0; y < 3; ++y)
            for (long long x = 0; x < 3; ++x) corner += a[p.extents.site(x, y, z)];
    CHECK(centre > 0.0);
    CHECK(corner == 0.0);
}

TEST_CASE("cloud parameters are validated", "[cloud][validation]") {
    scene::CloudParameters p;
    p.p_hum = 1.5;
    CHECK_THROWS_WITH(scene::generate_cloud(p), Catch::Matchers::Contains("p_hum = 1.5"));
    p = {};
    p.ellipsoids[0].radii[1] = 0.0;
    CHECK_THROWS_WITH(scene::generate_cloud(p), Catch::Matchers::Contains("ellipsoid radius = 0"));
    p = {};
    p.time_window = 100;
    CHECK_THROWS_WITH(scene::generate_cloud(p), Catch::Matchers::Contains("time_window = 100"));
}

TEST_CASE("a generated cloud never grows below its seeded base", "[cloud]") {
    for (std::uint64_t seed : {1u, 7u}) {
        scene::CloudParameters p = scene::cumulus(Extents{40, 40, 40}, seed);
        const auto cloud = scene::generate_cloud(p);
        // The base: the lowest cell any ellipsoid seeds (weight > 0); smoothing may reach r cells lower.
        long long base = p.extents.nz, lowest = p.extents.nz;
        for (long long z = 0; z < p.extents.nz; ++z)
            for (long long y = 0; y < p.extents.ny; ++y)
                for (long long x = 0; x < p.extents.nx; ++x) {
                    if (scene::ellipsoid_weight(p, x, y, z) > 0.0) base = std::min(base, z);
                    if (cloud[p.extents.site(x, y, z)] > 0.0f) lowest = std::min(lowest, z);
                }
        INFO("seed " << seed << ": base " << base << ", lowest cloud cell " << lowest);
        REQUIRE(lowest < p.extents.nz);
        CHECK(lowest >= base - p.smoothing_radius);
        // The same seed gives the same cloud, bit for bit.
        CHECK(scene::generate_cloud(p).values() == cloud.values());
    }
}

TEST_CASE("the generator's counter-based random numbers are uniform and independent", "[cloud]") {
    const scene::CloudRandom a(1, 0, 0), b(1, 0, 1), c(2, 0, 0), d(1, 1, 0);
    constexpr int n = 200000, bins = 16;
    std::array<int, bins> count{};
    double mean = 0.0, ab = 0.0, ac = 0.0, ad = 0.0, next = 0.0;
    int outside = 0;
    for (std::size_t s = 0; s < n; ++s) {
        const double u = a(s);
        if (u < 0.0 || u >= 1.0) {
            ++outside;
            continue;
        }
        ++count[std::size_t(u * bins)];
        mean += u / n;
        // Correlations, of centred values, with the other streams and with the neighbouring site.
        ab += (u - 0.5) * (b(s) - 0.5) / n;
        ac += (u - 0.5) * (c(s) - 0.5) / n;
        ad += (u - 0.5) * (d(s) - 0.5) / n;
        next += (u - 0.5) * (a(s + 1) - 0.5) / n;
    }
    double chi2 = 0.0;
    for (int k : count) chi2 += std::pow(k - double(n) / bins, 2) / (double(n) / bins);
    REQUIRE(outside == 0);
    INFO("mean " << mean << ", chi^2 " << chi2 << " over " << bins - 1 << " degrees of freedom");
    CHECK(std::abs(mean - 0.5) < 0.003);  // 4.6 standard deviations of the mean
    CHECK(chi2 < 45.0);                   // p < 1e-4 for 15 degrees of freedom
    // A correlation's standard deviation over n draws is 1 / (12 sqrt(n)) = 1.9e-4.
    for (double r : {ab, ac, ad, next}) CHECK(std::abs(r) < 1e-3);
    // The same counter, the same number: what makes a block of the lattice draw as the whole.
    CHECK(a(12345) == scene::CloudRandom(1, 0, 0)(12345));
}
