// The MPI tests' main: MPI around Catch's session (run under mpirun, every rank runs every test).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <mpi.h>

int main(int argc, char** argv) {
    MPI_Init(&argc, &argv);
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    Catch::Session session;
    // Only rank 0 reports passes; every rank reports its failures.
    if (const int status = session.applyCommandLine(argc, argv); status != 0) {
        MPI_Finalize();
        return status;
    }
    const int failed = session.run();
    int any = 0;
    MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    MPI_Finalize();
    return any != 0 ? 1 : 0;
}
