#include "tools/runs/ranks.h"
#include "cpu/error.h"
#include <cstdlib>
#ifdef SLICECAST_MPI
#include <mpi.h>
#endif

namespace sc {

namespace {
// The launcher's world size as it tells its processes (OpenMPI; PMI for MPICH-style launchers).
int launched_size() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
        if (const char* v = std::getenv(name)) return std::atoi(v);
    return 0;
}
}  // namespace

Ranks start_ranks() {
    Ranks r;
    const int launched = launched_size();
    if (launched <= 0) return r;
#ifdef SLICECAST_MPI
    MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &r.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &r.size);
    r.mpi = true;
#else
    if (launched > 1) throw UserError("mpirun: this slicecast was built without MPI (install libopenmpi-dev and build again)");
#endif
    return r;
}

int max_over_ranks(const Ranks& r, int value) {
#ifdef SLICECAST_MPI
    if (r.mpi) {
        int out = value;
        MPI_Allreduce(&value, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
        return out;
    }
#endif
    (void)r;
    return value;
}

long long sum_over_ranks(const Ranks& r, long long value) {
#ifdef SLICECAST_MPI
    if (r.mpi) {
        long long out = value;
        MPI_Allreduce(&value, &out, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
        return out;
    }
#endif
    (void)r;
    return value;
}

void wait_for_ranks(const Ranks& r) {
#ifdef SLICECAST_MPI
    if (r.mpi) MPI_Barrier(MPI_COMM_WORLD);
#endif
    (void)r;
}

void stop_ranks(Ranks& r) {
#ifdef SLICECAST_MPI
    if (r.mpi) MPI_Finalize();
#endif
    r.mpi = false;
}

}  // namespace sc
