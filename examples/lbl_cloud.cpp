// lbl-cloud: lights a cloud end to end. A generated cloud (or a .vdb / .vol
// volume) on a lattice, the sun and sky as inflow, the lattice iterated to
// steady state, then a picture of it and, on request, the light field as an
// OpenVDB file. Every setting is a flag; a scene file (TOML) holds the same
// settings under the same names, and flags given on the command line win.
// This file parses the flags (cloud_options.cpp); cloud_run.cpp does the work,
// cloud_mpi.cpp where mpirun started it on several ranks.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#if LBL_WITH_MPI
#include <mpi.h>

#include <fcntl.h>
#include <unistd.h>
#endif

#include "cloud_options.hpp"
#include "tool.hpp"

namespace {

int lbl_cloud(int argc, char** argv, [[maybe_unused]] bool over_ranks) {
    CLI::App app{"lbl-cloud: lights a cloud with the lattice and renders it"};
    lbl::cloud::Options o;
    lbl::cloud::add_options(app, o);
    app.footer(lbl::cloud::build_description());
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
#if LBL_WITH_MPI
    if (over_ranks) return lbl::tool::run("lbl-cloud", [&] { return lbl::cloud::run_over_ranks(o); });
#endif
    return lbl::tool::run("lbl-cloud", [&] { return lbl::cloud::run(o); });
}

/// A whole number from the environment, if it holds one.
std::optional<long> environment_number(const char* name) {
    const char* value = std::getenv(name);
    if (!value || !*value) return std::nullopt;
    char* end = nullptr;
    const long n = std::strtol(value, &end, 10);
    if (*end != '\0') return std::nullopt;
    return n;
}

/// The ranks and this process's rank, where a launcher (mpirun, Open MPI's or MPICH's) started it.
struct Launch {
    std::optional<long> ranks, rank;
    [[nodiscard]] bool by_launcher() const { return ranks || rank; }
    [[nodiscard]] bool several() const { return (ranks && *ranks > 1) || (rank && *rank > 0); }
};
Launch launch() {
    Launch l;
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
        if (!l.ranks) l.ranks = environment_number(name);
    for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
        if (!l.rank) l.rank = environment_number(name);
    return l;
}

#if LBL_WITH_MPI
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
    const Launch started = launch();
#if LBL_WITH_MPI
    if (started.by_launcher()) {
        MPI_Init(&argc, &argv);
        int rank = 0, ranks = 1;
        MPI_Comm_rank(MPI_COMM_WORLD, &rank);
        MPI_Comm_size(MPI_COMM_WORLD, &ranks);
        if (rank != 0 && ranks > 1) quiet();
        const int status = lbl_cloud(argc, argv, ranks > 1);
        MPI_Finalize();
        return status;
    }
#else
    // Each rank would light the whole cloud alone and write the same files: refused, rank 0 saying why.
    if (started.several()) {
        if (started.rank.value_or(0) == 0)
            std::fprintf(stderr,
                         "lbl-cloud: error: started by mpirun as one of %s ranks, but this lbl-cloud was built "
                         "without MPI (no MPI was found when it was configured). To run over ranks, install Open "
                         "MPI (scripts/install-deps --tests installs libopenmpi-dev and openmpi-bin), configure "
                         "and build again; or run lbl-cloud without mpirun\n",
                         started.ranks ? std::to_string(*started.ranks).c_str() : "several");
        return 2;
    }
#endif
    return lbl_cloud(argc, argv, false);
}
