#pragma once
// Reader for 2D particle-tracking data (what an experiment on the quasi-2D silo produces), one
// frame at a time, into hourglass::Snapshot with dim = 2 and z = 0.
//
// File: CSV with a header line naming the columns frame, time, id, x, y and optionally vx, vy
// (both or neither), in any order; other columns are ignored (reported in warnings()). Lines
// starting with '#' and blank lines are skipped. Rows are grouped by frame, frames increasing,
// time increasing with frame and equal within a frame; an id appears at most once per frame.
//
// Velocities, when the file has none: finite differences along each trajectory. A detection of
// id n in frame f uses frames f-1 and f+1 (central), or only one of them (one-sided) when n is
// missing from the other; a track broken by missing frames is thereby split at the gap and never
// differenced across it. A detection alone in its segment (n absent from both f-1 and f+1) has no
// velocity: see IsolatedDetections. Every such case is counted and reported in warnings().
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hourglass/core/snapshot.hpp"

namespace hourglass {

enum class IsolatedDetections {
  drop,           // default: leave it out of the snapshot (a lone detection is usually spurious,
                  // and a made-up velocity would bias the velocity and kinetic-stress fields)
  keep_at_rest,   // keep it with velocity 0 (its mass counts in the density)
  fail,           // throw IoError naming the line
};

struct TrackingCsvOptions {
  std::string path;
  double particle_radius = 0.0;  // [m], > 0: the bead size the experimenter knows
  double particle_mass = 0.0;    // [kg], > 0
  double length_scale = 1.0;     // [m per file unit] of x, y (e.g. metres per pixel), > 0
  double time_scale = 1.0;       // [s per file unit] of time, > 0
  IsolatedDetections isolated = IsolatedDetections::drop;
};

class TrackingCsvReader {
 public:
  explicit TrackingCsvReader(const TrackingCsvOptions& options);  // opens and reads the header
  ~TrackingCsvReader();
  TrackingCsvReader(const TrackingCsvReader&) = delete;
  TrackingCsvReader& operator=(const TrackingCsvReader&) = delete;

  // The next frame; false at the end. Holds at most three frames in memory.
  bool next(Snapshot& out);

  // Human-readable notes on everything not taken as given: ignored columns, isolated detections
  // (per frame, with ids and lines) and one-sided differences. Grows as frames are read.
  const std::vector<std::string>& warnings() const;
  std::size_t isolated_count() const;    // detections without any neighbour in time so far
  std::size_t one_sided_count() const;   // detections whose velocity is a one-sided difference

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// All frames at once (tests and small data).
std::vector<Snapshot> read_tracking_csv(const TrackingCsvOptions& options, std::vector<std::string>* warnings = nullptr);

}  // namespace hourglass
