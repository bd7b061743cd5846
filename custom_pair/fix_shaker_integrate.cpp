/* ----------------------------------------------------------------------
   shakerdeck: fix shaker/integrate (see the header)

   fix ID grains shaker/integrate keyword value ...

     inertia sphere|disc   moment of inertia 2/5 m r^2 (default) or 1/2 m r^2, as fix nve/sphere [disc]
     spin yes|no           yes (default): integrate positions, velocities and spins as fix nve/sphere;
                           no: positions and velocities only, as fix nve (omega and torque unused)
     gravity g             acceleration g (> 0) along -y on the grains, as fix gravity g vector 0 -1 0
     flat Y nu B gamma_s mu  flat walls of the contact law of gran/hertz/viscoelastic on the grains, with
                           the wall keywords of fix wall/hertz/viscoelastic:
       xplane lo hi        side walls at x = lo and x = hi (either may be NULL)
       yplane lo hi        floor / lid at y = lo / y = hi (either may be NULL)
       ymin Y              the xplane walls act only on grains whose centre is above y = Y
       limit_damping       clamp the total normal force of a wall contact at >= 0
     wiggle GROUP dim A T  the atoms of GROUP (the wall particles; none of them in the fix group) move
                           along dim (x or y) as fix move wiggle: x = x0 + A sin(2 pi (t - t0)/T),
                           v = A (2 pi/T) cos(2 pi (t - t0)/T), the other coordinates held at x0 (velocity
                           0); the flat walls (and ymin for dim = y) move with them; x0 = the positions
                           and t0 = the step at which this fix was defined

   In a 2D simulation the grains are held in the xy plane as by fix enforce2d (v_z, f_z, omega_x,y and
   torque_x,y zeroed after the forces). The operations and their order are those of the stock fixes it
   replaces, defined in the order

     fix nve/sphere [disc] (or nve) on the grains, fix gravity, fix enforce2d, fix wall/hertz/viscoelastic,
     fix move wiggle A 0.0 NULL (dim x) on the wall particles

   so that a deck using it follows the same trajectory as the stock-fix deck to the last bit: each
   update of a per-atom quantity is the same floating-point expression. (The drive's phase is computed
   as fix move computes it for the wall particles and as fix wall/hertz/viscoelastic computes it for the
   flat walls: the two differ in the last bit.) The drive's phase origin t0 and the positions x0 are
   stored in restart files. fix_modify energy yes adds the elastic energy of the flat-wall contacts (the
   fix's global scalar) to the potential energy. Needs atom_style sphere; not for run_style respa.
------------------------------------------------------------------------- */

#include "fix_shaker_integrate.h"

#include "flat_walls_parse.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "update.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

static constexpr double TWO_PI = 6.28318530717958647692;
static const char STYLE[] = "Fix shaker/integrate";

/* ---------------------------------------------------------------------- */

FixShakerIntegrate::FixShakerIntegrate(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), dtv(0.0), dtf(0.0), inertia(0.4), spin(1), gravity_flag(0), yacc(0.0), planar(0),
    wall_flag(0), wiggle_flag(0), wiggle_groupbit(0), wiggle_dim(0), amplitude(0.0), period(0.0),
    omega_drive(0.0), time_origin(update->ntimestep), xoriginal(nullptr), energy_local(0.0),
    energy_all(0.0), energy_summed(0)
{
  int have_plane[2] = {0, 0};
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "inertia") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix shaker/integrate inertia", error);
      if (strcmp(arg[iarg + 1], "sphere") == 0)
        inertia = 0.4;
      else if (strcmp(arg[iarg + 1], "disc") == 0)
        inertia = 0.5;
      else
        error->all(FLERR, "Fix shaker/integrate: inertia must be sphere or disc, not '{}'", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "spin") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix shaker/integrate spin", error);
      spin = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "gravity") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix shaker/integrate gravity", error);
      const double g = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (g < 0.0) error->all(FLERR, "Fix shaker/integrate: gravity g must be >= 0 (it acts along -y), got {}", g);
      gravity_flag = 1;
      yacc = g * -1.0;    // fix gravity g vector 0 -1 0: magnitude times the unit vector's y component
      iarg += 2;
    } else if (strcmp(arg[iarg], "flat") == 0) {
      if (iarg + 6 > narg) utils::missing_cmd_args(FLERR, "fix shaker/integrate flat", error);
      if (wall_flag) error->all(FLERR, "Fix shaker/integrate: flat given twice");
      HertzViscoelastic::parse_flat_material(lmp, STYLE, arg + iarg + 1, walls);
      wall_flag = 1;
      iarg += 6;
    } else if (strcmp(arg[iarg], "wiggle") == 0) {
      if (iarg + 5 > narg) utils::missing_cmd_args(FLERR, "fix shaker/integrate wiggle", error);
      wiggle_flag = 1;
      wiggle_group = arg[iarg + 1];
      if (strcmp(arg[iarg + 2], "x") == 0)
        wiggle_dim = 0;
      else if (strcmp(arg[iarg + 2], "y") == 0)
        wiggle_dim = 1;
      else
        error->all(FLERR, "Fix shaker/integrate: wiggle dim must be x or y, not '{}'", arg[iarg + 2]);
      amplitude = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      period = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
      if (period <= 0.0) error->all(FLERR, "Fix shaker/integrate: wiggle period must be > 0, got {}", period);
      omega_drive = TWO_PI / period;
      iarg += 5;
    } else {
      const int used = HertzViscoelastic::parse_flat_keyword(lmp, STYLE, narg, arg, iarg, walls, have_plane);
      if (used == 0)
        error->all(FLERR,
                   "Fix shaker/integrate: unknown keyword '{}' (expected inertia, spin, gravity, flat, "
                   "xplane, yplane, ymin, limit_damping, wiggle)",
                   arg[iarg]);
      iarg += used;
    }
  }

  if (walls.nplanes > 0 && !wall_flag)
    error->all(FLERR, "Fix shaker/integrate: xplane/yplane need the walls' material: add flat Y nu B gamma_s mu");
  if (wall_flag && walls.nplanes == 0)
    error->all(FLERR, "Fix shaker/integrate: flat needs a wall: add xplane lo hi and/or yplane lo hi");
  if ((walls.ymin_flag || walls.limit_damping) && !wall_flag)
    error->all(FLERR, "Fix shaker/integrate: ymin and limit_damping need flat walls: add flat Y nu B gamma_s mu");
  if (walls.ymin_flag && !have_plane[0])
    error->all(FLERR, "Fix shaker/integrate: ymin needs xplane walls to act on");
  if (inertia == 0.5 && domain->dimension != 2)
    error->all(FLERR, "Fix shaker/integrate: inertia disc requires a 2d simulation");

  if (wiggle_flag) {
    const int jgroup = group->find(wiggle_group);
    if (jgroup < 0) error->all(FLERR, "Fix shaker/integrate: wiggle group '{}' does not exist", wiggle_group);
    wiggle_groupbit = group->bitmask[jgroup];
  }
  planar = domain->dimension == 2 ? 1 : 0;

  time_integrate = 1;
  scalar_flag = 1;
  global_freq = 1;
  extscalar = 1;
  energy_global_flag = 1;
  restart_global = 1;
  restart_peratom = 1;

  // the driven atoms' positions at definition (unwrapped, as fix move keeps them)
  FixShakerIntegrate::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  double **x = atom->x;
  const imageint *image = atom->image;
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & wiggle_groupbit)
      domain->unmap(x[i], image[i], xoriginal[i]);
    else
      xoriginal[i][0] = xoriginal[i][1] = xoriginal[i][2] = 0.0;
  }
}

/* ---------------------------------------------------------------------- */

FixShakerIntegrate::~FixShakerIntegrate()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(xoriginal);
}

/* ---------------------------------------------------------------------- */

int FixShakerIntegrate::setmask()
{
  return INITIAL_INTEGRATE | POST_FORCE | FINAL_INTEGRATE;
}

/* ---------------------------------------------------------------------- */

void FixShakerIntegrate::init()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR,
               "Fix shaker/integrate requires per-atom radius, rmass, omega and torque: use atom_style sphere");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix shaker/integrate does not support run_style respa");

  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;

  // grains need a size; a driven atom must not also be integrated
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  int bad[2] = {0, 0};
  for (int i = 0; i < atom->nlocal; i++) {
    if ((mask[i] & groupbit) && radius[i] == 0.0) bad[0] = 1;
    if ((mask[i] & groupbit) && (mask[i] & wiggle_groupbit)) bad[1] = 1;
  }
  int bad_all[2];
  MPI_Allreduce(bad, bad_all, 2, MPI_INT, MPI_MAX, world);
  if (bad_all[0]) error->all(FLERR, "Fix shaker/integrate requires extended particles (radius > 0)");
  if (bad_all[1])
    error->all(FLERR, "Fix shaker/integrate: atoms of the wiggle group '{}' are also in the fix group: a driven "
                      "atom is not integrated", wiggle_group);
}

/* ---------------------------------------------------------------------- */

void FixShakerIntegrate::setup(int vflag)
{
  post_force(vflag);
}

/* ----------------------------------------------------------------------
   first half of velocity Verlet (fix nve/sphere or nve), then the drive (fix move wiggle)
------------------------------------------------------------------------- */

void FixShakerIntegrate::initial_integrate(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dtfrotate = dtf / inertia;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dtfm = dtf / rmass[i];
    v[i][0] += dtfm * f[i][0];
    v[i][1] += dtfm * f[i][1];
    v[i][2] += dtfm * f[i][2];
    x[i][0] += dtv * v[i][0];
    x[i][1] += dtv * v[i][1];
    x[i][2] += dtv * v[i][2];
    if (spin) {
      const double dtirotate = dtfrotate / (radius[i] * radius[i] * rmass[i]);
      omega[i][0] += dtirotate * torque[i][0];
      omega[i][1] += dtirotate * torque[i][1];
      omega[i][2] += dtirotate * torque[i][2];
    }
  }

  if (!wiggle_flag) return;

  // as fix move wiggle: phase omega * ((step - t0) dt); held coordinates get amplitude 0
  const double delta = (update->ntimestep - time_origin) * update->dt;
  const double arg = omega_drive * delta;
  const double sine = std::sin(arg);
  const double cosine = std::cos(arg);
  double amp[3] = {0.0, 0.0, 0.0};
  amp[wiggle_dim] = amplitude;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & wiggle_groupbit)) continue;
    double xold[3] = {x[i][0], x[i][1], x[i][2]};
    for (int k = 0; k < 3; k++) {
      v[i][k] = amp[k] * omega_drive * cosine;
      x[i][k] = xoriginal[i][k] + amp[k] * sine;
    }
    domain->remap_near(x[i], xold);
  }
}

/* ----------------------------------------------------------------------
   after the pair forces: gravity (fix gravity), the 2D constraint (fix enforce2d), the flat walls
   (fix wall/hertz/viscoelastic), in this order for each grain
------------------------------------------------------------------------- */

void FixShakerIntegrate::post_force(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;

  // the flat walls' state, as fix wall/hertz/viscoelastic computes it: phase (omega (step - t0)) dt
  double displacement = 0.0;
  double vwall[3] = {0.0, 0.0, 0.0};
  if (wiggle_flag) {
    const double arg = omega_drive * static_cast<double>(update->ntimestep - time_origin) * update->dt;
    displacement = amplitude * std::sin(arg);
    vwall[wiggle_dim] = amplitude * omega_drive * std::cos(arg);
  }
  double position[HertzViscoelastic::FlatWalls::MAXPLANES], ymin_now = 0.0;
  if (wall_flag) walls.displaced(wiggle_flag ? wiggle_dim : -1, displacement, position, ymin_now);

  energy_local = 0.0;
  energy_summed = 0;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    if (gravity_flag) {
      const double massone = rmass[i];
      f[i][1] += massone * yacc;
    }
    if (planar) {
      v[i][2] = 0.0;
      f[i][2] = 0.0;
      omega[i][0] = 0.0;
      omega[i][1] = 0.0;
      torque[i][0] = 0.0;
      torque[i][1] = 0.0;
    }
    if (wall_flag)
      walls.apply(x[i], v[i], omega[i], radius[i], rmass[i], f[i], torque[i], position, ymin_now, vwall,
                  energy_local);
  }
}

/* ----------------------------------------------------------------------
   second half of velocity Verlet (the driven atoms have no free coordinate)
------------------------------------------------------------------------- */

void FixShakerIntegrate::final_integrate()
{
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double dtfrotate = dtf / inertia;

  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double dtfm = dtf / rmass[i];
    v[i][0] += dtfm * f[i][0];
    v[i][1] += dtfm * f[i][1];
    v[i][2] += dtfm * f[i][2];
    if (spin) {
      const double dtirotate = dtfrotate / (radius[i] * radius[i] * rmass[i]);
      omega[i][0] += dtirotate * torque[i][0];
      omega[i][1] += dtirotate * torque[i][1];
      omega[i][2] += dtirotate * torque[i][2];
    }
  }
}

/* ----------------------------------------------------------------------
   elastic energy (erg) stored in all flat-wall contacts at the last force evaluation
------------------------------------------------------------------------- */

double FixShakerIntegrate::compute_scalar()
{
  if (!energy_summed) {
    MPI_Allreduce(&energy_local, &energy_all, 1, MPI_DOUBLE, MPI_SUM, world);
    energy_summed = 1;
  }
  return energy_all;
}

/* ---------------------------------------------------------------------- */

double FixShakerIntegrate::memory_usage()
{
  return static_cast<double>(atom->nmax) * 3 * sizeof(double);
}

/* ----------------------------------------------------------------------
   the drive's phase origin (global) and x0 (per atom), so that a fix redefined after read_restart
   keeps both
------------------------------------------------------------------------- */

void FixShakerIntegrate::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    const double list[1] = {static_cast<double>(time_origin)};
    const int size = sizeof(list);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 1, fp);
  }
}

/* ---------------------------------------------------------------------- */

void FixShakerIntegrate::restart(char *buf)
{
  const auto *list = reinterpret_cast<const double *>(buf);
  time_origin = static_cast<bigint>(list[0]);
}

/* ---------------------------------------------------------------------- */

void FixShakerIntegrate::grow_arrays(int nmax)
{
  memory->grow(xoriginal, nmax, 3, "shaker/integrate:xoriginal");
}

/* ---------------------------------------------------------------------- */

void FixShakerIntegrate::copy_arrays(int i, int j, int /*delflag*/)
{
  xoriginal[j][0] = xoriginal[i][0];
  xoriginal[j][1] = xoriginal[i][1];
  xoriginal[j][2] = xoriginal[i][2];
}

/* ----------------------------------------------------------------------
   an atom created after this fix: driven atoms keep their position as x0
------------------------------------------------------------------------- */

void FixShakerIntegrate::set_arrays(int i)
{
  if (atom->mask[i] & wiggle_groupbit)
    domain->unmap(atom->x[i], atom->image[i], xoriginal[i]);
  else
    xoriginal[i][0] = xoriginal[i][1] = xoriginal[i][2] = 0.0;
}

/* ---------------------------------------------------------------------- */

int FixShakerIntegrate::pack_exchange(int i, double *buf)
{
  buf[0] = xoriginal[i][0];
  buf[1] = xoriginal[i][1];
  buf[2] = xoriginal[i][2];
  return 3;
}

/* ---------------------------------------------------------------------- */

int FixShakerIntegrate::unpack_exchange(int nlocal, double *buf)
{
  xoriginal[nlocal][0] = buf[0];
  xoriginal[nlocal][1] = buf[1];
  xoriginal[nlocal][2] = buf[2];
  return 3;
}

/* ---------------------------------------------------------------------- */

int FixShakerIntegrate::pack_restart(int i, double *buf)
{
  // the first value is the number of values, itself included (LAMMPS's per-atom restart layout)
  buf[0] = 4;
  buf[1] = xoriginal[i][0];
  buf[2] = xoriginal[i][1];
  buf[3] = xoriginal[i][2];
  return 4;
}

/* ---------------------------------------------------------------------- */

void FixShakerIntegrate::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;

  // skip the values of the fixes stored before this one
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;

  xoriginal[nlocal][0] = extra[nlocal][m++];
  xoriginal[nlocal][1] = extra[nlocal][m++];
  xoriginal[nlocal][2] = extra[nlocal][m++];
}

/* ---------------------------------------------------------------------- */

int FixShakerIntegrate::maxsize_restart()
{
  return 4;
}

/* ---------------------------------------------------------------------- */

int FixShakerIntegrate::size_restart(int /*nlocal*/)
{
  return 4;
}
