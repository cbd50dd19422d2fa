#include <catch2/catch.hpp>

#include <cmath>

#include <lbl/analysis/flux.hpp>
#include <lbl/analysis/guard.hpp>
#include <lbl/analysis/stability.hpp>
#include <lbl/backend/cpu/stream_collide.hpp>
#include <lbl/collision/seed_anisotropic.hpp>
#include <lbl/collision/seed_isotropic.hpp>
#include <lbl/collision/two_stream.hpp>
#include <lbl/collision/vacuum.hpp>
#include <lbl/descriptor/d1q2.hpp>
#include <lbl/descriptor/d3q19.hpp>
#include <lbl/descriptor/d3q27.hpp>
#include <lbl/scene/steady_state.hpp>

using namespace lbl;

namespace {

// A collision that creates light: every population grows by 10% per step.
struct Amplifier {
    using descriptor = D1Q2;
    static constexpr int q = 2;
    [[nodiscard]] Matrix<D1Q2> lambda() const { return 1.1 * Matrix<D1Q2>::Identity(); }
    template <class V>
    void collide(std::array<V, q>& f, const V& density) const {
        for (auto& v : f) v = v + density * V(0.1) * v;
    }
};

}  // namespace

TEST_CASE("von Neumann: D1Q2 over rho, as the local eigenvalue 2 rho - 1 predicts", "[stability]") {
    const auto ballistic = analysis::von_neumann(collision::TwoStream<D1Q2>(1 - 1e-6));
    CHECK(ballistic.verdict == analysis::Verdict::stable);
    CHECK(ballistic.spectral_radius == Approx(1.0).epsilon(1e-12));
    const auto half = analysis::von_neumann(collision::TwoStream<D1Q2>(0.5));
    CHECK(half.verdict == analysis::Verdict::stable);
    CHECK(half.oscillation == Approx(0.0).margin(1e-12));
    const auto reversing = analysis::von_neumann(collision::TwoStream<D1Q2>(1e-6));
    CHECK(reversing.verdict == analysis::Verdict::oscillating);
    CHECK(reversing.oscillation == Approx(1 - 2e-6).epsilon(1e-9));
    CHECK(reversing.spectral_radius <= 1 + 1e-12);
    CHECK_THAT(reversing.reason, Catch::Matchers::Contains("alternates in sign"));
}

TEST_CASE("von Neumann: D3Q19 over sigma_t, stable throughout, oscillating near 2", "[stability]") {
    for (const auto& [s, a] : {std::pair{1e-6, 0.0}, {0.9, 0.1}, {1.0, 0.0}, {0.0, 0.3}}) {
        const auto r = analysis::von_neumann(collision::SeedIsotropic<D3Q19>({s, a}), 1.0, 8);
        INFO("sigma_s " << s << ", sigma_a " << a << ": " << r.reason);
        CHECK(r.verdict == analysis::Verdict::stable);
        CHECK(r.spectral_radius <= 1 + 1e-9);
        CHECK(r.spectral_radius >= 1 - 1e-9);  // k = 0 conserves photons
    }
    const auto stiff = analysis::von_neumann(collision::SeedIsotropic<D3Q19>({1.999, 0.0}), 1.0, 8);
    INFO(stiff.reason);
    CHECK(stiff.verdict == analysis::Verdict::oscillating);
    CHECK(stiff.oscillation == Approx(0.999).epsilon(1e-9));  // the flux decays by 1 - sigma_t
    CHECK(stiff.min_entry < 0);                               // 1 - sigma_t + sigma_s / 24 < 0
    CHECK_THAT(stiff.reason, Catch::Matchers::Contains("negative entry"));
}

TEST_CASE("von Neumann: HG from -0.99 to 0.999 and density 0 (pure streaming)", "[stability]") {
    for (double g : {-0.99, 0.0, 0.99, 0.999}) {
        const auto r = analysis::von_neumann(collision::SeedAnisotropic<D3Q19>({0.9, 0.1}, phase::HenyeyGreenstein(g)),
                                             1.0, 6);
        INFO("g = " << g << ": " << r.reason);
        CHECK(r.verdict != analysis::Verdict::unstable);
        CHECK(r.spectral_radius <= 1 + 1e-9);
    }
    // At density 0 every G(k) is a unitary shift: all eigenvalues on the unit circle.
    const auto vacuum = analysis::von_neumann(collision::SeedIsotropic<D3Q19>({0.9, 0.1}), 0.0, 6);
    CHECK(vacuum.spectral_radius == Approx(1.0).epsilon(1e-12));
    CHECK(vacuum.verdict == analysis::Verdict::stable);
}

TEST_CASE("von Neumann: a collision that creates light is unstable, with the reason", "[stability]") {
    const auto r = analysis::von_neumann(Amplifier{});
    CHECK(r.verdict == analysis::Verdict::unstable);
    CHECK(r.spectral_radius == Approx(1.1).epsilon(1e-12));
    CHECK_THAT(r.reason, Catch::Matchers::Contains("grows by 1.1 per step"));
}

TEST_CASE("Validation: unstable settings are refused with the reason, oscillating ones warned about", "[stability]") {
    CHECK_THROWS_WITH(analysis::require_stable(Amplifier{}, "amplifier"),
                      Catch::Matchers::Contains("amplifier: unstable") && Catch::Matchers::Contains("grows by 1.1"));
    const auto stiff = analysis::require_stable(collision::SeedIsotropic<D3Q19>({1.999, 0.0}), "sigma_s = 1.999");
    const std::string warning = analysis::stability_warning(stiff, "sigma_s = 1.999");
    CHECK_THAT(warning, Catch::Matchers::Contains("stable but oscillating") &&
                            Catch::Matchers::Contains("factor 0.999 per step") &&
                            Catch::Matchers::Contains("6905 steps to fall to 1e-3"));
    const auto calm = analysis::require_stable(collision::SeedIsotropic<D3Q19>({0.9, 0.1}), "calm");
    CHECK(calm.verdict == analysis::Verdict::stable);
    CHECK(analysis::stability_warning(calm, "calm").empty());
    // rho near 0 on D1Q2: allowed, with the decay factor named.
    const auto reversing = analysis::require_stable(collision::TwoStream<D1Q2>(1e-3), "rho = 0.001");
    CHECK_THAT(analysis::stability_warning(reversing, "rho = 0.001"), Catch::Matchers::Contains("factor 0.998"));
}

TEST_CASE("Guard: a NaN is named by step and site, wherever streaming has carried it", "[stability][guard]") {
    const Extents e{6, 5, 4};
    Lattice<D3Q19, layout::SoA, double> lattice(e);
    lattice.fill(0.1);
    lattice(e.site(2, 3, 1), 7) = std::nan("");  // direction (+1, +1, 0)
    analysis::RunGuard guard(e, {.inflow_per_step = 0.0});
    CHECK_THROWS_WITH(guard.check(lattice.site_densities(), 0),
                      Catch::Matchers::Contains("after step 0 site (2, 3, 1) holds nan") &&
                          Catch::Matchers::Contains("the first of 1 non-finite sites"));
    // In vacuum the NaN streams along c_7 and nowhere else.
    cpu::stream_collide(lattice, collision::Vacuum<D3Q19>{});
    cpu::stream_collide(lattice, collision::Vacuum<D3Q19>{});
    analysis::RunGuard later(e, {.inflow_per_step = 0.0});
    try {
        later.check(lattice.site_densities(), 2);
        FAIL("the guard let a NaN through");
    } catch (const analysis::NumericalFailure& failure) {
        CHECK(failure.step() == 2);
        CHECK(failure.site() == std::array<long long, 3>{4, 5 % 5, 1});
    }
    const std::vector<float> inf{1.0f, INFINITY, 2.0f};
    analysis::RunGuard row({3, 1, 1});
    CHECK_THROWS_WITH(row.check(inf, 9), Catch::Matchers::Contains("after step 9 site (1, 0, 0) holds inf"));
}

TEST_CASE("Guard: growth of the total beyond the inflow stops the run at the step it shows", "[stability][guard]") {
    const Extents e{16, 1, 1};
    Lattice<D1Q2, layout::SoA, double> lattice(e);
    lattice.fill(1.0);
    analysis::RunGuard guard(e, {.inflow_per_step = 0.0});
    guard.check(lattice.site_densities(), 0);
    cpu::stream_collide(lattice, Amplifier{});
    try {
        guard.check(lattice.site_densities(), 1);
        FAIL("the guard let a growing total through");
    } catch (const analysis::NumericalFailure& failure) {
        CHECK(failure.step() == 1);
        CHECK_THAT(std::string(failure.what()), Catch::Matchers::Contains("unstable: between steps 0 and 1") &&
                                                    Catch::Matchers::Contains("grew from 32 to 35.2"));
    }
    // Conserving runs pass, and so does an open lattice filling up at exactly its inflow.
    const Extents box{5, 4, 3};
    Lattice<D3Q19, layout::SoA, float> open(box, Boundaries::open());
    std::array<double, 19> inflow{};
    for (int i = 1; i < 19; ++i) open.set_inflow(i, inflow[i] = 0.01 * i);
    const double per_step = analysis::inflow_per_step<D3Q19>(box, open.boundaries(), inflow);
    analysis::RunGuard filling(box, {.inflow_per_step = per_step});
    filling.check(open.site_densities(), 0);
    cpu::stream_collide(open, collision::Vacuum<D3Q19>{});
    CHECK(open.total() == Approx(per_step).epsilon(1e-6));  // an empty box gains exactly the inflow
    for (int t = 2; t <= 30; ++t) {
        cpu::stream_collide(open, collision::SeedIsotropic<D3Q19>({0.9, 0.1}));
        CHECK_NOTHROW(filling.check(open.site_densities(), t));
    }
}

TEST_CASE("Guard in the steady-state iteration: a diverging run ends with the step and site", "[stability][guard]") {
    struct Diverging {
        long long steps = 0;
        void advance(long long n) { steps += n; }
        void density(std::vector<float>& rho) const {
            rho.assign(12, 1.0f);
            if (steps >= 30) rho[5] = NAN;
        }
        [[nodiscard]] std::size_t sites() const { return 12; }
        [[nodiscard]] Extents extents() const { return {3, 2, 2}; }
    } stepper;
    scene::SteadyStateSettings settings;
    settings.progress = 0;
    settings.min_steps = 100;  // a constant field has converged at once otherwise
    CHECK_THROWS_WITH(scene::iterate_to_steady_state(stepper, settings),
                      Catch::Matchers::Contains("after step 30 site (2, 1, 0) holds nan") &&
                          Catch::Matchers::Contains("last check, after step 20, was finite"));
}

TEMPLATE_TEST_CASE("Guard: the closed-form inflow per step equals the flux budget's, site by site",
                   "[stability][guard]", D3Q19, D3Q27) {
    // analysis::inflow_per_step (for the guard) counts the sites whose upstream neighbour is past an
    // open face; flux_balance measures the inflow site by site. Mixed boundaries, uneven extents.
    using D = TestType;
    const Extents e{5, 4, 3};
    for (const auto& periodic : {std::array{false, false, false}, std::array{true, false, false},
                                 std::array{false, true, true}, std::array{true, true, false}}) {
        Boundaries b = Boundaries::open();
        for (int a = 0; a < 3; ++a)
            if (periodic[a]) b.axis[a] = BoundaryKind::periodic;
        Lattice<D, layout::SoA, double> lattice(e, b);
        std::array<double, D::q> inflow{};
        for (int i = 1; i < D::q; ++i) lattice.set_inflow(i, inflow[i] = 0.01 * i + 0.003 * (i % 5));
        const double closed = analysis::inflow_per_step<D>(e, b, inflow);
        const double measured = analysis::flux_balance(lattice, collision::Vacuum<D>{}).inflow;
        INFO("periodic x, y, z: " << periodic[0] << periodic[1] << periodic[2]);
        CHECK(closed == Approx(measured).epsilon(1e-14));
        CHECK(closed > 0.0);
    }
}
