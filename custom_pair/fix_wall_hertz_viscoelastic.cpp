/* ----------------------------------------------------------------------
   shakerdeck: fix wall/hertz/viscoelastic (see the header)

   fix ID group wall/hertz/viscoelastic Y nu B gamma_s mu keyword value ...

     Y nu B gamma_s mu   as in pair_coeff of gran/hertz/viscoelastic (dyn/cm^2, -, s, 1/s, -)
     xplane lo hi        side walls at x = lo and x = hi (either may be NULL); grains live between them
     yplane lo hi        floor / lid at y = lo / y = hi (either may be NULL)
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

#include "hertz_viscoelastic_kernel.h"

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
static constexpr double NO_SPIN[3] = {0.0, 0.0, 0.0};

/* ---------------------------------------------------------------------- */

FixWallHertzViscoelastic::FixWallHertzViscoelastic(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), nplanes(0), limit_damping(0), ymin_flag(0), ymin(0.0), wiggle_dim(-1),
    amplitude(0.0), period(0.0), omega(0.0), time_origin(update->ntimestep), energy_local(0.0),
    energy_all(0.0), energy_summed(0)
{
  if (narg < 9)
    error->all(FLERR, "Fix wall/hertz/viscoelastic needs Y nu B gamma_s mu and at least one of xplane, "
                      "yplane (got {} args after the style)", narg - 3);

  const double y = utils::numeric(FLERR, arg[3], false, lmp);
  const double nu = utils::numeric(FLERR, arg[4], false, lmp);
  bdamp = utils::numeric(FLERR, arg[5], false, lmp);
  gamma_s = utils::numeric(FLERR, arg[6], false, lmp);
  mu = utils::numeric(FLERR, arg[7], false, lmp);
  if (y <= 0.0) error->all(FLERR, "Fix wall/hertz/viscoelastic: Young modulus Y must be > 0, got {}", y);
  if (nu <= -1.0 || nu >= 0.5)
    error->all(FLERR, "Fix wall/hertz/viscoelastic: Poisson ratio nu must be in (-1, 0.5), got {}", nu);
  if (bdamp < 0.0)
    error->all(FLERR, "Fix wall/hertz/viscoelastic: damping constant B must be >= 0, got {}", bdamp);
  if (gamma_s < 0.0)
    error->all(FLERR, "Fix wall/hertz/viscoelastic: shear damping gamma_s must be >= 0, got {}", gamma_s);
  if (mu < 0.0) error->all(FLERR, "Fix wall/hertz/viscoelastic: friction mu must be >= 0, got {}", mu);
  y_reduced = y / (1.0 - nu * nu);

  int have_plane[2] = {0, 0};
  int iarg = 8;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "xplane") == 0 || strcmp(arg[iarg], "yplane") == 0) {
      if (iarg + 3 > narg)
        utils::missing_cmd_args(FLERR, std::string("fix wall/hertz/viscoelastic ") + arg[iarg], error);
      const int axis = arg[iarg][0] == 'x' ? 0 : 1;
      if (have_plane[axis]) error->all(FLERR, "Fix wall/hertz/viscoelastic: {} given twice", arg[iarg]);
      have_plane[axis] = 1;
      parse_plane(axis, arg[iarg + 1], arg[iarg + 2]);
      iarg += 3;
    } else if (strcmp(arg[iarg], "ymin") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix wall/hertz/viscoelastic ymin", error);
      ymin_flag = 1;
      ymin = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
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
    } else if (strcmp(arg[iarg], "limit_damping") == 0) {
      limit_damping = 1;
      iarg++;
    } else {
      error->all(FLERR,
                 "Fix wall/hertz/viscoelastic: unknown keyword '{}' (expected xplane, yplane, ymin, "
                 "wiggle, limit_damping)",
                 arg[iarg]);
    }
  }

  if (nplanes == 0)
    error->all(FLERR, "Fix wall/hertz/viscoelastic: no wall given: add xplane lo hi and/or yplane lo hi");
  if (ymin_flag && !have_plane[0])
    error->all(FLERR, "Fix wall/hertz/viscoelastic: ymin needs xplane walls to act on");

  scalar_flag = 1;
  global_freq = 1;
  extscalar = 1;
  energy_global_flag = 1;
  restart_global = 1;
  dynamic_group_allow = 1;
}

/* ----------------------------------------------------------------------
   the lo and hi planes of one axis; either may be NULL, not both
------------------------------------------------------------------------- */

void FixWallHertzViscoelastic::parse_plane(int axis, const char *lo, const char *hi)
{
  const char *name = axis == 0 ? "xplane" : "yplane";
  const bool has_lo = strcmp(lo, "NULL") != 0;
  const bool has_hi = strcmp(hi, "NULL") != 0;
  if (!has_lo && !has_hi) error->all(FLERR, "Fix wall/hertz/viscoelastic: {} lo and hi are both NULL", name);
  const double vlo = has_lo ? utils::numeric(FLERR, lo, false, lmp) : 0.0;
  const double vhi = has_hi ? utils::numeric(FLERR, hi, false, lmp) : 0.0;
  if (has_lo && has_hi && vlo >= vhi)
    error->all(FLERR, "Fix wall/hertz/viscoelastic: {} lo must be below hi, got {} >= {}", name, vlo, vhi);
  if (has_lo) planes[nplanes++] = {axis, 1.0, vlo};
  if (has_hi) planes[nplanes++] = {axis, -1.0, vhi};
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
  const double ymin_now = ymin + (wiggle_dim == 1 ? displacement : 0.0);

  double position[MAXPLANES];
  for (int k = 0; k < nplanes; k++)
    position[k] = planes[k].position + (planes[k].axis == wiggle_dim ? displacement : 0.0);

  energy_local = 0.0;
  energy_summed = 0;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double radi = radius[i];

    for (int k = 0; k < nplanes; k++) {
      const int axis = planes[k].axis;
      const double side = planes[k].side;
      if (axis == 0 && ymin_flag && x[i][1] <= ymin_now) continue;

      // compression by the half-space beyond the plane; a grain wholly inside it (passed below ymin)
      // does not touch the wall's surface
      const double xi = radi - side * (x[i][axis] - position[k]);
      if (xi <= 0.0 || xi >= 2.0 * radi) continue;

      // as in the pair style, n points from the grain to the other body: here n = -side e_axis
      double n[3] = {0.0, 0.0, 0.0};
      n[axis] = -side;

      // dxi/dt = (v_i - v_wall) . n
      const double vr[3] = {v[i][0] - vwall[0], v[i][1] - vwall[1], v[i][2] - vwall[2]};
      const double vnn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];

      // eq. (1) with R_eff = R_i
      const double a = HertzViscoelastic::contact_radius(radi, xi);
      double fn = HertzViscoelastic::normal_force(y_reduced, a, xi, vnn, bdamp);
      if (limit_damping && fn < 0.0) fn = 0.0;

      // eqs. (4) and (3): the wall does not spin, m_eff = m_i (infinitely heavy wall)
      double vt[3];
      const double vt_sq = HertzViscoelastic::sliding_velocity(vr, omega_atom[i], NO_SPIN, radi, 0.0, n, vt);
      const double s = HertzViscoelastic::shear_factor(gamma_s, rmass[i], vt_sq, mu, fn);
      const double fs[3] = {s * vt[0], s * vt[1], s * vt[2]};

      // normal part along -n (repulsion), plus shear; torque of the shear force at r_i + R_i n
      double tori[3], torwall[3];
      HertzViscoelastic::contact_torques(radi, 0.0, n, fs, tori, torwall);
      f[i][0] += -fn * n[0] + fs[0];
      f[i][1] += -fn * n[1] + fs[1];
      f[i][2] += -fn * n[2] + fs[2];
      torque[i][0] += tori[0];
      torque[i][1] += tori[1];
      torque[i][2] += tori[2];

      energy_local += HertzViscoelastic::elastic_energy(y_reduced, a, xi);
    }
  }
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
