#pragma once
// Which run a checkpoint belongs to: the random id of its run directory, the run's effective
// config, the keys changed on resume and the wall time spent so far. `hourglass run --resume`
// continues a checkpoint only in its own directory and with its own config (or named changes of
// the keys that may change within a run); docs/config_run.md, "Run identity".
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace hourglass::dem {

using EffectiveConfig = std::map<std::string, std::string>;

struct ConfigChange {
  std::int64_t step = 0;  // step at which the run continued with the new value
  std::string key, before, after;
};

struct RunIdentity {
  std::string run_id;             // 32 hex digits, made when the run directory is created
  std::string directory;          // absolute path of the run directory when last written (for messages)
  EffectiveConfig config;         // the run's effective config now
  std::vector<ConfigChange> changes;
  double wall_time = 0.0;         // wall seconds of the run's invocations up to the checkpoint
  bool legacy = false;            // from a checkpoint without a run id (older, or not of a run directory)
};

// 128 random bits as 32 hex digits (the OS's entropy source).
std::string new_run_id();
bool is_run_id(const std::string& s);

// "key = value" lines, sorted by key; and back.
std::string config_to_text(const EffectiveConfig& config);
EffectiveConfig config_from_text(const std::string& text);
// FNV-1a 64 of config_to_text, as 16 hex digits.
std::string config_hash(const EffectiveConfig& config);

// The keys whose value may change when a run continues (--allow-changed): the end of the run,
// output intervals and the watchdog; nothing that changes the physics of the steps.
bool may_change_within_run(const std::string& key);
std::vector<std::string> keys_that_may_change();

// Compares the checkpoint's config with the one now in effect. Every differing key must be named
// in `allowed` and be one that may change; otherwise throws ConfigError listing the differing keys
// with both values. Returns the accepted changes, stamped with `step`.
std::vector<ConfigChange> check_resume_config(const EffectiveConfig& checkpoint, const EffectiveConfig& now,
                                              const std::vector<std::string>& allowed, std::int64_t step,
                                              const std::string& checkpoint_path);

// Lines "step<TAB>key<TAB>before<TAB>after" (values never hold tabs or newlines); and back.
std::string changes_to_text(const std::vector<ConfigChange>& changes);
std::vector<ConfigChange> changes_from_text(const std::string& text);

}  // namespace hourglass::dem
