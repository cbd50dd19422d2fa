// lbl-cloud: lights a cloud end to end. A generated cloud (or a .vdb / .vol
// volume) on a lattice, the sun and sky as inflow, the lattice iterated to
// steady state, then a picture of it and, on request, the light field as an
// OpenVDB file. Every setting is a flag; a scene file (TOML) holds the same
// settings under the same names, and flags given on the command line win.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <omp.h>

#include <lbl/io/mitsuba_vol.hpp>
#if LBL_WITH_OPENVDB
#include <lbl/io/openvdb.hpp>
#endif
#include <lbl/io/resample.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>
#if LBL_WITH_GL
#include <lbl/backend/gl/lighting.hpp>
#endif

#include "tool.hpp"

namespace {

using Vec = std::vector<double>;

struct Options {
    // Volume
    std::string input, grid, up = "z";
    bool normalize = false;
    long long size = 128;
    std::uint64_t seed = 1;
    double voxel_size = 1.0;
    // Medium and light
    double sigma_s = 0.9, sigma_a = 0.1, g = 0.0;
    std::string model = "seed";
    Vec sun{1.0, 0.0, -1.0};
    double sun_intensity = 10.0, sky = 0.15;
    // Solver
    double tolerance = 1e-5;
    long long max_steps = 20000;
    std::string backend = "cpu", gl_platform = "osmesa", progress = "auto";
    int threads = 0;
    // Camera and image
    std::optional<Vec> camera, target;
    double fov = 35.0, exposure = 0.5, march_step = 0.5;
    int width = 640, height = 480;
    std::string light = "single+multiple";
    // Output
    std::string output = "out/cloud.png", pfm, vdb;
    std::string scene_file;
};

Eigen::Vector3d vec3(const Vec& v) { return {v[0], v[1], v[2]}; }

std::string dims(const lbl::Extents& e) {
    return std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz);
}

void make_parent_directory(const std::string& path) {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    if (parent.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) throw std::runtime_error(path + ": cannot create the directory " + parent.string() + ": " + ec.message());
}

/// A volume whose up axis is y (Houdini's convention) turned a quarter about x so that y points up
/// along z: new (x, j, k) = old (x, k, nz - 1 - j).
lbl::io::GridVolume y_up_to_z_up(const lbl::io::GridVolume& in) {
    const lbl::Extents& e = in.extents;
    lbl::io::GridVolume out = in;
    out.extents = lbl::Extents{e.nx, e.nz, e.ny};
    for (long long k = 0; k < e.ny; ++k)
        for (long long j = 0; j < e.nz; ++j)
            for (long long x = 0; x < e.nx; ++x)
                out.values[out.extents.site(x, j, k)] = in.values[e.site(x, k, e.nz - 1 - j)];
    out.bounds = {in.bounds[0], -in.bounds[5], in.bounds[1], in.bounds[3], -in.bounds[2], in.bounds[4]};
    return out;
}

/// The density field: read and resampled, or generated.
lbl::DensityField<float> load_density(const Options& o, std::string& source) {
    if (o.input.empty()) {
        source = "generated cumulus, seed " + std::to_string(o.seed);
        return lbl::scene::generate_cloud(lbl::scene::cumulus(lbl::Extents{o.size, o.size, o.size}, o.seed));
    }
    const std::filesystem::path path(o.input);
    const std::string ext = path.extension().string();
    lbl::io::GridVolume volume;
    // A file that cannot be read is bad input, as a bad flag is: exit status 2.
    try {
        if (ext == ".vdb") {
#if LBL_WITH_OPENVDB
            volume = lbl::io::read_vdb(o.input, o.grid);
#else
            throw std::invalid_argument("--input " + o.input + ": this build reads no .vdb files (OpenVDB was not found)");
#endif
        } else if (ext == ".vol") volume = lbl::io::read_mitsuba_vol(o.input);
        else throw std::invalid_argument("--input " + o.input + ": unknown volume format '" + ext + "' (.vdb or .vol)");
    } catch (const std::runtime_error& e) {
        throw std::invalid_argument(e.what());
    }
    if (volume.channels != 1)
        throw std::invalid_argument(o.input + ": " + std::to_string(volume.channels) +
                                    " channels; a density needs one");
    volume.values = lbl::io::prepare_density(std::move(volume.values), volume.extents, o.normalize, o.input);
    if (o.up == "y") volume = y_up_to_z_up(volume);
    const lbl::Extents target = lbl::io::lattice_extents_for(volume.extents, o.size);
    source = o.input + " (" + dims(volume.extents) + ")";
    return lbl::DensityField<float>(target, lbl::io::resample(volume, target));
}

/// A camera in front of the cloud (looking along +y, up from below and from
/// the left), far enough for the cloud's bounding sphere to fill the view.
lbl::render::Camera camera_for(const Options& o, const lbl::DensityField<float>& density) {
    lbl::render::Camera c = lbl::render::framing_camera(density, o.voxel_size, o.width, o.height, o.fov);
    if (o.target) c.target = vec3(*o.target);
    if (o.camera) c.position = vec3(*o.camera);
    c.validate();
    return c;
}

void check_options(const Options& o) {
    lbl::require_positive("--size", o.size);
    lbl::require_positive("--width", o.width);
    lbl::require_positive("--height", o.height);
    lbl::require_in_range("--threads", o.threads, lbl::Range{0.0, 4096.0});
    if (o.output.empty() && o.pfm.empty() && o.vdb.empty())
        throw std::invalid_argument("nothing to write: give --output, --pfm or --vdb");
#if !LBL_WITH_OPENVDB
    if (!o.vdb.empty()) throw std::invalid_argument("--vdb: this build writes no .vdb files (OpenVDB was not found)");
#endif
#if !LBL_WITH_GL
    if (o.backend == "gl") throw std::invalid_argument("--backend gl: this build has no GL runtime (OSMesa)");
#endif
}

int run(const Options& o) {
    check_options(o);
    const auto start = std::chrono::steady_clock::now();
    auto since = [](auto t) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); };
    if (o.threads > 0) omp_set_num_threads(o.threads);

    // Everything the flags can get wrong is checked before the long part.
    lbl::scene::Scene scene;
    scene.voxel_size = o.voxel_size;
    scene.medium = lbl::scene::Medium{o.sigma_s, o.sigma_a, o.g,
                                      o.model == "physical" ? lbl::scene::Model::physical : lbl::scene::Model::seed};
    scene.sun = lbl::scene::Sun{{o.sun[0], o.sun[1], o.sun[2]}, o.sun_intensity};
    scene.sky = o.sky;
    scene.medium.validate();
    scene.sun.validate();
    lbl::scene::LightingSettings settings;
    settings.steady.tolerance = o.tolerance;
    settings.steady.max_steps = o.max_steps;
    settings.steady.progress = o.progress == "auto" ? -1 : o.progress == "on" ? 1 : 0;
    settings.steady.validate();
    const lbl::render::ToneMap tone{o.exposure, lbl::render::ToneCurve::filmic};
    tone.validate();
    lbl::render::RenderSettings render_settings;
    render_settings.mode = o.light == "lattice" ? lbl::render::InScattering::lattice
                                                : lbl::render::InScattering::single_plus_multiple;
    render_settings.step = o.march_step;
    render_settings.validate();

    const auto load_start = std::chrono::steady_clock::now();
    std::string source;
    scene.density = load_density(o, source);
    scene.extents = scene.density->extents();
    const double load_seconds = since(load_start);
    const lbl::render::Camera camera = camera_for(o, *scene.density);
    lbl::render::Volume volume{scene.extents, scene.voxel_size, scene.density->data(), nullptr, nullptr};
    if (!o.output.empty() || !o.pfm.empty())
        if (!lbl::render::view_sees_volume(camera, volume))
            std::fprintf(stderr, "lbl-cloud: warning: the camera's view misses the volume; the image will be sky only\n");
    for (const std::string* path : {&o.output, &o.pfm, &o.vdb})
        if (!path->empty()) make_parent_directory(*path);

    // Lighting.
    std::string backend_name = "cpu, " + std::to_string(omp_get_max_threads()) + " threads";
    lbl::scene::Illumination light;
    if (o.backend == "cpu") {
        light = lbl::scene::light_scene(scene, settings, lbl::scene::CpuBackend{});
    } else {
#if LBL_WITH_GL
        const auto context = lbl::gl::Context::create(o.gl_platform);
        backend_name = "gl, " + context.renderer();
        light = lbl::scene::light_scene(scene, settings, lbl::gl::LightingBackend{&context});
#endif
    }
    if (!light.warning.empty()) std::fprintf(stderr, "lbl-cloud: warning: %s\n", light.warning.c_str());
    if (!light.report.converged)
        std::fprintf(stderr, "lbl-cloud: warning: not converged: residual %.3g after %lld steps (tolerance %.3g)\n",
                     light.report.residual, light.report.steps, o.tolerance);

    // Image.
    const auto render_start = std::chrono::steady_clock::now();
    std::vector<std::string> written;
    const std::vector<float> scattered = light.scattered();
    if (!o.output.empty() || !o.pfm.empty()) {
        volume.lattice_light = render_settings.mode == lbl::render::InScattering::lattice ? light.total.data()
                                                                                          : scattered.data();
        // The renderer takes coefficients per voxel length: the seed's per-step ones as they are,
        // the physical model's per unit length times the voxel size.
        const double per_voxel = o.model == "physical" ? o.voxel_size : 1.0;
        const lbl::render::Medium medium{o.sigma_s * per_voxel, (o.sigma_s + o.sigma_a) * per_voxel, o.g};
        const lbl::render::Sun sun{vec3(o.sun), o.sun_intensity};
        const lbl::render::Image image = lbl::render::render(camera, volume, medium, sun, lbl::render::Sky{}, render_settings);
        if (!o.output.empty()) {
            lbl::render::write_png(o.output, image, tone);
            written.push_back(o.output);
        }
        if (!o.pfm.empty()) {
            lbl::render::write_pfm(o.pfm, image);
            written.push_back(o.pfm);
        }
    }
    const double render_seconds = since(render_start);
#if LBL_WITH_OPENVDB
    if (!o.vdb.empty()) {
        const auto values = [](const std::vector<float>& v) { return std::span<const float>(v.data(), v.size()); };
        lbl::io::write_vdb(o.vdb, {{"density", scene.extents, o.voxel_size, values(scene.density->values())},
                                   {"light", scene.extents, o.voxel_size, values(light.total)},
                                   {"light_scattered", scene.extents, o.voxel_size, values(scattered)}});
        written.push_back(o.vdb);
    }
#endif

    // Summary.
    const auto& r = light.report;
    std::printf("lbl-cloud summary\n");
    std::printf("  %-15s %s\n", "volume", source.c_str());
    std::printf("  %-15s %s = %zu sites, %s\n", "lattice", dims(scene.extents).c_str(), scene.extents.sites(),
                light.kernel.c_str());
    std::printf("  %-15s %s\n", "backend", backend_name.c_str());
    std::printf("  %-15s %s (spectral radius %.6g, oscillation %.3g per step)\n", "stability",
                lbl::analysis::to_string(light.stability.verdict), light.stability.spectral_radius,
                light.stability.oscillation);
    std::printf("  %-15s %lld to steady state + %lld uncollided\n", "steps", r.steps, light.uncollided_steps);
    std::printf("  %-15s %.3g (tolerance %.3g, %s); estimated error %.2g\n", "residual", r.residual, o.tolerance,
                r.converged ? "converged" : "NOT converged", r.estimated_error);
    std::printf("  %-15s %.2f s volume, %.2f s lighting (%.0f MLUPS), %.2f s image\n", "time", load_seconds,
                r.seconds + light.uncollided_seconds, light.mlups(), render_seconds);
    std::printf("  %-15s %.2f s\n", "total", since(start));
    std::string files;
    for (const auto& f : written) files += (files.empty() ? "" : ", ") + f;
    std::printf("  %-15s %s\n", "files", files.empty() ? "none" : files.c_str());
    return r.converged ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"lbl-cloud: lights a cloud with the lattice and renders it"};
    app.set_config("--scene", "", "Scene file (TOML): the same settings as the flags, e.g. sigma-s = 0.9");
    app.allow_config_extras(false);
    Options o;
    auto* volume = app.add_option_group("volume");
    volume->add_option("--input", o.input, "Density volume, .vdb (float or double grid) or .vol; none: generate one")
        ->check(CLI::ExistingFile);
    volume->add_option("--grid", o.grid, "VDB grid to read (default: 'density', else the first scalar grid)");
    volume->add_option("--up", o.up, "The input volume's up axis: z, or y (turned to z)")
        ->check(CLI::IsMember({"y", "z"}))->capture_default_str();
    volume->add_flag("--normalize", o.normalize, "Divide densities by their maximum (else values above 1 are refused)");
    volume->add_option("--size", o.size, "Lattice sites along the longest edge")->capture_default_str();
    volume->add_option("--seed", o.seed, "Seed of the generated cloud")->capture_default_str();
    volume->add_option("--voxel-size", o.voxel_size, "World length of one site")->capture_default_str();
    auto* medium = app.add_option_group("medium and light");
    medium->add_option("--model", o.model, "seed (per-step coefficients) or physical (per unit length, true absorption)")
        ->check(CLI::IsMember({"seed", "physical"}))->capture_default_str();
    medium->add_option("--sigma-s", o.sigma_s, "Scattering at density 1: per step (seed), per unit length (physical)")->capture_default_str();
    medium->add_option("--sigma-a", o.sigma_a, "Absorption at density 1: per step (seed), per unit length (physical)")->capture_default_str();
    medium->add_option("--g", o.g, "Henyey-Greenstein asymmetry; 0 is isotropic")->capture_default_str();
    medium->add_option("--sun", o.sun, "Direction the sunlight travels, x,y,z (z up)")
        ->expected(3)->delimiter(',')->capture_default_str();
    medium->add_option("--sun-intensity", o.sun_intensity, "Sun irradiance")->capture_default_str();
    medium->add_option("--sky", o.sky, "Isotropic sky radiance entering the lattice")->capture_default_str();
    auto* solver = app.add_option_group("solver");
    solver->add_option("--tolerance", o.tolerance, "Stop when the relative L1 change per step is below this")
        ->capture_default_str();
    solver->add_option("--max-steps", o.max_steps, "Step limit")->capture_default_str();
    solver->add_option("--backend", o.backend, "cpu or gl")->check(CLI::IsMember({"cpu", "gl"}))->capture_default_str();
    solver->add_option("--gl", o.gl_platform, "GL platform for --backend gl")
        ->check(CLI::IsMember({"osmesa", "egl"}))->capture_default_str();
    solver->add_option("--threads", o.threads, "CPU threads (0: OpenMP's default)")->capture_default_str();
    solver->add_option("--progress", o.progress, "Progress bar on stderr: auto (when a terminal), on, off")
        ->check(CLI::IsMember({"auto", "on", "off"}))->capture_default_str();
    auto* image = app.add_option_group("camera and image");
    image->add_option("--camera", o.camera, "Camera position x,y,z (default: in front of the volume)")
        ->expected(3)->delimiter(',');
    image->add_option("--target", o.target, "Point the camera looks at (default: the volume's centre)")
        ->expected(3)->delimiter(',');
    image->add_option("--fov", o.fov, "Vertical field of view, degrees")->capture_default_str();
    image->add_option("--width", o.width, "Image width")->capture_default_str();
    image->add_option("--height", o.height, "Image height")->capture_default_str();
    image->add_option("--light", o.light,
                      "In-scattered light: lattice (the lattice alone) or single+multiple (exact single scattering "
                      "of the sun plus the lattice's scattered light)")
        ->check(CLI::IsMember({"lattice", "single+multiple"}))->capture_default_str();
    image->add_option("--exposure", o.exposure, "Exposure before tone mapping")->capture_default_str();
    image->add_option("--march-step", o.march_step, "Ray-march step, in sites")->capture_default_str();
    auto* output = app.add_option_group("output");
    output->add_option("--output", o.output, "Tone-mapped PNG (empty: none); folders are created")
        ->capture_default_str();
    output->add_option("--pfm", o.pfm, "Linear radiance image, PFM");
    output->add_option("--vdb", o.vdb, "Light field as OpenVDB float grids: density, light, light_scattered");
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-cloud", [&] { return run(o); });
}
