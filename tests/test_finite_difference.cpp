#include <catch2/catch.hpp>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/SparseLU>

#include <lbl/analysis/finite_difference.hpp>
#include <lbl/lattice.hpp>

using namespace lbl;

namespace {

// A Gaussian of variance 0.01 on the periodic unit interval, D = 1: smooth enough that the
// leading truncation error dominates from 64 points on.
constexpr double variance0 = 0.01;

std::vector<double> gaussian(long long n, double variance) {
    std::vector<double> u(static_cast<std::size_t>(n));
    for (long long i = 0; i < n; ++i)
        u[std::size_t(i)] = analysis::periodic_gaussian(double(i) / double(n), 0.5, variance, 1.0);
    return u;
}

double l2_error(const std::vector<double>& u, const std::vector<double>& exact, double cell) {
    double sum = 0.0;
    for (std::size_t i = 0; i < u.size(); ++i) sum += (u[i] - exact[i]) * (u[i] - exact[i]);
    return std::sqrt(sum * cell);
}

double mass(const std::vector<double>& u) { return std::accumulate(u.begin(), u.end(), 0.0); }

double order(double coarse, double fine) { return std::log2(coarse / fine); }

}  // namespace

TEST_CASE("periodic Gaussian: unit mass, and a plain Gaussian when narrow", "[finite_difference]") {
    const auto wide = gaussian(256, 0.04);  // images matter: 2.5 standard deviations to the edge
    CHECK(mass(wide) / 256.0 == Approx(1.0).epsilon(1e-12));
    const double v = 1e-3;
    const double plain = std::exp(-0.5 * 0.01 / v) / std::sqrt(2.0 * std::numbers::pi * v);
    CHECK(analysis::periodic_gaussian(0.6, 0.5, v, 1.0) == Approx(plain).epsilon(1e-14));
    CHECK(analysis::periodic_gaussian(1.1, 0.1, v, 1.0) == Approx(analysis::periodic_gaussian(0.0, 0.0, v, 1.0)));
}

TEST_CASE("FTCS 1-D: second order at fixed D dt / dx^2, and mass conserved", "[finite_difference]") {
    // r = 0.4 at both resolutions: T = 100 steps of the coarse grid.
    const double r = 0.4, time = r * 100.0 / (64.0 * 64.0);
    std::vector<double> error;
    for (long long n : {64, 128}) {
        const double dx = 1.0 / double(n), dt = r * dx * dx;
        const long long steps = std::llround(time / dt);
        auto u = gaussian(n, variance0);
        const double m0 = mass(u);
        analysis::Ftcs1D ftcs(n, 1.0, dx, dt);
        CHECK(ftcs.r() == Approx(r));
        ftcs.advance(u, steps);
        CHECK(std::abs(mass(u) - m0) / m0 < 1e-13);
        error.push_back(l2_error(u, gaussian(n, variance0 + 2.0 * time), dx));
    }
    INFO("errors " << error[0] << " " << error[1]);
    CHECK(order(error[0], error[1]) > 1.8);
    CHECK(order(error[0], error[1]) < 2.2);
}

TEST_CASE("Crank-Nicolson 1-D: second order with dt ~ dx, mass conserved, the periodic solve exact",
          "[finite_difference]") {
    const double time = 0.01;
    std::vector<double> error;
    for (long long n : {64, 128}) {
        const double dx = 1.0 / double(n);
        const long long steps = n / 4;
        auto u = gaussian(n, variance0);
        const double m0 = mass(u);
        analysis::CrankNicolson1D cn(n, 1.0, dx, time / double(steps));
        CHECK(cn.r() > 1.0);  // beyond any explicit limit
        cn.advance(u, steps);
        CHECK(std::abs(mass(u) - m0) / m0 < 1e-13);
        error.push_back(l2_error(u, gaussian(n, variance0 + 2.0 * time), dx));
    }
    INFO("errors " << error[0] << " " << error[1]);
    CHECK(order(error[0], error[1]) > 1.8);
    CHECK(order(error[0], error[1]) < 2.2);

    // The Sherman-Morrison solve against Eigen's sparse LU of the full periodic matrix.
    const long long n = 37;
    const double r = 3.7;
    const analysis::CrankNicolson1D cn(n, 1.0, 1.0, r);
    Eigen::SparseMatrix<double> a(n, n);
    std::vector<Eigen::Triplet<double>> entries;
    for (long long i = 0; i < n; ++i) {
        entries.emplace_back(i, i, 1.0 + r);
        entries.emplace_back(i, (i + 1) % n, -0.5 * r);
        entries.emplace_back(i, (i + n - 1) % n, -0.5 * r);
    }
    a.setFromTriplets(entries.begin(), entries.end());
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(a);
    std::mt19937 random(7);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    Eigen::VectorXd y(n);
    for (long long i = 0; i < n; ++i) y(i) = uniform(random);
    const Eigen::VectorXd expected = lu.solve(y);
    cn.solve(y);
    CHECK((y - expected).norm() < 1e-13 * expected.norm());
}

TEST_CASE("FTCS 3-D: second order at fixed D dt / dx^2, and mass conserved", "[finite_difference]") {
    const double r = 0.15, time = r * 20.0 / (32.0 * 32.0), variance = 0.02;
    std::vector<double> error;
    for (long long n : {32, 64}) {
        const double dx = 1.0 / double(n), dt = r * dx * dx;
        const long long steps = std::llround(time / dt);
        auto field = [&](double v) {
            const auto g = gaussian(n, v);
            std::vector<double> u(static_cast<std::size_t>(n * n * n));
            for (long long z = 0; z < n; ++z)
                for (long long y = 0; y < n; ++y)
                    for (long long x = 0; x < n; ++x)
                        u[std::size_t((z * n + y) * n + x)] = g[std::size_t(x)] * g[std::size_t(y)] * g[std::size_t(z)];
            return u;
        };
        auto u = field(variance);
        const double m0 = mass(u);
        analysis::Ftcs3D ftcs(n, n, n, 1.0, dx, dt);
        ftcs.advance(u, steps);
        CHECK(std::abs(mass(u) - m0) / m0 < 1e-12);
        error.push_back(l2_error(u, field(variance + 2.0 * time), dx * dx * dx));
    }
    INFO("errors " << error[0] << " " << error[1]);
    CHECK(order(error[0], error[1]) > 1.8);
    CHECK(order(error[0], error[1]) < 2.2);
}

TEST_CASE("FTCS refuses D dt / dx^2 above its stability limit", "[finite_difference]") {
    // dx = 1/2, so r = 4 dt is exact and prints as given.
    REQUIRE_THROWS_WITH(analysis::Ftcs1D(64, 1.0, 0.5, 0.15),
                        Catch::Contains("= 0.6") && Catch::Contains("limit 1/2") && Catch::Contains("(0, 0.5]"));
    CHECK_NOTHROW(analysis::Ftcs1D(64, 1.0, 0.5, 0.125));
    REQUIRE_THROWS_WITH(analysis::Ftcs3D(8, 8, 8, 1.0, 0.5, 0.05),
                        Catch::Contains("= 0.2") && Catch::Contains("limit 1/6"));
    CHECK_NOTHROW(analysis::Ftcs3D(8, 8, 8, 1.0, 0.5, 0.04));
    CHECK_THROWS_WITH(analysis::Ftcs1D(64, -1.0, 0.1, 0.001), Catch::Contains("D = -1"));
    CHECK_THROWS_WITH(analysis::CrankNicolson1D(2, 1.0, 0.1, 0.001), Catch::Contains("at least 3"));
}

TEST_CASE("D1Q2 lattice: second order to the exact Gaussian with tau from formula (5)", "[finite_difference]") {
    // Fixed physical D = 1 and T = 1/64; lambda = dx, tau = dx^2 D_lattice / D; start in equilibrium.
    const double time = 1.0 / 64.0;
    for (double rho : {0.5, 0.8}) {
        const collision::TwoStream<D1Q2> collision(rho);
        std::vector<double> error;
        for (long long n : {128, 256}) {
            const double dx = 1.0 / double(n), tau = dx * dx * analysis::diffusion_formula(collision);
            const long long steps = std::llround(time / tau);
            REQUIRE(std::abs(double(steps) * tau - time) < 1e-12);
            const auto u0 = gaussian(n, variance0);
            Lattice<D1Q2, layout::SoA, double> lattice(Extents{n, 1, 1});
            for (long long i = 0; i < n; ++i)
                lattice.set_site(std::size_t(i), {0.5 * u0[std::size_t(i)] * dx, 0.5 * u0[std::size_t(i)] * dx});
            for (long long t = 0; t < steps; ++t) cpu::stream_collide(lattice, collision);
            std::vector<double> u(static_cast<std::size_t>(n));
            for (long long i = 0; i < n; ++i) u[std::size_t(i)] = lattice.site_density(std::size_t(i)) / dx;
            CHECK(std::abs(mass(u) * dx - 1.0) < 1e-12);
            error.push_back(l2_error(u, gaussian(n, variance0 + 2.0 * time), dx));
        }
        INFO("rho " << rho << " errors " << error[0] << " " << error[1]);
        CHECK(order(error[0], error[1]) > 1.8);
        CHECK(order(error[0], error[1]) < 2.2);
    }
}
