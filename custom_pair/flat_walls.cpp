/* ----------------------------------------------------------------------
   shakerdeck: the flat-wall keywords shared by fix wall/hertz/viscoelastic and fix shaker/integrate
   (see flat_walls.h)
------------------------------------------------------------------------- */

#include "flat_walls.h"
#include "contact_coefficients.h"
#include "flat_walls_parse.h"

#include "domain.h"
#include "error.h"
#include "lammps.h"
#include "utils.h"

#include <cstring>
#include <string>

using namespace LAMMPS_NS;

namespace HertzViscoelastic {

/* ----------------------------------------------------------------------
   Y nu B gamma_s mu at arg[0..4]; `style` names the command in messages ("Fix wall/hertz/viscoelastic")
------------------------------------------------------------------------- */

void parse_flat_material(LAMMPS *lmp, const std::string &style, char **arg, FlatWalls &walls)
{
  const ContactCoefficients c = read_contact_coefficients(lmp, style, arg);
  walls.bdamp = c.bdamp;
  walls.gamma_s = c.gamma_s;
  walls.mu = c.mu;
  walls.y_reduced = c.y_reduced();
}

/* ----------------------------------------------------------------------
   one of xplane lo hi, yplane lo hi, zplane lo hi (3d only), ymin Y, limit_damping at arg[iarg]: the number of words it takes,
   0 if arg[iarg] is none of them; have_plane[axis] records which axes got planes
------------------------------------------------------------------------- */

int parse_flat_keyword(LAMMPS *lmp, const std::string &style, int narg, char **arg, int iarg, FlatWalls &walls,
                       int *have_plane)
{
  Error *error = lmp->error;
  const std::string command = utils::lowercase(style.substr(0, 1)) + style.substr(1);
  if (strcmp(arg[iarg], "xplane") == 0 || strcmp(arg[iarg], "yplane") == 0 || strcmp(arg[iarg], "zplane") == 0) {
    if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, command + " " + arg[iarg], error);
    const int axis = arg[iarg][0] - 'x';
    const char *name = arg[iarg];
    if (axis == 2 && lmp->domain->dimension != 3) error->all(FLERR, "{}: zplane requires a 3d simulation", style);
    if (have_plane[axis]) error->all(FLERR, "{}: {} given twice", style, name);
    have_plane[axis] = 1;
    const char *lo = arg[iarg + 1];
    const char *hi = arg[iarg + 2];
    const bool has_lo = strcmp(lo, "NULL") != 0;
    const bool has_hi = strcmp(hi, "NULL") != 0;
    if (!has_lo && !has_hi) error->all(FLERR, "{}: {} lo and hi are both NULL", style, name);
    const double vlo = has_lo ? utils::numeric(FLERR, lo, false, lmp) : 0.0;
    const double vhi = has_hi ? utils::numeric(FLERR, hi, false, lmp) : 0.0;
    if (has_lo && has_hi && vlo >= vhi)
      error->all(FLERR, "{}: {} lo must be below hi, got {} >= {}", style, name, vlo, vhi);
    if (has_lo) walls.planes[walls.nplanes++] = {axis, 1.0, vlo};
    if (has_hi) walls.planes[walls.nplanes++] = {axis, -1.0, vhi};
    return 3;
  }
  if (strcmp(arg[iarg], "ymin") == 0) {
    if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, command + " ymin", error);
    walls.ymin_flag = 1;
    walls.ymin = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
    return 2;
  }
  if (strcmp(arg[iarg], "limit_damping") == 0) {
    walls.limit_damping = 1;
    return 1;
  }
  return 0;
}

}    // namespace HertzViscoelastic
