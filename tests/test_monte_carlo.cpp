// The Monte Carlo reference against exact slab values (Beer-Lambert,
// Chandrasekhar's H-function, diffusion theory), its HG sampling, and its
// images: exact where the answer is known, deterministic, and converging as
// 1/sqrt(samples). Each tolerance is stated with its check.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <lbl/analysis/chandrasekhar.hpp>
#include <lbl/reference/monte_carlo.hpp>

#include "helpers.hpp"

using namespace lbl::reference;
using Catch::Matchers::Contains;
using lbl::scene::Sun;

TEST_CASE("H-function: moments and semi-infinite reflectances", "[monte_carlo][chandrasekhar]") {
    const lbl::analysis::HFunction h08(0.8);
    // Tabulated values (Chandrasekhar; Prahl's adding-doubling), five digits.
    CHECK(std::abs(h08.normal_reflectance() - 0.28525) < 1e-5);
    CHECK(std::abs(h08.diffuse_reflectance() - 0.34187) < 1e-5);
    for (double a : {0.3, 0.8, 0.99, 1.0}) {
        const lbl::analysis::HFunction h(a);
        // Zeroth moment identity: Int_0^1 H dmu = (2 / a) (1 - sqrt(1 - a)).
        CHECK(std::abs(h.moment(0) - 2 / a * (1 - std::sqrt(1 - a))) < 1e-8);
    }
    const lbl::analysis::HFunction h1(1.0);
    CHECK(std::abs(h1.normal_reflectance() - 1) < 1e-12);
    CHECK(std::abs(h1.diffuse_reflectance() - 1) < 1e-12);
    // Conservative scattering: first moment 2 / sqrt(3), H(1) = 2.9078 (Chandrasekhar's table).
    CHECK(std::abs(h1.moment(1) - 2 / std::sqrt(3.0)) < 1e-8);
    CHECK(std::abs(h1(1.0) - 2.9078) < 1e-4);
    CHECK_THROWS_WITH(lbl::analysis::HFunction(1.5), Contains("albedo = 1.5 is outside the valid range [0, 1]"));
}

TEST_CASE("Monte Carlo slab: non-scattering transmittance is exp(-tau)", "[monte_carlo]") {
    for (double tau : {0.1, 1.0, 4.0}) {
        const SlabResult r = slab(tau, 0.0, 0.0, {1000000, 0, 7});
        INFO("tau = " << tau << " T = " << r.T.value << " +- " << r.T.standard_error);
        CHECK(std::abs(r.T.value - std::exp(-tau)) < 3 * r.T.standard_error);
        CHECK(r.T_direct.value == r.T.value);
        CHECK(r.R.value == 0);
        CHECK(r.samples == 1000000);
    }
}

TEST_CASE("Monte Carlo slab: semi-infinite reflectance matches the H-function", "[monte_carlo]") {
    const double exact = lbl::analysis::HFunction(0.8).normal_reflectance();
    const SlabResult r = slab(30.0, 0.8, 0.0, {1000000, 0, 11});
    INFO("R = " << r.R.value << " +- " << r.R.standard_error << " exact " << exact);
    CHECK(std::abs(r.R.value - exact) < 3 * r.R.standard_error);
    CHECK(r.T.value < 1e-6);  // tau = 30 is semi-infinite to within far less than an error bar
}

TEST_CASE("Monte Carlo slab: without absorption every photon leaves", "[monte_carlo]") {
    const SlabResult r = slab(2.0, 1.0, 0.5, {50000, 0, 3});
    CHECK(r.R.value + r.T.value == Approx(1.0).margin(1e-12));
    CHECK(std::abs(r.T_direct.value - std::exp(-2.0)) < 3 * r.T_direct.standard_error);
}

TEST_CASE("Monte Carlo slab: thick non-absorbing slabs follow diffusion theory", "[monte_carlo]") {
    constexpr double z_e = 0.7104;
    for (double g : {0.0, 0.5}) {
        const double tau_reduced = 8.0, tau = tau_reduced / (1 - g);
        const double diffusion = (1 + z_e) / (tau_reduced + 2 * z_e);
        const SlabResult r = slab(tau, 1.0, g, {g == 0 ? 200000 : 100000, 0, 5});
        INFO("g = " << g << " T = " << r.T.value << " +- " << r.T.standard_error << " diffusion " << diffusion);
        CHECK(std::abs(r.T.value - diffusion) < 0.02 * diffusion + 3 * r.T.standard_error);
    }
}

TEST_CASE("Monte Carlo slab: deterministic for a seed, a time budget runs batches", "[monte_carlo]") {
    const SlabResult a = slab(1.0, 0.9, 0.85, {20000, 0, 42}), b = slab(1.0, 0.9, 0.85, {20000, 0, 42});
    CHECK(a.R.value == b.R.value);
    CHECK(a.T.value == b.T.value);
    const SlabResult c = slab(1.0, 0.9, 0.85, {20000, 0, 43});
    CHECK(c.R.value != a.R.value);
#ifdef _OPENMP
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const SlabResult single = slab(1.0, 0.9, 0.85, {20000, 0, 42});
    omp_set_num_threads(threads);
    CHECK(single.R.value == a.R.value);
    CHECK(single.T.value == a.T.value);
#endif
    const SlabResult timed = slab(1.0, 0.9, 0.85, {4096, 0.05, 1});
    CHECK(timed.seconds >= 0.05);
    CHECK(timed.samples % 4096 == 0);
    CHECK(timed.samples >= 4096);  // more batches where the machine is not busy
    CHECK_THROWS_WITH(slab(-1.0, 0.5, 0.0), Contains("tau = -1 is outside the valid range (0, 1e+06]"));
    CHECK_THROWS_WITH(slab(1.0, std::nan(""), 0.0), Contains("albedo = nan is not a number"));
    CHECK_THROWS_WITH(slab(1.0, 0.5, 1.0), Contains("g = 1 is outside the valid range (-1, 1)"));
    CHECK_THROWS_WITH(slab(1.0, 0.5, 0.0, {0, 0, 1}), Contains("samples = 0 must be positive"));
}

TEST_CASE("Monte Carlo: HG sampling has mean cosine g", "[monte_carlo]") {
    for (double g : {-0.7, 0.0, 0.3, 0.85, 0.99}) {
        Rng rng(9, 0);
        const int n = 400000;
        double s = 0, s2 = 0;
        for (int i = 0; i < n; ++i) {
            const double c = sample_hg_cosine(g, rng.uniform());
            s += c;
            s2 += c * c;
        }
        const double mean = s / n, se = std::sqrt((s2 / n - mean * mean) / n);
        INFO("g = " << g << " mean " << mean << " +- " << se);
        CHECK(std::abs(mean - g) < 3 * se);
        // Second moment: <cos^2> = (1 + 2 g^2) / 3 for HG.
        CHECK(std::abs(s2 / n - (1 + 2 * g * g) / 3) < 0.01);
    }
    CHECK(sample_hg_cosine(0.0, 0.25) == -0.5);
    CHECK(sample_hg_cosine(0.6, 0.0) == Approx(-1.0).margin(1e-15));
    CHECK(sample_hg_cosine(0.6, 1.0) == Approx(1.0).margin(1e-15));
}

namespace {

lbl::render::Camera camera(int w, int h) {
    lbl::render::Camera c;
    c.position = {4, -20, 4};
    c.target = {4, 4, 4};
    c.up = {0, 0, 1};
    c.fov_y_degrees = 30;
    c.width = w;
    c.height = h;
    return c;
}

/// A medium with coefficients per unit world length, as the tracer takes them.
lbl::scene::Medium physical_medium(double sigma_s, double sigma_a, double g) {
    return {sigma_s, sigma_a, g, lbl::scene::Model::physical};
}

}  // namespace

TEST_CASE("Monte Carlo images: an empty scene shows the sky exactly", "[monte_carlo][render]") {
    const lbl::Extents e{8, 8, 8};
    const lbl::DensityField<float> empty(e, std::vector<float>(e.sites(), 0.0f));
    const Volume v{e, 1.0, &empty, physical_medium(2.0, 0.5, 0.3)};
    const ImageResult r = render_image(v, {Sun{{0.3, 0.2, -1}, 2.0}, 0.37}, camera(12, 10), {4, 0, 1});
    for (float x : r.radiance.rgb) REQUIRE(x == 0.37f);
    for (float x : r.standard_error.rgb) REQUIRE(x == 0.0f);
    CHECK(r.samples_per_pixel == 4);
}

TEST_CASE("Monte Carlo images: an absorbing cube attenuates the sky by Beer-Lambert", "[monte_carlo][render]") {
    // Density 0.5 in the front half along the view, 1 behind: optical depth
    // sigma_t (0.5 + 1) 4 through the middle, the same for every ray of the
    // narrow centre pixel to within its spread.
    const lbl::Extents e{8, 8, 8};
    const auto density = lbl::test::density_field(e,
                                                  [](long long, long long y, long long) { return y < 4 ? 0.5 : 1.0; });
    const Volume v{e, 2.0, &density, physical_medium(0.0, 0.1, 0.0)};  // voxel size 2: world depth 8 per half
    lbl::render::Camera c = camera(9, 9);
    c.position = {8, -40, 8};
    c.target = {8, 8, 8};
    c.fov_y_degrees = 1;
    const ImageResult r = render_image(v, {Sun{{0, 0, -1}, 1.0}, 1.0}, c, {20000, 0, 2});
    const double exact = std::exp(-0.1 * (0.5 * 8 + 1.0 * 8));
    const double mean = r.radiance.at(4, 4, 0), se = r.standard_error.at(4, 4, 0);
    INFO("radiance " << mean << " +- " << se << " exact " << exact);
    CHECK(std::abs(mean - exact) < 3 * se + 1e-6);
}

TEST_CASE("Monte Carlo images: single scattering of the sun matches its closed form", "[monte_carlo][render]") {
    // Albedo 0.005: multiple scattering is below 0.5% of single. Density 1
    // below z = 4, 0.5 above; the view ray runs along +y at z = 3, the sun
    // shines straight down, so the optical depth towards the sun is
    // sigma_t (1 + 0.5 * 4) and the scattering angle is 90 degrees:
    //   L = sigma_s E p_HG(0) exp(-3 sigma_t) (1 - exp(-8 sigma_t)) / sigma_t.
    const lbl::Extents e{8, 8, 8};
    const auto density = lbl::test::density_field(e,
                                                  [](long long, long long, long long z) { return z < 4 ? 1.0 : 0.5; });
    const double sigma_s = 0.001, sigma_a = 0.199, sigma_t = sigma_s + sigma_a, g = 0.5;
    const Volume v{e, 1.0, &density, physical_medium(sigma_s, sigma_a, g)};
    lbl::render::Camera c = camera(9, 9);
    c.position = {4, -40, 3};
    c.target = {4, 4, 3};
    c.fov_y_degrees = 1;
    const ImageResult r = render_image(v, {Sun{{0, 0, -1}, 3.0}, 0.0}, c, {20000, 0, 4});
    const double p = (1 - g * g) / (4 * std::numbers::pi * std::pow(1 + g * g, 1.5));
    const double exact = sigma_s * 3.0 * p * std::exp(-3 * sigma_t) * (1 - std::exp(-8 * sigma_t)) / sigma_t;
    const double mean = r.radiance.at(4, 4, 0), se = r.standard_error.at(4, 4, 0);
    INFO("radiance " << mean << " +- " << se << " single scattering " << exact);
    CHECK(std::abs(mean - exact) < 0.01 * exact + 3 * se);
}

TEST_CASE("Monte Carlo images: deterministic for a seed, error falls as 1/sqrt(samples)", "[monte_carlo][render]") {
    const lbl::Extents e{8, 8, 8};
    const Volume v{e, 1.0, nullptr, physical_medium(0.8, 0.1, 0.5)};
    const Lighting light{Sun{{0.4, 0.3, -1}, 1.0}, 0.2};
    const lbl::render::Camera c = camera(16, 12);
    const ImageResult a = render_image(v, light, c, {16, 0, 5}), b = render_image(v, light, c, {16, 0, 5});
    CHECK(a.radiance.rgb == b.radiance.rgb);
#ifdef _OPENMP
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const ImageResult single = render_image(v, light, c, {16, 0, 5});
    omp_set_num_threads(threads);
    CHECK(single.radiance.rgb == a.radiance.rgb);
#endif
    const ImageResult more = render_image(v, light, c, {64, 0, 6});
    const double ratio = a.mean_standard_error / more.mean_standard_error;
    INFO("mean standard error " << a.mean_standard_error << " at 16 spp, " << more.mean_standard_error << " at 64");
    CHECK(ratio == Approx(2.0).epsilon(0.15));
    // The 64-sample image agrees with the 16-sample one within their errors, on average.
    double chi2 = 0;
    for (std::size_t i = 0; i < a.radiance.rgb.size(); i += 3) {
        const double diff = a.radiance.rgb[i] - more.radiance.rgb[i];
        const double var = std::pow(a.standard_error.rgb[i], 2) + std::pow(more.standard_error.rgb[i], 2);
        if (var > 0) chi2 += diff * diff / var;
    }
    CHECK(chi2 / double(a.radiance.pixels()) < 1.5);
    const ImageResult timed = render_image(v, light, c, {4, 0.02, 7});
    CHECK(timed.seconds >= 0.02);
    CHECK(timed.samples_per_pixel % 4 == 0);
    CHECK(timed.samples_per_pixel >= 4);  // at least one whole pass, however busy the machine
    CHECK_THROWS_WITH(render_image({e, 1.0, nullptr, physical_medium(-1.0, 0.1, 0.0)}, light, c),
                      Contains("sigma_s = -1 is outside the valid range"));
    CHECK_THROWS_WITH(render_image(v, light, c, {0, 0, 1}), Contains("samples_per_pixel = 0 must be positive"));
}
