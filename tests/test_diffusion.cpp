#include <catch2/catch.hpp>

#include <lbl/lattice.hpp>

using namespace lbl;

TEST_CASE("D1Q2: measured D within 0.5% of formula (5)", "[diffusion]") {
    for (double rho : {0.2, 0.5, 0.8, 0.95}) {
        const collision::TwoStream<D1Q2> c(rho);
        const double formula = analysis::diffusion_formula(c);
        // Flux correlations decay as (2 rho - 1)^t: t1 = 400 leaves < 1e-18 of them at rho = 0.95.
        const auto m = cpu::measure_diffusion<layout::SoA, float>(c, Extents{4096}, 400, 1200);
        INFO("rho = " << rho << " measured " << m.mean_diffusion << " formula " << formula);
        CHECK(std::abs(m.mean_diffusion - formula) / formula < 0.005);
    }
}

namespace {
// A periodic N x 1 x 1 lattice (and its rotations) carries the same x-displacement process as a
// cube, so each axis is measured over long times at little cost.
const std::array<Extents, 3> lines{Extents{1024, 1, 1}, Extents{1, 1024, 1}, Extents{1, 1, 1024}};
}  // namespace

TEST_CASE("D3Q19: measured D within 0.5% of formula (8)", "[diffusion]") {
    // sigma_a = 0 and > 0; sigma_t < 1, = 1 and > 1; the nearly ballistic sigma_t = 0.1.
    const std::vector<ScatteringCoefficients> cases{{1.0, 0.0}, {0.9, 0.1}, {0.5, 0.0},
                                                    {1.5, 0.1}, {1.2, 0.3}, {0.1, 0.0}};
    for (const auto& s : cases) {
        const collision::SeedIsotropic<D3Q19> c(s);
        const double formula = analysis::diffusion_formula(c);
        for (int a = 0; a < 3; ++a) {
            const auto m = cpu::measure_diffusion<layout::SoA, float>(c, lines[a], 200, 600);
            INFO("sigma_s = " << s.sigma_s << " sigma_a = " << s.sigma_a << " axis " << a << " measured "
                              << m.diffusion[a] << " formula " << formula);
            CHECK(std::abs(m.diffusion[a] - formula) / formula < 0.005);
        }
    }
    // And in a cube, where the pulse spreads in all three directions at once.
    for (const ScatteringCoefficients s : {ScatteringCoefficients{0.9, 0.1}, ScatteringCoefficients{1.5, 0.1}}) {
        const collision::SeedIsotropic<D3Q19> c(s);
        const double formula = analysis::diffusion_formula(c);
        const auto m = cpu::measure_diffusion<layout::AoS, float>(c, Extents{48, 48, 48}, 15, 45);
        for (int a = 0; a < 3; ++a) CHECK(std::abs(m.diffusion[a] - formula) / formula < 0.005);
    }
}

TEST_CASE("Green-Kubo D from Lambda equals the closed forms to 1e-9", "[diffusion]") {
    for (double rho : {0.05, 0.2, 0.5, 0.8, 0.95, 0.999}) {
        const collision::TwoStream<D1Q2> c(rho);
        CHECK(std::abs(analysis::diffusion_numeric(c) - analysis::diffusion_formula(c)) <
              1e-9 * analysis::diffusion_formula(c));
    }
    // The reference values of the seed's model (lattice units).
    const std::vector<std::pair<ScatteringCoefficients, double>> known{
        {{0.9, 0.1}, 0.227273}, {{1.0, 0.0}, 0.25}, {{0.1, 0.0}, 4.75}, {{1.5, 0.1}, 0.0568182}};
    for (const auto& [s, d] : known) {
        const collision::SeedIsotropic<D3Q19> c(s);
        CHECK(analysis::diffusion_formula(c) == Approx(d).margin(5e-7));  // six digits given
        for (int a = 0; a < 3; ++a)
            CHECK(std::abs(analysis::diffusion_numeric(c, a) - analysis::diffusion_formula(c)) <
                  1e-9 * analysis::diffusion_formula(c));
    }
    for (double ss : {0.01, 0.3, 1.0, 1.7})
        for (double sa : {0.0, 0.05, 0.25}) {
            const collision::SeedIsotropic<D3Q19> c({ss, sa});
            CHECK(std::abs(analysis::diffusion_numeric(c) - analysis::diffusion_formula(c)) <
                  1e-9 * analysis::diffusion_formula(c));
        }
}

TEST_CASE("a uniform density d gives formula (8) with sigma_t scaled by d", "[diffusion]") {
    // I + d Omega keeps the equilibrium and makes the flux decay by (1 - d sigma_t) per step, so
    // D = (2 / (d sigma_t) - 1) / (4 (1 + sigma_a)).
    const collision::SeedIsotropic<D3Q19> c({0.9, 0.1});
    const double d = 0.6;
    const double expected = (2.0 / (d * 1.0) - 1.0) / (4.0 * 1.1);
    const double numeric = analysis::diffusion_numeric(c, 0, d);
    CHECK(std::abs(numeric - expected) < 1e-9 * expected);

    const Extents e{600, 1, 1};
    const DensityField<double> field(e, std::vector<double>(e.sites(), d));
    Lattice<D3Q19, layout::SoA, double> lattice(e);
    const auto pi = analysis::equilibrium<19>(lambda_at_density(c, d));
    std::array<double, 19> f{};
    for (int i = 0; i < 19; ++i) f[i] = pi(i);
    lattice.set_site(e.site(300, 0, 0), f);
    for (int t = 0; t < 100; ++t) cpu::stream_collide(lattice, c, field);
    const double v1 = analysis::pulse_variance(lattice, 0, 300);
    for (int t = 100; t < 400; ++t) cpu::stream_collide(lattice, c, field);
    const double v2 = analysis::pulse_variance(lattice, 0, 300);
    CHECK((v2 - v1) / 600.0 == Approx(expected).epsilon(1e-9));
}

TEST_CASE("anisotropic HG: pulse D equals Green-Kubo, forward scattering diffuses faster", "[diffusion]") {
    double previous = 0.0;
    for (double g : {-0.5, 0.0, 0.5, 0.8}) {
        const collision::SeedAnisotropic<D3Q19> c({0.9, 0.1}, phase::HenyeyGreenstein(g));
        const double numeric = analysis::diffusion_numeric(c);
        INFO("g = " << g);
        for (int a = 0; a < 3; ++a) {
            const auto m = cpu::measure_diffusion<layout::AoS, double>(c, lines[a], 300, 800);
            CHECK(m.diffusion[a] == Approx(numeric).epsilon(1e-6));
        }
        CHECK(numeric > previous);
        previous = numeric;
    }
}
