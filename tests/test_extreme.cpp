// Stiff and extreme cases, each run and held to what the stability analysis
// (analysis/stability.hpp) predicts for it: decay factors, oscillation,
// conservation, positivity, and the exact global update on tiny lattices.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include <lbl/analysis/diffusion.hpp>
#include <lbl/analysis/guard.hpp>
#include <lbl/analysis/stability.hpp>
#include <lbl/lattice.hpp>

#include "helpers.hpp"

using namespace lbl;

namespace {

template <class Lat, class C, class Density = UniformDensity>
void run(Lat& lattice, const C& collision, long long steps, const Density& density = {}) {
    for (long long t = 0; t < steps; ++t) cpu::stream_collide(lattice, collision, density);
}

/// Every site holds the same populations f: the uniform (k = 0) state.
template <class Lat>
void fill_uniform(Lat& lattice, const std::array<double, Lat::q>& f) {
    for (std::size_t s = 0; s < lattice.sites(); ++s) lattice.set_site(s, f);
}

template <class Lat>
double min_population(const Lat& lattice) {
    double m = HUGE_VAL;
    for (std::size_t s = 0; s < lattice.sites(); ++s)
        for (int i = 0; i < Lat::q; ++i) m = std::min(m, double(lattice(s, i)));
    return m;
}

/// The whole step as one matrix on the state vector (site-major): pull-stream, then collide.
template <class C>
Eigen::MatrixXd global_update(const C& collision, const Extents& e) {
    using D = typename C::descriptor;
    const auto n = static_cast<Eigen::Index>(e.sites() * D::q);
    Eigen::MatrixXd stream = Eigen::MatrixXd::Zero(n, n), collide = Eigen::MatrixXd::Zero(n, n);
    const Matrix<D> lambda = collision.lambda();
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const auto r = static_cast<Eigen::Index>(e.site(x, y, z));
                for (int i = 0; i < D::q; ++i) {
                    const long long c[3] = {D::c[i][0], D::d > 1 ? D::c[i][1] : 0, D::d > 2 ? D::c[i][2] : 0};
                    const auto from = static_cast<Eigen::Index>(e.site(
                        detail::wrap(x - c[0], e.nx), detail::wrap(y - c[1], e.ny), detail::wrap(z - c[2], e.nz)));
                    stream(r * D::q + i, from * D::q + i) = 1.0;
                    for (int j = 0; j < D::q; ++j) collide(r * D::q + i, r * D::q + j) = lambda(i, j);
                }
            }
    return collide * stream;
}

double spectral_radius(const Eigen::MatrixXd& m) {
    return Eigen::EigenSolver<Eigen::MatrixXd>(m, false).eigenvalues().cwiseAbs().maxCoeff();
}

template <class Lat>
Eigen::VectorXd state(const Lat& lattice) {
    Eigen::VectorXd v(static_cast<Eigen::Index>(lattice.sites() * Lat::q));
    for (std::size_t s = 0; s < lattice.sites(); ++s)
        for (int i = 0; i < Lat::q; ++i) v(static_cast<Eigen::Index>(s * Lat::q + i)) = double(lattice(s, i));
    return v;
}

}  // namespace

TEST_CASE("D1Q2 at rho 1e-6, 0.5 and 1 - 1e-6: the flux decays by the predicted 2 rho - 1 per step", "[extreme]") {
    for (const double rho : {1e-6, 0.5, 1 - 1e-6}) {
        const collision::TwoStream<D1Q2> c(rho);
        const auto report = analysis::von_neumann(c);
        Lattice<D1Q2, layout::SoA, double> lattice({8, 1, 1});
        fill_uniform(lattice, {1.0, 0.0});
        const long long steps = 1000;
        run(lattice, c, steps);
        // The uniform flux f_+ - f_- is Lambda's eigenvector of eigenvalue 2 rho - 1.
        const double flux = lattice(3, 0) - lattice(3, 1);
        INFO("rho = " << rho << ": " << report.reason);
        CHECK(flux == Approx(std::pow(2 * rho - 1, double(steps))).margin(1e-12));
        CHECK(lattice.total() == Approx(8.0).epsilon(1e-14));
        if (rho < 0.5) {
            // Oscillating, as the analysis says, by the factor it names: the sign flips each step.
            CHECK(report.verdict == analysis::Verdict::oscillating);
            CHECK(report.oscillation == Approx(1 - 2 * rho).epsilon(1e-12));
            run(lattice, c, 1);
            CHECK(lattice(3, 0) - lattice(3, 1) == Approx(-report.oscillation * flux).epsilon(1e-9));
        } else {
            CHECK(report.verdict == analysis::Verdict::stable);
        }
    }
}

TEST_CASE("D3Q19 from sigma_t = 1e-6 to 1.999, sigma_a = 0, sigma_s = 0: uniform states follow Lambda^t", "[extreme]") {
    struct Case {
        double sigma_s, sigma_a;
    };
    for (const auto& [s, a] : {Case{1e-6, 0.0}, Case{0.9, 0.1}, Case{1.999, 0.0}, Case{1.5, 0.0}, Case{0.0, 0.5}}) {
        const collision::SeedIsotropic<D3Q19> c({s, a});
        const auto report = analysis::von_neumann(c, 1.0, 6);
        INFO("sigma_s " << s << ", sigma_a " << a << ": " << report.reason);
        REQUIRE(report.verdict != analysis::Verdict::unstable);
        // A uniform state only collides: after t steps it is Lambda^t f0, at every site.
        Lattice<D3Q19, layout::SoA, double> lattice({4, 3, 2});
        std::array<double, 19> f0{};
        f0[1] = 1.0;  // a beam along +x
        f0[0] = 0.25;
        fill_uniform(lattice, f0);
        const long long steps = 60;
        run(lattice, c, steps);
        Eigen::Matrix<double, 19, 1> expected = Eigen::Map<const Eigen::Matrix<double, 19, 1>>(f0.data());
        for (long long t = 0; t < steps; ++t) expected = c.lambda() * expected;
        for (int i = 0; i < 19; ++i) CHECK(lattice(7, i) == Approx(expected(i)).margin(1e-12));
        CHECK(lattice.total() == Approx(1.25 * 24).epsilon(1e-13));
        // The x flux decays by 1 - sigma_t per step: alternating in sign past sigma_t = 1.
        const double flux = lattice(5, 1) - lattice(5, 2);
        run(lattice, c, 1);
        CHECK(lattice(5, 1) - lattice(5, 2) == Approx((1 - s - a) * flux).margin(1e-15));
        if (s + a > 1.5) {
            CHECK(report.verdict == analysis::Verdict::oscillating);
            CHECK(report.oscillation == Approx(s + a - 1).epsilon(1e-9));
        }
    }
}

TEST_CASE("D3Q19 near sigma_t = 2: negative entries of Lambda turn positive populations negative", "[extreme]") {
    const collision::SeedIsotropic<D3Q19> c({1.999, 0.0});
    const auto report = analysis::von_neumann(c, 1.0, 6);
    REQUIRE(report.min_entry < 0);
    Lattice<D3Q19, layout::SoA, double> lattice({6, 6, 6});
    test::fill_random(lattice, 3);
    const double total = lattice.total();
    REQUIRE(min_population(lattice) >= 0);
    run(lattice, c, 1);
    CHECK(min_population(lattice) < 0);  // as the negative entry predicts
    run(lattice, c, 400);
    CHECK(lattice.total() == Approx(total).epsilon(1e-12));  // still conserved, and stable
    for (double u : lattice.site_densities()) CHECK(std::isfinite(u));
}

TEST_CASE("HG g in {-0.99, 0, 0.99, 0.999}: conserving, positive and bounded as the analysis says", "[extreme]") {
    for (const double g : {-0.99, 0.0, 0.99, 0.999}) {
        const collision::SeedAnisotropic<D3Q19> c({0.9, 0.1}, phase::HenyeyGreenstein(g));
        const auto report = analysis::von_neumann(c, 1.0, 6);
        INFO("g = " << g << ": " << report.reason);
        CHECK(report.spectral_radius <= 1 + 1e-9);
        CHECK(report.min_entry >= 0);  // so positive states stay positive
        Lattice<D3Q19, layout::SoA, double> lattice({6, 5, 4});
        test::fill_random(lattice, 11);
        const double total = lattice.total();
        run(lattice, c, 300);
        CHECK(lattice.total() == Approx(total).epsilon(1e-12));
        CHECK(min_population(lattice) >= 0);
        // Bounded: no population can exceed the total (it is a sum of non-negative shares).
        for (std::size_t s = 0; s < lattice.sites(); ++s)
            for (int i = 0; i < 19; ++i) CHECK(lattice(s, i) <= total);
    }
}

TEST_CASE("Density 0 is pure streaming (exact), 1 is the homogeneous kernel (bitwise), 0/1 checkerboard conserves",
          "[extreme]") {
    const collision::SeedAnisotropic<D3Q19> c({0.9, 0.1}, phase::HenyeyGreenstein(0.6));
    const Extents e{5, 4, 3};
    Lattice<D3Q19, layout::SoA, float> start(e);
    test::fill_random(start, 5);
    const auto analysis_vacuum = analysis::von_neumann(c, 0.0, 4);
    CHECK(analysis_vacuum.spectral_radius == Approx(1.0).epsilon(1e-12));  // unitary: nothing decays

    SECTION("all 0: every population moves by exactly c_i per step") {
        Lattice<D3Q19, layout::SoA, float> lattice = start;
        const DensityField<float> zero(e, std::vector<float>(e.sites(), 0.0f));
        const long long steps = 7;
        run(lattice, c, steps, zero);
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x)
                    for (int i = 0; i < 19; ++i) {
                        const auto from = e.site(detail::wrap(x - steps * D3Q19::c[i][0], e.nx),
                                                 detail::wrap(y - steps * D3Q19::c[i][1], e.ny),
                                                 detail::wrap(z - steps * D3Q19::c[i][2], e.nz));
                        CHECK(lattice(e.site(x, y, z), i) == start(from, i));  // bit for bit
                    }
    }
    SECTION("all 1: the density-field kernel equals the homogeneous one bit for bit") {
        Lattice<D3Q19, layout::SoA, float> field = start, homogeneous = start;
        const DensityField<float> one(e, std::vector<float>(e.sites(), 1.0f));
        run(field, c, 20, one);
        run(homogeneous, c, 20);
        CHECK(test::bitwise_equal(test::canonical(field), test::canonical(homogeneous)));
    }
    SECTION("0/1 checkerboard: conserved, positive, finite") {
        std::vector<float> board(e.sites());
        for (long long z = 0; z < e.nz; ++z)
            for (long long y = 0; y < e.ny; ++y)
                for (long long x = 0; x < e.nx; ++x) board[e.site(x, y, z)] = float((x + y + z) % 2);
        const DensityField<float> checkerboard(e, board);
        Lattice<D3Q19, layout::SoA, double> lattice(e);
        test::fill_random(lattice, 8);
        const double total = lattice.total();
        analysis::RunGuard guard(e, {.inflow_per_step = 0.0});
        for (int t = 1; t <= 200; ++t) {
            cpu::stream_collide(lattice, c, checkerboard);
            guard.check(lattice.site_densities(), t);
        }
        CHECK(lattice.total() == Approx(total).epsilon(1e-12));
        CHECK(min_population(lattice) >= 0);
    }
}

TEST_CASE("Lattices of 1 and 2 sites: the run is the global update matrix, its spectrum the von Neumann one",
          "[extreme]") {
    const collision::SeedAnisotropic<D3Q19> hg({1.2, 0.05}, phase::HenyeyGreenstein(0.5));
    const collision::TwoStream<D1Q2> two(0.3);
    auto check_shape = [](const auto& c, Extents e, int samples) {
        using D = typename std::decay_t<decltype(c)>::descriptor;
        INFO(D::name << " on " << e.nx << " x " << e.ny << " x " << e.nz);
        const Eigen::MatrixXd m = global_update(c, e);
        // On a lattice of 1 or 2 sites per axis the Fourier modes are exactly k = 0 (and pi): the
        // analysis on that grid must give the global matrix's spectral radius.
        CHECK(analysis::von_neumann(c, 1.0, samples).spectral_radius == Approx(spectral_radius(m)).epsilon(1e-9));
        Lattice<D, layout::SoA, double> lattice(e);
        test::fill_random(lattice, 2);
        Eigen::VectorXd expected = state(lattice);
        for (int t = 0; t < 25; ++t) {
            cpu::stream_collide(lattice, c);
            expected = m * expected;
        }
        const Eigen::VectorXd got = state(lattice);
        CHECK((got - expected).cwiseAbs().maxCoeff() <= 1e-12 * expected.cwiseAbs().maxCoeff());
    };
    check_shape(hg, {1, 1, 1}, 1);
    check_shape(hg, {2, 2, 2}, 2);
    check_shape(two, {1, 1, 1}, 1);
    check_shape(two, {2, 1, 1}, 2);
}

TEST_CASE("A 1 x 1 x N periodic lattice: D along its axis is still formula (8)", "[extreme]") {
    for (const auto& [s, a] : {std::pair{0.9, 0.1}, {1.5, 0.1}, {0.3, 0.0}}) {
        const collision::SeedIsotropic<D3Q19> c({s, a});
        const double formula = analysis::diffusion_formula(c);
        const long long n = 256;
        const long long t2 = std::max<long long>(200, static_cast<long long>(0.2 * n * n / (2 * formula) / 25));
        const auto m = cpu::measure_diffusion<layout::SoA, double>(c, {1, 1, n}, t2 / 2, t2);
        INFO("sigma_s " << s << ", sigma_a " << a << ", " << t2 << " steps");
        CHECK(m.diffusion[0] == 0.0);
        CHECK(m.diffusion[2] == Approx(formula).epsilon(1e-4));
        CHECK(m.mass_end == Approx(m.mass_start).epsilon(1e-12));
    }
}

TEST_CASE("100,000 float steps: the total drifts by less than 1e-5, double as the comparison", "[extreme][long]") {
    const Extents e{16, 8, 8};
    const auto density = test::random_density<float>(e, 4);
    const collision::SeedIsotropic<D3Q19> iso({0.9, 0.1});
    const collision::SeedAnisotropic<D3Q19> hg({1.2, 0.1}, phase::HenyeyGreenstein(0.8));
    const long long steps = 100000;
    auto drift = [&](auto lattice, const auto& c) {
        test::fill_random(lattice, 6);
        const double start = lattice.total();
        analysis::RunGuard guard(e, {.inflow_per_step = 0.0});
        for (long long t = 1; t <= steps; ++t) {
            cpu::stream_collide(lattice, c, density);
            if (t % 10000 == 0) guard.check(lattice.site_densities(), t);
        }
        return std::abs(lattice.total() - start) / start;
    };
    using Float = Lattice<D3Q19, layout::SoA, float, streaming::in_place>;
    using Double = Lattice<D3Q19, layout::SoA, double, streaming::in_place>;
    const double iso_float = drift(Float(e), iso), iso_double = drift(Double(e), iso);
    const double hg_float = drift(Float(e), hg);
    INFO("isotropic: float " << iso_float << ", double " << iso_double << "; HG float " << hg_float);
    CHECK(iso_float < 1e-5);
    CHECK(hg_float < 1e-5);
    CHECK(iso_double < 1e-12);

    // D1Q2: the two-stream update moves the same rounded amount between the streams.
    Lattice<D1Q2, layout::SoA, float> line({512, 1, 1});
    test::fill_random(line, 9);
    const double line_start = line.total();
    run(line, collision::TwoStream<D1Q2>(0.3), steps);
    CHECK(std::abs(line.total() - line_start) / line_start < 1e-5);
}
