#pragma once
// What build this is, for provenance (run_info.json, --version): the CMake project version and
// the git commit of the source tree when it was configured ("unknown" outside git).
namespace hourglass::build_info {

const char* version();
const char* git_commit();

}  // namespace hourglass::build_info
