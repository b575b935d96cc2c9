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

// The process's part under mpirun, called first thing by main: -1 to go on
// with the command line (not under mpirun, another command, or rank 0 — whose
// transport is then started, so that its exit always releases the clients),
// else the exit code of a tile rank (≥ 1), which serves the server's sessions
// (no output directory, no report) until rank 0 says finish.
int mpi_entry(int argc, char** argv);
// After a fault (a dead or silent client) rank 0 does not call MPI_Finalize,
// which would wait for the lost rank: at exit it tells the live clients to
// leave at once and leaves itself (exit code 2).
void abort_mpi_at_exit();

}  // namespace compdisp::wall
