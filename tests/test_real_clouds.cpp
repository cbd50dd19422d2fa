// Real clouds: the cloud phase function, its moments and its sampling; delta-M
// truncation on each lattice; the renderer's directional in-scattering.
#include <catch2/catch.hpp>

#include "helpers.hpp"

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

TEST_CASE("forward cone: what stays is normalised, sampled exactly, and HG's share is the closed form",
          "[phase][real_clouds][monte_carlo]") {
    // HG's share inside mu_c: (1/2) integral_{mu_c}^1 p = (1 - g^2) / (2 g) ((1 - g)^-1 - D(mu_c)^-1/2),
    // D = 1 + g^2 - 2 g mu; the cone removes that less the cap's rectangle p(mu_c) (1 - mu_c) / 2.
    const double g = 0.99, degrees = 3, mu_c = std::cos(degrees * std::numbers::pi / 180);
    const phase::PhaseFunction hg = phase::PhaseFunction::henyey_greenstein(g);
    const double inside = (1 - g * g) / (2 * g) * (1 / (1 - g) - 1 / std::sqrt(1 + g * g - 2 * g * mu_c));
    CHECK(reference::ForwardCone(hg, degrees).kept() == Approx(1 - inside + hg(mu_c) * (1 - mu_c) / 2).epsilon(1e-9));
    CHECK(reference::ForwardCone(hg, 0).kept() == 1.0);
    CHECK_THROWS_WITH(reference::ForwardCone(hg, -1), Catch::Matchers::Contains("forward cone"));

    const reference::ForwardCone cone(phase::PhaseFunction::cloud(20.0), 2.0);
    CHECK(cone.kept() == Approx(0.6114).margin(1e-4));  // the diffraction peak is most of what goes
    // The density of what stays integrates to 1; its mean cosine, by quadrature and by sampling.
    const int n = 400000;
    double norm = 0, first = 0;
    for (int k = 0; k < n; ++k) {  // midpoint rule in mu, fine: what stays is bounded by p(mu_c)
        const double mu = -1 + (k + 0.5) * 2.0 / n, w = cone.density(mu) * 2 * std::numbers::pi * 2.0 / n;
        norm += w;
        first += w * mu;
    }
    CHECK(norm == Approx(1.0).epsilon(1e-6));
    reference::Rng rng(11, 0);
    double s = 0, s2 = 0;
    const int draws = 200000;
    for (int k = 0; k < draws; ++k) {
        const double mu = cone.sample_cosine([&] { return rng.uniform(); });
        s += mu;
        s2 += mu * mu;
    }
    const double mean = s / draws, se = std::sqrt((s2 / draws - mean * mean) / draws);
    CHECK(std::abs(mean - first) < 4 * se);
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
                const auto c = render::directional_weights(light, w, g);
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
        const auto c = render::directional_weights(light, off, 0.99);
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
    double single_multiple, lattice_only;  // relative MSE against a reference of 30,000+ paths per pixel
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
          "[real_clouds][monte_carlo][scene][long]") {
    // A small version of docs/validation.md's matrix: a 24^3 cumulus, D3Q19, delta-M and the
    // directional in-scattering, against a Monte Carlo image of 4096 paths per pixel. The bound
    // on each error is the one measured against a reference of 30,000 paths per pixel or more with
    // a margin of half of it, plus twice this reference's own noise (which the measured error
    // includes). The old way (no truncation, isotropic in-scattering) is far off on HG 0.85.
    scene::Medium cloud{0.999, 0.001, 0.0, scene::Model::physical};
    cloud.phase = phase::PhaseKind::cloud;
    const std::vector<MatrixCase> cases{
        {"HG 0.85, sun on a lattice direction", {0.999, 0.001, 0.85, scene::Model::physical}, {1, 0, -1}, 0.0014,
         0.0022},
        // Between directions the sun's beam is marched and its first collisions are the lattice's
        // source (scene/lighting.hpp); as an inflow fanned over three directions it gave 0.0105 and 0.021.
        {"HG 0.85, sun between directions", {0.999, 0.001, 0.85, scene::Model::physical}, {2, 1, -3}, 0.00145,
         0.0066},
        {"isotropic, sun between directions", {0.999, 0.001, 0.0, scene::Model::physical}, {2, 1, -3}, 0.00139,
         0.00139},
        // The reference counts deflections below 2 degrees as none (reference::ForwardCone): through
        // the diffraction peak its next-event estimate is otherwise heavy-tailed (standard error
        // 0.021 at 4,096 paths per pixel, 0.019 at 30,000).
        // Lattice-only scatters the sun's light towards the camera with the lattice's HG(g*), which
        // at right angles is 8 times the droplets' phase (Draine's lobes leave little light there).
        {"cloud phase, sun on a lattice direction", cloud, {1, 0, -1}, 0.0049, 0.088},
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
            if (c.medium.phase == phase::PhaseKind::cloud) rs.forward_cone_degrees = 2;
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

TEST_CASE("Monte Carlo through the renderer's medium: trilinear density, paths through the pixels' centres",
          "[monte_carlo][render][real_clouds]") {
    // A pure absorber seen against a sky of radiance 1: each pixel is the view ray's
    // transmittance. The renderer marches the trilinear density; the tracer, told to read the
    // density so and to send every path through the pixel's centre, estimates the same number.
    const Extents e{10, 9, 8};
    std::vector<float> v(e.sites());
    for (std::size_t s = 0; s < e.sites(); ++s) v[s] = float((s * 37 % 11) / 10.0);
    const DensityField<float> field(e, v);
    scene::Medium absorber{0.0, 0.6, 0.0, scene::Model::physical};
    const render::Camera camera = render::framing_camera(field, 1.0, 12, 9);
    render::Volume rv;
    rv.extents = e;
    rv.density = field.data();
    render::Sky sky;
    sky.zenith = sky.horizon = Eigen::Vector3d::Constant(1.0);
    const scene::Sun sun{{0, 0, -1}, 0.0};
    const render::Image picture =
        render::render(camera, rv, absorber, sun, sky, render::RenderSettings(render::InScattering::single_plus_multiple,
                                                                              0.05));
    reference::Volume mv{e, 1.0, &field, absorber};
    reference::ImageSettings rs;
    rs.samples_per_pixel = 4000;
    rs.pixel_centres = true;
    for (const auto interpolation : {reference::DensityInterpolation::trilinear, reference::DensityInterpolation::cells}) {
        mv.interpolation = interpolation;
        const auto mc = reference::render_image(mv, {sun, 1.0}, camera, rs);
        double worst = 0;  // in standard errors
        for (std::size_t i = 0; i < std::size_t(camera.width * camera.height); ++i) {
            const double se = std::max(double(mc.standard_error.rgb[3 * i]), 1e-4);
            worst = lbl::test::worst_of(worst, std::abs(double(picture.rgb[3 * i]) - mc.radiance.rgb[3 * i]) / se);
        }
        INFO("largest difference " << worst << " standard errors");
        if (interpolation == reference::DensityInterpolation::trilinear) CHECK(worst < 5);
        else CHECK(worst > 8);  // the cells' medium is another one (measured: 14)
    }
}
