#pragma once
// The device engine: the DEM steps on a GPU (CUDA), or the same kernels run one index at a time on
// the host ("host emulation", what the tests check without a GPU). It takes a CPU engine's state
// (dem::EngineState, walls) and gives one back, so the silo driver keeps its CPU engine as the
// host copy for outputs and re-insertion and hands the steps between them to the device
// (device_stepper.hpp). The CPU engine, on any number of threads, is its bit-for-bit reference.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hourglass/dem/engine.hpp"

namespace hourglass::gpu {

enum class Backend { host_emulation, cuda };

// Whether this build has the CUDA backend, and the devices it sees (0 without CUDA).
bool cuda_built();
int cuda_device_count();
std::string cuda_device_name();  // of device 0; empty without one
// Throws a ConfigError saying why, unless this build has CUDA and the machine a CUDA device.
void require_cuda_device();

// What a backend implements (engine_core.hpp over an execution policy).
class DeviceCoreBase {
 public:
  virtual ~DeviceCoreBase() = default;
  virtual void load(const dem::EngineState& state, const std::vector<dem::Wall>& walls) = 0;
  virtual dem::EngineState state() const = 0;
  virtual void run(std::int64_t n) = 0;
  virtual std::int64_t step_count() const = 0;
  virtual std::int64_t rebuild_count() const = 0;
  virtual double time() const = 0;
  virtual std::uint32_t size() const = 0;
};

class DeviceEngine {
 public:
  // Throws with the reason when the backend is cuda and this build or machine has none.
  DeviceEngine(const dem::EngineSettings& settings, Backend backend);

  Backend backend() const { return backend_; }
  void load(const dem::EngineState& state, const std::vector<dem::Wall>& walls) { core_->load(state, walls); }
  dem::EngineState state() const { return core_->state(); }
  void run(std::int64_t n) { core_->run(n); }
  std::int64_t step_count() const { return core_->step_count(); }
  std::int64_t rebuild_count() const { return core_->rebuild_count(); }
  double time() const { return core_->time(); }
  std::uint32_t size() const { return core_->size(); }

 private:
  Backend backend_;
  std::unique_ptr<DeviceCoreBase> core_;
};

}  // namespace hourglass::gpu
