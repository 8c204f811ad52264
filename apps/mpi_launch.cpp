#include "mpi_launch.hpp"

#include <cstdlib>

#if HOURGLASS_HAVE_MPI
#include <mpi.h>
#endif

namespace hourglass::cli::mpi {

namespace {
bool g_active = false, g_released = false, g_go = false;
int g_rank = 0, g_ranks = 1;
#if HOURGLASS_HAVE_MPI
void finalize() {
  int done = 0;
  MPI_Finalized(&done);
  if (!done) MPI_Finalize();
}
#endif
}  // namespace

void init_if_launched(int* argc, char*** argv) {
#if HOURGLASS_HAVE_MPI
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK");
  if (!launched) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_ranks);
  g_active = true;
  std::atexit(finalize);
#else
  (void)argc;
  (void)argv;
#endif
}

bool active() { return g_active; }
int rank() { return g_rank; }
int ranks() { return g_ranks; }

bool release(bool go) {
  if (!g_active || g_released) return g_go;
#if HOURGLASS_HAVE_MPI
  int v = go ? 1 : 0;
  MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
  g_go = v != 0;
#endif
  g_released = true;
  return g_go;
}

}  // namespace hourglass::cli::mpi
