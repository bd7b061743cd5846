/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: parsing of the flat-wall keywords (flat_walls.cpp), shared by the fixes that have walls
------------------------------------------------------------------------- */

#ifndef SHAKERDECK_FLAT_WALLS_PARSE_H
#define SHAKERDECK_FLAT_WALLS_PARSE_H

#include "flat_walls.h"

#include <string>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace HertzViscoelastic {

void parse_flat_material(LAMMPS_NS::LAMMPS *lmp, const std::string &style, char **arg, FlatWalls &walls);
int parse_flat_keyword(LAMMPS_NS::LAMMPS *lmp, const std::string &style, int narg, char **arg, int iarg,
                       FlatWalls &walls, int *have_plane);

}    // namespace HertzViscoelastic

#endif
