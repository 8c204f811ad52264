#pragma once
// A run directory's snapshots as VTK XML time series (io/vtk_file.hpp), for ParaView's default
// readers:
//   DIR/particles.pvd  -> DIR/vtk/particles_<step, 12 digits>.vtp   one vertex per particle
//   DIR/contacts.pvd   -> DIR/vtk/contacts_<step, 12 digits>.vtp    one line per contact
// The collections list the snapshots of DIR/snapshots/ whose VTK files exist, at the snapshot
// times, so a resumed run or a partial export gives a consistent series. Format: docs/file_formats.md.
#include <string>

#include "hourglass/core/snapshot.hpp"
#include "hourglass/io/vtk_file.hpp"

namespace hourglass {

// Particle centres with one vertex cell each; point data velocity, angular_velocity (when the
// snapshot has it), radius, mass, id.
VtkPolyData particles_vtk(const Snapshot& snap);

// Contacts as lines: a pair from centre j to centre i, a wall contact from the centre to its
// contact point. Points: every particle centre, then the wall contact points. Cell data (pairs
// first, then wall contacts): force (on i, or on the particle from the wall) [N], normal_force
// (force . n, n the unit vector from j, or from the wall point, to i; positive pushing apart) [N],
// kind (0 pair, 1 wall), id_i, id_j (-1 for walls), wall (-1 for pairs). Throws IoError when a
// contact names a particle the snapshot lacks.
VtkPolyData contacts_vtk(const Snapshot& snap);

// Writes DIR/vtk/particles_<step>.vtp, and DIR/vtk/contacts_<step>.vtp when the snapshot has
// contacts.
void write_vtk_snapshot(const std::string& dir, const Snapshot& snap);

// (Re)writes DIR/particles.pvd and DIR/contacts.pvd (each only when it has an entry).
void write_vtk_collections(const std::string& dir);

// Removes the VTK files of an earlier run in DIR (the collections, walls.vtp, vtk/*_<step>.vtp).
void remove_vtk_outputs(const std::string& dir);

}  // namespace hourglass
