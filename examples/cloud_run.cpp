// lbl-cloud's run: the scene from the flags, the lighting on the backend asked
// for, the picture and the light field, the summary.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <omp.h>

#include <lbl/core/system_memory.hpp>
#include <lbl/io/atomic_file.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/render/camera.hpp>
#include <lbl/render/image.hpp>
#include <lbl/scene/lighting.hpp>
#if LBL_WITH_GL
#include <lbl/backend/gl/context.hpp>
#endif

#include "cloud_parts.hpp"
#include "out_of_memory.hpp"

namespace lbl::cloud {

std::invalid_argument missing_part(const std::string& what, const std::string& part, const std::string& packages) {
    return std::invalid_argument(what + " (" + part + " was not found when it was configured: install " + packages +
                                 ", e.g. with scripts/install-deps, then configure and build again)");
}

std::string build_description() {
    const auto parts = kernels::lbl_kernels();
    std::string s = "This build: CPU kernels for " + cpu::isa_list(parts.cpu_isas()) +
                    " (LBL_ISA picks one; by default the widest this CPU runs); ";
#if LBL_WITH_GL
    s += "--backend gl (OSMesa";
#if LBL_GL_WITH_EGL
    s += ", EGL";
#endif
    s += "); ";
#else
    s += "no --backend gl (OSMesa not found: libosmesa6-dev); ";
#endif
    s += has_openvdb() ? ".vdb files; " : "no .vdb files (OpenVDB not found: libopenvdb-dev); ";
#if LBL_WITH_MPI
    s += "MPI ranks under mpirun.";
#else
    s += "no MPI ranks (MPI not found: libopenmpi-dev, openmpi-bin).";
#endif
    return s;
}

void print_medium(const scene::Scene& scene, const scene::Illumination& light) {
    std::printf("  %-15s %s\n", "medium", scene.medium.describe().c_str());
    if (light.lattice_medium.fraction > 0)
        std::printf(
            "  %-15s delta-M: %.3g of the scattering stays in the beam; the lattice runs sigma_s %.4g, "
            "HG g %.3g\n",
            "truncation", light.lattice_medium.fraction, light.lattice_medium.medium.sigma_s,
            light.lattice_medium.medium.g);
    std::printf("  %-15s %s (spectral radius %.6g, oscillation %.3g per step)\n", "stability",
                lbl::analysis::to_string(light.stability.verdict), light.stability.spectral_radius,
                light.stability.oscillation);
}

void print_residual(const scene::SteadyStateReport& r, double tolerance) {
    if (std::isfinite(r.noise_floor)) {
        std::printf("  %-15s %.3g (tolerance %.3g, converged to the noise of half storage, relative %.2g)\n",
                    "residual", r.residual, tolerance, r.noise_floor);
        return;
    }
    char estimate[96];
    if (std::isfinite(r.estimated_error))
        std::snprintf(estimate, sizeof estimate, "estimated error %.2g", r.estimated_error);
    else std::snprintf(estimate, sizeof estimate, "no error estimate (no two falling residuals to measure a rate)");
    std::printf("  %-15s %.3g (tolerance %.3g, %s); %s\n", "residual", r.residual, tolerance,
                r.converged ? "converged" : "NOT converged", estimate);
}

std::string address_space(double mapped, double estimate) {
    const std::optional<double> limit = address_space_limit();
    if (!limit) return "";
    return "; under the address-space limit of " + std::to_string((long long)(*limit / 1024.0)) +
           " kB (ulimit -v): " + std::to_string((long long)((mapped + estimate) / 1024.0)) +
           " kB estimated, the run beside the " + std::to_string((long long)(mapped / 1024.0)) + " kB mapped then";
}

/// The residual as the report holds it: a line per residual check of the steps (every few steps, per
/// step), or per sweep with --solver sweep.
void write_history(const std::string& file, const lbl::scene::SteadyStateReport& report) {
    std::FILE* f = std::fopen(file.c_str(), "w");
    if (!f) throw std::runtime_error("--history: cannot write " + file);
    bool ok = std::fprintf(f, "iteration,residual,seconds\n") > 0;
    for (const auto& sample : report.history)
        ok = ok && std::fprintf(f, "%lld,%.9g,%.6f\n", sample.step, sample.residual, sample.seconds) > 0;
    ok = std::fclose(f) == 0 && ok;
    if (!ok) throw std::runtime_error("--history: writing " + file + " failed");
}

namespace {

void check_options(const Options& o) {
    lbl::require_positive("--size", o.volume.size);
    // Where the voxel size is taken: a zero, NaN or subnormal one would surface later as a camera error.
    lbl::require_in_range("--voxel-size", o.voxel_size, lbl::render::voxel_size_range);
    lbl::require_positive("--width", o.image.width);
    lbl::require_positive("--height", o.image.height);
    lbl::require_in_range("--threads", o.threads, lbl::Range{0.0, 4096.0});
    // Before the lighting: a step the renderer refuses would otherwise be found only after it.
    lbl::render::RenderSettings(lbl::render::InScattering::lattice, o.image.march_step).validate();
    if (o.image.output.empty() && o.image.pfm.empty() && o.vdb.empty())
        throw std::invalid_argument("nothing to write: give --output, --pfm or --vdb");
    require_extension("--vdb", o.vdb, ".vdb");
    require_extension("--history", o.history, ".csv");
    if (!o.vdb.empty() && !has_openvdb())
        throw missing_part("--vdb: this build writes no .vdb files", "OpenVDB",
                           "libopenvdb-dev and libboost-iostreams-dev");
#if !LBL_WITH_GL
    if (o.backend == "gl")
        throw missing_part("--backend gl: this build has no GL runtime", "OSMesa", "libosmesa6-dev and pkg-config");
#endif
}

}  // namespace

RunPlan plan_run(Options& o) {
    if (o.camera) o.image.camera = std::array<double, 3>{(*o.camera)[0], (*o.camera)[1], (*o.camera)[2]};
    if (o.target) o.image.target = std::array<double, 3>{(*o.target)[0], (*o.target)[1], (*o.target)[2]};
    if (o.camera_up) o.image.camera_up = std::array<double, 3>{(*o.camera_up)[0], (*o.camera_up)[1], (*o.camera_up)[2]};
    check_options(o);
    if (o.threads > 0) omp_set_num_threads(o.threads);

    // Everything the flags can get wrong is checked before the long part.
    RunPlan plan;
    lbl::scene::Scene& scene = plan.scene;
    lbl::scene::LightingSettings& settings = plan.settings;
    scene.voxel_size = o.voxel_size;
    // The model's own defaults: a water cloud (albedo 0.999, the droplet phase) for the physical
    // model, the paper's medium for the seed's; --g asks for Henyey-Greenstein.
    const bool seed = o.model == "seed";
    scene.medium = lbl::scene::Medium{o.sigma_s.value_or(seed ? 0.9 : 0.999), o.sigma_a.value_or(seed ? 0.1 : 0.001),
                                      o.g, seed ? lbl::scene::Model::seed : lbl::scene::Model::physical};
    scene.sun = lbl::scene::Sun{{o.sun[0], o.sun[1], o.sun[2]}, o.sun_intensity};
    scene.sky = o.sky;
    scene.medium.phase = lbl::phase::parse_phase_kind(o.phase.value_or(seed || o.g != 0.0 ? "hg" : "cloud"));
    // What this medium does not use is refused, not ignored.
    if (o.droplet_diameter && scene.medium.phase != lbl::phase::PhaseKind::cloud)
        throw std::invalid_argument(
            "--droplet-diameter applies to the cloud phase; this run's phase is "
            "Henyey-Greenstein (--phase hg, --g, or the seed's model)");
    if (o.truncation && seed)
        throw std::invalid_argument("--truncation applies to the physical model; the seed's lights its phase as it is");
    scene.medium.droplet_diameter = o.droplet_diameter.value_or(scene.medium.droplet_diameter);
    scene.lattice = lbl::scene::parse_lattice(o.lattice);
    scene.truncation = lbl::scene::parse_truncation(o.truncation.value_or("delta-m"));
    scene.medium.validate();
    scene.medium.require_voxel_thickness(scene.voxel_size);
    lbl::scene::require_model_lattice(scene);
    scene.sun.validate();
    settings.steady.tolerance = o.tolerance;
    settings.steady.max_steps = o.max_steps;
    settings.steady.progress = o.progress == "auto" ? -1 : o.progress == "on" ? 1 : 0;
    settings.steady.validate();
    settings.sweep.tolerance = o.tolerance;
    settings.sweep.max_iterations = o.max_sweeps;
    settings.sweep.block = o.coarse_cells == "auto" ? lbl::scene::SweepSettings::by_medium : std::stoi(o.coarse_cells);
    settings.sweep.progress = settings.steady.progress;
    settings.sweep.validate();
    settings.storage = lbl::scene::parse_storage(o.storage);
    if (settings.storage == lbl::scene::Storage::float16 && (o.backend != "cpu" || seed))
        throw std::invalid_argument("--storage half: the physical model on the CPU backend stores half (this run: " +
                                    std::string(seed ? "the seed's model" : "the GL backend") + ")");
    const auto backend_kind = plan.backend = o.backend == "gl" ? lbl::scene::BackendKind::gl
                                                               : lbl::scene::BackendKind::cpu;
    const bool auto_solver = plan.auto_solver = o.solver == "auto";
    settings.solver = auto_solver        ? lbl::scene::fastest_solver(backend_kind, settings.storage)
                      : o.solver == "sweep" ? lbl::scene::Solver::sweep
                                            : lbl::scene::Solver::step;
    if (settings.solver == lbl::scene::Solver::sweep && o.backend != "cpu")
        throw std::invalid_argument("--solver sweep runs on the CPU backend; --backend gl steps in time (--solver step)");
    if (settings.solver == lbl::scene::Solver::sweep && settings.storage != lbl::scene::Storage::float32)
        throw std::invalid_argument("--solver sweep stores float; --storage half is for time stepping (--solver step)");
    check_image_options(o.image);
    plan.rendered = !o.image.output.empty() || !o.image.pfm.empty();
    return plan;
}

int run(Options o) {
    const auto start = std::chrono::steady_clock::now();
    auto since = [](auto t) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); };
    RunPlan plan = plan_run(o);
    lbl::scene::Scene& scene = plan.scene;
    lbl::scene::LightingSettings& settings = plan.settings;
    const auto backend_kind = plan.backend;
    const bool auto_solver = plan.auto_solver;
    const bool rendered = plan.rendered;
    const lbl::scene::KernelTable kernels = lbl::kernels::lbl_kernels();
    // The CPU kernels' instruction set (LBL_ISA may ask for one this CPU or build lacks).
    const std::string cpu_code =
        o.backend == "cpu" ? lbl::cpu::describe(kernels.cpu_isa(), kernels.cpu_isas()) : "";

    // Before the volume is made: the lighting, the density, the renderer's copies of the light
    // and the image must fit in memory together.
    lbl::scene::OtherMemory besides;
    std::string solver_note;
    double resident_at_check = 0.0, mapped_at_check = 0.0;
    lbl::settle_address_space();
    auto check_memory = [&](const lbl::Extents& e) {
        const bool directional = settings.directional && !lbl::scene::lattice_medium(scene).medium.isotropic();
        const double q = scene.lattice == lbl::scene::LatticeKind::d3q27 ? 27.0 : 19.0;
        // The density field; after the lighting, the renderer's copies of the scattered light (by
        // direction too where the phase is anisotropic), its sun transmittance, and the image.
        // The .vdb file's light flux needs the scattered light by direction copied, three flux
        // fields and its grids (about 4 bytes a voxel each); the image and the file come one after
        // the other.
        besides.per_site = sizeof(float);
        const double render = rendered ? sizeof(float) * (2.0 + (directional ? q : 0.0)) : 0.0;
        const double light_file = o.vdb.empty() ? 0.0 : sizeof(float) * (directional ? q + 3.0 + 6.0 : 3.0);
        besides.after_per_site = std::max(render, light_file);
        const double pixels = double(o.image.width) * double(o.image.height);
        besides.after_fixed = rendered ? pixels * lbl::render::rendering_bytes_per_pixel : 0.0;
        if (rendered)
            lbl::render::Image::require_memory_for(o.image.width, o.image.height, 0.0, lbl::available_memory_bytes(),
                                                   lbl::render::rendering_bytes_per_pixel);
        resident_at_check = lbl::resident_bytes();
        mapped_at_check = lbl::mapped_bytes();
        const lbl::scene::LatticeShape shape{e, true};
        // --solver auto: time stepping where the sweeps' two buffers do not fit and its one does.
        bool fits = false;
        if (auto_solver && settings.solver == lbl::scene::Solver::sweep) try {
                lbl::scene::require_lighting_memory(scene, settings.parts(), backend_kind, shape, besides);
                fits = true;
            } catch (const lbl::MemoryRefused& refused) {
                settings.solver = lbl::scene::Solver::step;
                solver_note = " (--solver auto: time stepping, as the sweeps' memory does not fit: " +
                              lbl::format_bytes(refused.needed()) + " needed)";
            }
        if (!fits) lbl::scene::require_lighting_memory(scene, settings.parts(), backend_kind, shape, besides);
        lbl::tool::memory_context() =
            "a " + dims(e) + " lattice" +
            (rendered ? " and a " + std::to_string(o.image.width) + " x " + std::to_string(o.image.height) + " image"
                      : "") +
            ", " +
            lbl::format_bytes(besides.peak_with(
                lbl::scene::lighting_memory(scene, settings.parts(), backend_kind, shape), e.site_count())) +
            " estimated beside the " + lbl::format_bytes(resident_at_check) + " held";
    };
    const auto load_start = std::chrono::steady_clock::now();
    std::string source;
    scene.density = load_density(o.volume, source, check_memory);
    scene.extents = scene.density->extents();
    const double load_seconds = since(load_start);
    if (rendered)
        if (!camera_sees_volume(
                camera_for(o.image, lbl::render::dense_box(*scene.density), scene.extents, scene.voxel_size),
                scene.extents, scene.voxel_size))
            std::fprintf(stderr,
                         "lbl-cloud: warning: the camera's view misses the volume; the image will be sky only\n");
    // Every output checked before the lighting, and written as one set: a run that fails leaves
    // every earlier file as it was and none of its own.
    lbl::io::OutputSet outputs(lbl::io::OutputSet::Folders::create);
    for (const std::string* path : {&o.image.output, &o.image.pfm, &o.vdb, &o.history})
        if (!path->empty()) outputs.add(*path);

    // Lighting.
    std::string backend_name = "cpu " + cpu_code + ", " + std::to_string(omp_get_max_threads()) + " threads, " +
                               std::string(lbl::scene::token(settings.storage)) + " populations";
    lbl::scene::Illumination light;
    if (o.backend == "cpu") {
        light = lbl::scene::light_scene(scene, settings, kernels);
    } else {
#if LBL_WITH_GL
        const auto context = lbl::gl::Context::create(o.gl_platform);
        backend_name = "gl, " + context.renderer();
        light = lbl::scene::light_scene(scene, settings, kernels, lbl::scene::Device::gl(context));
#endif
    }
    if (!light.warning.empty()) std::fprintf(stderr, "lbl-cloud: warning: %s\n", light.warning.c_str());
    if (!light.report.converged) {
        if (light.report.sweeps > 0)
            std::fprintf(stderr, "lbl-cloud: warning: not converged: %s\n", light.report.stopped_because.c_str());
        else
            std::fprintf(stderr, "lbl-cloud: warning: not converged: residual %.3g after %lld steps (tolerance %.3g)\n",
                         light.report.residual, light.report.steps, o.tolerance);
    }

    // Image and light field.
    const auto render_start = std::chrono::steady_clock::now();
    write_images(o.image, scene, light, outputs);
    const double render_seconds = since(render_start);
    if (!o.vdb.empty()) outputs.write(o.vdb, [&](const std::string& file) { write_light_vdb(file, scene, light); });
    if (!o.history.empty())
        outputs.write(o.history, [&](const std::string& file) { write_history(file, light.report); });
    const std::vector<std::string> written = outputs.paths();
    outputs.commit();

    // Summary.
    const auto& r = light.report;
    std::printf("lbl-cloud summary\n");
    std::printf("  %-15s %s\n", "volume", source.c_str());
    std::printf("  %-15s %s = %zu sites, %s\n", "lattice", dims(scene.extents).c_str(), scene.extents.sites(),
                light.kernel.c_str());
    std::printf("  %-15s %s\n", "backend", backend_name.c_str());
    print_medium(scene, light);
    if (r.sweeps > 0)
        std::printf("  %-15s %lld to steady state (each a step and a sweep; coarse cells of %d sites, %.2f s of "
                    "their balance) + %lld uncollided\n",
                    "sweeps", r.sweeps, r.coarse_cells, r.coarse_seconds, light.uncollided_steps);
    else
        std::printf("  %-15s %lld to steady state + %lld uncollided%s\n", "steps", r.steps, light.uncollided_steps,
                    solver_note.c_str());
    print_residual(r, o.tolerance);
    std::printf("  %-15s %.2f s volume, %.2f s lighting (%.2f s of it iterating, %.0f MLUPS), %.2f s image\n", "time",
                load_seconds, light.seconds, r.seconds + light.uncollided_seconds, light.mlups(), render_seconds);
    std::printf("  %-15s %.2f s\n", "total", since(start));
    const double estimate = besides.peak_with(lbl::scene::lighting_memory(scene, settings.parts(), backend_kind),
                                              double(scene.extents.sites()));
    std::printf("  %-15s %s peak resident, %s estimated before the run (%s for the run beside the %s held then)%s\n",
                "memory", lbl::format_bytes(lbl::peak_resident_bytes()).c_str(),
                lbl::format_bytes(resident_at_check + estimate).c_str(), lbl::format_bytes(estimate).c_str(),
                lbl::format_bytes(resident_at_check).c_str(), address_space(mapped_at_check, estimate).c_str());
    std::string files;
    for (const auto& f : written) files += (files.empty() ? "" : ", ") + f;
    std::printf("  %-15s %s\n", "files", files.empty() ? "none" : files.c_str());
    return r.converged ? 0 : 3;
}

}  // namespace lbl::cloud
