#pragma once
// How `hourglass sweep` starts one run on several MPI ranks: a launcher template such as
// "mpirun -np {ranks}" whose words go before the hourglass executable.
#include <string>
#include <vector>

namespace hourglass::cli {

// Splits the template at spaces (no shell quoting) and replaces {ranks} and {threads}; any other
// {...} is an error. An empty template gives no words: the run is started directly.
std::vector<std::string> expand_launcher(const std::string& tmpl, int ranks, int threads);

// The local default: nothing for one rank, else "mpirun -np {ranks}", with "--bind-to none" when a
// rank has several threads (Open MPI binds a rank to one core when np <= 2) and "--oversubscribe"
// when ranks x threads exceeds the cores (Open MPI refuses more ranks than slots).
std::string default_local_launcher(int ranks, int threads, int cores);

}  // namespace hourglass::cli
