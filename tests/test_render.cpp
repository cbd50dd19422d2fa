// The renderer: background, sun shadowing, single scattering against closed
// forms, phase anisotropy, image files, camera and parameter checks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <lbl/render/camera.hpp>
#include <lbl/render/image.hpp>
#include <lbl/render/renderer.hpp>

#include "helpers.hpp"

using Catch::Matchers::Contains;
using namespace lbl::render;
using lbl::scene::Medium;
using lbl::scene::Sun;

namespace {

constexpr double pi = std::numbers::pi;

Camera camera_at(Eigen::Vector3d position, Eigen::Vector3d target, int width, int height) {
    Camera c;
    c.position = position;
    c.target = target;
    c.width = width;
    c.height = height;
    return c;
}

std::vector<unsigned char> file_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A folder of its own per run, so that runs side by side do not share files.
std::filesystem::path scratch_dir(const std::string& name) {
    const auto dir = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(std::random_device{}()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

double normalised_hg(double g, double cos_theta) {
    return (1 - g * g) / (4 * pi * std::pow(1 + g * g - 2 * g * cos_theta, 1.5));
}

/// Density as the renderer's header defines it, written out here: trilinear between site centres
/// (x + 0.5, ...), clamped to the outermost centres inside the box [0, n]^3, zero outside it.
double trilinear_density(const lbl::Extents& e, const std::vector<float>& density, const Eigen::Vector3d& p) {
    const std::array<long long, 3> n{e.nx, e.ny, e.nz};
    std::array<long long, 3> lo{}, hi{};
    std::array<double, 3> f{};
    for (int k = 0; k < 3; ++k) {
        if (p[k] < 0 || p[k] > double(n[k])) return 0.0;
        const double c = std::clamp(p[k] - 0.5, 0.0, double(n[k] - 1));
        lo[k] = std::min(static_cast<long long>(c), n[k] - 1);
        hi[k] = std::min(lo[k] + 1, n[k] - 1);
        f[k] = c - double(lo[k]);
    }
    double v = 0;
    for (int corner = 0; corner < 8; ++corner) {
        double w = 1;
        std::array<long long, 3> at{};
        for (int k = 0; k < 3; ++k) {
            const bool upper = (corner >> k) & 1;
            at[k] = upper ? hi[k] : lo[k];
            w *= upper ? f[k] : 1 - f[k];
        }
        v += w * double(density[e.site(at[0], at[1], at[2])]);
    }
    return v;
}

/// exp(-optical depth) from each site centre towards the sun, by the midpoint rule in steps of
/// 1/50 voxel: another way to the lbl::scene::sun_transmittance of a medium of sigma_t per voxel.
std::vector<float> fine_sun_transmittance(const lbl::Extents& e, const std::vector<float>& density, double sigma_t,
                                          const Sun& sun) {
    const Eigen::Vector3d to_sun = -sun.unit_vector();
    std::vector<float> out(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const Eigen::Vector3d centre(x + 0.5, y + 0.5, z + 0.5);
                const Eigen::Vector3d size(double(e.nx), double(e.ny), double(e.nz));
                double way_out = std::numeric_limits<double>::infinity();
                for (int k = 0; k < 3; ++k)
                    if (to_sun[k] != 0)
                        way_out = std::min(way_out, ((to_sun[k] > 0 ? size[k] : 0.0) - centre[k]) / to_sun[k]);
                const auto steps = static_cast<long long>(std::ceil(way_out * 50));
                const double dt = way_out / double(steps);
                double depth = 0;
                for (long long i = 0; i < steps; ++i)
                    depth += trilinear_density(e, density, centre + (double(i) + 0.5) * dt * to_sun) * dt;
                out[e.site(x, y, z)] = static_cast<float>(std::exp(-sigma_t * depth));
            }
    return out;
}

}  // namespace

TEST_CASE("an empty scene renders exactly the sky background", "[render]") {
    const lbl::Extents e{8, 8, 8};
    const std::vector<float> density(e.sites(), 0.0f), light(e.sites(), 1.0f);
    const Volume volume{e, 1.0, density.data(), light.data(), nullptr};
    const Medium medium{0.5, 0.5, 0.3};
    const Sky sky{{0.1, 0.2, 0.9}, {0.8, 0.7, 0.6}, {1, 1, 1}};
    // From the side and a little below the box's top: rays above, into and below the horizon.
    const Camera camera = camera_at({-12, 4, 6}, {4, 4, 4}, 24, 18);
    REQUIRE(view_sees_volume(camera, volume));
    for (const InScattering mode : {InScattering::lattice, InScattering::single_plus_multiple}) {
        const Image image = render(camera, volume, medium, Sun{{1, 0, -1}, 3.0}, sky, RenderSettings{mode, 0.5});
        REQUIRE(image.width == 24);
        REQUIRE(image.height == 18);
        std::vector<float> expected;
        for (int row = 0; row < camera.height; ++row)
            for (int column = 0; column < camera.width; ++column) {
                const Eigen::Vector3d b = sky.background(camera.ray(column + 0.5, row + 0.5).direction);
                for (int ch = 0; ch < 3; ++ch) expected.push_back(static_cast<float>(b[ch]));
            }
        CHECK(lbl::test::bitwise_equal(image.rgb, expected));
    }
}

TEST_CASE("a slab between the sun and a region shades it by exp(-optical depth)", "[render]") {
    // For each axis: a layer 4 sites thick across the volume, the sun beyond it
    // and tilted off that axis. Trilinear density across the layer integrates
    // to 4 voxels, so below it T_sun = exp(-sigma_t * 4 / cos(tilt)).
    const long long n = 16;
    const lbl::Extents e{n, n, n};
    const Medium medium{0.2, 0.3 - 0.2, 0.0};  // sigma_t = 0.3 exactly
    for (int axis = 0; axis < 3; ++axis) {
        std::vector<float> density(e.sites(), 0.0f);
        for (long long z = 0; z < n; ++z)
            for (long long y = 0; y < n; ++y)
                for (long long x = 0; x < n; ++x) {
                    const long long along = axis == 0 ? x : axis == 1 ? y : z;
                    if (along >= 10 && along <= 13) density[e.site(x, y, z)] = 1.0f;
                }
        Eigen::Vector3d travel{0.2, 0.1, 0.15};
        travel[axis] = -1;  // from the high side of the axis down through the layer
        const Sun sun{{travel.x(), travel.y(), travel.z()}, 1.0};
        const Eigen::Vector3d to_sun = -travel.normalized();
        const double expected = std::exp(-medium.per_voxel(1.0).sigma_t * 4.0 / to_sun[axis]);
        const Volume volume{e, 1.0, density.data(), nullptr, nullptr};
        const std::vector<float> t_sun = lbl::scene::sun_transmittance(volume.extents, volume.density, medium, sun,
                                                                       volume.voxel_size);
        REQUIRE(t_sun.size() == e.sites());
        int checked = 0;
        for (long long z = 0; z < n; ++z)
            for (long long y = 0; y < n; ++y)
                for (long long x = 0; x < n; ++x) {
                    const Eigen::Vector3d centre{x + 0.5, y + 0.5, z + 0.5};
                    if (centre[axis] > 10.0) continue;  // below the layer only
                    // Only where the sun ray and its neighbours leave through the far face, not a side.
                    const Eigen::Vector3d exit = centre + (double(n) - centre[axis]) / to_sun[axis] * to_sun;
                    bool clear = true;
                    for (int k = 0; k < 3; ++k)
                        if (k != axis && (exit[k] < 2.0 || exit[k] > double(n) - 2.0)) clear = false;
                    if (!clear) continue;
                    CHECK(t_sun[e.site(x, y, z)] == Approx(expected).margin(1e-3));
                    ++checked;
                }
        CHECK(checked > 100);
        // Above the layer nothing stands in the sunlight.
        CHECK(t_sun[e.site(n - 1 - (axis == 0 ? 0 : 8), n - 1 - (axis == 1 ? 0 : 8), n - 1 - (axis == 2 ? 0 : 8))] ==
              1.0f);
    }
}

TEST_CASE("sunlight through a density ramp is attenuated by its integral", "[render]") {
    // Density rising with height, rho = z / n between the lowest and highest
    // centres and constant beyond: along a slanted ray from height z0 to the top,
    // depth = (integral of z / n from z0 to n - 1/2, plus 1/2 (n - 1/2) / n) / cos.
    const long long n = 16;
    const lbl::Extents e{n, n, n};
    std::vector<float> density(e.sites());
    for (std::size_t s = 0; s < e.sites(); ++s) density[s] = float((double(s / std::size_t(n * n)) + 0.5) / double(n));
    const Medium medium{0.3, 0.1, 0.0};
    const Sun sun{{0.25, -0.2, -1}, 1.0};
    const Eigen::Vector3d to_sun = -sun.unit_vector();
    const std::vector<float> t_sun = lbl::scene::sun_transmittance(e, density.data(), medium, sun, 1.0);
    const double top = double(n) - 0.5;
    for (long long z = 0; z < n; ++z) {
        const double z0 = double(z) + 0.5;
        const double depth = ((top * top - z0 * z0) / (2 * double(n)) + 0.5 * top / double(n)) / to_sun.z();
        // A column whose sunward ray leaves through the top, away from the sides.
        CHECK(t_sun[e.site(12, 3, z)] == Approx(std::exp(-medium.per_voxel(1.0).sigma_t * depth)).margin(1e-5));
    }
}

TEST_CASE("single scattering of a thin uniform medium matches the closed form", "[render]") {
    // Looking straight down into a homogeneous box lit from straight above:
    // at depth s the sunlight and the view are both attenuated by exp(-sigma_t s),
    // and the scattering angle is 180 degrees, so
    //   L = sigma_s I p(-1) (1 - exp(-2 sigma_t n)) / (2 sigma_t) + exp(-sigma_t n) horizon.
    const long long n = 16;
    const Volume volume{{n, n, n}, 1.0, nullptr, nullptr, nullptr};
    const Medium medium{0.015, 0.005, 0.3};
    const Sun sun{{0, 0, -1}, 2.0};
    const Sky sky{{0.3, 0.3, 0.3}, {0.1, 0.2, 0.4}, {1, 1, 1}};
    Camera camera = camera_at({8, 8, 40}, {8, 8, 0}, 3, 3);
    camera.up = {0, 1, 0};
    camera.fov_y_degrees = 10;
    const double st = medium.per_voxel(volume.voxel_size).sigma_t, depth = double(n);
    const double single = medium.sigma_s * sun.intensity * normalised_hg(medium.g, -1.0) *
                          (1 - std::exp(-2 * st * depth)) / (2 * st);
    // Against a black sky the pixel is the scattered light alone.
    const Sky black{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}};
    // Both ways to say "density 1 everywhere": no field, and a field of ones.
    const std::vector<float> ones(volume.extents.sites(), 1.0f);
    Volume filled = volume;
    filled.density = ones.data();
    for (const Volume& v : {volume, filled}) {
        const Image alone = render(camera, v, medium, sun, black, {InScattering::single_plus_multiple, 0.5});
        for (int ch = 0; ch < 3; ++ch) CHECK(alone.at(1, 1, ch) == Approx(single).epsilon(1e-3));
    }
    // The sky behind is attenuated through the whole depth and added.
    const Image image = render(camera, volume, medium, sun, sky, {InScattering::single_plus_multiple, 0.5});
    for (int ch = 0; ch < 3; ++ch)
        CHECK(image.at(1, 1, ch) == Approx(single + std::exp(-st * depth) * sky.horizon[ch]).epsilon(1e-3));

    // The lattice mode with a uniform light field: a constant source, integrated exactly.
    const std::vector<float> light(volume.extents.sites(), 3.0f);
    Volume lit = volume;
    lit.lattice_light = light.data();
    const Image uniform = render(camera, lit, medium, sun, sky, {InScattering::lattice, 0.5});
    const double source = medium.sigma_s * 3.0 / (4 * pi) * (1 - std::exp(-st * depth)) / st;
    for (int ch = 0; ch < 3; ++ch)
        CHECK(uniform.at(1, 1, ch) == Approx(source + std::exp(-st * depth) * sky.horizon[ch]).epsilon(1e-6));
}

TEST_CASE("voxel size: an absorbing box seen along an axis transmits exp(-sigma_t L), L in world units",
          "[render][voxel_size]") {
    // The physical model's coefficients are per unit world length: a box of n voxels of size h is
    // L = n h deep, whatever n and h are. Nothing scatters; the sky's horizon shows through.
    const Sky sky{{0.3, 0.3, 0.3}, {0.2, 0.5, 0.8}, {1, 1, 1}};
    const Sun dark{{0, 0, -1}, 0.0};
    for (const double h : {0.25, 1.0, 2.5}) {
        for (const long long n : {8LL, 15LL}) {
            const double depth = double(n) * h;
            const double sigma_a = 1.7 / depth;  // optical depth 1.7 across
            const Medium medium{0.0, sigma_a, 0.0, lbl::scene::Model::physical};
            const std::vector<float> ones(std::size_t(n * n * n), 1.0f), halves(ones.size(), 0.5f);
            for (const float* density : {static_cast<const float*>(nullptr), ones.data(), halves.data()}) {
                const double rho = density == halves.data() ? 0.5 : 1.0;
                INFO("voxel size " << h << ", " << n << " voxels, density " << rho);
                const Volume volume{{n, n, n}, h, density, nullptr, nullptr};
                const double expected = std::exp(-rho * sigma_a * depth);
                // Straight down, and along -x (both see the horizon colour).
                Camera down = camera_at({depth / 2, depth / 2, 3 * depth}, {depth / 2, depth / 2, 0}, 3, 3);
                down.up = {0, 1, 0};
                down.fov_y_degrees = 5;
                Camera side = camera_at({4 * depth, depth / 2, depth / 2}, {0, depth / 2, depth / 2}, 3, 3);
                side.fov_y_degrees = 5;
                for (const Camera& camera : {down, side}) {
                    const Image image = render(camera, volume, medium, dark, sky, {InScattering::single_plus_multiple});
                    for (int ch = 0; ch < 3; ++ch)
                        CHECK(image.at(1, 1, ch) == Approx(expected * sky.horizon[ch]).epsilon(1e-5));
                }
            }
        }
    }
}

TEST_CASE("voxel size: the sun's transmittance to each site is exp(-sigma_t * world distance)",
          "[render][voxel_size]") {
    // A homogeneous box of n voxels of size h, density 1 given as a field: from a site's centre the
    // way out towards the sun is min over the axes of (distance to that face / |cosine|), in world units.
    const long long n = 12;
    const lbl::Extents e{n, n, n};
    const std::vector<float> ones(e.sites(), 1.0f);
    const Sun sun{{0.3, -0.2, -1}, 1.0};
    const Eigen::Vector3d to_sun = -sun.unit_vector();
    for (const double h : {0.2, 1.0, 3.0}) {
        const Medium medium{0.3 / h, 0.2 / h, 0.0, lbl::scene::Model::physical};  // 0.5 per voxel
        const std::vector<float> t = lbl::scene::sun_transmittance(e, ones.data(), medium, sun, h);
        double worst = 0;
        for (long long z = 0; z < n; ++z)
            for (long long y = 0; y < n; ++y)
                for (long long x = 0; x < n; ++x) {
                    const Eigen::Vector3d centre = h * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5);
                    double way_out = std::numeric_limits<double>::infinity();
                    for (int k = 0; k < 3; ++k)
                        way_out = std::min(way_out, ((to_sun[k] > 0 ? double(n) * h : 0.0) - centre[k]) / to_sun[k]);
                    const double expected = std::exp(-(medium.sigma_s + medium.sigma_a) * way_out);
                    worst = std::max(worst, std::abs(double(t[e.site(x, y, z)]) - expected) / expected);
                }
        INFO("voxel size " << h);
        CHECK(worst < 1e-5);
    }
}

TEST_CASE("voxel size: a finer grid over the same world box gives the same image, as the closed form says",
          "[render][voxel_size]") {
    // A homogeneous box 8 world units on a side at 8, 16 and 32 voxels, lit from straight above and
    // seen from straight above (the closed form of the single-scattering test, in world units), and
    // from an oblique camera, whose images must agree.
    const double size = 8.0;
    const Medium medium{0.03, 0.01, 0.3, lbl::scene::Model::physical};  // per world unit
    const double st = medium.sigma_s + medium.sigma_a;
    const Sun sun{{0, 0, -1}, 2.0};
    const Sky black{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}};
    const double single =
        medium.sigma_s * sun.intensity * normalised_hg(medium.g, -1.0) * (1 - std::exp(-2 * st * size)) / (2 * st);
    Camera down = camera_at({4, 4, 20}, {4, 4, 0}, 3, 3);
    down.up = {0, 1, 0};
    down.fov_y_degrees = 10;
    const Camera oblique = camera_at({-9, -6, 14}, {4, 4, 3}, 16, 12);
    const Sun slanted{{0.4, 0.3, -1}, 2.0};
    std::vector<Image> views;
    for (const long long n : {8LL, 16LL, 32LL}) {
        INFO(n << " voxels");
        const Volume volume{{n, n, n}, size / double(n), nullptr, nullptr, nullptr};
        const Image image = render(down, volume, medium, sun, black, {InScattering::single_plus_multiple, 0.5});
        for (int ch = 0; ch < 3; ++ch) CHECK(image.at(1, 1, ch) == Approx(single).epsilon(2e-3));
        views.push_back(render(oblique, volume, medium, slanted, black, {InScattering::single_plus_multiple, 0.5}));
    }
    // The oblique views differ where the sun's optical depth, interpolated between site centres, is
    // not linear (clamped within half a voxel of the faces; bent where its way out turns from one
    // face to another): by less than 1% of the brightest pixel, and second order in the voxel size.
    const float brightest = *std::max_element(views[2].rgb.begin(), views[2].rgb.end());
    std::array<double, 2> difference{0, 0};
    int lit = 0;
    for (std::size_t i = 0; i < views[2].rgb.size(); ++i) {
        lit += views[2].rgb[i] > 0.0f;
        for (std::size_t k = 0; k < 2; ++k)
            difference[k] = std::max(difference[k], double(std::abs(views[k].rgb[i] - views[2].rgb[i])));
    }
    INFO("largest differences from 32 voxels: " << difference[0] << " at 8, " << difference[1] << " at 16; brightest "
                                                << brightest);
    CHECK(lit > 100);
    CHECK(difference[0] < 1e-2 * brightest);
    CHECK(difference[1] < difference[0] / 3);
}

TEST_CASE("voxel size: scaling the voxels and the camera together changes nothing", "[render][voxel_size]") {
    // A ball of cloud seen from the side, with a lattice light field. Scaled by s: the seed's
    // coefficients are per step (one voxel) and stay; the physical ones per unit length go as 1 / s.
    const lbl::Extents e{20, 18, 16};
    std::vector<float> density(e.sites()), light(e.sites());
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const double r = std::hypot(x - 9.5, y - 8.0, z - 7.5) / 7.0;
                density[e.site(x, y, z)] = r < 1 ? float(1 - r * r) : 0.0f;
                light[e.site(x, y, z)] = 1.0f + float(z) / 8.0f;
            }
    const Sun sun{{0.4, -0.3, -0.8}, 2.0};
    const Sky sky{};
    const Camera base = camera_at({-14, -10, 12}, {10, 9, 8}, 14, 10);
    auto scaled = [&](double s) {
        Camera c = base;
        c.position *= s;
        c.target *= s;
        return c;
    };
    for (const InScattering mode : {InScattering::single_plus_multiple, InScattering::lattice}) {
        const Volume unit{e, 1.0, density.data(), light.data(), nullptr};
        const Medium seed{0.3, 0.05, 0.4};
        const Medium physical{0.3, 0.05, 0.4, lbl::scene::Model::physical};
        const Image seed_image = render(base, unit, seed, sun, sky, {mode, 0.5});
        const Image physical_image = render(base, unit, physical, sun, sky, {mode, 0.5});
        // At voxel size 1 the two models' coefficients mean the same.
        CHECK(lbl::test::bitwise_equal(seed_image.rgb, physical_image.rgb));
        for (const double s : {0.125, 3.0}) {
            INFO("scale " << s);
            Volume volume = unit;
            volume.voxel_size = s;
            const Image a = render(scaled(s), volume, seed, sun, sky, {mode, 0.5});
            const Image b = render(scaled(s), volume, Medium{0.3 / s, 0.05 / s, 0.4, lbl::scene::Model::physical}, sun,
                                   sky, {mode, 0.5});
            for (std::size_t i = 0; i < a.rgb.size(); ++i) {
                CHECK(a.rgb[i] == Approx(seed_image.rgb[i]).epsilon(1e-5));
                CHECK(b.rgb[i] == Approx(seed_image.rgb[i]).epsilon(1e-5));
            }
            // The physical medium kept per unit length is s times as thick per voxel: another image.
            const Image thicker = render(scaled(s), volume, physical, sun, sky, {mode, 0.5});
            double change = 0;
            for (std::size_t i = 0; i < a.rgb.size(); ++i)
                change = std::max(change, double(std::abs(thicker.rgb[i] - a.rgb[i])));
            CHECK(change > 0.05);
        }
    }
}

TEST_CASE("voxel size: a uniform lattice light field seen through the box, in world units", "[render][voxel_size]") {
    // Lattice mode, a constant source: L = (sigma_s / sigma_t) E / (4 pi) (1 - exp(-sigma_t L)).
    const Sky black{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}};
    const Medium medium{0.15, 0.05, 0.0, lbl::scene::Model::physical};
    const double st = medium.sigma_s + medium.sigma_a;
    for (const double h : {0.3, 2.0}) {
        const long long n = 10;
        const std::vector<float> light(std::size_t(n * n * n), 3.0f);
        const Volume volume{{n, n, n}, h, nullptr, light.data(), nullptr};
        const double depth = double(n) * h;
        Camera down = camera_at({depth / 2, depth / 2, 3 * depth}, {depth / 2, depth / 2, 0}, 3, 3);
        down.up = {0, 1, 0};
        down.fov_y_degrees = 5;
        const Image image = render(down, volume, medium, Sun{}, black, {InScattering::lattice, 0.5});
        const double expected = medium.sigma_s / st * 3.0 / (4 * pi) * (1 - std::exp(-st * depth));
        INFO("voxel size " << h);
        for (int ch = 0; ch < 3; ++ch) CHECK(image.at(1, 1, ch) == Approx(expected).epsilon(1e-6));
    }
}

TEST_CASE("forward scattering brightens the view towards the sun", "[render]") {
    // The sun shines along +x; the camera on the far side looks back at it through the cloud.
    const Volume volume{{8, 8, 8}, 1.0, nullptr, nullptr, nullptr};
    const Sun sun{{1, 0, 0}, 1.0};
    const Sky black{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}};
    const Camera camera = camera_at({30, 4, 4}, {0, 4, 4}, 5, 5);
    auto brightness = [&](double g) {
        const Image image = render(camera, volume, Medium{0.1, 0.12 - 0.1, g}, sun, black,
                                   {InScattering::single_plus_multiple, 0.5});
        return image.at(2, 2, 0);
    };
    const float forward = brightness(0.6), isotropic = brightness(0.0), backward = brightness(-0.6);
    CHECK(forward > 5 * isotropic);
    CHECK(isotropic > 5 * backward);
    CHECK(backward > 0);
}

TEST_CASE("the sun's transmittance: against a fine march of its own, given or computed, empty blocks skipped",
          "[render]") {
    // A ball of cloud in a larger empty box. The grid is checked against an independent fine march;
    // render reads a grid it is given (one of zeros: no sunlight); computing the transmittance only
    // where density lookups can read it, and jumping over empty blocks, changes no pixel.
    const lbl::Extents e{30, 26, 20};
    std::vector<float> density(e.sites(), 0.0f), light(e.sites(), 0.0f);
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x) {
                const double r = std::hypot(x - 12.0, y - 14.0, z - 9.0) / 6.0;
                density[e.site(x, y, z)] = r < 1 ? float(1 - r * r) : 0.0f;
                light[e.site(x, y, z)] = float(z) / 20.0f;
            }
    const Medium medium{0.4, 0.1, 0.5};
    const Camera camera = camera_at({-10, -8, 12}, {7, 6, 5}, 20, 16);
    const RenderSettings settings{InScattering::single_plus_multiple, 0.5};
    // From above, and from below and the side: shadows fall across block faces both ways.
    for (const Eigen::Vector3d& travel : {Eigen::Vector3d(0.4, -0.3, -0.8), Eigen::Vector3d(-0.5, 0.6, 0.4)}) {
        const Sun sun{{travel.x(), travel.y(), travel.z()}, 2.0};
        Volume volume{e, 0.5, density.data(), light.data(), nullptr};
        const std::vector<float> grid = lbl::scene::sun_transmittance(volume.extents, volume.density, medium, sun,
                                                                      volume.voxel_size);
        const std::vector<float> reference = fine_sun_transmittance(e, density, medium.sigma_s + medium.sigma_a, sun);
        // The grid's trapezoids span one plane spacing along the ray (1.2 and 1.5 voxels here),
        // second order: its optical depths are within 2% of the deepest's.
        double worst = 0, deepest = 0;
        for (std::size_t s = 0; s < e.sites(); ++s) {
            const double depth = -std::log(double(reference[s]));
            worst = std::max(worst, std::abs(-std::log(double(grid[s])) - depth));
            deepest = std::max(deepest, depth);
        }
        INFO("largest optical depth difference from the fine march " << worst << ", deepest " << deepest);
        CHECK(worst < 0.02 * deepest);
        CHECK(deepest > 3);  // the ball casts a deep shadow

        const Image computed = render(camera, volume, medium, sun, Sky{}, settings);
        volume.sun_transmittance = grid.data();
        CHECK(lbl::test::bitwise_equal(computed.rgb, render(camera, volume, medium, sun, Sky{}, settings).rgb));
        volume.sun_transmittance = reference.data();
        const Image fine = render(camera, volume, medium, sun, Sky{}, settings);
        for (std::size_t i = 0; i < fine.rgb.size(); ++i) CHECK(computed.rgb[i] == Approx(fine.rgb[i]).epsilon(1e-2));
        // A grid of zeros: the sun reaches no site, as if it did not shine.
        const std::vector<float> zeros(e.sites(), 0.0f);
        volume.sun_transmittance = zeros.data();
        const Image shadowed = render(camera, volume, medium, sun, Sky{}, settings);
        volume.sun_transmittance = nullptr;
        const Image sunless = render(camera, volume, medium, Sun{sun.direction, 0.0}, Sky{}, settings);
        CHECK(lbl::test::bitwise_equal(shadowed.rgb, sunless.rgb));
        CHECK_FALSE(lbl::test::bitwise_equal(shadowed.rgb, computed.rgb));
    }
    // The ball shows: some pixels differ from the sky behind them.
    const Image image = render(camera, {e, 0.5, density.data(), light.data(), nullptr}, medium, Sun{}, Sky{}, settings);
    int cloudy = 0;
    for (int row = 0; row < camera.height; ++row)
        for (int column = 0; column < camera.width; ++column)
            cloudy += image.at(row, column, 2) !=
                      static_cast<float>(Sky{}.background(camera.ray(column + 0.5, row + 0.5).direction)[2]);
    CHECK(cloudy > 20);
}

TEST_CASE("tone mapping: exposure, curve and sRGB to 8 bits", "[render]") {
    CHECK(srgb_encode(0.0) == 0.0);
    CHECK(srgb_encode(1.0) == Approx(1.0));
    CHECK(srgb_encode(0.5) == Approx(0.7353569831));
    CHECK(tone_curve(1.0, ToneCurve::reinhard) == 0.5);
    CHECK(tone_curve(1e30, ToneCurve::filmic) == 1.0);
    CHECK(tone_curve(-1.0, ToneCurve::filmic) == 0.0);
    CHECK(tone_curve(std::nan(""), ToneCurve::reinhard) == 0.0);
    const Image image{2, 1, {0.0f, 0.5f, 1.0f, 4.0f, 1e6f, -1.0f}};
    const auto bytes = tone_map(image, {2.0, ToneCurve::reinhard});
    // 2 * 0.5 = 1 -> 0.5 -> sRGB 0.735 -> 188.
    CHECK(std::vector<int>(bytes.begin(), bytes.end()) == std::vector<int>{0, 188, 213, 242, 255, 0});
    CHECK_THROWS_WITH(tone_map(image, {-1.0, ToneCurve::filmic}), Contains("exposure = -1"));
}

TEST_CASE("PNG files are written whole, with the image's size", "[render]") {
    const auto dir = scratch_dir("lbl-render-png");
    Image image = Image::blank(7, 5);
    for (std::size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = float(i) / float(image.rgb.size());
    const auto path = dir / "out.png";
    write_png(path, image, {});
    const auto bytes = file_bytes(path);
    REQUIRE(bytes.size() > 33);
    const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    CHECK(std::memcmp(bytes.data(), signature, 8) == 0);
    CHECK(std::memcmp(bytes.data() + 12, "IHDR", 4) == 0);
    auto be32 = [&](std::size_t at) {
        return unsigned(bytes[at]) << 24 | unsigned(bytes[at + 1]) << 16 | unsigned(bytes[at + 2]) << 8 | bytes[at + 3];
    };
    CHECK(be32(16) == 7);   // width
    CHECK(be32(20) == 5);   // height
    CHECK(bytes[24] == 8);  // bits per channel
    CHECK(bytes[25] == 2);  // colour type: RGB
    // Written again over the old one, and no temporary is left beside it.
    write_png(path, image, {0.5, ToneCurve::clamp});
    CHECK(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()) == 1);
    CHECK_THROWS_WITH(write_png(dir / "missing" / "out.png", image), Contains("missing/out.png"));
    CHECK_THROWS_WITH(write_png(path, Image{2, 2, {1.0f}}), Contains("expected 12"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("PFM files round-trip exactly, rows bottom to top", "[render]") {
    const auto dir = scratch_dir("lbl-render-pfm");
    Image image = Image::blank(6, 4);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-3.0f, 1e4f);
    for (float& v : image.rgb) v = u(rng);
    image.rgb[5] = 1e-42f;  // subnormal
    const auto path = dir / "out.pfm";
    write_pfm(path, image);
    const Image back = read_pfm(path);
    CHECK(back.width == 6);
    CHECK(back.height == 4);
    CHECK(lbl::test::bitwise_equal(back.rgb, image.rgb));
    const auto bytes = file_bytes(path);
    const std::string header = "PF\n6 4\n-1\n";
    REQUIRE(bytes.size() == header.size() + image.rgb.size() * 4);
    CHECK(std::memcmp(bytes.data(), header.data(), header.size()) == 0);
    float first;
    std::memcpy(&first, bytes.data() + header.size(), 4);  // little-endian on the test machine too
    CHECK(first == image.at(3, 0, 0));                     // the bottom row comes first
    CHECK_THROWS_WITH(read_pfm(dir / "absent.pfm"), Contains("cannot open"));
    std::ofstream(dir / "short.pfm", std::ios::binary) << "PF\n6 4\n-1\n1234";
    CHECK_THROWS_WITH(read_pfm(dir / "short.pfm"), Contains("truncated"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("camera settings are checked, naming what is wrong", "[render]") {
    Camera good = camera_at({-5, 0, 0}, {0, 0, 0}, 4, 3);
    CHECK_NOTHROW(good.validate());
    Camera c = good;
    c.width = 0;
    CHECK_THROWS_WITH(c.validate(), Contains("camera width = 0"));
    c = good;
    c.height = -2;
    CHECK_THROWS_WITH(c.validate(), Contains("camera height = -2"));
    c = good;
    c.target = c.position;
    CHECK_THROWS_WITH(c.validate(), Contains("same point"));
    c = good;
    c.fov_y_degrees = 180;
    CHECK_THROWS_WITH(c.validate(), Contains("fov_y_degrees = 180"));
    c = good;
    c.up = {2, 0, 0};
    CHECK_THROWS_WITH(c.validate(), Contains("parallel"));
    c = good;
    c.position.x() = std::nan("");
    CHECK_THROWS_WITH(c.validate(), Contains("camera position"));
    const Volume volume{{4, 4, 4}, 1.0, nullptr, nullptr, nullptr};
    c = good;
    c.width = 0;
    CHECK_THROWS_WITH(render(c, volume, {}, {}, {}, {InScattering::single_plus_multiple, 0.5}),
                      Contains("camera width = 0"));
    // The centre ray is the view direction; the top-left corner ray points up and to the left.
    CHECK(good.ray(2, 1.5).direction.isApprox(Eigen::Vector3d(1, 0, 0)));
    const Eigen::Vector3d corner = good.ray(0, 0).direction;
    CHECK(corner.y() > 0);  // left of +x, with z up, is +y
    CHECK(corner.z() > 0);
    const Eigen::Vector3d top = good.ray(2, 0).direction;
    CHECK(std::atan2(top.z(), top.x()) * 360 / pi == Approx(good.fov_y_degrees));
}

TEST_CASE("the camera's field of view and the framing camera's inputs are checked before use", "[render]") {
    Camera c = camera_at({-5, 0, 0}, {0, 0, 0}, 4, 3);
    for (double fov : {1e-320, 0.001, 179.5, std::nan("")}) {
        c.fov_y_degrees = fov;
        CHECK_THROWS_WITH(c.validate(), Contains("fov_y_degrees = ") && Contains("[0.01, 179]"));
    }
    c.fov_y_degrees = 0.01;
    CHECK_NOTHROW(c.validate());
    const lbl::DensityField<float> density({4, 4, 4}, std::vector<float>(64, 1.0f));
    // A fov of 1e-320 would put the camera at -inf, a voxel size of 0 on the target.
    CHECK_THROWS_WITH(framing_camera(density, 1.0, 4, 3, 1e-320), Contains("fov_y_degrees = 1e-320"));
    for (double voxel : {0.0, 1e-320, std::nan(""), -1.0})
        CHECK_THROWS_WITH(framing_camera(density, voxel, 4, 3), Contains("voxel size = "));
    CHECK_THROWS_WITH(framing_camera(density, 1.0, 0, 3), Contains("camera width = 0"));
    const Camera framed = framing_camera(density, 1e-30, 4, 3, 0.01);
    CHECK(framed.position.allFinite());
}

TEST_CASE("the default up is z, and y for a camera looking straight down or up", "[render]") {
    CHECK(default_up({1, 2, -3}) == Eigen::Vector3d(0, 0, 1));
    CHECK(default_up({0, 0, -7}) == Eigen::Vector3d(0, 1, 0));
    CHECK(default_up({0, 0, 2}) == Eigen::Vector3d(0, 1, 0));
    CHECK_THROWS_WITH(default_up({0, 0, 0}), Contains("view direction is zero"));
    // Straight down with that default: the image's top is +y, its right +x.
    Camera top = camera_at({2, 2, 10}, {2, 2, 0}, 4, 4);
    top.up = default_up(top.target - top.position);
    CHECK_NOTHROW(top.validate());
    CHECK(top.ray(2, 0).direction.y() > 0);
    CHECK(top.ray(4, 2).direction.x() > 0);
    top.up = {0, 0, 1};
    CHECK_THROWS_WITH(top.validate(), Contains("camera up (0, 0, 1) is zero or parallel to the view direction"));
}

TEST_CASE("render parameters are checked, naming what is wrong", "[render]") {
    const Volume volume{{4, 4, 4}, 1.0, nullptr, nullptr, nullptr};
    const Camera camera = camera_at({-5, 2, 2}, {2, 2, 2}, 4, 3);
    const RenderSettings single{InScattering::single_plus_multiple, 0.5};
    const Medium medium{0.5, 0.5, 0.0};
    CHECK_THROWS_WITH(render(camera, volume, medium, Sun{{0, 0, 0}, 1}, {}, single), Contains("sun direction is zero"));
    CHECK_THROWS_WITH(render(camera, volume, Medium{-1, 0.1, 0}, {}, {}, single), Contains("sigma_s = -1"));
    CHECK_THROWS_WITH(render(camera, volume, Medium{0.5, std::nan(""), 0}, {}, {}, single), Contains("sigma_a = nan"));
    CHECK_THROWS_WITH(render(camera, volume, Medium{0.5, 0.5, 1}, {}, {}, single), Contains("g = 1"));
    // Physical coefficients per unit length overflow per voxel of a huge size.
    Volume huge = volume;
    huge.voxel_size = 1e10;
    CHECK_THROWS_WITH(render(camera, huge, Medium{1e300, 0, 0, lbl::scene::Model::physical}, {}, {}, single),
                      Contains("sigma_t per voxel = inf"));
    CHECK_THROWS_WITH(render(camera, volume, medium, {}, {}, {InScattering::single_plus_multiple, 0}),
                      Contains("march step (voxels) = 0"));
    CHECK_THROWS_WITH(render(camera, volume, medium, {}, {}, {InScattering::single_plus_multiple, 1e-9}),
                      Contains("march step (voxels) = 1e-09 is outside the valid range [0.001"));
    CHECK_THROWS_WITH(render(camera, volume, medium, {}, {}, {InScattering::lattice, 0.5}), Contains("lattice_light"));
    Volume bad = volume;
    bad.voxel_size = 0;
    CHECK_THROWS_WITH(render(camera, bad, medium, {}, {}, single), Contains("voxel_size = 0"));
    const std::vector<float> density(64, 1.5f);
    bad = volume;
    bad.density = density.data();
    CHECK_THROWS_WITH(render(camera, bad, medium, {}, {}, single), Contains("density at site (0, 0, 0) = 1.5"));
}

TEST_CASE("view_sees_volume tells whether any pixel looks at the box", "[render]") {
    const Volume volume{{8, 8, 8}, 0.5, nullptr, nullptr, nullptr};  // the box [0, 4]^3
    CHECK(view_sees_volume(camera_at({-10, 2, 2}, {2, 2, 2}, 16, 12), volume));
    CHECK_FALSE(view_sees_volume(camera_at({-10, 2, 2}, {-20, 2, 2}, 16, 12), volume));
    CHECK_FALSE(view_sees_volume(camera_at({-10, 2, 2}, {2, 40, 2}, 16, 12), volume));  // off to the side
    CHECK(view_sees_volume(camera_at({1, 1, 1}, {-5, 1, 1}, 4, 3), volume));            // from inside
}
