#include "hourglass/domain/domain_stepper.hpp"

#include "hourglass/domain/gathered_state.hpp"

namespace hourglass::domain {

DomainStepper::DomainStepper(MPI_Comm comm, const dem::EngineSettings& settings, int threads)
    : comm_(comm), halo_(comm, settings.skin), local_(settings) {
  local_.set_halo(&halo_);
  local_.set_threads(threads);
}

void DomainStepper::run(dem::Engine& host, std::int64_t steps) {
  // The host may have changed walls (the outlet opened) or settings since the last run.
  local_.settings = host.settings;
  local_.walls = host.walls;
  local_.meshes = host.meshes;
  local_.import_state(halo_.take_share(host.export_state()));
  local_.run(steps);
  host.import_state(broadcast_state(gather_state(local_, comm_, 0), comm_, 0));
}

int DomainStepper::agree_stop(int local) {
  int all = 0;
  MPI_Allreduce(&local, &all, 1, MPI_INT, MPI_MAX, comm_);
  return all;
}

}  // namespace hourglass::domain
