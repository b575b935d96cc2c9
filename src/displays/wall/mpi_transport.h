// The wall's transport over MPI (rank 0 the server, ranks 1..N the tiles),
// through the plugin of mpi_plugin.h, loaded only when the process runs under
// mpirun (OMPI_COMM_WORLD_SIZE or PMIX_RANK set).
#pragma once

#include "displays/wall/protocol.h"

namespace compdisp::wall {

// Started by mpirun (OpenMPI sets OMPI_COMM_WORLD_SIZE).
bool under_mpirun();
// This process's rank under mpirun (-1 when not under mpirun).
int mpirun_rank();

// The process's MPI transport: MPI initialised on first use (the plugin
// loaded); at exit rank 0 tells every client to finish and MPI is finalised.
// Throws UserError when the plugin or MPI cannot be loaded.
Transport& mpi_transport();

// Under mpirun, a rank ≥ 1 of `compdisp wall` / `compdisp run` is a tile: it
// serves the server's sessions (no output directory, no report) and exits.
bool is_mpi_client_process(int argc, char** argv);
// After a fault (a dead or silent client) rank 0 ends with MPI_Abort instead of
// MPI_Finalize, which would wait for the lost rank; mpirun then stops the rest.
void abort_mpi_at_exit();
int mpi_client_main();

}  // namespace compdisp::wall
