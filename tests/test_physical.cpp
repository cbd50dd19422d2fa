// The physically calibrated collision: its phase matrix, weights and kernels,
// and the slab validation of docs/theory.md, section 14.
#include <catch2/catch.hpp>

#include <lbl/analysis/chandrasekhar.hpp>
#include <lbl/collision/physical.hpp>
#include <lbl/problems/slab.hpp>

#include <cmath>

#include "helpers.hpp"

using namespace lbl;

namespace {

/// Slab of optical thickness tau over n cells.
template <class Phase = phase::Isotropic, class D = D3Q27>
scene::SlabResult slab(double tau, double albedo, long long n, Phase phase = {}) {
    const PhysicalCoefficients c{albedo * tau, (1.0 - albedo) * tau, 1.0 / double(n)};
    return scene::slab_steady_state(collision::Physical<Phase, D>(c, phase), n, scene::slab_settings());
}

}  // namespace

namespace {

/// <n_x^a n_y^b n_z^c> over D's ordinates.
template <class D>
double ordinate_moment(int a, int b, int c) {
    const auto& w = phase::ordinate_weights<D>;
    double s = 0.0;
    for (int i = 1; i < D::q; ++i)
        s += w[i] * std::pow(unit_direction<D>(i, 0), a) * std::pow(unit_direction<D>(i, 1), b) *
             std::pow(unit_direction<D>(i, 2), c);
    return s;
}

}  // namespace

TEST_CASE("ordinate weights: D3Q19 exact to degree 5, D3Q27 (Lebedev) to degree 7", "[physical]") {
    auto moment = ordinate_moment<D3Q19>;
    CHECK(moment(0, 0, 0) == Approx(1.0).epsilon(1e-15));
    CHECK(moment(2, 0, 0) == Approx(1.0 / 3.0).epsilon(1e-14));
    CHECK(std::abs(moment(1, 1, 0)) < 1e-15);
    CHECK(moment(4, 0, 0) == Approx(1.0 / 5.0).epsilon(1e-14));
    CHECK(moment(2, 2, 0) == Approx(1.0 / 15.0).epsilon(1e-14));
    CHECK(moment(0, 2, 2) == Approx(1.0 / 15.0).epsilon(1e-14));
    CHECK(std::abs(moment(3, 1, 0)) < 1e-15);
    CHECK(std::abs(moment(1, 2, 2)) < 1e-15);
    CHECK(moment(6, 0, 0) == Approx(2.0 / 15.0).epsilon(1e-14));  // not 1/7: degree 6 is not exact
    // Lebedev's 26 points: every even moment to degree 6 (odd ones vanish by symmetry); degree 8 not.
    auto lebedev = ordinate_moment<D3Q27>;
    CHECK(lebedev(0, 0, 0) == Approx(1.0).epsilon(1e-15));
    CHECK(lebedev(2, 0, 0) == Approx(1.0 / 3.0).epsilon(1e-14));
    CHECK(lebedev(4, 0, 0) == Approx(1.0 / 5.0).epsilon(1e-14));
    CHECK(lebedev(2, 2, 0) == Approx(1.0 / 15.0).epsilon(1e-14));
    CHECK(lebedev(6, 0, 0) == Approx(1.0 / 7.0).epsilon(1e-14));
    CHECK(lebedev(4, 2, 0) == Approx(1.0 / 35.0).epsilon(1e-14));
    CHECK(lebedev(2, 2, 2) == Approx(1.0 / 105.0).epsilon(1e-14));
    CHECK(std::abs(lebedev(3, 3, 1)) < 1e-15);
    CHECK(lebedev(8, 0, 0) != Approx(1.0 / 9.0).epsilon(1e-3));
}

TEMPLATE_TEST_CASE("phase matrix columns sum to 1 and keep the mean cosine g", "[physical]", D3Q19, D3Q27) {
    using D = TestType;
    for (double g : {-0.9, -0.3, 0.0, 0.3, 0.5, 0.85, 0.95, 0.99}) {
        const auto p = phase::ordinate_phase_matrix<D>(phase::HenyeyGreenstein(g));
        for (int j = 1; j < D::q; ++j) {
            double sum = 0.0, mean = 0.0;
            for (int i = 1; i < D::q; ++i) {
                CHECK(p(i, j) >= 0.0);
                sum += p(i, j);
                mean += p(i, j) * cosine<D>(i, j);
            }
            INFO("g = " << g << ", column " << j);
            CHECK(sum == Approx(1.0).epsilon(1e-14));
            CHECK(mean == Approx(g).margin(1e-11));
            CHECK(p(0, j) == 0.0);
        }
    }
}

TEMPLATE_TEST_CASE("physical update: the kernel equals Lambda at the site's density, exp(-rho sigma_t l)", "[physical]",
                   D3Q19, D3Q27) {
    using D = TestType;
    const collision::Physical<phase::Isotropic, D> iso({0.7, 0.3, 0.4});
    const collision::Physical<phase::HenyeyGreenstein, D> hg({0.7, 0.3, 0.4}, phase::HenyeyGreenstein(0.6));
    std::array<double, D::q> f{};
    for (int i = 1; i < D::q; ++i) f[i] = 0.1 + 0.03 * i;
    auto check = [&](const auto& col, double density) {
        const auto m = col.lambda_at(density);
        auto out = f;
        col.collide(out, density);
        for (int i = 0; i < D::q; ++i) {
            double expected = 0.0;
            for (int j = 0; j < D::q; ++j) expected += m(i, j) * f[j];
            CHECK(out[i] == Approx(expected).epsilon(1e-14));
        }
    };
    for (double density : {1.0, 0.37, 0.0}) {
        check(iso, density);
        check(hg, density);
    }
    // Not the seed's linearisation: at density 0.37 an axial link keeps exp(-0.37 sigma_t h).
    CHECK(iso.lambda_at(0.37)(1, 1) - iso.lambda_at(0.37)(2, 1) == Approx(std::exp(-0.37 * 0.4)).epsilon(1e-14));
    // lambda_at_density, which the stability and diffusion analyses use, against Lambda written out:
    // Lambda_ij = delta_ij e_j + (1 - e_j) albedo w_i, e_j = exp(-rho sigma_t h |c_j|), the rest
    // direction untouched; w_i the ordinate weights, typed in here.
    auto ordinate_weight = [](int length2) {
        if constexpr (D::q == 19) return length2 == 1 ? 1.0 / 30.0 : 1.0 / 15.0;
        else return length2 == 1 ? 1.0 / 21.0 : length2 == 2 ? 4.0 / 105.0 : 9.0 / 280.0;
    };
    auto length2 = [](int i) { return D::c[i][0] * D::c[i][0] + D::c[i][1] * D::c[i][1] + D::c[i][2] * D::c[i][2]; };
    for (double density : {1.0, 0.37, 0.0}) {
        const auto m = lambda_at_density(iso, density);
        for (int i = 0; i < D::q; ++i)
            for (int j = 0; j < D::q; ++j) {
                double expected = i == j ? 1.0 : 0.0;
                if (i > 0 && j > 0) {
                    const double kept = std::exp(-density * 1.0 * 0.4 * std::sqrt(double(length2(j))));
                    expected = (i == j ? kept : 0.0) + (1.0 - kept) * 0.7 * ordinate_weight(length2(i));
                }
                INFO("density " << density << ", Lambda(" << i << ", " << j << ")");
                CHECK(m(i, j) == Approx(expected).epsilon(1e-14).margin(1e-16));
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

TEMPLATE_TEST_CASE("physical collision: SIMD equals scalar", "[physical][simd]", D3Q19, D3Q27) {
    using D = TestType;
    const collision::Physical<phase::HenyeyGreenstein, D> hg({2.0, 0.5, 0.1}, phase::HenyeyGreenstein(0.6));
    const collision::Physical<phase::Isotropic, D> iso({2.0, 0.5, 0.1});
    Boundaries b = Boundaries::open();
    b.axis[1] = BoundaryKind::periodic;
    const Extents e{13, 5, 6};
    auto run = [&]<class Exec>(Exec, const auto& col) {
        Lattice<D, layout::SoA, double> lat(e, b);
        test::fill_random(lat, 5);
        for (std::size_t s = 0; s < lat.sites(); ++s) lat(s, 0) = 0.0;
        for (int i = 1; i < D::q; ++i) lat.set_inflow(i, 0.01 * i);
        const auto density = test::random_density<double>(e, 6);
        for (int t = 0; t < 30; ++t) cpu::stream_collide<Exec>(lat, col, density);
        return test::canonical(lat);
    };
    auto worst = [&](const auto& col) {
        const auto a = run(cpu::scalar{}, col), v = run(cpu::simd{}, col);
        double w = 0.0;
        for (std::size_t k = 0; k < a.size(); ++k) w = std::max(w, std::abs(a[k] - v[k]) / (std::abs(a[k]) + 1e-300));
        return w;
    };
    CHECK(worst(hg) < 1e-13);
    CHECK(worst(iso) < 1e-13);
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

// The lattice converges first order in sigma_t h to its ordinates' discrete-ordinates limit
// (docs/validation.md): for the semi-infinite albedo-0.8 medium that is 0.2703 on D3Q27 (Lebedev
// weights) and 0.2636 on D3Q19, against Chandrasekhar's 0.28525.
TEST_CASE("semi-infinite isotropic albedo 0.8: R within 0.02 of Chandrasekhar", "[physical][slab]") {
    const double exact = analysis::HFunction(0.8).normal_reflectance();
    const auto s = scene::solve_slab({16.0, 0.8, 0.0});
    INFO("D3Q27: R = " << s.R << " (error estimate " << s.error << "), exact " << exact);
    CHECK(std::abs(s.R - exact) < 0.02);
    CHECK(s.R == Approx(0.2703).margin(1e-3));
    CHECK(s.error < 1e-3);
    scene::SlabProblem d3q19{16.0, 0.8, 0.0};
    d3q19.lattice = scene::LatticeKind::d3q19;
    const auto r = scene::solve_slab(d3q19);
    INFO("D3Q19: R = " << r.R);
    CHECK(r.R == Approx(0.2636).margin(1e-3));  // D3Q19's own limit, 0.022 short: why D3Q27 is the default
}

TEST_CASE("thick non-absorbing slabs: T within 2% of diffusion theory", "[physical][slab][long]") {
    auto diffusion = [](double tau_reduced) { return (1.0 + 0.7104) / (tau_reduced + 2.0 * 0.7104); };
    auto settings = scene::slab_settings();
    settings.tolerance = 1e-8;  // R and T to ~1e-6, far inside 2%
    // tau' = (1 - g) tau = 8: isotropic tau 8, HG g = 0.5 tau 16.
    for (const auto& [tau, g] : {std::pair{8.0, 0.0}, std::pair{16.0, 0.5}}) {
        const auto s = scene::solve_slab({tau, 1.0, g}, {}, settings);
        const double tau_reduced = (1.0 - g) * tau;
        INFO("tau = " << tau << ", g = " << g << ": T = " << s.T << ", diffusion " << diffusion(tau_reduced));
        CHECK(std::abs(s.T / diffusion(tau_reduced) - 1.0) < 0.02);
        CHECK(std::abs(s.R + s.T - 1.0) < 1e-3);
    }
}
