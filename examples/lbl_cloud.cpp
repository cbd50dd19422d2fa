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

#include <climits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <lbl/mpi/distributed_lattice.hpp>
#endif

#include "cloud_options.hpp"
#include "tool.hpp"

namespace {

#if LBL_WITH_MPI
/// Where a rank reports a failure of its own: its stderr, kept when quiet() silences it.
int own_stderr = STDERR_FILENO;

/// Sends this process's stdout and stderr nowhere: ranks other than 0 say what rank 0 says.
void quiet() {
    std::fflush(stdout);
    std::fflush(stderr);
    const int null = open("/dev/null", O_WRONLY);
    if (null < 0) return;
    own_stderr = dup(STDERR_FILENO);
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
    close(null);
}

/// Runs a rank's part with tool::run's statuses. A failure every rank shares (mpi::agree's) ends
/// each as one rank alone would; a failure of this rank's alone would leave the others waiting in
/// their next collective call, so this rank reports it, whichever rank it is, and ends them all.
template <class Body>
int run_on_rank(Body&& body) {
    std::optional<lbl::tool::Failure> alone;
    const int status = lbl::tool::run("lbl-cloud", [&] {
        try {
            return body();
        } catch (const lbl::mpi::AgreedInvalidArgument&) {
            throw;
        } catch (const lbl::mpi::AgreedFailure&) {
            throw;
        } catch (const lbl::mpi::AgreedOutOfMemory&) {
            throw;
        } catch (const std::exception&) {
            alone = lbl::tool::failure_of(std::current_exception());
            return alone->status;
        }
    });
    if (!alone) return status;
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    dprintf(own_stderr, "lbl-cloud: error: rank %d: %s (every rank is ended)\n", rank, alone->message.c_str());
    MPI_Abort(MPI_COMM_WORLD, status);
    return status;
}

/// Rank `root`'s `text` on every rank.
std::string broadcast(MPI_Comm comm, std::string text, int root = 0) {
    unsigned long long size = text.size();
    lbl::mpi::require_success(MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, root, comm), "MPI_Bcast");
    text.resize(std::size_t(size));
    for (std::size_t at = 0; at < text.size(); at += INT_MAX / 2) {
        const int count = int(std::min<std::size_t>(INT_MAX / 2, text.size() - at));
        lbl::mpi::require_success(MPI_Bcast(text.data() + at, count, MPI_CHAR, root, comm), "MPI_Bcast");
    }
    return text;
}

/// The first of `mine` that differs from `theirs` (lines, or arguments), with what each holds there.
std::string first_difference(const std::vector<std::string>& mine, const std::vector<std::string>& theirs,
                             const std::string& what) {
    std::size_t k = 0;
    while (k < mine.size() && k < theirs.size() && mine[k] == theirs[k]) ++k;
    auto item = [&](const std::vector<std::string>& v) { return k < v.size() ? "'" + v[k] + "'" : "nothing"; };
    return "its " + what + " " + std::to_string(k + 1) + " is " + item(mine) + " where rank 0's is " + item(theirs);
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

/// Over ranks every rank lights one scene: each rank parses its flags, and they must be rank 0's
/// (mpirun's MPMD form, `a : b`, can start ranks with others), as must the settings read from them
/// (a scene file may differ between machines). Otherwise every rank ends, with status 2, before any
/// work, rank 0 naming the rank and the first difference. Returns parse()'s status, the same on every rank.
std::optional<int> parse_over_ranks(CLI::App& app, int argc, char** argv) {
    MPI_Comm world = MPI_COMM_WORLD;
    int rank = 0;
    MPI_Comm_rank(world, &rank);
    const std::vector<std::string> args(argv + 1, argv + argc);
    std::string joined;
    for (const std::string& a : args) joined += a + '\0';
    const std::string first = broadcast(world, joined);
    lbl::mpi::agree(world, [&] {
        if (joined == first) return;
        std::vector<std::string> theirs;
        for (std::size_t at = 0; at < first.size();) {
            const std::size_t end = first.find('\0', at);
            theirs.push_back(first.substr(at, end - at));
            at = end + 1;
        }
        throw std::invalid_argument("started with other flags than rank 0 (" +
                                    first_difference(args, theirs, "argument") +
                                    "); every rank lights one scene: start every rank with the same flags");
    });
    // The same flags: a rank parses them otherwise only where what it reads (a scene file) differs.
    std::ostringstream err;
    const std::optional<int> status = lbl::tool::parse(app, argc, argv, rank == 0 ? std::cerr : err);
    const int failed = status && *status != 0 ? rank : INT_MAX;
    int first_failed = INT_MAX;
    lbl::mpi::require_success(MPI_Allreduce(&failed, &first_failed, 1, MPI_INT, MPI_MIN, world), "MPI_Allreduce");
    if (first_failed != INT_MAX) {
        const std::string message = broadcast(world, err.str(), first_failed);
        if (rank == 0 && first_failed != 0)
            std::fprintf(stderr, "lbl-cloud: error: rank %d: %s", first_failed, message.c_str());
        return 2;
    }
    int help = status ? 1 : 0;
    lbl::mpi::require_success(MPI_Allreduce(MPI_IN_PLACE, &help, 1, MPI_INT, MPI_MAX, world), "MPI_Allreduce");
    if (help) return 0;
    const std::string settings = app.config_to_str(true, false);
    const std::string rank0 = broadcast(world, settings);
    lbl::mpi::agree(world, [&] {
        if (settings != rank0)
            throw std::invalid_argument("reads other settings than rank 0 from the same flags (" +
                                        first_difference(lines_of(settings), lines_of(rank0), "setting") +
                                        "); is its scene file another?");
    });
    return std::nullopt;
}
#endif

int lbl_cloud(int argc, char** argv, [[maybe_unused]] bool over_ranks) {
    CLI::App app{"lbl-cloud: lights a cloud with the lattice and renders it"};
    lbl::cloud::Options o;
    lbl::cloud::add_options(app, o);
    app.footer(lbl::cloud::build_description());
#if LBL_WITH_MPI
    if (over_ranks) {
        std::optional<int> status;
        if (const int failed = lbl::tool::run("lbl-cloud", [&] {
                status = parse_over_ranks(app, argc, argv);
                return 0;
            }))
            return failed;
        if (status) return *status;
        return run_on_rank([&] { return lbl::cloud::run_over_ranks(o); });
    }
#endif
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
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
