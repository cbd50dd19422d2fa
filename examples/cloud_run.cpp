// lbl-cloud's run: the scene from the flags, the lighting on the backend asked
// for, the picture and the light field, the summary; in one process, or the
// same on each MPI rank with its block of the lattice (cloud_mpi.cpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <omp.h>

#include <lbl/core/system_memory.hpp>
#include <lbl/io/atomic_file.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/render/camera.hpp>
#include <lbl/render/image.hpp>
#include <lbl/scene/cloud_generator.hpp>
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

namespace {

/// One process: the whole lattice, every collective the identity.
class OneProcessRun final : public Processes {
public:
    [[nodiscard]] int rank() const override { return 0; }
    [[nodiscard]] int ranks() const override { return 1; }
    void agree(const std::function<void()>& part) const override { part(); }
    const Domain& make_domain(const Extents& extents) const override {
        domain_.emplace(extents);
        return *domain_;
    }
    DensityField<float> load_density(const VolumeOptions& o, std::string& source,
                                     const Prepare& prepare) const override {
        return cloud::load_density(o, source, [&](const Extents& e) {
            prepare(e, [&](const Block& b) {
                return o.input.empty() ? scene::generator_bytes(scene::cumulus(e, o.seed), b.owned_region(), 0) : 0.0;
            });
        });
    }
    [[nodiscard]] std::pair<double, int> on_this_machine(double bytes) const override { return {bytes, 1}; }
    void require_image(long long, long long) const override {}
    [[nodiscard]] std::string part_file(const std::string& path) const override { return path; }

private:
    mutable std::optional<OneProcess> domain_;
};

}  // namespace

std::unique_ptr<Processes> one_process() { return std::make_unique<OneProcessRun>(); }

int run(Options o) { return run(std::move(o), *one_process()); }

int run(Options o, const Processes& where) {
    const auto start = std::chrono::steady_clock::now();
    auto since = [](auto t) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); };
    const int rank = where.rank(), ranks = where.ranks();
    const bool over_ranks = ranks > 1;
    // Every check is made by every process, each ending as every other does (Processes::agree).
    RunPlan plan;
    where.agree([&] {
        plan = plan_run(o);
        if (!over_ranks) return;
        if (plan.backend != scene::BackendKind::cpu)
            throw std::invalid_argument("--backend gl runs on one rank; over MPI ranks lbl lights on the CPU");
        if (plan.settings.solver == scene::Solver::sweep && !plan.auto_solver)
            throw std::invalid_argument(
                "--solver sweep runs on one rank: over MPI ranks the lighting steps in time (--solver step)");
        if (plan.settings.storage != scene::Storage::float32)
            throw std::invalid_argument("--storage half runs on one rank: over MPI ranks populations are float");
    });
    scene::Scene& scene = plan.scene;
    scene::LightingSettings& settings = plan.settings;
    if (over_ranks) settings.solver = scene::Solver::step;
    if (rank != 0) settings.steady.progress = 0;  // rank 0 reports for all
    const auto backend_kind = plan.backend;
    const bool auto_solver = plan.auto_solver && !over_ranks;
    const bool rendered = plan.rendered;
    const scene::KernelTable kernels = kernels::lbl_kernels();
    // The CPU kernels' instruction set (LBL_ISA may ask for one this CPU or build lacks).
    const std::string cpu_code = o.backend == "cpu" ? cpu::describe(kernels.cpu_isa(), kernels.cpu_isas()) : "";

    // Before the volume is made: this process's part of the lighting, its density, the renderer's
    // copies of the light and the image must fit in its memory together, and beside the other
    // processes' on its machine in the machine's.
    scene::OtherMemory besides;
    std::string solver_note;
    double resident_at_check = 0.0, mapped_at_check = 0.0, need = 0.0;
    settle_address_space();
    const Domain* domain = nullptr;
    auto prepare = [&](const Extents& e, const std::function<double(const Block&)>& load_bytes_of) {
        scene.extents = e;
        where.agree([&] { domain = &where.make_domain(e); });
        const Block& block = domain->block();
        double load_bytes = 0.0;
        where.agree([&] { load_bytes = load_bytes_of(block); });
        const Extents local = block.local();
        const bool directional = settings.directional && !scene::lattice_medium(scene).medium.isotropic();
        const double q = scene.lattice == scene::LatticeKind::d3q27 ? 27.0 : 19.0;
        // The density (over ranks, its block's part two sites around it and the local lattice's
        // copy); after the lighting, the renderer's copies of the scattered light (by direction too
        // where the phase is anisotropic), its sun transmittance (over ranks, and the sun's march
        // over them: two doubles and two masks a site), and the image. The .vdb file's light flux
        // needs the scattered light by direction copied, three flux fields and its grids (about 4
        // bytes a voxel each); the image and the file come one after the other.
        const double local_sites = double(local.sites());
        besides.per_site = sizeof(float) *
                           (over_ranks ? 1.0 + double(block.grown(2).extents().sites()) / local_sites : 1.0);
        const double march = over_ranks ? 2.0 * sizeof(double) + sizeof(float) + 2.0 : 0.0;
        const double render = rendered ? sizeof(float) * (2.0 + (directional ? q : 0.0)) + march : 0.0;
        const double light_file = o.vdb.empty() ? 0.0 : sizeof(float) * (directional ? q + 3.0 + 6.0 : 3.0);
        besides.after_per_site = std::max(render, light_file);
        const double pixels = rendered ? double(o.image.width) * double(o.image.height) : 0.0;
        const double per_pixel = render::rendering_bytes_per_pixel_over(ranks);
        besides.after_fixed = pixels * per_pixel;
        resident_at_check = resident_bytes();
        mapped_at_check = mapped_bytes();
        const scene::LatticeShape shape{local, true};
        auto estimate = [&] {
            return std::max(
                besides.peak_with(scene::lighting_memory(scene, settings.parts(), backend_kind, shape), local_sites),
                load_bytes);
        };
        need = estimate();
        // (A pair, not a structured binding: the lambda below captures it, which clang 14 refuses.)
        const std::pair<double, int> machine_need = where.on_this_machine(need);
        const std::string what = "lighting a " + dims(e) + " lattice over " + std::to_string(ranks) + " ranks";
        const std::string hint = "more machines, fewer ranks a machine, or a smaller --size";
        where.agree([&] {
            if (rendered) where.require_image(o.image.width, o.image.height);
            if (rendered)
                render::Image::require_memory_for(o.image.width, o.image.height, 0.0, available_memory_bytes(),
                                                  per_pixel);
            if (over_ranks) {
                require_memory(what + " (a rank's part)", need, hint);
                const double machine = machine_available_bytes();
                if (machine_need.second > 1 && std::isfinite(machine))
                    require_memory(what + " (the " + std::to_string(machine_need.second) + " ranks on this machine)",
                                   machine_need.first, hint, machine);
            } else {
                // --solver auto: time stepping where the sweeps' two buffers do not fit and its one does.
                bool fits = false;
                if (auto_solver && settings.solver == scene::Solver::sweep) try {
                        scene::require_lighting_memory(scene, settings.parts(), backend_kind, shape, besides);
                        fits = true;
                    } catch (const MemoryRefused& refused) {
                        settings.solver = scene::Solver::step;
                        solver_note = " (--solver auto: time stepping, as the sweeps' memory does not fit: " +
                                      format_bytes(refused.needed()) + " needed)";
                    }
                if (!fits) scene::require_lighting_memory(scene, settings.parts(), backend_kind, shape, besides);
                need = estimate();
            }
            tool::memory_context() = (over_ranks ? "a rank's part of " + what
                                                 : "a " + dims(e) + " lattice" +
                                                       (rendered ? " and a " + std::to_string(o.image.width) + " x " +
                                                                       std::to_string(o.image.height) + " image"
                                                                 : "")) +
                                     ", " + format_bytes(need) + " estimated beside the " +
                                     format_bytes(resident_at_check) + " held";
        });
    };
    const auto load_start = std::chrono::steady_clock::now();
    std::string source;
    DensityField<float> region = where.load_density(o.volume, source, prepare);
    const Block& block = domain->block();
    // The part's scene: its local lattice and density (in one process the whole scene, its density
    // the field just made); the density two sites around its block for the sun's march.
    scene::Scene local = scene;  // no density yet: the settings
    if (domain->whole()) local.density = std::move(region);
    const DensityPart density{block.grown(2), domain->whole() ? local.density->data() : region.data()};
    if (!domain->whole()) local = scene::part_scene(block, scene, &density);
    const double load_seconds = since(load_start);

    // The camera frames the dense sites of every block.
    std::optional<render::Camera> camera;
    if (rendered) {
        render::SiteBox dense;
        const Extents owned = block.owned_extents();
        for (long long z = 0; z < owned.nz; ++z)
            for (long long y = 0; y < owned.ny; ++y)
                for (long long x = 0; x < owned.nx; ++x)
                    if (density(x + block.begin[0], y + block.begin[1], z + block.begin[2]) > render::SiteBox::dense)
                        dense.add(x + block.begin[0], y + block.begin[1], z + block.begin[2]);
        for (int k = 0; k < 3; ++k) {
            dense.lo[k] = -domain->largest(-dense.lo[k]);
            dense.hi[k] = domain->largest(dense.hi[k]);
        }
        where.agree([&] { camera = camera_for(o.image, dense, scene.extents, scene.voxel_size); });
        if (rank == 0 && !camera_sees_volume(*camera, scene.extents, scene.voxel_size))
            std::fprintf(stderr,
                         "lbl-cloud: warning: the camera's view misses the volume; the image will be sky only\n");
    }
    // Every output checked before the lighting, and written as one set on every process: a run
    // that fails leaves every earlier file as it was and none of its own.
    io::OutputSet outputs(io::OutputSet::Folders::create);
    const std::string vdb = o.vdb.empty() ? "" : where.part_file(o.vdb);
    where.agree([&] {
        if (rank == 0)
            for (const std::string* path : {&o.image.output, &o.image.pfm, &o.history})
                if (!path->empty()) outputs.add(*path);
        if (!vdb.empty()) outputs.add(vdb);
    });

    // Lighting.
    std::string backend_name = "cpu " + cpu_code + ", " + std::to_string(omp_get_max_threads()) + " threads" +
                               (over_ranks ? " a rank" : "") + ", " + std::string(scene::token(settings.storage)) +
                               " populations";
    scene::Illumination light;
    scene::Communication exchanged;
    if (o.backend == "cpu") {
        where.agree(
            [&] { light = light_part(*domain, local, density, settings, kernels, scene::Device::cpu(), &exchanged); });
    } else {
#if LBL_WITH_GL
        const auto context = gl::Context::create(o.gl_platform);
        backend_name = "gl, " + context.renderer();
        light = light_part(*domain, local, density, settings, kernels, scene::Device::gl(context), &exchanged);
#endif
    }
    if (rank == 0 && !light.warning.empty()) std::fprintf(stderr, "lbl-cloud: warning: %s\n", light.warning.c_str());
    if (rank == 0 && !light.report.converged) {
        if (light.report.sweeps > 0)
            std::fprintf(stderr, "lbl-cloud: warning: not converged: %s\n", light.report.stopped_because.c_str());
        else
            std::fprintf(stderr, "lbl-cloud: warning: not converged: residual %.3g after %lld steps (tolerance %.3g)\n",
                         light.report.residual, light.report.steps, o.tolerance);
    }

    // The image, sort-last over ranks; the light field, a block a rank.
    const auto render_start = std::chrono::steady_clock::now();
    if (rendered) {
        const render::Image image = render_lit(o.image, *domain, *camera, scene, local, density, light);
        where.agree([&] {
            if (rank == 0) write_image_files(o.image, image, outputs);
        });
    }
    const double render_seconds = since(render_start);
    where.agree([&] {
        if (!vdb.empty()) {
            const LatticePart part{
                {block.begin[0] - block.origin(0), block.begin[1] - block.origin(1), block.begin[2] - block.origin(2)},
                block.begin,
                block.owned_extents()};
            outputs.write(vdb, [&](const std::string& file) {
                write_light_vdb(file, local, light, domain->whole() ? nullptr : &part);
            });
        }
        if (rank == 0 && !o.history.empty())
            outputs.write(o.history, [&](const std::string& file) { write_history(file, light.report); });
    });
    const std::vector<std::string> written = outputs.paths();
    where.agree([&] { outputs.commit(); });

    // What the processes did, at their largest or summed.
    const double peak = domain->largest(peak_resident_bytes()), largest_need = domain->largest(need),
                 held = domain->largest(resident_at_check), mapped = domain->largest(mapped_at_check + need);
    const double exchanging = domain->largest(exchanged.seconds);
    const double halo_most = domain->largest(exchanged.halo_bytes_per_step);
    const double halo_total = domain->sum(exchanged.halo_bytes_per_step);
    const double total_seconds = since(start);
    if (rank != 0) return light.report.converged ? 0 : 3;
    const auto& r = light.report;
    std::printf("lbl-cloud summary\n");
    std::printf("  %-15s %s\n", "volume", source.c_str());
    std::printf("  %-15s %s = %zu sites, %s\n", "lattice", dims(scene.extents).c_str(), scene.extents.sites(),
                light.kernel.c_str());
    if (over_ranks) {
        std::printf("  %-15s %d MPI ranks, blocks %d x %d x %d (rank 0's %s with its halo)\n", "ranks", ranks,
                    block.dims[0], block.dims[1], block.dims[2], dims(block.local()).c_str());
        std::printf(
            "  %-15s %s per step over all ranks (the most a rank sends: %s); %.2f s exchanging at most, "
            "%.1f%% of the lighting\n",
            "halo", format_bytes(halo_total).c_str(), format_bytes(halo_most).c_str(), exchanging,
            light.seconds > 0 ? 100.0 * exchanging / light.seconds : 0.0);
    }
    std::printf("  %-15s %s\n", "backend", backend_name.c_str());
    print_medium(scene, light);
    if (r.sweeps > 0)
        std::printf("  %-15s %lld to steady state (each a step and a sweep; coarse cells of %d sites, %.2f s of "
                    "their balance) + %lld uncollided\n",
                    "sweeps", r.sweeps, r.coarse_cells, r.coarse_seconds, light.uncollided_steps);
    else
        std::printf("  %-15s %lld to steady state + %lld uncollided%s\n", "steps", r.steps, light.uncollided_steps,
                    over_ranks ? " (time stepping: the sweeps run on one rank)" : solver_note.c_str());
    print_residual(r, o.tolerance);
    const double iterating = r.seconds + light.uncollided_seconds;
    const double mlups = iterating > 0 ? double(scene.extents.sites()) * double(r.steps + light.uncollided_steps) /
                                             iterating / 1e6
                                       : 0.0;
    std::printf("  %-15s %.2f s volume, %.2f s lighting (%.2f s of it iterating, %.0f MLUPS%s), %.2f s image\n", "time",
                load_seconds, light.seconds, iterating, over_ranks ? mlups : light.mlups(),
                over_ranks ? " over the ranks" : "", render_seconds);
    std::printf("  %-15s %.2f s\n", "total", total_seconds);
    std::printf(
        "  %-15s %s peak resident%s, %s estimated%s before the run (%s for the run beside the %s held then)%s\n",
        "memory", format_bytes(peak).c_str(), over_ranks ? " on the largest rank" : "",
        format_bytes(held + largest_need).c_str(), over_ranks ? " a rank" : "", format_bytes(largest_need).c_str(),
        format_bytes(held).c_str(), address_space(mapped - largest_need, largest_need).c_str());
    std::string files;
    for (const auto& f : written) files += (files.empty() ? "" : ", ") + f;
    if (over_ranks && !vdb.empty()) files += (files.empty() ? "" : ", ") + std::string("one .vdb a rank");
    std::printf("  %-15s %s\n", "files", files.empty() ? "none" : files.c_str());
    return r.converged ? 0 : 3;
}

}  // namespace lbl::cloud
