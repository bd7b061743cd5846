/* ----------------------------------------------------------------------
   shakerdeck: fix wall/hertz/viscoelastic (see the header)

   fix ID group wall/hertz/viscoelastic Y nu B gamma_s mu keyword value ...

     Y nu B gamma_s mu   as in pair_coeff of gran/hertz/viscoelastic (dyn/cm^2, -, s, 1/s, -)
     xplane lo hi        side walls at x = lo and x = hi (either may be NULL); grains live between them
     yplane lo hi        floor / lid at y = lo / y = hi (either may be NULL)
     zplane lo hi        front / back plates at z = lo / z = hi (either may be NULL; 3d only; at every height)
     ymin Y              the xplane walls act only on grains whose centre is above y = Y
                         (below it a rough particle wall holds them)
     wiggle dim A T      the container moves along dim (x or y) as A sin(2 pi (t - t0)/T), velocity
                         A (2 pi/T) cos(2 pi (t - t0)/T); t0 = the step at which this fix was defined
                         (as fix move wiggle); walls perpendicular to dim (and ymin for dim = y) are
                         displaced, every wall has the drive's velocity
     limit_damping       clamp the total normal force at >= 0 (as the pair style's keyword)

   Positions are in box units. Each wall is a half-space: a grain i of radius R_i whose centre lies a
   signed distance d from the plane (d > 0 on the box side) is compressed by xi = R_i - d > 0 (a grain
   wholly beyond the plane, xi >= 2 R_i, e.g. one that passed below ymin, is left alone). With the
   wall normal n (into the box) and v_w the wall velocity, eqs. (1)-(4) of the pair style apply with
   R_eff = R_i, m_eff = m_i (the wall is infinitely heavy), dxi/dt = -(v_i - v_w).n, and the sliding
   velocity of the contact point r_i - R_i n relative to the wall (wall spin 0). The shear force acts
   at the contact point and gives the torque -R_i n x F_S on i. The pair style's diagnostic torque paper
   (M_i = F R_i, M_j = -F R_j) changes nothing here: a wall contact has one sphere, the paper's first
   one, whose M_i = F R_i is the physical torque, so this fix has no torque keyword. fix_modify energy
   yes adds the elastic energy of the wall contacts (the fix's global scalar) to the potential energy.
   The drive's phase origin is stored in restart files. Needs atom_style sphere; per-atom, so no
   communication.
------------------------------------------------------------------------- */

#include "fix_wall_hertz_viscoelastic.h"

#include "flat_walls_parse.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>
#include <string>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double TWO_PI = 6.28318530717958647692;

/* ---------------------------------------------------------------------- */

FixWallHertzViscoelastic::FixWallHertzViscoelastic(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), wiggle_dim(-1),
    amplitude(0.0), period(0.0), omega(0.0), time_origin(update->ntimestep), energy_local(0.0),
    energy_all(0.0), energy_summed(0)
{
  if (narg < 9)
    error->all(FLERR, "Fix wall/hertz/viscoelastic needs Y nu B gamma_s mu and at least one of xplane, "
                      "yplane, zplane (got {} args after the style)", narg - 3);

  const std::string style = "Fix wall/hertz/viscoelastic";
  HertzViscoelastic::parse_flat_material(lmp, style, arg + 3, walls);

  int have_plane[3] = {0, 0, 0};
  int iarg = 8;
  while (iarg < narg) {
    const int used = HertzViscoelastic::parse_flat_keyword(lmp, style, narg, arg, iarg, walls, have_plane);
    if (used > 0) {
      iarg += used;
    } else if (strcmp(arg[iarg], "wiggle") == 0) {
      if (iarg + 4 > narg) utils::missing_cmd_args(FLERR, "fix wall/hertz/viscoelastic wiggle", error);
      if (strcmp(arg[iarg + 1], "x") == 0)
        wiggle_dim = 0;
      else if (strcmp(arg[iarg + 1], "y") == 0)
        wiggle_dim = 1;
      else
        error->all(FLERR, "Fix wall/hertz/viscoelastic: wiggle dim must be x or y, not '{}'", arg[iarg + 1]);
      amplitude = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      period = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      if (period <= 0.0)
        error->all(FLERR, "Fix wall/hertz/viscoelastic: wiggle period must be > 0, got {}", period);
      omega = TWO_PI / period;
      iarg += 4;
    } else {
      error->all(FLERR,
                 "Fix wall/hertz/viscoelastic: unknown keyword '{}' (expected xplane, yplane, zplane, ymin, "
                 "wiggle, limit_damping)",
                 arg[iarg]);
    }
  }

  if (walls.nplanes == 0)
    error->all(FLERR, "Fix wall/hertz/viscoelastic: no wall given: add xplane lo hi, yplane lo hi and/or zplane lo hi");
  if (walls.ymin_flag && !have_plane[0])
    error->all(FLERR, "Fix wall/hertz/viscoelastic: ymin needs xplane walls to act on");

  scalar_flag = 1;
  global_freq = 1;
  extscalar = 1;
  energy_global_flag = 1;
  restart_global = 1;
  dynamic_group_allow = 1;
}

/* ---------------------------------------------------------------------- */

int FixWallHertzViscoelastic::setmask()
{
  return POST_FORCE | MIN_POST_FORCE;
}

/* ---------------------------------------------------------------------- */

void FixWallHertzViscoelastic::init()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR,
               "Fix wall/hertz/viscoelastic requires per-atom radius, rmass, omega and torque: use "
               "atom_style sphere");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix wall/hertz/viscoelastic does not support run_style respa");
}

/* ---------------------------------------------------------------------- */

void FixWallHertzViscoelastic::setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixWallHertzViscoelastic::min_setup(int vflag)
{
  post_force(vflag);
}

/* ---------------------------------------------------------------------- */

void FixWallHertzViscoelastic::min_post_force(int vflag)
{
  post_force(vflag);
}

/* ----------------------------------------------------------------------
   displacement (cm) and velocity (cm/s) of the container along wiggle_dim at this step
------------------------------------------------------------------------- */

void FixWallHertzViscoelastic::wall_state(double &displacement, double &velocity) const
{
  displacement = velocity = 0.0;
  if (wiggle_dim < 0) return;
  const double arg = omega * static_cast<double>(update->ntimestep - time_origin) * update->dt;
  displacement = amplitude * std::sin(arg);
  velocity = amplitude * omega * std::cos(arg);
}

/* ---------------------------------------------------------------------- */

void FixWallHertzViscoelastic::post_force(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega_atom = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  double displacement, drive_velocity;
  wall_state(displacement, drive_velocity);
  double vwall[3] = {0.0, 0.0, 0.0};
  if (wiggle_dim >= 0) vwall[wiggle_dim] = drive_velocity;
  double position[HertzViscoelastic::FlatWalls::MAXPLANES], ymin_now;
  walls.displaced(wiggle_dim, displacement, position, ymin_now);

  energy_local = 0.0;
  energy_summed = 0;

  for (int i = 0; i < nlocal; i++)
    if (mask[i] & groupbit)
      walls.apply(x[i], v[i], omega_atom[i], radius[i], rmass[i], f[i], torque[i], position, ymin_now, vwall,
                  energy_local);
}

/* ----------------------------------------------------------------------
   elastic energy (erg) stored in all wall contacts at the last force evaluation
------------------------------------------------------------------------- */

double FixWallHertzViscoelastic::compute_scalar()
{
  if (!energy_summed) {
    MPI_Allreduce(&energy_local, &energy_all, 1, MPI_DOUBLE, MPI_SUM, world);
    energy_summed = 1;
  }
  return energy_all;
}

/* ----------------------------------------------------------------------
   the drive's phase origin, so that a fix redefined after read_restart keeps the phase
------------------------------------------------------------------------- */

void FixWallHertzViscoelastic::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    const double list[1] = {static_cast<double>(time_origin)};
    const int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 1, fp);
  }
}

/* ---------------------------------------------------------------------- */

void FixWallHertzViscoelastic::restart(char *buf)
{
  const auto *list = reinterpret_cast<const double *>(buf);
  time_origin = static_cast<bigint>(list[0]);
}
