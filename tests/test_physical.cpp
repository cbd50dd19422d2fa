// The physically calibrated collision: its phase matrix, weights and kernels,
// and the slab validation of docs/theory.md, section 14.
#include <catch2/catch.hpp>

#include <lbl/collision/physical.hpp>
#include <lbl/scene/slab.hpp>

#include <cmath>

#include "helpers.hpp"

using namespace lbl;

namespace {

scene::SteadyStateSettings tight() {
    scene::SteadyStateSettings s;
    s.tolerance = 1e-10;
    s.max_steps = 10000000;
    s.check_interval = 100;
    s.progress = 0;
    return s;
}

/// Slab of optical thickness tau over n cells.
template <class Phase = phase::Isotropic>
scene::SlabResult slab(double tau, double albedo, long long n, Phase phase = {}) {
    const PhysicalCoefficients c{albedo * tau, (1.0 - albedo) * tau, 1.0 / double(n)};
    return scene::slab_steady_state(collision::Physical<Phase>(c, phase), n, tight());
}

}  // namespace

TEST_CASE("ordinate weights integrate the isotropic moments to degree 5", "[physical]") {
    const auto& w = phase::ordinate_weights;
    auto moment = [&](int a, int b, int c) {
        double s = 0.0;
        for (int i = 1; i < 19; ++i)
            s += w[i] * std::pow(unit_direction<D3Q19>(i, 0), a) * std::pow(unit_direction<D3Q19>(i, 1), b) *
                 std::pow(unit_direction<D3Q19>(i, 2), c);
        return s;
    };
    CHECK(moment(0, 0, 0) == Approx(1.0).epsilon(1e-15));
    CHECK(moment(2, 0, 0) == Approx(1.0 / 3.0).epsilon(1e-14));
    CHECK(std::abs(moment(1, 1, 0)) < 1e-15);
    CHECK(moment(4, 0, 0) == Approx(1.0 / 5.0).epsilon(1e-14));
    CHECK(moment(2, 2, 0) == Approx(1.0 / 15.0).epsilon(1e-14));
    CHECK(moment(0, 2, 2) == Approx(1.0 / 15.0).epsilon(1e-14));
    CHECK(std::abs(moment(3, 1, 0)) < 1e-15);
    CHECK(std::abs(moment(1, 2, 2)) < 1e-15);
    CHECK(moment(6, 0, 0) == Approx(2.0 / 15.0).epsilon(1e-14));  // not 1/7: degree 6 is not exact
}

TEST_CASE("phase matrix columns sum to 1 and keep the mean cosine g", "[physical]") {
    for (double g : {-0.9, -0.3, 0.0, 0.3, 0.5, 0.85, 0.95, 0.99}) {
        const auto p = phase::ordinate_phase_matrix(phase::HenyeyGreenstein(g));
        for (int j = 1; j < 19; ++j) {
            double sum = 0.0, mean = 0.0;
            for (int i = 1; i < 19; ++i) {
                CHECK(p(i, j) >= 0.0);
                sum += p(i, j);
                mean += p(i, j) * cosine<D3Q19>(i, j);
            }
            INFO("g = " << g << ", column " << j);
            CHECK(sum == Approx(1.0).epsilon(1e-14));
            CHECK(mean == Approx(g).margin(1e-11));
            CHECK(p(0, j) == 0.0);
        }
    }
}

TEST_CASE("physical Lambda: kept share exp(-sigma_t l), absorption leaves", "[physical]") {
    const PhysicalCoefficients c{0.6, 0.4, 0.5};
    const collision::Physical<phase::HenyeyGreenstein> col(c, phase::HenyeyGreenstein(0.7));
    const auto m = col.lambda();
    CHECK(col.transmission(1) == Approx(std::exp(-0.5)));
    CHECK(col.transmission(7) == Approx(std::exp(-0.5 * std::sqrt(2.0))));
    for (int j = 1; j < 19; ++j) {
        const double e = col.transmission(j);
        CHECK(m.col(j).sum() == Approx(1.0 - (1.0 - e) * 0.4).epsilon(1e-14));
        CHECK(m(0, j) == 0.0);
    }
    CHECK(m(0, 0) == 1.0);
    CHECK(leaves_rest_out<collision::Physical<>>);
}

TEST_CASE("physical parameters out of range are refused", "[physical]") {
    CHECK_THROWS_WITH(collision::Physical<>({-0.1, 0.0, 1.0}), Catch::Matchers::Contains("sigma_s = -0.1"));
    CHECK_THROWS_WITH(collision::Physical<>({0.1, NAN, 1.0}), Catch::Matchers::Contains("sigma_a = nan"));
    CHECK_THROWS_WITH(collision::Physical<>({0.1, 0.1, 0.0}), Catch::Matchers::Contains("voxel_size = 0"));
    CHECK_THROWS_WITH(phase::HenyeyGreenstein(1.0), Catch::Matchers::Contains("g = 1"));
    CHECK(resolution_warning({0.5, 0.1, 1.0}).empty());
    CHECK_THAT(resolution_warning({2.0, 1.0, 1.0}),
               Catch::Matchers::Contains("sigma_t h = 3 > 1") && Catch::Matchers::Contains("voxel size <= 0.333"));
}

TEST_CASE("physical collision: SIMD equals scalar", "[physical][simd]") {
    const collision::Physical<phase::HenyeyGreenstein> col({2.0, 0.5, 0.1}, phase::HenyeyGreenstein(0.6));
    Boundaries b = Boundaries::open();
    b.axis[1] = BoundaryKind::periodic;
    const Extents e{13, 5, 6};
    auto run = [&]<class Exec>(Exec) {
        Lattice<D3Q19, layout::SoA, double> lat(e, b);
        test::fill_random(lat, 5);
        for (std::size_t s = 0; s < lat.sites(); ++s) lat(s, 0) = 0.0;
        for (int i = 1; i < 19; ++i) lat.set_inflow(i, 0.01 * i);
        const auto density = test::random_density<double>(e, 6);
        for (int t = 0; t < 30; ++t) cpu::stream_collide<Exec>(lat, col, density);
        return test::canonical(lat);
    };
    const auto a = run(cpu::scalar{}), v = run(cpu::simd{});
    double worst = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - v[k]) / (std::abs(a[k]) + 1e-300));
    CHECK(worst < 1e-13);
}

TEST_CASE("non-scattering slab: T = exp(-tau)", "[physical][slab]") {
    for (double tau : {0.1, 1.0, 4.0}) {
        const auto r = slab(tau, 0.0, 32);
        INFO("tau = " << tau << ": T = " << r.transmittance);
        CHECK(std::abs(r.transmittance - std::exp(-tau)) < 1e-12);  // issue 7 asks 1e-3
        CHECK(r.reflectance == 0.0);
    }
}

TEST_CASE("slab with albedo 1 conserves energy: R + T = 1", "[physical][slab]") {
    for (double g : {0.0, 0.5, 0.85}) {
        const auto r = slab(4.0, 1.0, 64, phase::HenyeyGreenstein(g == 0.0 ? 1e-9 : g));
        INFO("g = " << g << ": R = " << r.reflectance << ", T = " << r.transmittance);
        CHECK(std::abs(r.reflectance + r.transmittance - 1.0) < 1e-6);  // issue 7 asks 1e-3
    }
}

// Measured (tau = 16, albedo 0.8, isotropic): R = 0.3442, 0.3094, 0.2878, 0.2760, 0.2699, 0.2652 at
// N = 16 .. 1024, first order in sigma_t h; limit ~0.2636 by extrapolation: the 18 D3Q19 ordinates
// miss Chandrasekhar's 0.28525 by ~0.022, just past issue 7's 0.02.
TEST_CASE("semi-infinite isotropic albedo 0.8: R near 0.28525 (D3Q19 limit 0.264)", "[physical][slab]") {
    const auto r = slab(16.0, 0.8, 256);
    INFO("R = " << r.reflectance);
    CHECK(r.reflectance == Approx(0.2699).margin(1e-3));
    CHECK(std::abs(r.reflectance - 0.28525) < 0.02);  // holds at this resolution, not in the limit
}

TEST_CASE("semi-infinite isotropic albedo 0.8, resolved: issue 7's 0.02 not met", "[physical][slab][!shouldfail]") {
    // Richardson extrapolation of N = 512 and 1024 (first order): the lattice's converged value.
    const double r512 = slab(16.0, 0.8, 512).reflectance, r1024 = slab(16.0, 0.8, 1024).reflectance;
    const double limit = 2.0 * r1024 - r512;
    INFO("R(512) = " << r512 << ", R(1024) = " << r1024 << ", extrapolated " << limit);
    CHECK(std::abs(limit - 0.28525) < 0.02);
}

TEST_CASE("thick non-absorbing slabs: T within 2% of diffusion theory", "[physical][slab]") {
    auto diffusion = [](double tau_reduced) { return (1.0 + 0.7104) / (tau_reduced + 2.0 * 0.7104); };
    // Isotropic, tau' = 8 and 16, sigma_t h = 1/16.
    for (double tau : {8.0, 16.0}) {
        const auto r = slab(tau, 1.0, static_cast<long long>(16 * tau));
        INFO("tau = " << tau << ": T = " << r.transmittance << ", diffusion " << diffusion(tau));
        CHECK(std::abs(r.transmittance / diffusion(tau) - 1.0) < 0.02);
    }
}
