// lbl-mpi-scaling: time stepping of a lattice split over MPI ranks
// (lbl/mpi/distributed_lattice.hpp), for the strong and weak scaling of
// docs/scaling.md. Each rank computes its own part of the medium (a ball of
// density 1 filling most of the lattice), so no rank holds the whole lattice.
// Rank 0 prints one line: the decomposition, the time per step (the slowest
// rank's), the share of it spent exchanging halos, the halo bytes per step and
// the memory per rank.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <mpi.h>
#include <omp.h>

#include <lbl/collision/physical.hpp>
#include <lbl/descriptor/d3q19.hpp>
#include <lbl/descriptor/d3q27.hpp>
#include <lbl/mpi/distributed_lattice.hpp>
#include <lbl/phase/henyey_greenstein.hpp>

#include "../examples/tool.hpp"

namespace {

struct Options {
    long long size = 128;
    int steps = 20;
    bool weak = false;
    std::string lattice = "d3q19";
    int threads = 0;
};

double max_over_ranks(double v) {
    double out = 0.0;
    MPI_Allreduce(&v, &out, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return out;
}

template <lbl::Descriptor D>
void run(const Options& o, int ranks, int rank) {
    using Lat = lbl::Lattice<D, lbl::layout::SoA, float, lbl::streaming::two_buffer>;
    const lbl::Extents e{o.size, o.size, o.weak ? o.size * ranks : o.size};
    std::optional<lbl::mpi::DistributedLattice<Lat>> split;
    std::optional<lbl::DensityField<float>> field;
    lbl::mpi::agree(MPI_COMM_WORLD, [&] {
        split.emplace(MPI_COMM_WORLD, e, lbl::Boundaries::open());
        const lbl::Block& b = split->block();
        const lbl::Extents l = b.local();
        std::vector<float> density(l.sites());
        const double c[3] = {0.5 * double(e.nx - 1), 0.5 * double(e.ny - 1), 0.5 * double(e.nz - 1)};
        const double radius = 0.45 * double(std::min({e.nx, e.ny, e.nz}));
        for (long long z = 0; z < l.nz; ++z)
            for (long long y = 0; y < l.ny; ++y)
                for (long long x = 0; x < l.nx; ++x) {
                    // The ball stretched along z with the lattice (weak scaling).
                    const double dx = double(x + b.origin(0)) - c[0], dy = double(y + b.origin(1)) - c[1],
                                 dz = (double(z + b.origin(2)) - c[2]) * double(e.nx) / double(e.nz);
                    density[l.site(x, y, z)] = dx * dx + dy * dy + dz * dz <= radius * radius ? 1.0f : 0.0f;
                }
        field.emplace(l, std::move(density));
        for (int i = 0; i < D::q; ++i)
            split->set_inflow(i, D::c[i][0] == 0 && D::c[i][1] == 0 && D::c[i][2] == -1 ? 1.0 : 0.05);
    });
    const lbl::collision::Physical<lbl::phase::HenyeyGreenstein, D> collision({0.9, 0.01, 1.0},
                                                                              lbl::phase::HenyeyGreenstein(0.6));
    const lbl::SparseDensity<float> sparse(*field);
    for (int t = 0; t < 2; ++t) split->step(collision, sparse);  // first touch, caches
    const double communication_before = split->communication_seconds();
    MPI_Barrier(MPI_COMM_WORLD);
    const auto start = std::chrono::steady_clock::now();
    for (int t = 0; t < o.steps; ++t) split->step(collision, sparse);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double communication = split->communication_seconds() - communication_before;

    const double slowest = max_over_ranks(seconds), most_communication = max_over_ranks(communication);
    std::array<double, 2> sums{communication, split->halo_bytes_per_step()};  // over the ranks
    split->sum_over_ranks(sums);
    const double mean_communication = sums[0] / ranks, halo = sums[1];
    const lbl::Block& b = split->block();
    const double memory = max_over_ranks(Lat::bytes(b.local()) + double(b.local().sites()) * sizeof(float));
    if (rank != 0) return;
    const auto& d = b.dims;
    std::printf(
        "ranks=%d threads=%d lattice=%s %lldx%lldx%lld dims=%dx%dx%d block=%lldx%lldx%lld steps=%d "
        "seconds_per_step=%.4f mlups=%.1f communication_share=%.3f communication_share_max=%.3f "
        "halo_bytes_per_step=%.0f memory_per_rank_gb=%.3f\n",
        ranks, omp_get_max_threads(), o.lattice.c_str(), e.nx, e.ny, e.nz, d[0], d[1], d[2], b.owned(0), b.owned(1),
        b.owned(2), o.steps, slowest / o.steps, double(e.sites()) * o.steps / slowest * 1e-6,
        mean_communication / slowest, most_communication / slowest, halo, memory * 1e-9);
}

}  // namespace

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    int ranks = 1, rank = 0;
    MPI_Comm_size(MPI_COMM_WORLD, &ranks);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    CLI::App app{"lbl-mpi-scaling: time stepping of a lattice split over MPI ranks"};
    Options o;
    app.add_option("--size", o.size, "Lattice sites along x and y (and z, unless --weak)")
        ->check(CLI::Range(8LL, 4096LL))
        ->capture_default_str();
    app.add_option("--steps", o.steps, "Steps timed (after 2 untimed)")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    app.add_flag("--weak", o.weak, "Weak scaling: z is --size times the rank count");
    app.add_option("--lattice", o.lattice, "d3q19 or d3q27")
        ->check(CLI::IsMember({"d3q19", "d3q27"}))
        ->capture_default_str();
    app.add_option("--threads", o.threads, "OpenMP threads per rank (0: OpenMP's default)")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    int status = 0;
    lbl::tool::read_integers_as_decimal(app);
    try {
        app.parse(argc, argv);
        if (o.threads > 0) omp_set_num_threads(o.threads);
        if (o.lattice == "d3q19") run<lbl::D3Q19>(o, ranks, rank);
        else run<lbl::D3Q27>(o, ranks, rank);
    } catch (const CLI::ParseError& e) {
        const int code = rank == 0 ? app.exit(e) : e.get_exit_code();
        status = code == 0 ? 0 : 2;
    } catch (const std::exception& e) {
        if (rank == 0) std::fprintf(stderr, "lbl-mpi-scaling: error: %s\n", e.what());
        status = 2;
    }
    MPI_Finalize();
    return status;
}
