// The MPI transport's plugin (compdisp_wall_mpi.so): OpenMPI behind a C ABI,
// dlopen'ed on first use (mpi_transport.cpp) so that the compdisp binary does
// not load libmpi for every other command.
#pragma once

#include <cstddef>

extern "C" {

constexpr int kCompdispWallMpiAbi = 1;

struct CompdispWallMpiApi {
    int abi;
    int (*init)(int* rank, int* size);                                      // 0 on success
    int (*isend)(int to, const void* data, std::size_t size, void** request);
    int (*test)(void* request, int* done);                                  // frees the request when done
    void (*cancel)(void* request);
    int (*iprobe)(int* from, std::size_t* size, int* found);
    int (*recv)(int from, void* data, std::size_t size);
    void (*finalize)();
    void (*abort)(int code);
};

const CompdispWallMpiApi* compdisp_wall_mpi_api();
}
