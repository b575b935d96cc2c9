// OpenMPI for the wall's transport: tag 0, MPI_BYTE messages on MPI_COMM_WORLD.
#include "displays/wall/mpi_plugin.h"

// The C API only (OpenMPI's C++ bindings do not build warning-free).
#define OMPI_SKIP_MPICXX 1
#include <mpi.h>

namespace {

int init(int* rank, int* size) {
    int done = 0;
    MPI_Initialized(&done);
    if (!done) {
        int provided = 0;
        if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) return 1;
    }
    // Errors come back as codes (a dead peer is the caller's fault report, not an abort).
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, size);
    return 0;
}

int isend(int to, const void* data, std::size_t size, void** request) {
    auto* r = new MPI_Request;
    const int rc = MPI_Isend(data, int(size), MPI_BYTE, to, 0, MPI_COMM_WORLD, r);
    if (rc != MPI_SUCCESS) {
        delete r;
        return rc;
    }
    *request = r;
    return 0;
}

int test(void* request, int* done) {
    auto* r = static_cast<MPI_Request*>(request);
    const int rc = MPI_Test(r, done, MPI_STATUS_IGNORE);
    if (*done || rc != MPI_SUCCESS) delete r;
    return rc;
}

void cancel(void* request) {
    auto* r = static_cast<MPI_Request*>(request);
    MPI_Cancel(r);
    MPI_Request_free(r);
    delete r;
}

int iprobe(int* from, std::size_t* size, int* found) {
    MPI_Status st;
    const int rc = MPI_Iprobe(MPI_ANY_SOURCE, 0, MPI_COMM_WORLD, found, &st);
    if (rc == MPI_SUCCESS && *found) {
        int count = 0;
        MPI_Get_count(&st, MPI_BYTE, &count);
        *from = st.MPI_SOURCE;
        *size = std::size_t(count);
    }
    return rc;
}

int recv(int from, void* data, std::size_t size) {
    return MPI_Recv(data, int(size), MPI_BYTE, from, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
}

void finalize() {
    int done = 0;
    MPI_Finalized(&done);
    if (!done) MPI_Finalize();
}

void abort_all(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

const CompdispWallMpiApi kApi{kCompdispWallMpiAbi, init, isend, test, cancel, iprobe, recv, finalize, abort_all};

}  // namespace

extern "C" __attribute__((visibility("default"))) const CompdispWallMpiApi* compdisp_wall_mpi_api() { return &kApi; }
