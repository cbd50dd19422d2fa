// lbl-equal-time: the default cloud rendered from the lattice's light field
// (each model, lattice-only and single + multiple) and by Monte Carlo, each
// against a converged Monte Carlo image (docs/validation.md).
//
// The scene is lbl-cloud's former default (generated cumulus seed 1, sun along
// (1, 0, -1) of irradiance 10, sky radiance 0.15, sigma_s 0.9 and sigma_a 0.1
// per voxel, isotropic), seen through lbl-cloud's framing camera at a small
// image size. The sky is a constant background of the same radiance as the
// sky light, as the Monte Carlo tracer sees it. Error: relative MSE,
// mean((x - r)^2 / (r^2 + eps)) over the pixels whose reference differs from
// the sky (the cloud), eps = 1e-4, every image the radiance through the pixels'
// centres (the renderer's one ray per pixel; Monte Carlo's paths there too,
// ImageSettings::pixel_centres, so a small image judges the lighting, not how
// a pixel's area averages the cloud's detail); the reference's own noise,
// mean(se^2 / (r^2 + eps)), is printed beside it.
//
// --sigma-s, --sigma-a, --g or --phase cloud, --sun, --size and the image size
// change the scene (e.g. a forward-scattering cloud of albedo 0.999, g 0.85);
// --models, --lattices, --truncations (delta-m, none) and --in-scattering
// (directional, isotropic) choose the runs: each combination of the physical
// model's, against the same reference, to measure what each piece gives.
//
// At lbl-cloud's 640 x 480 the lattice's time barely changes; Monte Carlo given
// that time is measured by its own standard errors (it is unbiased).
//
// Output: CSV rows method,model,light,setting,seconds,rel_mse to --output, PNG
// images to --images (and the reference and its standard errors as PFM), a
// summary on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <CLI/CLI.hpp>

#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/lattice.hpp>
#include <lbl/reference/monte_carlo.hpp>
#include <lbl/render/lit_scene.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>

#include "../examples/tool.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr double sky_radiance = 0.15;
constexpr double eps = 1e-4;

struct Study {
    long long size = 128;
    int width = 160, height = 120;
    int full_width = 640, full_height = 480;  // lbl-cloud's image
    bool full_size = true;                    // also measure at lbl-cloud's image size
    double reference_seconds = 240;
    std::vector<double> mc_seconds{0.5, 1, 2, 4, 8, 16, 32, 64};
    std::vector<double> tolerances{1e-2, 1e-3, 1e-4, 1e-5};
    double sigma_s = 0.9, sigma_a = 0.1, g = 0.0;  // per voxel (the voxel size is 1)
    std::string phase = "hg";
    double droplet_diameter = 20.0;
    std::vector<std::string> truncations{"delta-m"};        // the physical model's
    std::vector<std::string> in_scattering{"directional"};  // of the lattice's light in the picture
    std::vector<double> sun{1.0, 0.0, -1.0};
    double forward_cone = 0;  // Monte Carlo's, degrees (reference::ForwardCone)
    double step = lbl::render::RenderSettings{}.step;  // the view march's
    std::vector<std::string> models{"seed", "physical"};
    std::vector<std::string> lattices{"d3q19", "d3q27"};  // the physical model's
    std::string output, images;
};

/// The pixels where the reference shows the cloud, not the sky.
std::vector<std::size_t> cloud_pixels(const lbl::render::Image& reference) {
    std::vector<std::size_t> m;
    const std::size_t n = std::size_t(reference.width) * std::size_t(reference.height);
    for (std::size_t i = 0; i < n; ++i)
        if (std::abs(reference.rgb[3 * i] - sky_radiance) > 1e-3 * sky_radiance) m.push_back(i);
    return m;
}

double relative_mse(const lbl::render::Image& x, const lbl::render::Image& r, const std::vector<std::size_t>& mask) {
    double s = 0;
    for (std::size_t i : mask) {
        const double d = double(x.rgb[3 * i]) - double(r.rgb[3 * i]), ref = r.rgb[3 * i];
        s += d * d / (ref * ref + eps);
    }
    return mask.empty() ? 0.0 : s / double(mask.size());
}

lbl::scene::Medium medium_of(const Study& st, lbl::scene::Model model) {
    lbl::scene::Medium m{st.sigma_s, st.sigma_a, st.g, model};
    m.phase = lbl::phase::parse_phase_kind(st.phase);
    m.droplet_diameter = st.droplet_diameter;
    return m;
}

/// What a Monte Carlo image holds a pixel: its two sums, then its image and standard error.
constexpr double monte_carlo_bytes_per_pixel = 2.0 * sizeof(double) + 2.0 * lbl::render::Image::bytes_per_pixel;

/// A Monte Carlo image given less time than its paths take is biased dark: said, not hidden.
void warn_if_cut(const lbl::reference::ImageResult& r, double seconds) {
    if (r.cut_paths > 0)
        std::fprintf(stderr,
                     "lbl-equal-time: warning: Monte Carlo in %.3g s: %lld paths cut at twice its time (%.3g s); "
                     "its image is biased dark\n",
                     seconds, r.cut_paths, r.seconds);
}

int run(const Study& st) {
    lbl::scene::Scene scene;
    scene.density = lbl::scene::generate_cloud(lbl::scene::cumulus(lbl::Extents{st.size, st.size, st.size}, 1));
    scene.extents = scene.density->extents();
    scene.sun = lbl::scene::Sun{{st.sun[0], st.sun[1], st.sun[2]}, 10.0};
    scene.sky = sky_radiance;
    scene.medium = medium_of(st, lbl::scene::Model::physical);
    scene.validate();
    const lbl::render::Camera camera = lbl::render::framing_camera(*scene.density, 1.0, st.width, st.height);
    lbl::render::Sky sky;
    sky.zenith = sky.horizon = Eigen::Vector3d::Constant(sky_radiance);
    std::printf("cloud %lld^3, %s per voxel, sun (%g, %g, %g)\n", st.size, scene.medium.describe().c_str(), st.sun[0],
                st.sun[1], st.sun[2]);

    // The lattice runs: each model (the physical one on each lattice), at each tolerance, the image
    // in both lighting modes. Every run's scene and memory are checked before the reference's
    // minutes: each model's range, the lattices, the images (the reference's two beside a Monte
    // Carlo image's sums and pair, or the renderer's rays and image).
    struct Run {
        lbl::scene::Model model;
        lbl::scene::LatticeKind lattice;
        lbl::scene::Truncation truncation;
        bool directional;
        std::string name;  // "seed", "physical-d3q19", with "-none" and "-isotropic" where they differ
    };
    std::vector<Run> runs;
    for (const std::string& m : st.models) {
        if (m == "seed") {
            runs.push_back(
                {lbl::scene::Model::seed, lbl::scene::LatticeKind::d3q19, lbl::scene::Truncation::none, false, "seed"});
            continue;
        }
        for (const std::string& l : st.lattices)
            for (const std::string& t : st.truncations)
                for (const std::string& i : st.in_scattering)
                    runs.push_back(
                        {lbl::scene::Model::physical, lbl::scene::parse_lattice(l), lbl::scene::parse_truncation(t),
                         i == "directional",
                         "physical-" + l + (t == "delta-m" ? "" : "-" + t) + (i == "directional" ? "" : "-" + i)});
    }
    for (const Run& r : runs) try {
            lbl::scene::Scene checked = scene;
            checked.medium = medium_of(st, r.model);
            checked.lattice = r.lattice;
            checked.truncation = r.truncation;
            checked.validate();
            lbl::scene::require_model_lattice(checked);
            lbl::scene::LightingSettings ls;
            ls.directional = r.directional;
            lbl::scene::require_lighting_memory(checked, ls.parts(), lbl::scene::BackendKind::cpu);
        } catch (const lbl::MemoryRefused&) {
            throw;
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("the " + r.name + " run (--models " +
                                        (r.model == lbl::scene::Model::seed ? "seed" : "physical") + "): " + e.what());
        }
    const double making_per_pixel = std::max(monte_carlo_bytes_per_pixel, lbl::render::rendering_bytes_per_pixel);
    const double image_per_pixel = 2.0 * lbl::render::Image::bytes_per_pixel + making_per_pixel;
    lbl::render::Image::require_memory_for(st.width, st.height, 0.0, lbl::available_memory_bytes(), image_per_pixel);
    if (st.full_size)
        lbl::render::Image::require_memory_for(st.full_width, st.full_height,
                                               double(st.width) * double(st.height) * image_per_pixel,
                                               lbl::available_memory_bytes(), making_per_pixel);

    // The CSV: to stdout as it goes, or to --output whole once the study is done (a failed study
    // leaves an earlier file as it was).
    std::string csv;
    auto row = [&](const char* format, auto... values) {
        char line[512];
        std::snprintf(line, sizeof line, format, values...);
        if (st.output.empty()) std::fputs(line, stdout);
        else csv += line;
    };
    row("method,model,light,setting,seconds,rel_mse\n");
    const lbl::render::ToneMap tone{0.5, lbl::render::ToneCurve::filmic};
    auto save = [&](const std::string& name, const lbl::render::Image& image) {
        if (!st.images.empty()) lbl::render::write_png(std::filesystem::path(st.images) / (name + ".png"), image, tone);
    };

    // The reference: Monte Carlo with the physical coefficients, long.
    auto volume = lbl::reference::volume_of(scene);
    volume.interpolation = lbl::reference::DensityInterpolation::trilinear;  // the renderer's medium
    const auto lighting = lbl::reference::lighting_of(scene);
    lbl::reference::ImageSettings ref_settings;
    ref_settings.time_budget_seconds = st.reference_seconds;
    ref_settings.seed = 1;
    ref_settings.forward_cone_degrees = st.forward_cone;
    ref_settings.pixel_centres = true;
    const auto reference = lbl::reference::render_image(volume, lighting, camera, ref_settings);
    if (reference.cut_paths > 0)
        throw std::invalid_argument(
            "the Monte Carlo reference's paths outlast its time: " + std::to_string(reference.cut_paths) + " of " +
            std::to_string(std::int64_t(st.width) * st.height * reference.samples_per_pixel) +
            " in its first pass were cut after " + std::to_string(int(reference.seconds)) + " s (--reference-seconds " +
            lbl::format_value(st.reference_seconds) + ", the first pass cut at twice " + "that); in this medium (" +
            scene.medium.describe() +
            ") a path scatters too often to finish; give more --reference-seconds or a thinner medium");
    const auto mask = cloud_pixels(reference.radiance);
    double noise = 0;
    for (std::size_t i : mask) {
        const double se = reference.standard_error.rgb[3 * i], r = reference.radiance.rgb[3 * i];
        noise += se * se / (r * r + eps);
    }
    noise = mask.empty() ? 0.0 : noise / double(mask.size());
    save("reference", reference.radiance);
    if (!st.images.empty()) {  // linear, to compare references (docs/validation/compare_references.py)
        lbl::render::write_pfm(std::filesystem::path(st.images) / "reference.pfm", reference.radiance);
        lbl::render::write_pfm(std::filesystem::path(st.images) / "reference-standard-error.pfm",
                               reference.standard_error);
    }
    if (st.forward_cone > 0)
        std::printf("Monte Carlo: deflections below %g degrees count as none, %.4g of the scattering kept\n",
                    st.forward_cone,
                    lbl::reference::ForwardCone(scene.medium.phase_function(), st.forward_cone).kept());
    std::printf(
        "reference: Monte Carlo, %lld samples per pixel in %.1f s; %zu cloud pixels of %d; its own noise "
        "(relative MSE) %.3g\n",
        reference.samples_per_pixel, reference.seconds, mask.size(), st.width * st.height, noise);
    row("reference,physical,all,%lld spp,%.4g,%.4g\n", reference.samples_per_pixel, reference.seconds, noise);

    // Monte Carlo with less time: error against time.
    auto monte_carlo = [&](double seconds, std::uint64_t seed) {
        lbl::reference::ImageSettings s;
        s.forward_cone_degrees = st.forward_cone;
        s.pixel_centres = true;
        s.time_budget_seconds = seconds;
        s.samples_per_pixel = 1;
        s.seed = seed;
        auto result = lbl::reference::render_image(volume, lighting, camera, s);
        warn_if_cut(result, seconds);
        return result;
    };
    std::uint64_t seed = 100;
    for (double t : st.mc_seconds) {
        const auto mc = monte_carlo(t, ++seed);
        const double e = relative_mse(mc.radiance, reference.radiance, mask);
        row("monte_carlo,physical,all,%lld spp,%.4g,%.4g\n", mc.samples_per_pixel, mc.seconds, e);
        std::printf("monte carlo %6.2f s (%lld spp): relative MSE %.3g\n", mc.seconds, mc.samples_per_pixel, e);
    }

    // At lbl-cloud's image size the lattice's light field is the same and only the ray march grows,
    // while Monte Carlo needs more paths for the same noise: its own standard errors measure its
    // error there (it is unbiased), with no reference needed.
    auto at_full_size = [&](const lbl::scene::Illumination& light, double, double light_seconds) {
        lbl::render::Camera big = lbl::render::framing_camera(*scene.density, 1.0, st.full_width, st.full_height);
        const lbl::render::LitScene lit(scene, light, lbl::render::InScattering::single_plus_multiple);
        const auto r0 = Clock::now();
        (void)lit.render(big, sky);
        const double seconds = light_seconds + since(r0);
        lbl::reference::ImageSettings s;
        s.forward_cone_degrees = st.forward_cone;
        s.pixel_centres = true;
        s.time_budget_seconds = seconds;
        s.samples_per_pixel = 1;
        s.seed = 7;
        const auto mc = lbl::reference::render_image(volume, lighting, big, s);
        warn_if_cut(mc, seconds);
        double noise = 0;
        long long n = 0;
        for (std::size_t i = 0; i < std::size_t(big.width) * std::size_t(big.height); ++i) {
            const double r = mc.radiance.rgb[3 * i], se = mc.standard_error.rgb[3 * i];
            if (std::abs(r - sky_radiance) <= 1e-3 * sky_radiance) continue;
            noise += se * se / (r * r + eps);
            ++n;
        }
        noise = n > 0 ? noise / double(n) : 0.0;
        row("lbl_full_size,physical,single+multiple,%dx%d,%.4g,\n", big.width, big.height, seconds);
        row("monte_carlo_full_size_noise,physical,all,%lld spp %dx%d,%.4g,%.4g\n", mc.samples_per_pixel, big.width,
            big.height, mc.seconds, noise);
        std::printf(
            "  at %d x %d: lbl %.2f s; monte carlo in the same time %lld spp, its own noise (relative MSE) %.3g\n",
            big.width, big.height, seconds, mc.samples_per_pixel, noise);
    };

    bool full_size_done = false;
    int bad_runs = 0;  // images with a non-finite error or lighting that did not converge
    for (const Run& run : runs) {
        const lbl::scene::Model model = run.model;
        const lbl::scene::LatticeKind lattice = run.lattice;
        scene.medium = medium_of(st, model);
        scene.lattice = lattice;
        scene.truncation = run.truncation;
        const std::string& name = run.name;
        for (double tol : st.tolerances) {
            lbl::scene::LightingSettings ls;
            ls.steady.tolerance = tol;
            ls.steady.max_steps = 100000;
            ls.steady.progress = 0;
            ls.directional = run.directional;
            const auto t0 = Clock::now();
            const auto light = lbl::scene::light_scene(scene, ls, lbl::kernels::lbl_kernels());
            const double light_seconds = since(t0);
            const int q = lattice == lbl::scene::LatticeKind::d3q27 ? 27 : 19;
            std::printf("lbl %-14s %s: %lld + %lld steps, %.2f s lighting, populations %.0f MiB\n", name.c_str(),
                        light.kernel.c_str(), light.report.steps, light.uncollided_steps, light_seconds,
                        double(scene.extents.sites()) * q * 4 / 1048576.0);
            for (const auto mode :
                 {lbl::render::InScattering::lattice, lbl::render::InScattering::single_plus_multiple}) {
                const bool lattice_only = mode == lbl::render::InScattering::lattice;
                const auto r0 = Clock::now();
                const lbl::render::LitScene lit(scene, light, mode);
                const auto image = lit.render(camera, sky, st.step);
                const double seconds = light_seconds + since(r0);
                const double e = relative_mse(image, reference.radiance, mask);
                if (!std::isfinite(e) || !light.report.converged) ++bad_runs;
                const char* light_name = lattice_only ? "lattice" : "single+multiple";
                row("lbl,%s,%s,tolerance %g (%lld steps),%.4g,%.4g\n", name.c_str(), light_name, tol,
                    light.report.steps, seconds, e);
                std::printf("lbl %-14s %-15s tolerance %-6g %5lld steps %6.2f s: relative MSE %.3g\n", name.c_str(),
                            light_name, tol, light.report.steps, seconds, e);
                if (tol != st.tolerances.back()) continue;
                save("lbl-" + name + "-" + (lattice_only ? "lattice" : "single-multiple"), image);
                // Monte Carlo given the same time.
                const auto mc = monte_carlo(seconds, ++seed);
                const double emc = relative_mse(mc.radiance, reference.radiance, mask);
                row("monte_carlo_equal_time,%s,%s,%lld spp,%.4g,%.4g\n", name.c_str(), light_name, mc.samples_per_pixel,
                    mc.seconds, emc);
                std::printf("  monte carlo in the same %.2f s (%lld spp): relative MSE %.3g\n", mc.seconds,
                            mc.samples_per_pixel, emc);
                if (model == lbl::scene::Model::physical && !lattice_only && st.full_size && !full_size_done) {
                    save("monte-carlo-equal-time", mc.radiance);
                    at_full_size(light, seconds, light_seconds);
                    full_size_done = true;  // the first physical run's, once
                }
            }
        }
    }
    if (!st.output.empty()) lbl::tool::write_text(st.output, csv);
    if (bad_runs > 0) {
        std::printf("equal-time summary: %d images with a non-finite error or unconverged lighting\n", bad_runs);
        return 1;
    }
    std::printf("equal-time summary: done\n");
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"The default cloud: lbl (each model) and Monte Carlo against a converged Monte Carlo image."};
    Study st;
    bool quick = false;
    int threads = 0;
    app.add_option("--size", st.size, "sites along each edge of the generated cloud")->capture_default_str();
    app.add_option("--width", st.width, "image width")->capture_default_str();
    app.add_option("--height", st.height, "image height")->capture_default_str();
    app.add_option("--reference-seconds", st.reference_seconds, "time budget of the reference image")
        ->capture_default_str();
    app.add_option("--mc-seconds", st.mc_seconds, "Monte Carlo time budgets for error against time")->delimiter(',');
    app.add_option("--tolerances", st.tolerances, "steady-state tolerances of the lattice runs")->delimiter(',');
    app.add_option("--output", st.output, "CSV file (default: stdout)");
    app.add_option("--images", st.images, "folder for PNG images of the reference and the lbl and equal-time images");
    app.add_option("--threads", threads, "OpenMP threads (0: the default)")->capture_default_str();
    app.add_option("--sigma-s", st.sigma_s, "scattering per voxel at density 1")->capture_default_str();
    app.add_option("--sigma-a", st.sigma_a, "absorption per voxel at density 1")->capture_default_str();
    app.add_option("--g", st.g, "Henyey-Greenstein asymmetry")->capture_default_str();
    app.add_option("--phase", st.phase, "phase function: hg (of --g) or cloud (of --droplet-diameter)")
        ->check(CLI::IsMember({"hg", "cloud"}))
        ->capture_default_str();
    app.add_option("--droplet-diameter", st.droplet_diameter, "cloud droplet diameter, micrometres")
        ->capture_default_str();
    app.add_option("--truncations", st.truncations, "the physical model's forward peak: delta-m, none")
        ->delimiter(',')
        ->check(CLI::IsMember({"delta-m", "none"}));
    app.add_option("--in-scattering", st.in_scattering,
                   "the picture scatters the lattice's light: directional, isotropic")
        ->delimiter(',')
        ->check(CLI::IsMember({"directional", "isotropic"}));
    app.add_option("--sun", st.sun, "direction the sunlight travels, x,y,z")
        ->expected(3)
        ->delimiter(',')
        ->capture_default_str();
    app.add_option("--models", st.models, "lattice models to run: seed, physical")
        ->delimiter(',')
        ->check(CLI::IsMember({"seed", "physical"}));
    app.add_option("--lattices", st.lattices, "lattices of the physical model: d3q19, d3q27")
        ->delimiter(',')
        ->check(CLI::IsMember({"d3q19", "d3q27"}));
    app.add_option("--mc-forward-cone", st.forward_cone,
                   "Monte Carlo (the reference too) counts deflections below this half-angle, degrees, as none")
        ->capture_default_str();
    app.add_option("--step", st.step, "the renderer's view-march step, voxels")->capture_default_str();
    app.add_option("--full-width", st.full_width, "width of the second measurement (Monte Carlo's own noise)")
        ->capture_default_str();
    app.add_option("--full-height", st.full_height, "its height")->capture_default_str();
    app.add_flag("!--no-full-size", st.full_size, "skip the measurement at lbl-cloud's image size");
    app.add_flag("--quick", quick, "a 24^3 cloud, 32 x 24 pixels, seconds in all (smoke test)");
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-equal-time", [&] {
        lbl::require_positive("--size", st.size);
        lbl::require_positive("--width", st.width);
        lbl::require_positive("--height", st.height);
        lbl::require_positive("--full-width", st.full_width);
        lbl::require_in_range("--step", st.step, lbl::Range{0.0, 16.0, lbl::Bound::open});
        lbl::require_positive("--full-height", st.full_height);
        lbl::require_in_range("--reference-seconds", st.reference_seconds, lbl::Range{0.0, 1e6, lbl::Bound::open});
        lbl::require_in_range("--mc-forward-cone", st.forward_cone, lbl::Range{0.0, 90.0});
        for (double t : st.mc_seconds) lbl::require_in_range("--mc-seconds", t, lbl::Range{0.0, 1e6, lbl::Bound::open});
        for (double t : st.tolerances) lbl::require_in_range("--tolerances", t, lbl::Range{0.0, 1.0, lbl::Bound::open});
        if (st.tolerances.empty()) throw std::invalid_argument("--tolerances: give at least one");
        if (quick) {  // what the flags do not name
            auto unless_given = [&](const char* flag, auto& value, auto quick_value) {
                if (!app.count(flag)) value = quick_value;
            };
            unless_given("--size", st.size, 24LL);
            unless_given("--width", st.width, 32);
            unless_given("--height", st.height, 24);
            unless_given("--full-width", st.full_width, 64);
            unless_given("--full-height", st.full_height, 48);
            unless_given("--reference-seconds", st.reference_seconds, 1.0);
            unless_given("--mc-seconds", st.mc_seconds, std::vector<double>{0.1});
            unless_given("--tolerances", st.tolerances, std::vector<double>{1e-3});
        }
        // The outputs, before the study's minutes: the CSV's path, the images' folder (made here).
        lbl::tool::require_text_output("--output", st.output);
        if (!st.images.empty()) {
            std::error_code ec;
            if (std::filesystem::exists(st.images, ec) && !std::filesystem::is_directory(st.images, ec))
                throw std::invalid_argument("--images " + st.images + ": it is a file, not a folder");
            std::filesystem::create_directories(st.images, ec);
            if (ec)
                throw std::invalid_argument("--images " + st.images + ": cannot create the folder: " + ec.message());
            lbl::tool::require_text_output("--images", (std::filesystem::path(st.images) / "reference.png").string());
        }
        lbl::tool::set_threads(threads);
        return run(st);
    });
}
