// lbl-cloud over MPI ranks (mpirun -np N lbl-cloud ...): the flags and the
// scene of one rank's run, the lattice split in blocks, one a rank
// (lbl/mpi/). Each rank makes its block of the density and the two sites
// around it, generating it or reading only the voxels of a file that it reads;
// each rank lights its block (time stepping) and renders
// its part of every pixel's ray; rank 0 composites the image and writes it and
// the summary; every rank writes its block of the light field as a .vdb file of
// its own. A rank that fails ends every rank with its message.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <omp.h>

#include <lbl/core/system_memory.hpp>
#include <lbl/io/atomic_file.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/mpi/cloud.hpp>
#include <lbl/mpi/lighting.hpp>
#include <lbl/mpi/render.hpp>
#include <lbl/render/lit_scene.hpp>
#include <lbl/scene/cloud_generator.hpp>

#include "cloud_parts.hpp"
#include "out_of_memory.hpp"

namespace lbl::cloud {

namespace {

/// The file a rank writes its block of the light field to: light.vdb as light.rank3.vdb.
std::string rank_file(const std::string& path, int rank) {
    std::filesystem::path p(path);
    const std::string stem = p.stem().string() + ".rank" + std::to_string(rank);
    return (p.parent_path() / (stem + p.extension().string())).string();
}

/// Bytes a rank holds per site of its local lattice in its two phases. Lighting: the
/// populations (in place), the density (its region and the local copy), the steady state's two
/// fields of the residual and the stepper's own, the sun's source and uncollided light, and the
/// fields handed out, taken while the populations are held. Rendering: the density, those fields,
/// the renderer's copies of the scattered light and its sun transmittance, and the sun's march over
/// the ranks (mpi::sun_transmittance: two doubles, the owned transmittance and two masks a site;
/// without them the estimate was 8% under the peak at 256^3). (The default cloud at 512^3 on 2
/// ranks: 188 bytes a site, 12.7 GB a rank; it was killed for memory at 12.2 GB.)
struct SiteBytes {
    double lighting = 0.0, rendering = 0.0;
};
SiteBytes bytes_per_local_site(const RunPlan& plan, bool directional) {
    const double q = plan.scene.lattice == scene::LatticeKind::d3q27 ? 27.0 : 19.0;
    const double by_direction = directional ? q * sizeof(float) : 0.0;
    const double fields = 2.0 * sizeof(float) + by_direction;  // total and uncollided, and by direction
    const double lighting = q * sizeof(float) + 2.0 * sizeof(float) + 3.0 * sizeof(float) + sizeof(float) + fields;
    const double march = 2.0 * sizeof(double) + sizeof(float) + 2.0;
    const double rendering =
        2.0 * sizeof(float) + fields + (plan.rendered ? 2.0 * sizeof(float) + by_direction + march : 0.0);
    return {lighting, rendering};
}

}  // namespace

int run_over_ranks(Options o) {
    const auto start = std::chrono::steady_clock::now();
    auto since = [](auto t) { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count(); };
    MPI_Comm world = MPI_COMM_WORLD;
    int rank = 0, ranks = 1;
    MPI_Comm_rank(world, &rank);
    MPI_Comm_size(world, &ranks);
    // Every check is made by every rank, each ending as every other does (mpi::agree).
    RunPlan plan;
    mpi::agree(world, [&] {
        plan = plan_run(o);
        if (plan.backend != scene::BackendKind::cpu)
            throw std::invalid_argument("--backend gl runs on one rank; over MPI ranks lbl lights on the CPU");
        if (plan.settings.solver == scene::Solver::sweep && !plan.auto_solver)
            throw std::invalid_argument(
                "--solver sweep runs on one rank: over MPI ranks the lighting steps in time "
                "(--solver step)");
        if (plan.settings.storage != scene::Storage::float32)
            throw std::invalid_argument("--storage half runs on one rank: over MPI ranks populations are float");
    });
    scene::Scene& scene = plan.scene;
    scene::LightingSettings& settings = plan.settings;
    settings.solver = scene::Solver::step;
    if (rank != 0) settings.steady.progress = 0;  // rank 0 reports for all
    const scene::KernelTable kernels = kernels::lbl_kernels();

    // No rank holds the whole density: a generated cloud is made block by block, each rank its own
    // (mpi::generate_cloud), and each rank reads the voxels of a file that its block reads. Every
    // rank learns the lattice's extents first (from rank 0's read of the file's header), so that
    // the memory is checked before the density is made.
    const auto load_start = std::chrono::steady_clock::now();
    std::string source;
    const bool generated = o.volume.input.empty();
    VolumeFile file;
    long long extents[3] = {o.volume.size, o.volume.size, o.volume.size};
    if (generated) {
        source = generated_cloud_name(o.volume.seed);
    } else {
        mpi::agree(world, [&] {
            if (rank == 0) file = read_volume_file(o.volume);
        });
        long long header[9] = {file.extents.nx, file.extents.ny, file.extents.nz};
        for (int k = 0; k < 6; ++k) header[3 + k] = file.vdb_box[std::size_t(k)];
        mpi::require_success(MPI_Bcast(header, 9, MPI_LONG_LONG, 0, world), "MPI_Bcast");
        file.extents = Extents{header[0], header[1], header[2]};
        for (int k = 0; k < 6; ++k) file.vdb_box[std::size_t(k)] = std::int32_t(header[3 + k]);
        mpi::agree(world, [&] {
            const Extents lattice = lattice_extents(o.volume, file);
            extents[0] = lattice.nx, extents[1] = lattice.ny, extents[2] = lattice.nz;
            source = file_source(o.volume, file);
        });
    }
    scene.extents = Extents{extents[0], extents[1], extents[2]};
    std::optional<mpi::CartesianGrid> blocks;
    mpi::agree(world, [&] { blocks.emplace(world, scene.extents, Boundaries::open()); });
    const mpi::CartesianGrid& grid = *blocks;
    const mpi::Block& block = grid.block();

    // Every rank's part fits in what the rank may hold (LBL_MEMORY_LIMIT, its cgroup, RLIMIT_AS),
    // and beside those of the ranks on its machine in the machine's memory.
    const bool directional = settings.directional && !scene::lattice_medium(scene).medium.isotropic();
    MPI_Comm node = MPI_COMM_NULL;
    mpi::require_success(MPI_Comm_split_type(world, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node),
                         "MPI_Comm_split_type");
    settle_address_space();
    const double held = resident_bytes();  // the libraries and MPI's buffers, before the run
    const double mapped = mapped_bytes();
    const SiteBytes per_site = bytes_per_local_site(plan, directional);
    const double local_sites = double(block.local().sites());
    // The image while it is rendered (every rank holds every pixel's rays) and written (rank 0).
    const double image_per_pixel = mpi::rendering_bytes_per_pixel(ranks);
    const double pixels = plan.rendered ? double(o.image.width) * double(o.image.height) : 0.0;
    double need = std::max(per_site.lighting * local_sites,
                           per_site.rendering * local_sites + pixels * image_per_pixel);
    // Before the lighting, a generated cloud's automaton on the rank's block and its halo, or the
    // rank's part of a file.
    const scene::CloudParameters cloud = scene::cumulus(scene.extents, o.volume.seed);
    need = std::max(need, generated ? scene::generator_bytes(cloud, block.owned_region(), 2)
                                    : density_part_bytes(o.volume, file, block.grown(2)));
    double on_node = 0.0;
    mpi::require_success(MPI_Allreduce(&need, &on_node, 1, MPI_DOUBLE, MPI_SUM, node), "MPI_Allreduce");
    int node_ranks = 1;
    MPI_Comm_size(node, &node_ranks);
    MPI_Comm_free(&node);
    mpi::agree(world, [&] {
        const std::string what = "lighting a " + dims(scene.extents) + " lattice over " + std::to_string(ranks) +
                                 " ranks";
        const std::string hint = "more machines, fewer ranks a machine, or a smaller --size";
        if (plan.rendered) mpi::require_pixels_over_ranks(o.image.width, o.image.height);
        if (plan.rendered)
            render::Image::require_memory_for(o.image.width, o.image.height, per_site.rendering * local_sites,
                                              available_memory_bytes(), image_per_pixel);
        require_memory(what + " (a rank's part)", need, hint);
        lbl::tool::memory_context() = "a rank's part of " + what + ", " + format_bytes(need) + " estimated";
        const double machine = std::min(lbl::detail::proc_kilobytes("/proc/meminfo", "MemAvailable"),
                                        lbl::detail::cgroup_memory_left());
        if (node_ranks > 1 && std::isfinite(machine))
            require_memory(what + " (the " + std::to_string(node_ranks) + " ranks on this machine)", on_node, hint,
                           machine);
    });
    std::vector<float> region_values;
    if (generated) {
        mpi::agree(world, [&] { region_values = mpi::generate_cloud(grid, cloud); });
    } else {
        DensityFilePart part;
        mpi::agree(world, [&] { part = read_density_part(o.volume, file, block.grown(2)); });
        const float largest = mpi::largest_over_ranks(world, part.largest);  // --normalize divides by the whole's
        mpi::agree(world, [&] {
            region_values = density_from_part(o.volume, file, block.grown(2), std::move(part), largest);
        });
    }
    const mpi::DensityPart density{block.grown(2), region_values.data()};
    const double load_seconds = since(load_start);

    // The camera frames the dense sites of every block.
    render::SiteBox dense;
    const Extents owned = block.owned_extents();
    for (long long z = 0; z < owned.nz; ++z)
        for (long long y = 0; y < owned.ny; ++y)
            for (long long x = 0; x < owned.nx; ++x)
                if (density(x + block.begin[0], y + block.begin[1], z + block.begin[2]) > render::SiteBox::dense)
                    dense.add(x + block.begin[0], y + block.begin[1], z + block.begin[2]);
    Eigen::Vector3d hi = dense.hi;
    mpi::require_success(MPI_Allreduce(MPI_IN_PLACE, dense.lo.data(), 3, MPI_DOUBLE, MPI_MIN, world), "MPI_Allreduce");
    mpi::require_success(MPI_Allreduce(MPI_IN_PLACE, hi.data(), 3, MPI_DOUBLE, MPI_MAX, world), "MPI_Allreduce");
    dense.hi = hi;
    std::optional<render::Camera> camera;
    if (plan.rendered) {
        mpi::agree(world, [&] { camera = camera_for(o.image, dense, scene.extents, scene.voxel_size); });
        if (rank == 0 && !camera_sees_volume(*camera, scene.extents, scene.voxel_size))
            std::fprintf(stderr,
                         "lbl-cloud: warning: the camera's view misses the volume; the image will be sky only\n");
    }
    // Every output checked before the lighting; written as one set on every rank, or none.
    io::OutputSet outputs(io::OutputSet::Folders::create);
    const std::string vdb = o.vdb.empty() ? "" : rank_file(o.vdb, rank);
    mpi::agree(world, [&] {
        if (rank == 0)
            for (const std::string* path : {&o.image.output, &o.image.pfm, &o.history})
                if (!path->empty()) outputs.add(*path);
        if (!vdb.empty()) outputs.add(vdb);
    });

    // Lighting.
    mpi::Communication exchanged;
    scene::Illumination light;
    mpi::agree(world, [&] { light = mpi::light_scene(grid, scene, &density, settings, kernels, &exchanged); });
    if (rank == 0 && !light.warning.empty()) std::fprintf(stderr, "lbl-cloud: warning: %s\n", light.warning.c_str());
    if (rank == 0 && !light.report.converged)
        std::fprintf(stderr, "lbl-cloud: warning: not converged: residual %.3g after %lld steps (tolerance %.3g)\n",
                     light.report.residual, light.report.steps, o.tolerance);

    // The image, sort-last; the light field, a block a rank.
    const scene::Scene local = mpi::local_scene(block, scene, &density);
    const auto render_start = std::chrono::steady_clock::now();
    if (plan.rendered) {
        const render::RenderSettings look = render_settings(o.image);
        const render::LitScene lit(local, light, look.mode);
        render::Volume volume = lit.volume();
        const render::VolumePart part = mpi::volume_part(block);
        volume.part = &part;
        std::vector<float> sun_transmittance;
        if (look.mode == render::InScattering::single_plus_multiple) {
            sun_transmittance = mpi::on_local_lattice(
                grid,
                mpi::sun_transmittance(grid, &density, light.lattice_medium.medium, scene.sun, scene.voxel_size, true));
            volume.sun_transmittance = sun_transmittance.data();
        }
        const render::Image image = mpi::render(grid, *camera, volume, scene.medium, scene.sun, render::Sky{},
                                                lit.settings(look.step));
        mpi::agree(world, [&] {
            if (rank == 0) write_image_files(o.image, image, outputs);
        });
    }
    const double render_seconds = since(render_start);
    mpi::agree(world, [&] {
        if (!vdb.empty()) {
            const LatticePart part{
                {block.begin[0] - block.origin(0), block.begin[1] - block.origin(1), block.begin[2] - block.origin(2)},
                block.begin,
                owned};
            outputs.write(vdb, [&](const std::string& file) { write_light_vdb(file, local, light, &part); });
        }
        if (rank == 0 && !o.history.empty())
            outputs.write(o.history, [&](const std::string& file) { write_history(file, light.report); });
    });
    const std::vector<std::string> written = outputs.paths();
    mpi::agree(world, [&] { outputs.commit(); });

    // What the ranks did, summed or at their largest.
    double per_rank[6] = {exchanged.seconds, exchanged.halo_bytes_per_step, peak_resident_bytes(), need, held,
                          mapped + need};
    double largest[6] = {0, 0, 0, 0, 0, 0};
    mpi::require_success(MPI_Reduce(per_rank, largest, 6, MPI_DOUBLE, MPI_MAX, 0, world), "MPI_Reduce");
    double halo_total = 0.0;
    mpi::require_success(MPI_Reduce(&exchanged.halo_bytes_per_step, &halo_total, 1, MPI_DOUBLE, MPI_SUM, 0, world),
                         "MPI_Reduce");
    double total_seconds = since(start);
    if (rank == 0) {
        const auto& r = light.report;
        const double sites = double(scene.extents.sites());
        const double iterating = r.seconds + light.uncollided_seconds;
        std::printf("lbl-cloud summary\n");
        std::printf("  %-15s %s\n", "volume", source.c_str());
        std::printf("  %-15s %s = %zu sites, %s\n", "lattice", dims(scene.extents).c_str(), scene.extents.sites(),
                    light.kernel.c_str());
        std::printf("  %-15s %d MPI ranks, blocks %d x %d x %d (rank 0's %s with its halo)\n", "ranks", ranks,
                    block.dims[0], block.dims[1], block.dims[2], dims(block.local()).c_str());
        std::printf(
            "  %-15s %s per step over all ranks (the most a rank sends: %s); %.2f s exchanging at most, "
            "%.1f%% of the lighting\n",
            "halo", format_bytes(halo_total).c_str(), format_bytes(largest[1]).c_str(), largest[0],
            light.seconds > 0 ? 100.0 * largest[0] / light.seconds : 0.0);
        std::printf("  %-15s cpu %s, %d threads a rank, float populations\n", "backend",
                    lbl::cpu::describe(kernels.cpu_isa(), kernels.cpu_isas()).c_str(), omp_get_max_threads());
        print_medium(scene, light);
        std::printf("  %-15s %lld to steady state + %lld uncollided (time stepping: the sweeps run on one rank)\n",
                    "steps", r.steps, light.uncollided_steps);
        print_residual(r, o.tolerance);
        std::printf(
            "  %-15s %.2f s volume, %.2f s lighting (%.2f s of it iterating, %.0f MLUPS over the ranks), "
            "%.2f s image\n",
            "time", load_seconds, light.seconds, iterating,
            iterating > 0 ? sites * double(r.steps + light.uncollided_steps) / iterating / 1e6 : 0.0, render_seconds);
        std::printf("  %-15s %.2f s\n", "total", total_seconds);
        std::printf(
            "  %-15s %s peak resident on the largest rank, %s estimated a rank before the run (%s for the run "
            "beside the %s held then)%s\n",
            "memory", format_bytes(largest[2]).c_str(), format_bytes(largest[3] + largest[4]).c_str(),
            format_bytes(largest[3]).c_str(), format_bytes(largest[4]).c_str(),
            address_space(largest[5] - largest[3], largest[3]).c_str());
        std::string files;
        for (const auto& f : written) files += (files.empty() ? "" : ", ") + f;
        if (!vdb.empty()) files += (files.empty() ? "" : ", ") + std::string("one .vdb a rank");
        std::printf("  %-15s %s\n", "files", files.empty() ? "none" : files.c_str());
    }
    return light.report.converged ? 0 : 3;
}

}  // namespace lbl::cloud
