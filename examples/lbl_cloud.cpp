// lbl-cloud: lights a cloud end to end. A generated cloud (or a .vdb / .vol
// volume) on a lattice, the sun and sky as inflow, the lattice iterated to
// steady state, then a picture of it and, on request, the light field as an
// OpenVDB file. Every setting is a flag; a scene file (TOML) holds the same
// settings under the same names, and flags given on the command line win.
// This file parses the flags (cloud_options.cpp); cloud_run.cpp does the work,
// cloud_mpi.cpp where mpirun started it on several ranks.
#include <CLI/CLI.hpp>

#if LBL_WITH_MPI
#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <unistd.h>
#endif

#include "cloud_options.hpp"
#include "tool.hpp"

namespace {

int lbl_cloud(int argc, char** argv, bool over_ranks) {
    CLI::App app{"lbl-cloud: lights a cloud with the lattice and renders it"};
    lbl::cloud::Options o;
    lbl::cloud::add_options(app, o);
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-cloud", [&] { return over_ranks ? lbl::cloud::run_over_ranks(o) : lbl::cloud::run(o); });
}

#if LBL_WITH_MPI
/// Whether a launcher (mpirun, Open MPI's or MPICH's) started this process as one of its ranks.
bool started_by_mpirun() {
    return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

/// Sends this process's stdout and stderr nowhere: ranks other than 0 say what rank 0 says.
void quiet() {
    std::fflush(stdout);
    std::fflush(stderr);
    const int null = open("/dev/null", O_WRONLY);
    if (null < 0) return;
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    close(null);
}
#endif

}  // namespace

int main(int argc, char** argv) {
#if LBL_WITH_MPI
    if (started_by_mpirun()) {
        MPI_Init(&argc, &argv);
        int rank = 0, ranks = 1;
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &ranks);
        if (rank != 0 && ranks > 1) quiet();
        const int status = lbl_cloud(argc, argv, ranks > 1);
        MPI_Finalize();
        return status;
    }
#endif
    return lbl_cloud(argc, argv, false);
}
