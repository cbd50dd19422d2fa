#include <catch2/catch.hpp>

#include <lbl/analysis/stability.hpp>
#include <lbl/collision/seed_anisotropic.hpp>
#include <lbl/collision/seed_isotropic.hpp>
#include <lbl/collision/two_stream.hpp>
#include <lbl/descriptor/d1q2.hpp>
#include <lbl/descriptor/d3q19.hpp>

using namespace lbl;

namespace {

// A collision that creates light: every population grows by 10% per step.
struct Amplifier {
    using descriptor = D1Q2;
    static constexpr int q = 2;
    static constexpr bool isotropic = true;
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
    CHECK(stiff.min_entry < 0);                                // 1 - sigma_t + sigma_s / 24 < 0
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
