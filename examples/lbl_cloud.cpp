// lbl-cloud: lights a cloud end to end. A generated cloud (or a .vdb / .vol
// volume) on a lattice, the sun and sky as inflow, the lattice iterated to
// steady state, then a picture of it and, on request, the light field as an
// OpenVDB file. Every setting is a flag; a scene file (TOML) holds the same
// settings under the same names, and flags given on the command line win.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <omp.h>

#include <lbl/kernels/lbl_kernels_cpu.hpp>
#include <lbl/scene/lighting.hpp>
#if LBL_WITH_GL
#include <lbl/backend/gl/context.hpp>
#include <lbl/kernels/lbl_kernels_gl.hpp>
#endif

#include "cloud_parts.hpp"
#include "tool.hpp"

namespace {

using Vec = std::vector<double>;

struct Options {
    lbl::cloud::VolumeOptions volume;
    double voxel_size = 1.0;
    // Medium and light
    double sigma_s = 0.9, sigma_a = 0.1, g = 0.0;
    std::string model = "seed", lattice = "d3q19";
    Vec sun{1.0, 0.0, -1.0};
    double sun_intensity = 10.0, sky = 0.15;
    // Solver
    double tolerance = 1e-5;
    long long max_steps = 20000;
    std::string backend = "cpu", gl_platform = "osmesa", progress = "auto";
    int threads = 0;
    // Camera and image
    std::optional<Vec> camera, target;
    lbl::cloud::ImageOptions image;
    // Output
    std::string vdb;
};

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

void check_options(const Options& o) {
    lbl::require_positive("--size", o.volume.size);
    lbl::require_positive("--width", o.image.width);
    lbl::require_positive("--height", o.image.height);
    lbl::require_in_range("--threads", o.threads, lbl::Range{0.0, 4096.0});
    if (o.image.output.empty() && o.image.pfm.empty() && o.vdb.empty())
        throw std::invalid_argument("nothing to write: give --output, --pfm or --vdb");
    if (!o.vdb.empty() && !lbl::cloud::has_openvdb())
        throw std::invalid_argument("--vdb: this build writes no .vdb files (OpenVDB was not found)");
#if !LBL_WITH_GL
    if (o.backend == "gl") throw std::invalid_argument("--backend gl: this build has no GL runtime (OSMesa)");
#endif
}

int run(Options o) {
    if (o.camera) o.image.camera = std::array<double, 3>{(*o.camera)[0], (*o.camera)[1], (*o.camera)[2]};
    if (o.target) o.image.target = std::array<double, 3>{(*o.target)[0], (*o.target)[1], (*o.target)[2]};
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
    scene.lattice = o.lattice == "d3q27" ? lbl::scene::LatticeKind::d3q27 : lbl::scene::LatticeKind::d3q19;
    scene.medium.validate();
    (void)lbl::scene::choose_kernel(scene, lbl::scene::BackendKind::cpu);  // refuses a lattice the model lacks
    scene.sun.validate();
    lbl::scene::LightingSettings settings;
    settings.steady.tolerance = o.tolerance;
    settings.steady.max_steps = o.max_steps;
    settings.steady.progress = o.progress == "auto" ? -1 : o.progress == "on" ? 1 : 0;
    settings.steady.validate();
    lbl::cloud::check_image_options(o.image);

    const auto load_start = std::chrono::steady_clock::now();
    std::string source;
    scene.density = lbl::cloud::load_density(o.volume, source);
    scene.extents = scene.density->extents();
    const double load_seconds = since(load_start);
    if (!o.image.output.empty() || !o.image.pfm.empty())
        if (!lbl::cloud::camera_sees_volume(o.image, scene))
            std::fprintf(stderr,
                         "lbl-cloud: warning: the camera's view misses the volume; the image will be sky only\n");
    for (const std::string* path : {&o.image.output, &o.image.pfm, &o.vdb})
        if (!path->empty()) make_parent_directory(*path);

    // Lighting.
    std::string backend_name = "cpu, " + std::to_string(omp_get_max_threads()) + " threads";
    lbl::scene::Illumination light;
    if (o.backend == "cpu") {
        light = lbl::scene::light_scene(scene, settings, lbl::kernels::lbl_kernels_cpu());
    } else {
#if LBL_WITH_GL
        const auto context = lbl::gl::Context::create(o.gl_platform);
        backend_name = "gl, " + context.renderer();
        light = lbl::scene::light_scene(scene, settings, lbl::kernels::lbl_kernels_gl(),
                                        lbl::scene::Device::gl(context));
#endif
    }
    if (!light.warning.empty()) std::fprintf(stderr, "lbl-cloud: warning: %s\n", light.warning.c_str());
    if (!light.report.converged)
        std::fprintf(stderr, "lbl-cloud: warning: not converged: residual %.3g after %lld steps (tolerance %.3g)\n",
                     light.report.residual, light.report.steps, o.tolerance);

    // Image and light field.
    const auto render_start = std::chrono::steady_clock::now();
    std::vector<std::string> written = lbl::cloud::write_images(o.image, scene, light);
    const double render_seconds = since(render_start);
    if (!o.vdb.empty()) {
        lbl::cloud::write_light_vdb(o.vdb, scene, light.total, light.scattered());
        written.push_back(o.vdb);
    }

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
    volume
        ->add_option("--input", o.volume.input,
                     "Density volume, .vdb (float or double grid) or .vol; none: generate one")
        ->check(CLI::ExistingFile);
    volume->add_option("--grid", o.volume.grid, "VDB grid to read (default: 'density', else the first scalar grid)");
    volume->add_option("--up", o.volume.up, "The input volume's up axis: z, or y (turned to z)")
        ->check(CLI::IsMember({"y", "z"}))
        ->capture_default_str();
    volume->add_flag("--normalize", o.volume.normalize,
                     "Divide densities by their maximum (else values above 1 are refused)");
    volume->add_option("--size", o.volume.size, "Lattice sites along the longest edge")->capture_default_str();
    volume->add_option("--seed", o.volume.seed, "Seed of the generated cloud")->capture_default_str();
    volume->add_option("--voxel-size", o.voxel_size, "World length of one site")->capture_default_str();
    auto* medium = app.add_option_group("medium and light");
    medium
        ->add_option("--model", o.model, "seed (per-step coefficients) or physical (per unit length, true absorption)")
        ->check(CLI::IsMember({"seed", "physical"}))
        ->capture_default_str();
    medium
        ->add_option("--lattice", o.lattice,
                     "Lattice: d3q19, or d3q27 (physical model only: a few percent more accurate for "
                     "forward scattering, 1.4-1.8x the time and memory)")
        ->check(CLI::IsMember({"d3q19", "d3q27"}))
        ->capture_default_str();
    medium->add_option("--sigma-s", o.sigma_s, "Scattering at density 1: per step (seed), per unit length (physical)")
        ->capture_default_str();
    medium->add_option("--sigma-a", o.sigma_a, "Absorption at density 1: per step (seed), per unit length (physical)")
        ->capture_default_str();
    medium->add_option("--g", o.g, "Henyey-Greenstein asymmetry; 0 is isotropic")->capture_default_str();
    medium->add_option("--sun", o.sun, "Direction the sunlight travels, x,y,z (z up)")
        ->expected(3)
        ->delimiter(',')
        ->capture_default_str();
    medium->add_option("--sun-intensity", o.sun_intensity, "Sun irradiance")->capture_default_str();
    medium->add_option("--sky", o.sky, "Isotropic sky radiance entering the lattice")->capture_default_str();
    auto* solver = app.add_option_group("solver");
    solver->add_option("--tolerance", o.tolerance, "Stop when the relative L1 change per step is below this")
        ->capture_default_str();
    solver->add_option("--max-steps", o.max_steps, "Step limit")->capture_default_str();
    solver->add_option("--backend", o.backend, "cpu or gl")->check(CLI::IsMember({"cpu", "gl"}))->capture_default_str();
    solver->add_option("--gl", o.gl_platform, "GL platform for --backend gl")
        ->check(CLI::IsMember({"osmesa", "egl"}))
        ->capture_default_str();
    solver->add_option("--threads", o.threads, "CPU threads (0: OpenMP's default)")->capture_default_str();
    solver->add_option("--progress", o.progress, "Progress bar on stderr: auto (when a terminal), on, off")
        ->check(CLI::IsMember({"auto", "on", "off"}))
        ->capture_default_str();
    auto* image = app.add_option_group("camera and image");
    image->add_option("--camera", o.camera, "Camera position x,y,z (default: in front of the volume)")
        ->expected(3)
        ->delimiter(',');
    image->add_option("--target", o.target, "Point the camera looks at (default: the volume's centre)")
        ->expected(3)
        ->delimiter(',');
    image->add_option("--fov", o.image.fov, "Vertical field of view, degrees")->capture_default_str();
    image->add_option("--width", o.image.width, "Image width")->capture_default_str();
    image->add_option("--height", o.image.height, "Image height")->capture_default_str();
    image
        ->add_option("--light", o.image.light,
                     "In-scattered light: lattice (the lattice alone) or single+multiple (exact single scattering "
                     "of the sun plus the lattice's scattered light)")
        ->check(CLI::IsMember({"lattice", "single+multiple"}))
        ->capture_default_str();
    image->add_option("--exposure", o.image.exposure, "Exposure before tone mapping")->capture_default_str();
    image->add_option("--march-step", o.image.march_step, "Ray-march step, in sites")->capture_default_str();
    auto* output = app.add_option_group("output");
    output->add_option("--output", o.image.output, "Tone-mapped PNG (empty: none); folders are created")
        ->capture_default_str();
    output->add_option("--pfm", o.image.pfm, "Linear radiance image, PFM");
    output->add_option("--vdb", o.vdb, "Light field as OpenVDB float grids: density, light, light_scattered");
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-cloud", [&] { return run(o); });
}
