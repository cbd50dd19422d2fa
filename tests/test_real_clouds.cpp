// Real clouds: the cloud phase function, its moments and its sampling; delta-M
// truncation on each lattice; the renderer's directional in-scattering.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include <lbl/descriptor/d3q19.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/descriptor/d3q27.hpp>
#include <lbl/phase/discrete_ordinates.hpp>
#include <lbl/phase/phase_function.hpp>
#include <lbl/reference/monte_carlo.hpp>
#include <lbl/render/lit_scene.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/truncation.hpp>

using namespace lbl;

namespace {

/// (1/2) integral of p(mu) P_l(mu) dmu by the composite Simpson rule in the angle, fine enough
/// for the 0.995 diffraction peak (its width is about 0.3 degrees).
double numeric_moment(const phase::PhaseFunction& p, int l) {
    const int n = 200000;
    const double h = std::numbers::pi / n;
    double sum = 0;
    for (int k = 0; k <= n; ++k) {
        const double theta = k * h, mu = std::cos(theta);
        const double weight = k == 0 || k == n ? 1 : k % 2 ? 4 : 2;
        sum += weight * p(mu) * std::legendre(unsigned(l), mu) * std::sin(theta);
    }
    return 0.5 * sum * h / 3;
}

}  // namespace

TEST_CASE("cloud phase: the fit's parameters, normalisation and closed-form moments", "[phase][real_clouds]") {
    const phase::CloudPhase c(20.0);
    CHECK(c.peak().g() == Approx(0.99461).margin(5e-5));
    CHECK(c.draine().g() == Approx(0.59379).margin(5e-5));
    CHECK(c.draine().alpha() == Approx(27.114).margin(5e-3));
    CHECK(c.draine_weight() == Approx(0.49816).margin(5e-5));
    for (double d : {5.0, 20.0, 50.0}) {
        const auto p = phase::PhaseFunction::cloud(d);
        CHECK(numeric_moment(p, 0) == Approx(1.0).epsilon(1e-6));
        CHECK(p.mean_cosine() == Approx(p.legendre_moment(1)).epsilon(1e-12));
        for (int l = 1; l <= 5; ++l) CHECK(p.legendre_moment(l) == Approx(numeric_moment(p, l)).epsilon(1e-5));
    }
    const auto hg = phase::PhaseFunction::henyey_greenstein(0.85);
    for (int l = 0; l <= 4; ++l) CHECK(hg.legendre_moment(l) == Approx(numeric_moment(hg, l)).epsilon(1e-6));
    CHECK_THROWS_WITH(phase::CloudPhase(4.0), Catch::Matchers::Contains("droplet diameter"));
    CHECK_THROWS_WITH(phase::CloudPhase(60.0), Catch::Matchers::Contains("droplet diameter"));
}

TEST_CASE("cloud phase: the Monte Carlo sampler draws the function itself", "[phase][real_clouds][monte_carlo]") {
    // The sampled moments of P_1 .. P_3 match the closed forms within 4 standard errors, and a
    // histogram in mu matches the density bin by bin.
    const auto p = phase::PhaseFunction::cloud(20.0);
    reference::Rng rng(7, 0);
    const int n = 400000, bins = 40;
    std::vector<double> moment(4, 0.0), moment2(4, 0.0);
    std::vector<long long> histogram(bins, 0);
    for (int k = 0; k < n; ++k) {
        const double mu = p.sample_cosine([&] { return rng.uniform(); });
        REQUIRE(std::abs(mu) <= 1.0);
        for (int l = 1; l <= 3; ++l) {
            const double v = std::legendre(unsigned(l), mu);
            moment[l] += v;
            moment2[l] += v * v;
        }
        ++histogram[std::min(bins - 1, int((mu + 1) / 2 * bins))];
    }
    for (int l = 1; l <= 3; ++l) {
        const double mean = moment[l] / n, se = std::sqrt((moment2[l] / n - mean * mean) / n);
        CHECK(std::abs(mean - p.legendre_moment(l)) < 4 * se);
    }
    for (int b = 0; b < bins - 1; ++b) {  // the last bin holds the peak: its share is the rest's complement
        const double lo = -1.0 + 2.0 * b / bins, hi = lo + 2.0 / bins;
        double expected = 0;
        for (int k = 0; k < 200; ++k) expected += p(lo + (k + 0.5) * (hi - lo) / 200) * (hi - lo) / 200 / 2;
        const double se = std::sqrt(expected * (1 - expected) / n);
        CHECK(std::abs(double(histogram[b]) / n - expected) < 4.5 * se + 1e-6);
    }
}

TEST_CASE("delta-M: the lattice's medium keeps the moments its directions carry", "[truncation][real_clouds]") {
    using scene::LatticeKind;
    const scene::Medium hg{0.999, 0.001, 0.85, scene::Model::physical};
    const auto q19 = scene::lattice_medium(hg, LatticeKind::d3q19, scene::Truncation::delta_m);
    const auto q27 = scene::lattice_medium(hg, LatticeKind::d3q27, scene::Truncation::delta_m);
    CHECK(q19.fraction == Approx(std::pow(0.85, 3)));
    CHECK(q27.fraction == Approx(std::pow(0.85, 4)));
    for (const auto& t : {q19, q27}) {
        // Energy and the mean cosine of f delta + (1 - f) HG(g*) are the phase function's.
        CHECK(t.medium.sigma_s == Approx((1 - t.fraction) * 0.999));
        CHECK(t.medium.sigma_a == 0.001);
        CHECK(t.fraction + (1 - t.fraction) * t.medium.g == Approx(0.85));
        CHECK(t.medium.phase == phase::PhaseKind::henyey_greenstein);
    }
    CHECK(q19.medium.g == Approx(0.61127).margin(1e-5));
    // Nothing to truncate: isotropic, backward, the seed's model; none keeps the mean cosine.
    const scene::Medium iso{0.9, 0.1, 0.0, scene::Model::physical};
    CHECK(scene::lattice_medium(iso, LatticeKind::d3q19, scene::Truncation::delta_m).fraction == 0.0);
    CHECK(scene::lattice_medium(iso, LatticeKind::d3q19, scene::Truncation::delta_m).medium.sigma_s == 0.9);
    const scene::Medium back{0.9, 0.1, -0.5, scene::Model::physical};
    CHECK(scene::lattice_medium(back, LatticeKind::d3q19, scene::Truncation::delta_m).fraction == 0.0);
    const scene::Medium seed{0.9, 0.1, 0.85, scene::Model::seed};
    CHECK(scene::lattice_medium(seed, LatticeKind::d3q19, scene::Truncation::delta_m).medium.g == 0.85);
    scene::Medium cloud{0.999, 0.001, 0.0, scene::Model::physical};
    cloud.phase = phase::PhaseKind::cloud;
    const auto none = scene::lattice_medium(cloud, LatticeKind::d3q19, scene::Truncation::none);
    CHECK(none.fraction == 0.0);
    CHECK(none.medium.g == Approx(cloud.phase_function().mean_cosine()));
    const auto truncated = scene::lattice_medium(cloud, LatticeKind::d3q19, scene::Truncation::delta_m);
    CHECK(truncated.fraction == Approx(cloud.phase_function().legendre_moment(3)));
    CHECK(truncated.medium.g > 0.0);
    CHECK(truncated.medium.g < cloud.phase_function().mean_cosine());
    // The cloud phase is the physical model's, with g left at 0.
    cloud.g = 0.5;
    CHECK_THROWS_WITH(cloud.validate(), Catch::Matchers::Contains("leave g at 0"));
    cloud.g = 0.0;
    cloud.model = scene::Model::seed;
    CHECK_THROWS_WITH(cloud.validate(), Catch::Matchers::Contains("needs the physical model"));
}

TEST_CASE("directional in-scattering: energy and mean cosine of the weights towards the camera",
          "[render][real_clouds]") {
    auto check = [](const auto& velocities, const auto& weights) {
        render::AngularLight light;
        light.velocities.assign(velocities.begin(), velocities.end());
        light.weights.assign(weights.begin(), weights.end());
        for (const Eigen::Vector3d& w : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 2, -3).normalized(),
                                         Eigen::Vector3d(0.3, -0.1, 0.2).normalized()})
            for (double g : {0.0, 0.3, 0.61, 0.75}) {
                const auto c = render::detail::directional_weights(light, w, g);
                double energy = 0, first = 0;
                for (std::size_t i = 0; i < c.size(); ++i) {
                    if (!(light.weights[i] > 0)) continue;
                    const auto& v = light.velocities[i];
                    const Eigen::Vector3d n = Eigen::Vector3d(v[0], v[1], v[2]).normalized();
                    energy += light.weights[i] * 4 * std::numbers::pi * c[i];
                    first += light.weights[i] * 4 * std::numbers::pi * c[i] * n.dot(w);
                }
                CHECK(energy == Approx(1.0).epsilon(1e-12));
                CHECK(first == Approx(g).margin(1e-9));
            }
        // Off the lattice's directions HG's weights tend to w_i (1 - mu_i)^(-3/2) as g' -> 1, not to
        // the nearest direction: a larger mean cosine is out of reach, and the weights stop there.
        const Eigen::Vector3d off = Eigen::Vector3d(1, 2, -3).normalized();
        const auto c = render::detail::directional_weights(light, off, 0.99);
        double first = 0;
        for (std::size_t i = 0; i < c.size(); ++i) {
            const auto& v = light.velocities[i];
            if (light.weights[i] > 0)
                first += light.weights[i] * 4 * std::numbers::pi * c[i] *
                         Eigen::Vector3d(v[0], v[1], v[2]).normalized().dot(off);
        }
        CHECK(first > 0.75);
        CHECK(first < 0.99);
    };
    check(velocities3<D3Q19>, phase::ordinate_weights<D3Q19>);
    check(velocities3<D3Q27>, phase::ordinate_weights<D3Q27>);
}

namespace {

struct MatrixCase {
    const char* name;
    scene::Medium medium;
    Eigen::Vector3d sun;
    double single_multiple, lattice_only;  // relative MSE measured against an 8 s reference (32 x 24, 24^3)
};

/// The relative MSE of docs/validation.md over the cloud's pixels, and the reference's own noise.
std::array<double, 2> relative_mse(const render::Image& x, const reference::ImageResult& r, double sky) {
    constexpr double eps = 1e-4;
    double e = 0, noise = 0;
    long long n = 0;
    for (std::size_t i = 0; i < std::size_t(x.width) * std::size_t(x.height); ++i) {
        const double ref = r.radiance.rgb[3 * i], se = r.standard_error.rgb[3 * i];
        if (std::abs(ref - sky) <= 1e-3 * sky) continue;
        const double d = double(x.rgb[3 * i]) - ref;
        e += d * d / (ref * ref + eps);
        noise += se * se / (ref * ref + eps);
        ++n;
    }
    return {e / double(n), noise / double(n)};
}

}  // namespace

TEST_CASE("real clouds against Monte Carlo: albedo 0.999, forward peaks, the sun on and off the lattice",
          "[real_clouds][monte_carlo][scene]") {
    // A small version of docs/validation.md's matrix: a 24^3 cumulus, D3Q19, delta-M and the
    // directional in-scattering, against a Monte Carlo image of 4096 paths per pixel. The bound
    // on each error is the one measured against a reference of 8 s (30,000 paths per pixel) with
    // a margin of half of it, plus twice this reference's own noise (which the measured error
    // includes). The old way (no truncation, isotropic in-scattering) is far off on HG 0.85.
    scene::Medium cloud{0.999, 0.001, 0.0, scene::Model::physical};
    cloud.phase = phase::PhaseKind::cloud;
    const std::vector<MatrixCase> cases{
        {"HG 0.85, sun on a lattice direction", {0.999, 0.001, 0.85, scene::Model::physical}, {1, 0, -1}, 0.0014,
         0.0022},
        {"HG 0.85, sun between directions", {0.999, 0.001, 0.85, scene::Model::physical}, {2, 1, -3}, 0.0105, 0.021},
        // The diffraction peak makes the reference's noise heavy-tailed: its sample standard error
        // hardly falls from 4,096 to 30,000 paths (0.021, 0.019), and the measured errors include it.
        {"cloud phase, sun on a lattice direction", cloud, {1, 0, -1}, 0.037, 0.145},
    };
    constexpr double sky_radiance = 0.15;
    scene::Scene sc;
    sc.density = scene::generate_cloud(scene::cumulus(Extents{24, 24, 24}, 1));
    sc.extents = sc.density->extents();
    sc.sky = sky_radiance;
    const render::Camera camera = render::framing_camera(*sc.density, 1.0, 32, 24);
    render::Sky sky;
    sky.zenith = sky.horizon = Eigen::Vector3d::Constant(sky_radiance);
    scene::LightingSettings ls;
    ls.steady.progress = 0;
    ls.steady.tolerance = 1e-5;
    const auto kernels = lbl::kernels::lbl_kernels();
    for (const MatrixCase& c : cases) {
        SECTION(c.name) {
            sc.medium = c.medium;
            sc.sun = scene::Sun{{c.sun.x(), c.sun.y(), c.sun.z()}, 10.0};
            reference::ImageSettings rs;
            rs.samples_per_pixel = 4096;
            rs.seed = 3;
            const auto ref = reference::render_image(reference::volume_of(sc), reference::lighting_of(sc), camera, rs);
            const auto light = scene::light_scene(sc, ls, kernels);
            REQUIRE(light.report.converged);
            for (const auto mode : {render::InScattering::single_plus_multiple, render::InScattering::lattice}) {
                const render::LitScene lit(sc, light, mode);
                const auto [error, noise] = relative_mse(lit.render(camera, sky), ref, sky_radiance);
                const double measured =
                    mode == render::InScattering::lattice ? c.lattice_only : c.single_multiple;
                INFO(c.name << (mode == render::InScattering::lattice ? ", lattice only" : ", single + multiple")
                            << ": relative MSE " << error << ", the reference's noise " << noise);
                CHECK(error < 1.5 * measured + 2 * noise);
            }
            if (c.medium.phase == phase::PhaseKind::henyey_greenstein && c.sun.y() == 0) {
                sc.truncation = scene::Truncation::none;
                ls.directional = false;
                const auto old = scene::light_scene(sc, ls, kernels);
                const render::LitScene lit(sc, old, render::InScattering::single_plus_multiple);
                const auto [error, noise] = relative_mse(lit.render(camera, sky), ref, sky_radiance);
                INFO("no truncation, isotropic in-scattering: relative MSE " << error);
                CHECK(error > 20 * c.single_multiple);
            }
        }
    }
}
