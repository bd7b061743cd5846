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
       zplane lo hi        front / back plates at z = lo / z = hi (either may be NULL; 3d only; at every height)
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
#include "pair.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "timer.h"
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
    omega_drive(0.0), time_origin(update->ntimestep), xoriginal(nullptr), grain_index(nullptr),
    driven_index(nullptr), deferred_index(nullptr), ngrain(0), ndriven(0), dtfm_cache(nullptr),
    dtirotate_cache(nullptr), gforce_cache(nullptr), rmass_seen(nullptr), radius_seen(nullptr), run_atom(nullptr),
    run_grain(nullptr), nrun_(0), ncache(-1), maxcache(0), rmax_local(0.0), merged(0), ahead(0), planar_quiet(0),
    energy_local(0.0), energy_all(0.0), energy_summed(0)
{
  int have_plane[3] = {0, 0, 0};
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
                   "xplane, yplane, zplane, ymin, limit_damping, wiggle)",
                   arg[iarg]);
      iarg += used;
    }
  }

  if (walls.nplanes > 0 && !wall_flag)
    error->all(FLERR, "Fix shaker/integrate: xplane/yplane/zplane need the walls' material: add flat Y nu B gamma_s mu");
  if (wall_flag && walls.nplanes == 0)
    error->all(FLERR, "Fix shaker/integrate: flat needs a wall: add xplane lo hi, yplane lo hi and/or zplane lo hi");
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
  memory->destroy(grain_index);
  memory->destroy(driven_index);
  memory->destroy(deferred_index);
  memory->destroy(dtfm_cache);
  memory->destroy(dtirotate_cache);
  memory->destroy(gforce_cache);
  memory->destroy(rmass_seen);
  memory->destroy(radius_seen);
  memory->destroy(run_atom);
  memory->destroy(run_grain);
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
  ncache = -1;    // masses, radii or dt may have changed since the last run
  merged = 0;
  ahead = 0;
  post_force(vflag);
  merged = (modify->n_post_force_any == 1 && modify->n_final_integrate == 1) ? 1 : 0;

  // the post_force above zeroed v_z, f_z, omega_x,y and torque_x,y of every grain. They stay +0.0 during the
  // run where nothing else writes them: no other fix acts at any stage of a step, the forces come from a
  // pair style that writes only x, y forces and z torques (gran/hertz/viscoelastic in 2D, torque physical),
  // with no kspace or bonded terms, so force clearing leaves them +0.0, and the flat walls add only zeros of
  // either sign to them (+0.0 + -0.0 = +0.0); this fix's 2D loops never write v_z or omega_x,y
  planar_quiet = 0;
  if (planar && merged && modify->n_initial_integrate == 1 && modify->n_post_integrate == 0 &&
      modify->n_pre_exchange == 0 && modify->n_pre_neighbor == 0 && modify->n_post_neighbor == 0 &&
      modify->n_pre_force == 0 && modify->n_pre_reverse == 0 && modify->n_end_of_step == 0 &&
      force->kspace == nullptr && atom->molecular == Atom::ATOMIC &&
      force->pair != nullptr && force->pair_match("gran/hertz/viscoelastic", 1) == force->pair) {
    int dim = 0;
    const auto *only = static_cast<const int *>(force->pair->extract("planar_only", dim));
    if (only && *only) planar_quiet = 1;
  }
}

/* ----------------------------------------------------------------------
   whether final_integrate may do the next step's first half-step of the grains now: between the two, Verlet
   runs only output (when due), end_of_step fixes and a timeout check; the next step's first half-step uses
   the forces of this one (unchanged until the next force evaluation) and the same per-grain factors (atoms
   are reordered only after it). So it may where this step is not the run's last, writes no output, no
   end_of_step fix runs, no timeout can end the run, and no other fix acts in the first half-step.
------------------------------------------------------------------------- */

int FixShakerIntegrate::ahead_allowed() const
{
  return merged && update->ntimestep < update->laststep && update->ntimestep != output->next &&
      modify->n_end_of_step == 0 && modify->n_initial_integrate == 1 && modify->n_post_integrate == 0 &&
      !timer->has_timeout();
}

/* ----------------------------------------------------------------------
   the per-atom factors of both velocity-Verlet halves, as fix nve/sphere computes them each step
------------------------------------------------------------------------- */

void FixShakerIntegrate::cache_factors()
{
  const int nlocal = atom->nlocal;
  // the factors of a slot are kept where its grain has the same mass and radius as when they were computed
  // (the same divisions of the same numbers: the same bits); ncache < 0 (a new run): all computed afresh
  int nkeep = ncache < 0 ? 0 : ngrain;
  if (nlocal > maxcache || maxcache == 0) {
    maxcache = MAX(atom->nmax, 1);    // at least one slot: run_grain always holds its end marker
    nkeep = 0;
    memory->destroy(grain_index);
    memory->destroy(driven_index);
    memory->destroy(deferred_index);
    memory->destroy(dtfm_cache);
    memory->destroy(dtirotate_cache);
    memory->destroy(gforce_cache);
    memory->destroy(rmass_seen);
    memory->destroy(radius_seen);
    memory->destroy(run_atom);
    memory->destroy(run_grain);
    memory->create(grain_index, maxcache, "shaker/integrate:grain_index");
    memory->create(driven_index, maxcache, "shaker/integrate:driven_index");
    memory->create(deferred_index, maxcache, "shaker/integrate:deferred_index");
    memory->create(dtfm_cache, maxcache, "shaker/integrate:dtfm");
    memory->create(dtirotate_cache, maxcache, "shaker/integrate:dtirotate");
    memory->create(gforce_cache, maxcache, "shaker/integrate:gforce");
    memory->create(rmass_seen, maxcache, "shaker/integrate:rmass_seen");
    memory->create(radius_seen, maxcache, "shaker/integrate:radius_seen");
    memory->create(run_atom, maxcache, "shaker/integrate:run_atom");
    memory->create(run_grain, maxcache + 1, "shaker/integrate:run_grain");
  }
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *mask = atom->mask;
  const double dtfrotate = dtf / inertia;
  double rmax = 0.0;
  int n = 0, nd = 0, nr = 0;
  for (int i = 0; i < nlocal; i++) {
    if (wiggle_flag && (mask[i] & wiggle_groupbit)) driven_index[nd++] = i;
    if (!(mask[i] & groupbit)) continue;
    if (n == 0 || grain_index[n - 1] != i - 1) {
      run_atom[nr] = i;
      run_grain[nr++] = n;
    }
    grain_index[n] = i;
    const double m = rmass[i], r = radius[i];
    if (!(n < nkeep && m == rmass_seen[n] && r == radius_seen[n])) {
      rmass_seen[n] = m;
      radius_seen[n] = r;
      dtfm_cache[n] = dtf / m;
      dtirotate_cache[n] = dtfrotate / (r * r * m);
      gforce_cache[n] = gravity_flag ? m * yacc : -0.0;    // what fix gravity adds to f_y (-0.0: none)
    }
    n++;
    rmax = MAX(rmax, r);
  }
  ngrain = n;
  ndriven = nd;
  nrun_ = nr;
  run_grain[nr] = n;
  rmax_local = rmax;
  ncache = nlocal;
}

/* ----------------------------------------------------------------------
   first half of velocity Verlet (fix nve/sphere or nve), then the drive (fix move wiggle)
------------------------------------------------------------------------- */

void FixShakerIntegrate::initial_integrate(int /*vflag*/)
{
  double **x = atom->x;
  const int nlocal = atom->nlocal;
  const double dtv_ = dtv;
  const int *const gindex = grain_index;

  // the per-atom arrays are contiguous (nmax x 3): index them flat, no row pointers; every value of an atom
  // is loaded before its first store (so that no load waits on a store it might alias)
  double *const xx = nlocal ? x[0] : nullptr;
  double *const vv = nlocal ? atom->v[0] : nullptr;
  const double *const ff = nlocal ? atom->f[0] : nullptr;
  double *const ww = nlocal ? atom->omega[0] : nullptr;
  const double *const tt = nlocal ? atom->torque[0] : nullptr;

  if (ahead) {
    // done by the last final_integrate
    ahead = 0;
  } else if (planar && merged) {
    // 2D with no other fix between the pair forces and final_integrate: v_z, f_z, omega_x,y and torque_x,y
    // of every grain are exactly 0 here (zeroed after the last forces, and 0 + dt/2m 0 stays 0), so the z
    // and x, y spin updates of the 3D loop below change no bit: leave them out
    for (int g = 0; g < ngrain; g++) {
      const int k = 3 * gindex[g];
      const double dtfm = dtfm_cache[g];
      const double v0 = vv[k] + dtfm * ff[k];
      const double v1 = vv[k + 1] + dtfm * ff[k + 1];
      const double x0 = xx[k] + dtv_ * v0;
      const double x1 = xx[k + 1] + dtv_ * v1;
      vv[k] = v0;
      vv[k + 1] = v1;
      xx[k] = x0;
      xx[k + 1] = x1;
      if (spin) ww[k + 2] += dtirotate_cache[g] * tt[k + 2];
    }
  } else {
    for (int g = 0; g < ngrain; g++) {
      const int k = 3 * gindex[g];
      const double dtfm = dtfm_cache[g];
      const double v0 = vv[k] + dtfm * ff[k];
      const double v1 = vv[k + 1] + dtfm * ff[k + 1];
      const double v2 = vv[k + 2] + dtfm * ff[k + 2];
      const double x0 = xx[k] + dtv_ * v0;
      const double x1 = xx[k + 1] + dtv_ * v1;
      const double x2 = xx[k + 2] + dtv_ * v2;
      vv[k] = v0;
      vv[k + 1] = v1;
      vv[k + 2] = v2;
      xx[k] = x0;
      xx[k + 1] = x1;
      xx[k + 2] = x2;
      if (spin) kick_spin(ww + k, tt + k, dtirotate_cache[g]);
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
  // the per-step constants of fix move's expressions (A omega cos, A sin: evaluated left to right there too)
  const double vel[3] = {amp[0] * omega_drive * cosine, amp[1] * omega_drive * cosine,
                         amp[2] * omega_drive * cosine};
  const double dx[3] = {amp[0] * sine, amp[1] * sine, amp[2] * sine};
  // the periodic flags and constants in registers (the stores of the loop could alias domain's flags for the
  // compiler)
  const int p0 = domain->periodicity[0], p1 = domain->periodicity[1], p2 = domain->periodicity[2];
  const bool any_periodic = p0 || p1 || p2;
  const double vel0 = vel[0], vel1 = vel[1], vel2 = vel[2], dx0 = dx[0], dx1 = dx[1], dx2 = dx[2];
  const double *const x0 = nlocal ? xoriginal[0] : nullptr;
  const int ndriven_ = ndriven;
  const int *const dindex = driven_index;
  for (int d = 0; d < ndriven_; d++) {
    const int k = 3 * dindex[d];
    const double old0 = xx[k], old1 = xx[k + 1], old2 = xx[k + 2];
    const double new0 = x0[k] + dx0, new1 = x0[k + 1] + dx1, new2 = x0[k + 2] + dx2;
    vv[k] = vel0;
    vv[k + 1] = vel1;
    vv[k + 2] = vel2;
    xx[k] = new0;
    xx[k + 1] = new1;
    xx[k + 2] = new2;
    // as fix move (remap_near changes nothing along a coordinate that did not move or is not periodic)
    if (any_periodic && ((p0 && new0 != old0) || (p1 && new1 != old1) || (p2 && new2 != old2)))
      remap_driven(k, old0, old1, old2);
  }
}

/* ----------------------------------------------------------------------
   a driven atom (at 3 * its index) back near its old position across a periodic boundary, as fix move
------------------------------------------------------------------------- */

void FixShakerIntegrate::remap_driven(int k, double old0, double old1, double old2)
{
  double xold[3] = {old0, old1, old2};
  domain->remap_near(atom->x[k / 3], xold);
}

/* ----------------------------------------------------------------------
   the flat walls' state at this step, as fix wall/hertz/viscoelastic computes it: phase (omega (step - t0)) dt
------------------------------------------------------------------------- */

void FixShakerIntegrate::wall_state(WallState &w) const
{
  double displacement = 0.0;
  w.vwall[0] = w.vwall[1] = w.vwall[2] = 0.0;
  if (wiggle_flag) {
    const double arg = omega_drive * static_cast<double>(update->ntimestep - time_origin) * update->dt;
    displacement = amplitude * std::sin(arg);
    w.vwall[wiggle_dim] = amplitude * omega_drive * std::cos(arg);
  }
  w.ymin_now = 0.0;
  if (!wall_flag) return;
  walls.displaced(wiggle_flag ? wiggle_dim : -1, displacement, w.position, w.ymin_now);
  walls.clear_box(rmax_local, w.position, w.clear_lo, w.clear_hi);
}

/* ----------------------------------------------------------------------
   after the pair forces, on grain i: gravity (fix gravity), the 2D constraint (fix enforce2d), the flat
   walls (fix wall/hertz/viscoelastic), in this order
------------------------------------------------------------------------- */

FixShakerIntegrate::GrainArrays FixShakerIntegrate::grain_arrays() const
{
  GrainArrays a{};
  if (atom->nmax > 0) {
    a.x = atom->x[0];
    a.v = atom->v[0];
    a.f = atom->f[0];
    a.omega = atom->omega[0];
    a.torque = atom->torque[0];
  }
  a.radius = atom->radius;
  a.rmass = atom->rmass;
  return a;
}

void FixShakerIntegrate::grain_forces(int i, const WallState &w, const GrainArrays &a)
{
  const int k = 3 * i;
  double *fi = a.f + k;
  if (gravity_flag) fi[1] += a.rmass[i] * yacc;
  if (planar) {
    a.v[k + 2] = 0.0;
    fi[2] = 0.0;
    a.omega[k] = 0.0;
    a.omega[k + 1] = 0.0;
    a.torque[k] = 0.0;
    a.torque[k + 1] = 0.0;
  }
  if (wall_flag && !walls.clear_of(a.x + k, w.clear_lo, w.clear_hi, w.ymin_now)) wall_contacts(i, w, a);
}

/* ----------------------------------------------------------------------
   the flat walls on grain i (out of line: most grains are clear of every wall, and the per-grain loop
   stays small enough to keep its pointers in registers)
------------------------------------------------------------------------- */

void FixShakerIntegrate::wall_contacts(int i, const WallState &w, const GrainArrays &a)
{
  const int k = 3 * i;
  walls.apply(a.x + k, a.v + k, a.omega + k, a.radius[i], a.rmass[i], a.f + k, a.torque + k, w.position,
              w.ymin_now, w.vwall, energy_local);
}

/* ----------------------------------------------------------------------
   the per-step forces of all grains; when this fix is the only one acting between the pair forces and the
   second half-step (the fused deck), final_integrate applies them itself, grain by grain in the same loop
------------------------------------------------------------------------- */

void FixShakerIntegrate::post_force(int /*vflag*/)
{
  if (merged) return;
  if (neighbor->ago == 0 || ncache != atom->nlocal) cache_factors();
  WallState w;
  wall_state(w);
  energy_local = 0.0;
  energy_summed = 0;
  const GrainArrays a = grain_arrays();
  for (int g = 0; g < ngrain; g++) grain_forces(grain_index[g], w, a);
}

/* ----------------------------------------------------------------------
   second half of velocity Verlet (the driven atoms have no free coordinate)
------------------------------------------------------------------------- */

void FixShakerIntegrate::final_integrate()
{
  // atoms were reordered or exchanged only if the lists were rebuilt this step
  if (neighbor->ago == 0 || ncache != atom->nlocal) cache_factors();
  const GrainArrays a = grain_arrays();

  if (merged) {
    WallState w;
    wall_state(w);
    energy_local = 0.0;
    energy_summed = 0;
    ahead = ahead_allowed();
    if (planar) {
      // AHEAD, CONSTRAIN (not planar_quiet), SPIN
      static constexpr void (FixShakerIntegrate::*loops[8])(const WallState &, const GrainArrays &) = {
          &FixShakerIntegrate::final_merged_2d<0, 0, 0>, &FixShakerIntegrate::final_merged_2d<0, 0, 1>,
          &FixShakerIntegrate::final_merged_2d<0, 1, 0>, &FixShakerIntegrate::final_merged_2d<0, 1, 1>,
          &FixShakerIntegrate::final_merged_2d<1, 0, 0>, &FixShakerIntegrate::final_merged_2d<1, 0, 1>,
          &FixShakerIntegrate::final_merged_2d<1, 1, 0>, &FixShakerIntegrate::final_merged_2d<1, 1, 1>};
      (this->*loops[4 * (ahead ? 1 : 0) + 2 * (planar_quiet ? 0 : 1) + (spin ? 1 : 0)])(w, a);
    } else {
      if (ahead)
        spin ? final_merged_3d<1, 1>(w, a) : final_merged_3d<1, 0>(w, a);
      else
        spin ? final_merged_3d<0, 1>(w, a) : final_merged_3d<0, 0>(w, a);
    }
    return;
  }

  double *const vv = a.v;
  const double *const ff = a.f;
  double *const ww = a.omega;
  const double *const tt = a.torque;
  for (int g = 0; g < ngrain; g++) {
    const int k = 3 * grain_index[g];
    const double dtfm = dtfm_cache[g];
    const double v0 = vv[k] + dtfm * ff[k];
    const double v1 = vv[k + 1] + dtfm * ff[k + 1];
    const double v2 = vv[k + 2] + dtfm * ff[k + 2];
    vv[k] = v0;
    vv[k + 1] = v1;
    vv[k + 2] = v2;
    if (spin) kick_spin(ww + k, tt + k, dtirotate_cache[g]);
  }
}

/* ----------------------------------------------------------------------
   2D, no other fix between the pair forces and this one: the per-grain forces (grain_forces inlined by
   hand: gravity, [the 2D constraint], the walls), then the second half-step; v_z, f_z, omega_x,y and
   torque_x,y are zeroed there, so their updates would change no bit and are left out. AHEAD = 1: then the
   next step's first half-step as initial_integrate does it (velocity, position, spin), on the same forces.
   CONSTRAIN = 0 (planar_quiet): the zeroing is left out too, it would store the zeros that are there.

   The grains clear of every wall (nearly all) go through one loop without calls, so that the pointers and
   constants stay in registers; a grain that may touch a wall is noted and done afterwards by wall_grains_2d.
   Each grain's update reads and writes only its own values, so the order of the grains changes no bit; the
   wall grains keep their order among themselves, and so does the sum of their energies. The x and y parts of
   a grain's update are the same operations on the two halves of a Pair (one SIMD instruction for two scalar
   ones: the same IEEE operation on each half, so the same bits); gravity adds the grain's cached force m g to
   the y half and -0.0 to the x half (x + -0.0 is x for every x, signed zeros included)
------------------------------------------------------------------------- */

template <int AHEAD, int CONSTRAIN, int SPIN>
void FixShakerIntegrate::final_merged_2d(const WallState &w, const GrainArrays &a)
{
  double *const xx = a.x;
  double *const vv = a.v;
  double *const fw = a.f;
  double *const ww = a.omega;
  double *const tw = a.torque;
  const double *const dtfm_ = dtfm_cache;
  const double *const dtirotate_ = dtirotate_cache;
  const double *const gforce_ = gforce_cache;
  int *const deferred = deferred_index;
  const int nrun = nrun_;
  const Pair2 dtv2 = {dtv, dtv};

  // the clear box (without walls: everything finite is clear; a NaN centre never is, as in clear_of); with
  // ymin, a centre at or below ymin_now is clear of the side walls (else no finite y is)
  double lo0 = -HUGE_VAL, hi0 = HUGE_VAL, lo1 = -HUGE_VAL, hi1 = HUGE_VAL, ybelow = -HUGE_VAL;
  if (wall_flag) {
    lo0 = w.clear_lo[0];
    hi0 = w.clear_hi[0];
    lo1 = w.clear_lo[1];
    hi1 = w.clear_hi[1];
    if (walls.ymin_flag) ybelow = w.ymin_now;
  }

  // run by run (grains at consecutive atom indices: after the spatial sort most grains lie in runs of ten or
  // more between wall particles), so that the atom index needs no load and the arrays are walked in step
  int ndeferred = 0;
  for (int r = 0; r < nrun; r++) {
    const int g0 = run_grain[r], len = run_grain[r + 1] - g0;
    const int k0 = 3 * run_atom[r];
    double *const xr = xx + k0;
    double *const vr = vv + k0;
    double *const fr = fw + k0;
    double *const wr = ww + k0;
    double *const tr = tw + k0;
    const double *const dtfm_r = dtfm_ + g0;
    const double *const dtirotate_r = dtirotate_ + g0;
    const double *const gforce_r = gforce_ + g0;
    for (int j = 0; j < len; j++) {
      const int k = 3 * j;
      if (CONSTRAIN) {
        vr[k + 2] = 0.0;
        fr[k + 2] = 0.0;
        wr[k] = 0.0;
        wr[k + 1] = 0.0;
        tr[k] = 0.0;
        tr[k + 1] = 0.0;
      }
      const double x0 = xr[k], x1 = xr[k + 1];
      // clear_of's test without branches (a -HUGE_VAL ybelow: x1 <= -inf only for x1 = -inf, never inside lo1)
      const bool clear = (x1 > lo1) & (x1 < hi1) & ((x1 <= ybelow) | ((x0 > lo0) & (x0 < hi0)));
      if (!clear) {
        deferred[ndeferred++] = g0 + j;
        continue;
      }
      const Pair2 f = load2(fr + k) + Pair2{-0.0, gforce_r[j]};
      store2(fr + k, f);
      verlet_2d<AHEAD, SPIN>(xr + k, vr + k, wr + k, tr + k, f, dtfm_r[j], dtirotate_r[j], dtv2);
    }
  }
  if (ndeferred) wall_grains_2d<AHEAD, SPIN>(ndeferred, w, a);
}

/* ----------------------------------------------------------------------
   the grains of final_merged_2d that may touch a wall (deferred_index): gravity, the walls, the update
------------------------------------------------------------------------- */

template <int AHEAD, int SPIN>
void FixShakerIntegrate::wall_grains_2d(int ndeferred, const WallState &w, const GrainArrays &a)
{
  const Pair2 dtv2 = {dtv, dtv};
  for (int d = 0; d < ndeferred; d++) {
    const int g = deferred_index[d];
    const int i = grain_index[g];
    const int k = 3 * i;
    a.f[k + 1] += gforce_cache[g];
    if (wall_flag) wall_contacts(i, w, a);
    verlet_2d<AHEAD, SPIN>(a.x + k, a.v + k, a.omega + k, a.torque + k, load2(a.f + k), dtfm_cache[g],
                           dtirotate_cache[g], dtv2);
  }
}

/* ----------------------------------------------------------------------
   3D, no other fix between the pair forces and this one: gravity and the flat walls (grain_forces without
   the 2D constraint), then the second half-step; AHEAD = 1: then the next step's first half-step as
   initial_integrate does it, on the same forces. As final_merged_2d: the grains clear of every wall run by
   run in a loop without calls, x and y as a Pair, the others afterwards (wall_grains_3d)
------------------------------------------------------------------------- */

template <int AHEAD, int SPIN> void FixShakerIntegrate::final_merged_3d(const WallState &w, const GrainArrays &a)
{
  double *const xx = a.x;
  double *const vv = a.v;
  double *const fw = a.f;
  double *const ww = a.omega;
  double *const tw = a.torque;
  int *const deferred = deferred_index;
  const int nrun = nrun_;
  const double dtv_ = dtv;

  // clear_of's box (without walls: every grain is clear; a NaN centre goes to wall_grains_3d, which then
  // does the same operations)
  double lo0 = -HUGE_VAL, hi0 = HUGE_VAL, lo1 = -HUGE_VAL, hi1 = HUGE_VAL, lo2 = -HUGE_VAL, hi2 = HUGE_VAL;
  double ybelow = -HUGE_VAL;
  if (wall_flag) {
    lo0 = w.clear_lo[0];
    hi0 = w.clear_hi[0];
    lo1 = w.clear_lo[1];
    hi1 = w.clear_hi[1];
    lo2 = w.clear_lo[2];
    hi2 = w.clear_hi[2];
    if (walls.ymin_flag) ybelow = w.ymin_now;
  }

  int ndeferred = 0;
  for (int r = 0; r < nrun; r++) {
    const int g0 = run_grain[r], len = run_grain[r + 1] - g0;
    const int k0 = 3 * run_atom[r];
    double *const xr = xx + k0;
    double *const vr = vv + k0;
    double *const fr = fw + k0;
    double *const wr = ww + k0;
    double *const tr = tw + k0;
    const double *const dtfm_r = dtfm_cache + g0;
    const double *const dtirotate_r = dtirotate_cache + g0;
    const double *const gforce_r = gforce_cache + g0;
    for (int j = 0; j < len; j++) {
      const int k = 3 * j;
      const double x0 = xr[k], x1 = xr[k + 1], x2 = xr[k + 2];
      // clear_of without branches, NaN coordinates included (a -HUGE_VAL ybelow: as ymin off)
      const bool clear = !(x1 <= lo1) & !(x1 >= hi1) & !(x2 <= lo2) & !(x2 >= hi2) &
          ((x1 <= ybelow) | ((x0 > lo0) & (x0 < hi0)));
      if (!clear) {
        deferred[ndeferred++] = g0 + j;
        continue;
      }
      const Pair2 f01 = load2(fr + k) + Pair2{-0.0, gforce_r[j]};
      store2(fr + k, f01);
      verlet_3d<AHEAD, SPIN>(xr + k, vr + k, wr + k, tr + k, f01, fr[k + 2], dtfm_r[j], dtirotate_r[j], dtv_);
    }
  }
  if (ndeferred) wall_grains_3d<AHEAD, SPIN>(ndeferred, w, a);
}

/* ----------------------------------------------------------------------
   the grains of final_merged_3d that may touch a wall (deferred_index): gravity, the walls, the update
------------------------------------------------------------------------- */

template <int AHEAD, int SPIN>
void FixShakerIntegrate::wall_grains_3d(int ndeferred, const WallState &w, const GrainArrays &a)
{
  for (int d = 0; d < ndeferred; d++) {
    const int g = deferred_index[d];
    const int i = grain_index[g];
    const int k = 3 * i;
    a.f[k + 1] += gforce_cache[g];
    if (wall_flag) wall_contacts(i, w, a);
    verlet_3d<AHEAD, SPIN>(a.x + k, a.v + k, a.omega + k, a.torque + k, load2(a.f + k), a.f[k + 2], dtfm_cache[g],
                           dtirotate_cache[g], dtv);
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
