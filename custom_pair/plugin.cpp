/* ----------------------------------------------------------------------
   shakerdeck: plugin registration of pair style gran/hertz/viscoelastic
   and fixes wall/hertz/viscoelastic, shaker/integrate
------------------------------------------------------------------------- */

#include "lammpsplugin.h"

#include "fix_shaker_integrate.h"
#include "fix_wall_hertz_viscoelastic.h"
#include "pair_gran_hertz_viscoelastic.h"

#ifndef LAMMPS_VERSION
#define LAMMPS_VERSION "22 Jul 2025"
#endif

using namespace LAMMPS_NS;

// read back by `shakerdeck plugin` from the file itself (no need to load it); the fix style comes after
// the fields that reader parses
extern "C" __attribute__((used)) const char shakerdeck_plugin_build_info[] =
    "shakerdeck-plugin:style=gran/hertz/viscoelastic;lammps=" LAMMPS_VERSION
    ";fix=wall/hertz/viscoelastic;fix=shaker/integrate;";

static Pair *gran_hertz_viscoelastic_creator(LAMMPS *lmp)
{
  return new PairGranHertzViscoelastic(lmp);
}

static Fix *wall_hertz_viscoelastic_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixWallHertzViscoelastic(lmp, argc, argv);
}

static Fix *shaker_integrate_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixShakerIntegrate(lmp, argc, argv);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  lammpsplugin_t plugin;
  auto register_plugin = (lammpsplugin_regfunc) regfunc;

  plugin.version = LAMMPS_VERSION;
  plugin.style = "pair";
  plugin.name = "gran/hertz/viscoelastic";
  plugin.info = "shakerdeck: viscoelastic Hertz + Haff-Werner shear (Saluena & Poschel 1999, eqs. 1-4)";
  plugin.author = "shakerdeck developers";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &gran_hertz_viscoelastic_creator;
  plugin.handle = handle;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "wall/hertz/viscoelastic";
  plugin.info = "shakerdeck: flat moving walls with the contact law of gran/hertz/viscoelastic";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &wall_hertz_viscoelastic_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "shaker/integrate";
  plugin.info = "shakerdeck: nve/sphere + gravity + enforce2d + flat walls + wiggled wall particles in one fix";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &shaker_integrate_creator;
  (*register_plugin)(&plugin, lmp);
}
