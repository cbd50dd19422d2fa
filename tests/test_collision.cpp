#include <catch2/catch.hpp>

#include "helpers.hpp"

using namespace lbl;

namespace {

template <class C>
void check_collide_matches_lambda(const C& c, unsigned seed) {
    constexpr int q = C::descriptor::q;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 20; ++trial) {
        std::array<double, q> f;
        Eigen::Matrix<double, q, 1> v;
        for (int i = 0; i < q; ++i) v(i) = f[i] = u(rng);
        const double density = trial == 0 ? 1.0 : trial == 1 ? 0.0 : u(rng);
        const Eigen::Matrix<double, q, 1> expected = lambda_at_density(c, density) * v;
        c.collide(f, density);
        for (int i = 0; i < q; ++i) CHECK(f[i] == Approx(expected(i)).epsilon(1e-13).margin(1e-14));
    }
}

}  // namespace

TEST_CASE("two-stream Lambda is equation (1)", "[collision]") {
    const collision::TwoStream<D1Q2> c(0.3);
    const Matrix<D1Q2> m = c.lambda();
    CHECK(m(0, 0) == 0.3);
    CHECK(m(1, 1) == 0.3);
    CHECK(m(0, 1) == Approx(0.7));
    CHECK(m(1, 0) == Approx(0.7));
    const Eigen::Vector2cd eig = (m - Matrix<D1Q2>::Identity()).eigenvalues();
    const double lo = std::min(eig(0).real(), eig(1).real()), hi = std::max(eig(0).real(), eig(1).real());
    CHECK(lo == Approx(2 * 0.3 - 2));  // Omega's eigenvalues 0 and 2 rho - 2
    CHECK(hi == Approx(0.0).margin(1e-15));
    check_collide_matches_lambda(c, 1);
}

TEST_CASE("seed isotropic Lambda is equations (6)-(7)", "[collision]") {
    const double ss = 0.7, sa = 0.2, st = ss + sa;
    const collision::SeedIsotropic<D3Q19> c({ss, sa});
    const Matrix<D3Q19> m = c.lambda();
    CHECK(m(0, 0) == 0.0);
    for (int j = 1; j < 19; ++j) CHECK(m(0, j) == sa);
    for (int i = 1; i < 19; ++i) {
        const double w = i <= 6 ? 1.0 / 12.0 : 1.0 / 24.0;
        CHECK(m(i, 0) == w);
        for (int j = 1; j < 19; ++j) {
            if (i == j) CHECK(m(i, i) == Approx(1.0 - st + ss * w).epsilon(1e-15));
            else CHECK(m(i, j) == Approx(ss * w).epsilon(1e-15));
        }
    }
    for (int j = 0; j < 19; ++j) CHECK(m.col(j).sum() == Approx(1.0).epsilon(1e-15));
    check_collide_matches_lambda(c, 2);
    // At density d the seed's Lambda is I + d (Lambda - I): written out from equations (6)-(7).
    for (const double d : {0.0, 0.37, 1.0}) {
        const Matrix<D3Q19> at = lambda_at_density(c, d);
        for (int i = 0; i < 19; ++i)
            for (int j = 0; j < 19; ++j) {
                const double w = i == 0 ? 0.0 : i <= 6 ? 1.0 / 12.0 : 1.0 / 24.0;
                const double full = i == 0 ? (j == 0 ? 0.0 : sa) : j == 0 ? w : (i == j ? 1.0 - st : 0.0) + ss * w;
                const double identity = i == j ? 1.0 : 0.0;
                INFO("density " << d << ", Lambda(" << i << ", " << j << ")");
                CHECK(at(i, j) == Approx(identity + d * (full - identity)).epsilon(1e-14).margin(1e-16));
            }
    }
}

TEST_CASE("seed anisotropic columns conserve energy and match the per-site update", "[collision]") {
    for (double g : {-0.9, -0.3, 0.5, 0.9, 0.99}) {
        const collision::SeedAnisotropic<D3Q19> c({0.8, 0.3}, phase::HenyeyGreenstein(g));
        const Matrix<D3Q19> m = c.lambda();
        for (int j = 0; j < 19; ++j) CHECK(m.col(j).sum() == Approx(1.0).epsilon(1e-14));
        check_collide_matches_lambda(c, 3);
        // Forward scattering is the most likely for g > 0, backward for g < 0.
        const Matrix<D3Q19> p = phase_redistribution<D3Q19>(phase::HenyeyGreenstein(g));
        CHECK((g > 0 ? p(1, 1) > p(2, 1) : p(1, 1) < p(2, 1)));
    }
}

TEST_CASE("HG with g = 0 is the isotropic model", "[collision]") {
    const ScatteringCoefficients s{0.9, 0.1};
    const collision::SeedIsotropic<D3Q19> iso(s);
    const collision::SeedAnisotropic<D3Q19> hg(s, phase::HenyeyGreenstein(0.0));
    const collision::SeedAnisotropic<D3Q19, phase::Isotropic> dense(s, phase::Isotropic{});
    CHECK((iso.lambda() - hg.lambda()).cwiseAbs().maxCoeff() < 1e-15);
    CHECK((iso.lambda() - dense.lambda()).cwiseAbs().maxCoeff() == 0.0);

    const Extents e{12, 10, 8};
    const auto density = test::random_density<double>(e, 5);
    Lattice<D3Q19, layout::SoA, double> a(e), b(e);
    test::fill_random(a, 7);
    test::fill_random(b, 7);
    for (int t = 0; t < 50; ++t) {
        cpu::stream_collide(a, iso, density);
        cpu::stream_collide(b, hg, density);
    }
    double worst = 0.0;
    const auto ca = test::canonical(a), cb = test::canonical(b);
    for (std::size_t k = 0; k < ca.size(); ++k) worst = lbl::test::worst_of(worst, std::abs(ca[k] - cb[k]) / std::abs(ca[k]));
    CHECK(worst < 1e-13);
}

TEST_CASE("discrete mean cosine of the lattice HG phase", "[collision][phase]") {
    CHECK(analysis::discrete_mean_cosine<D3Q19>(phase::HenyeyGreenstein(0.0), DirectionClass::axial) ==
          Approx(0.0).margin(1e-15));
    double previous = -1.0;
    for (double g : {-0.9, -0.5, 0.0, 0.5, 0.9, 0.99}) {
        const phase::HenyeyGreenstein hg(g);
        const auto all = analysis::discrete_mean_cosine<D3Q19>(hg);
        const double axial = all[1];
        CHECK(axial > previous);  // monotone in g
        previous = axial;
        for (int j = 1; j < 19; ++j) {
            const double same_class = direction_class<D3Q19>[j] == DirectionClass::axial
                                          ? axial
                                          : analysis::discrete_mean_cosine<D3Q19>(hg, DirectionClass::diagonal);
            CHECK(all[j] == Approx(same_class).epsilon(1e-13).margin(1e-15));
        }
        // Column normalisation does not keep the continuous g: a strongly peaked phase
        // concentrates on the source direction itself, whose cosine is 1.
        CHECK(std::abs(axial) < 1.0);
    }
    CHECK(analysis::discrete_mean_cosine<D3Q19>(phase::HenyeyGreenstein(0.5), DirectionClass::axial) !=
          Approx(0.5).epsilon(1e-3));
}
