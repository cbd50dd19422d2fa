// The discrete-ordinates slab against what is known exactly: Chandrasekhar's
// semi-infinite reflectance, energy conservation at albedo 1, Beer-Lambert,
// diffusion theory for a thick slab, its own convergence in the nodes, and the
// Monte Carlo reference. Each tolerance is stated with its check.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include <lbl/analysis/chandrasekhar.hpp>
#include <lbl/reference/monte_carlo.hpp>
#include <lbl/reference/slab_ordinates.hpp>

using Catch::Matchers::Contains;
using lbl::reference::slab_ordinates;
using lbl::reference::SlabSolution;

TEST_CASE("Slab ordinates: a thick isotropic slab reflects as the H-function says", "[slab_ordinates]") {
    // Thick enough to be semi-infinite to far below the tolerance: the slab
    // transmits 8e-10 at albedo 0.8 and tau 30; albedo 0.99 needs tau 200
    // (at tau 30 it still transmits 3e-3 and R is 1.2e-5 short); tau 1000
    // checks that modes anchored at the far face do not overflow. Measured
    // differences are below 2e-12; 1e-8 leaves room for other instruction sets.
    struct Case {
        double albedo, tau;
    };
    for (const Case c : {Case{0.8, 30.0}, Case{0.3, 30.0}, Case{0.99, 200.0}, Case{0.8, 1000.0}}) {
        const double exact = lbl::analysis::HFunction(c.albedo).normal_reflectance();
        const SlabSolution s = slab_ordinates(c.tau, c.albedo, 0.0);
        INFO("albedo " << c.albedo << " tau " << c.tau << ": R = " << s.R << ", H-function " << exact);
        CHECK(std::abs(s.R - exact) < 1e-8);
    }
    CHECK(std::abs(lbl::analysis::HFunction(0.8).normal_reflectance() - 0.2852545) < 1e-7);
}

TEST_CASE("Slab ordinates: without absorption R + T = 1", "[slab_ordinates]") {
    // Albedo 1 is extrapolated from two albedos just below; measured
    // |1 - R - T| <= 8e-12 on these cases, checked to 1e-9.
    for (double tau : {0.5, 1.0, 4.0, 16.0})
        for (double g : {0.0, 0.5, 0.85}) {
            const SlabSolution s = slab_ordinates(tau, 1.0, g);
            INFO("tau " << tau << " g " << g << ": R = " << s.R << ", T = " << s.T);
            CHECK(std::abs(s.R + s.T - 1) < 1e-9);
            CHECK(s.R > 0);
            CHECK(s.T_direct == std::exp(-tau));
        }
}

TEST_CASE("Slab ordinates: without scattering T is Beer-Lambert", "[slab_ordinates]") {
    for (double tau : {0.1, 1.0, 8.0}) {
        const SlabSolution s = slab_ordinates(tau, 0.0, 0.5);
        CHECK(s.R == 0);
        CHECK(s.T == std::exp(-tau));
        CHECK(s.T_direct == std::exp(-tau));
    }
}

TEST_CASE("Slab ordinates: a thick conservative slab transmits as diffusion theory says", "[slab_ordinates]") {
    // Diffusion with the extrapolation length 0.7104 is good to O(1 / tau): at
    // tau = 16 it is 1.9% above the exact T, checked to 2%. T itself is this
    // method's 0.0963685 (N = 64 and 128 agree to 1e-11), checked to 1e-6.
    constexpr double z_e = 0.7104;
    const double diffusion = (1 + z_e) / (16 + 2 * z_e);
    const SlabSolution s = slab_ordinates(16.0, 1.0, 0.0);
    INFO("T = " << s.T << ", diffusion " << diffusion);
    CHECK(std::abs(s.T - diffusion) < 0.02 * diffusion);
    CHECK(std::abs(s.T - 0.0963685) < 1e-6);
}

TEST_CASE("Slab ordinates: converged in the number of nodes", "[slab_ordinates]") {
    // Forward scattering needs the most nodes: 32 and 64 per hemisphere
    // measured 1.2e-8 apart in R, 2e-9 in T (16 and 64: 7e-6), checked to 1e-7.
    const SlabSolution fine = slab_ordinates(4.0, 0.9, 0.85, 64), coarse = slab_ordinates(4.0, 0.9, 0.85, 32);
    INFO("R " << fine.R << " vs " << coarse.R << ", T " << fine.T << " vs " << coarse.T);
    CHECK(std::abs(fine.R - coarse.R) < 1e-7);
    CHECK(std::abs(fine.T - coarse.T) < 1e-7);
}

TEST_CASE("Slab ordinates: continuous through the particular solution's resonance", "[slab_ordinates]") {
    // Isotropic scattering on N nodes has the eigenvalue -1 (the beam's decay
    // rate) at albedo 1 / sum_j w_j / (1 - x_j^2); the plain particular
    // solution divides by zero there (R came out 1.2e-5 off). Measured: R and
    // T are linear in the albedo over +-1e-6 to 1e-14, checked to 1e-10.
    const int n = 64;
    const lbl::analysis::GaussLegendre q(n);
    double sum = 0;
    for (int j = 0; j < n; ++j) sum += q.w[std::size_t(j)] / (1 - q.x[std::size_t(j)] * q.x[std::size_t(j)]);
    const double resonant = 1 / sum;
    for (double tau : {0.5, 4.0}) {
        const SlabSolution at = slab_ordinates(tau, resonant, 0.0, n);
        const SlabSolution below = slab_ordinates(tau, resonant * (1 - 1e-6), 0.0, n);
        const SlabSolution above = slab_ordinates(tau, resonant * (1 + 1e-6), 0.0, n);
        INFO("tau " << tau << ": R " << below.R << ", " << at.R << ", " << above.R);
        CHECK(std::abs(at.R - 0.5 * (below.R + above.R)) < 1e-10);
        CHECK(std::abs(at.T - 0.5 * (below.T + above.T)) < 1e-10);
    }
}

TEST_CASE("Slab ordinates: agree with the Monte Carlo reference", "[slab_ordinates][monte_carlo]") {
    struct Case {
        double tau, albedo, g;
        std::uint64_t seed;
    };
    for (const Case c : {Case{2.0, 0.9, 0.5, 21}, Case{1.0, 0.99, 0.85, 22}}) {
        const SlabSolution s = slab_ordinates(c.tau, c.albedo, c.g);
        const lbl::reference::SlabResult mc = lbl::reference::slab(c.tau, c.albedo, c.g, {1000000, 0, c.seed});
        INFO("tau " << c.tau << " albedo " << c.albedo << " g " << c.g << ": R " << s.R << " vs " << mc.R.value
                    << " +- " << mc.R.standard_error << ", T " << s.T << " vs " << mc.T.value << " +- "
                    << mc.T.standard_error);
        CHECK(std::abs(s.R - mc.R.value) < 3 * mc.R.standard_error);
        CHECK(std::abs(s.T - mc.T.value) < 3 * mc.T.standard_error);
    }
}

TEST_CASE("Slab ordinates: bad input is refused with the parameter named", "[slab_ordinates]") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(slab_ordinates(nan, 0.5, 0.0), std::invalid_argument);
    CHECK_THROWS_WITH(slab_ordinates(nan, 0.5, 0.0),
                      Contains("tau = nan is not a number; the valid range is (0, inf)"));
    CHECK_THROWS_WITH(slab_ordinates(0.0, 0.5, 0.0), Contains("tau = 0 is outside the valid range (0, inf)"));
    CHECK_THROWS_WITH(slab_ordinates(HUGE_VAL, 0.5, 0.0), Contains("tau = inf is outside the valid range (0, inf)"));
    CHECK_THROWS_AS(slab_ordinates(1.0, 1.5, 0.0), std::invalid_argument);
    CHECK_THROWS_WITH(slab_ordinates(1.0, 1.5, 0.0), Contains("albedo = 1.5 is outside the valid range [0, 1]"));
    CHECK_THROWS_AS(slab_ordinates(1.0, 0.5, 1.0), std::invalid_argument);
    CHECK_THROWS_WITH(slab_ordinates(1.0, 0.5, 1.0), Contains("g = 1 is outside the valid range (-1, 1)"));
    CHECK_THROWS_WITH(slab_ordinates(1.0, 0.5, 0.0, 1),
                      Contains("nodes_per_hemisphere = 1 is outside the valid range [2, inf)"));
}

TEST_CASE("Slab ordinates: too few nodes for a strongly peaked phase function are refused", "[slab_ordinates]") {
    // HG at g = 0.99 cut to 16 Legendre terms has discrete moments above 1:
    // the modes turn complex and the method does not apply.
    CHECK_THROWS_AS(slab_ordinates(1.0, 0.9, 0.99, 8), std::runtime_error);
    CHECK_THROWS_WITH(slab_ordinates(1.0, 0.9, 0.99, 8), Contains("complex eigenvalue") && Contains("use more nodes"));
    CHECK_NOTHROW(slab_ordinates(1.0, 0.9, 0.99, 64));
}
