// Fuzz target: the 2D tracking CSV reader (io/tracking_csv). The input is the CSV; its length
// picks the isolated-detection policy and the length and time scales (from ordinary to extreme),
// so all of them are exercised. Every frame is read.
// Expected: frames of finite numbers or an IoError; anything else is a finding.
#include "fuzz_util.hpp"
#include "hourglass/core/error.hpp"
#include "hourglass/io/tracking_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hourglass::TrackingCsvOptions options;
  options.path = fuzz::write_input("tracks.csv", fuzz::as_text(data, size));
  options.particle_radius = 1e-3;
  options.particle_mass = 1e-5;
  const double scales[3][2] = {{1e-4, 1e-3}, {1.0, 1.0}, {1e200, 1e-200}};  // [m per unit], [s per unit]
  options.length_scale = scales[(size / 3) % 3][0];
  options.time_scale = scales[(size / 3) % 3][1];
  const hourglass::IsolatedDetections policies[3] = {hourglass::IsolatedDetections::drop,
                                                     hourglass::IsolatedDetections::keep_at_rest,
                                                     hourglass::IsolatedDetections::fail};
  options.isolated = policies[size % 3];
  try {
    hourglass::TrackingCsvReader reader(options);
    hourglass::Snapshot s;
    while (reader.next(s)) fuzz::require_finite(s);
    (void)reader.warnings();
  } catch (const hourglass::Error& e) {
    fuzz::rejected(e);
  }
  return 0;
}
