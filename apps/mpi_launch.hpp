#pragma once
// `hourglass` started by mpirun (with the MPI build, HOURGLASS_MPI): MPI is initialised in main()
// only then, and `hourglass run` decomposes the silo over the ranks (domain/). Rank 0 alone
// writes files and prints; the others are silent.
namespace hourglass::cli::mpi {

// Initialises MPI when the environment says mpirun started this process (OpenMPI, PMIx or
// Hydra variables); finalised at exit.
void init_if_launched(int* argc, char*** argv);
bool active();
int rank();
int ranks();
inline bool silent() { return active() && rank() != 0; }
// Rank 0 tells the others whether the run goes ahead (its checks of the input and of the output
// directory passed); the others wait for the word. Once per process; later calls do nothing.
bool release(bool go);

}  // namespace hourglass::cli::mpi
