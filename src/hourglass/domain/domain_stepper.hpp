#pragma once
// The silo driver's steps on every rank of an MPI job (dem::StepRunner): the driver runs on every
// rank alike on a full copy of the state (the host engine: re-insertion, the watchdog, outputs on
// rank 0, the recorded step of a snapshot with contacts), and each run of steps between its events
// is decomposed: every rank takes its slab's share of the host state (MpiHalo::take_share), steps
// it, and the gathered canonical state comes back to every rank's host engine. So checkpoints and
// snapshots are the single-engine format, written by rank 0, and restart on any rank count.
#include <cstdint>

#include <mpi.h>

#include "hourglass/dem/simulation.hpp"
#include "hourglass/domain/mpi_halo.hpp"

namespace hourglass::domain {

class DomainStepper final : public dem::StepRunner {
 public:
  DomainStepper(MPI_Comm comm, const dem::EngineSettings& settings, int threads);
  void run(dem::Engine& host, std::int64_t steps) override;
  // The largest stop flag of every rank (a signal may reach one rank only): all stop together.
  int agree_stop(int local) override;
  const MpiHalo& halo() const { return halo_; }

 private:
  MPI_Comm comm_;
  MpiHalo halo_;
  dem::Engine local_;
};

}  // namespace hourglass::domain
