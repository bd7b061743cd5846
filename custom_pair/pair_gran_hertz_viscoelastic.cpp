/* ----------------------------------------------------------------------
   shakerdeck: pair style gran/hertz/viscoelastic (see the header)

   pair_style gran/hertz/viscoelastic [limit_damping] [wall GROUP-ID] [wall_mass infinite|own]
                                      [torque physical|paper]
   pair_coeff I J Y nu B gamma_s mu

   torque paper is a DIAGNOSTIC, never the physical model: the torques as the paper prints them,
   M_i = F R_i and M_j = -F R_j, where the first sphere is the one with the lower atom ID (so that the
   result does not depend on the neighbor list or the processor count); that sphere keeps its physical
   torque, the other gets the opposite of its physical one.
------------------------------------------------------------------------- */

#include "pair_gran_hertz_viscoelastic.h"

#include "contact_coefficients.h"
#include "hertz_viscoelastic_kernel.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "utils.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

PairGranHertzViscoelastic::PairGranHertzViscoelastic(LAMMPS *lmp) :
    Pair(lmp), limit_damping(0), wall_mass_infinite(1), torque_paper(0), wall_groupbit(0), youngs(nullptr),
    poisson(nullptr), bdamp(nullptr), gamma_s(nullptr), mu(nullptr), y_reduced(nullptr),
    maxrad(nullptr), pairs(nullptr), npairs(-1), maxpairs(0), uniform(0), static_atoms(1), planar_only(0)
{
  single_enable = 0;
  restartinfo = 1;
  finitecutflag = 1;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
}

/* ---------------------------------------------------------------------- */

PairGranHertzViscoelastic::~PairGranHertzViscoelastic()
{
  memory->sfree(pairs);
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(youngs);
    memory->destroy(poisson);
    memory->destroy(bdamp);
    memory->destroy(gamma_s);
    memory->destroy(mu);
    memory->destroy(y_reduced);
    delete[] maxrad;
  }
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  if (domain->dimension == 2 && !torque_paper) {
    compute_2d(eflag);
    return;
  }

  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  if (neighbor->ago == 0 || npairs < 0)
    flatten_list();
  else if (!static_atoms)
    pair_factors();

  // the per-atom arrays are contiguous (nmax x 3): indexed flat, without row pointers; one loop over the flat
  // pairs, the forces and torques on i summed in registers and added when the next contact has another i (the
  // same additions in the same order as nested loops over ilist and the neighbours; see compute_2d)
  const bool any = atom->nmax > 0;
  const double *const xx = any ? x[0] : nullptr;
  const double *const vv = any ? v[0] : nullptr;
  const double *const ww = any ? omega[0] : nullptr;
  double *const ff = any ? f[0] : nullptr;
  double *const tt = any ? torque[0] : nullptr;

  // members in registers (ev_tally_xyz, a call, would make the compiler reload them after it)
  const int npairs_ = npairs, limit = limit_damping, paper = torque_paper, tally = evflag;
  int cur = -1;
  double fxi = 0.0, fyi = 0.0, fzi = 0.0, txi = 0.0, tyi = 0.0, tzi = 0.0;
  for (int p = 0; p < npairs_; p++) {
    const int i = pairs[p].i;
    const int j = pairs[p].j;
    const int i3 = 3 * i, j3 = 3 * j;

    // reject pairs out of contact before any square root or division
    const double delx = xx[i3] - xx[j3];
    const double dely = xx[i3 + 1] - xx[j3 + 1];
    const double delz = xx[i3 + 2] - xx[j3 + 2];
    const double rsq = delx * delx + dely * dely + delz * delz;
    const double radi = radius[i];
    const double radj = radius[j];
    const double radsum = radi + radj;
    if (rsq >= radsum * radsum) continue;
    if (i != cur) {
      if (cur >= 0) {
        ff[3 * cur] += fxi;
        ff[3 * cur + 1] += fyi;
        ff[3 * cur + 2] += fzi;
        tt[3 * cur] += txi;
        tt[3 * cur + 1] += tyi;
        tt[3 * cur + 2] += tzi;
      }
      cur = i;
      fxi = fyi = fzi = txi = tyi = tzi = 0.0;
    }

    const int itype = type[i];
    const int jtype = type[j];
    const double r = std::sqrt(rsq);
    const double rinv = 1.0 / r;

    // unit normal n pointing from i to j
    const double n[3] = {-delx * rinv, -dely * rinv, -delz * rinv};

    // compression and its rate: dxi/dt = (v_i - v_j) . n
    const double xi = radsum - r;
    const double vr[3] = {vv[i3] - vv[j3], vv[i3 + 1] - vv[j3 + 1], vv[i3 + 2] - vv[j3 + 2]};
    const double vnn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];

    // eq. (1), R_eff of eq. (2) computed at the list build
    const double a = HertzViscoelastic::contact_radius(pairs[p].reff, xi);
    double fn = HertzViscoelastic::normal_force(y_reduced[itype][jtype], a, xi, vnn, bdamp[itype][jtype]);
    if (limit && fn < 0.0) fn = 0.0;

    // eqs. (4) and (3): shear force on i, opposing the sliding velocity of the contact point
    double vt[3];
    const double vt_sq = HertzViscoelastic::sliding_velocity(vr, ww + i3, ww + j3, radi, radj, n, vt);
    const double s = HertzViscoelastic::shear_factor_viscous(pairs[p].viscous, vt_sq, mu[itype][jtype], fn);
    const double fs[3] = {s * vt[0], s * vt[1], s * vt[2]};

    // total force on i: normal part along -n (repulsion), plus shear; torques of the shear force
    const double fx = -fn * n[0] + fs[0];
    const double fy = -fn * n[1] + fs[1];
    const double fz = -fn * n[2] + fs[2];
    double tori[3], torj[3];
    if (!paper)
      HertzViscoelastic::contact_torques(radi, radj, n, fs, tori, torj);
    else if (tag[i] < tag[j])    // diagnostic: i is the paper's first sphere
      HertzViscoelastic::paper_torques(radi, radj, n, fs, tori, torj);
    else {    // j is first: its normal to i is -n and it feels -fs
      const double nj[3] = {-n[0], -n[1], -n[2]};
      const double fsj[3] = {-fs[0], -fs[1], -fs[2]};
      HertzViscoelastic::paper_torques(radj, radi, nj, fsj, torj, tori);
    }

    fxi += fx;
    fyi += fy;
    fzi += fz;
    txi += tori[0];
    tyi += tori[1];
    tzi += tori[2];

    if (newton_pair || j < nlocal) {
      ff[j3] -= fx;
      ff[j3 + 1] -= fy;
      ff[j3 + 2] -= fz;
      tt[j3] += torj[0];
      tt[j3 + 1] += torj[1];
      tt[j3 + 2] += torj[2];
    }

    if (tally) {
      const double evdwl = eflag ? HertzViscoelastic::elastic_energy(y_reduced[itype][jtype], a, xi) : 0.0;
      ev_tally_xyz(i, j, nlocal, newton_pair, evdwl, 0.0, fx, fy, fz, delx, dely, delz);
    }
  }
  if (cur >= 0) {
    ff[3 * cur] += fxi;
    ff[3 * cur + 1] += fyi;
    ff[3 * cur + 2] += fzi;
    tt[3 * cur] += txi;
    tt[3 * cur + 1] += tyi;
    tt[3 * cur + 2] += tzi;
  }
}

/* ----------------------------------------------------------------------
   dimension 2: every position, velocity and force lies in the xy plane (z = 0, as LAMMPS keeps it in 2d
   and fix enforce2d or shaker/integrate hold it), every spin along z. The same arithmetic as compute()
   with the terms that are zero in 2d left out (the x, y forces and the z torques come out identical),
   the z forces and x, y torques left untouched (they are zero).
------------------------------------------------------------------------- */

void PairGranHertzViscoelastic::compute_2d(int eflag)
{
  if (neighbor->ago == 0 || npairs < 0)
    flatten_list();
  else if (!static_atoms)
    pair_factors();
  if (uniform)
    loop_2d<1>(eflag);
  else
    loop_2d<0>(eflag);
}

/* ----------------------------------------------------------------------
   the 2d loop; UNIFORM = 1: the coefficients of type pair 1 1 hold for every pair (loaded once)
------------------------------------------------------------------------- */

template <int UNIFORM> void PairGranHertzViscoelastic::loop_2d(int eflag)
{
  const double *radius = atom->radius;
  const int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;

  const bool any = atom->nmax > 0;
  const double *const xx = any ? atom->x[0] : nullptr;
  const double *const vv = any ? atom->v[0] : nullptr;
  const double *const ww = any ? atom->omega[0] : nullptr;
  double *const ff = any ? atom->f[0] : nullptr;
  double *const tt = any ? atom->torque[0] : nullptr;
  const FlatPair *const list_ = pairs;
  const double y_reduced11 = y_reduced[1][1], bdamp11 = bdamp[1][1], mu11 = mu[1][1];
  // members in registers (ev_tally_xyz, a call, would make the compiler reload them after it)
  const int npairs_ = npairs, limit = limit_damping, tally = evflag;

  // one loop over the flat pairs (i, j) in the list's order; the sums on i are kept in registers and added
  // when the next contact has another i, so every force and torque gets the same additions in the same order
  // as in the two nested loops over ilist and each i's neighbours (bit for bit), without the inner loop's
  // exit (a few neighbours per atom: mispredicted more often than not)
  int cur = -1;
  double fxi = 0.0, fyi = 0.0, tzi = 0.0;
  for (int p = 0; p < npairs_; p++) {
    const int i = list_[p].i;
    const int j = list_[p].j;
    const int i3 = 3 * i, j3 = 3 * j;
    const double delx = xx[i3] - xx[j3];
    const double dely = xx[i3 + 1] - xx[j3 + 1];
    const double rsq = delx * delx + dely * dely;
    const double radi = radius[i];
    const double radj = radius[j];
    const double radsum = radi + radj;
    if (rsq >= radsum * radsum) continue;
    if (i != cur) {
      if (cur >= 0) {
        ff[3 * cur] += fxi;
        ff[3 * cur + 1] += fyi;
        tt[3 * cur + 2] += tzi;
      }
      cur = i;
      fxi = fyi = tzi = 0.0;
    }

    const int itype = UNIFORM ? 1 : type[i];
    const int jtype = UNIFORM ? 1 : type[j];
    const double yred = UNIFORM ? y_reduced11 : y_reduced[itype][jtype];
    const double r = std::sqrt(rsq);
    const double rinv = 1.0 / r;
    const double n0 = -delx * rinv, n1 = -dely * rinv;
    const double xi = radsum - r;
    const double vr0 = vv[i3] - vv[j3], vr1 = vv[i3 + 1] - vv[j3 + 1];
    const double vnn = vr0 * n0 + vr1 * n1;
    const double a = HertzViscoelastic::contact_radius(list_[p].reff, xi);
    double fn = HertzViscoelastic::normal_force(yred, a, xi, vnn, UNIFORM ? bdamp11 : bdamp[itype][jtype]);
    if (limit && fn < 0.0) fn = 0.0;
    double vt0, vt1;
    const double vt_sq = HertzViscoelastic::sliding_velocity_2d(vr0, vr1, radi * ww[i3 + 2] + radj * ww[j3 + 2],
                                                                n0, n1, vt0, vt1);
    const double s = HertzViscoelastic::shear_factor_viscous(list_[p].viscous, vt_sq,
                                                             UNIFORM ? mu11 : mu[itype][jtype], fn);
    const double fs0 = s * vt0, fs1 = s * vt1;
    const double fx = -fn * n0 + fs0;
    const double fy = -fn * n1 + fs1;
    const double t = HertzViscoelastic::contact_torque_2d(n0, n1, fs0, fs1);
    fxi += fx;
    fyi += fy;
    tzi += radi * t;
    if (newton_pair || j < nlocal) {
      ff[j3] -= fx;
      ff[j3 + 1] -= fy;
      tt[j3 + 2] += radj * t;
    }
    if (tally) {
      const double evdwl = eflag ? HertzViscoelastic::elastic_energy(yred, a, xi) : 0.0;
      ev_tally_xyz(i, j, nlocal, newton_pair, evdwl, 0.0, fx, fy, 0.0, delx, dely, 0.0);
    }
  }
  if (cur >= 0) {
    ff[3 * cur] += fxi;
    ff[3 * cur + 1] += fyi;
    tt[3 * cur + 2] += tzi;
  }
}

/* ----------------------------------------------------------------------
   the half neighbour list as flat pairs (i, j), in its own order (ilist, then each i's neighbours); rebuilt
   whenever the list was (neighbor->ago == 0: this step's build, in setup as in the run)
------------------------------------------------------------------------- */

void PairGranHertzViscoelastic::flatten_list()
{
  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  bigint n = 0;
  for (int ii = 0; ii < inum; ii++) n += numneigh[ilist[ii]];
  if (n > MAXSMALLINT / 2) error->one(FLERR, "Pair gran/hertz/viscoelastic: too many neighbour pairs ({})", n);
  if (n > maxpairs) {
    maxpairs = static_cast<int>(n);
    memory->sfree(pairs);
    pairs = static_cast<FlatPair *>(memory->smalloc(maxpairs * sizeof(FlatPair), "pair:pairs"));
  }
  npairs = 0;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      pairs[npairs].i = i;
      pairs[npairs].j = jlist[jj] & NEIGHMASK;
      npairs++;
    }
  }
  pair_factors();
}

/* ----------------------------------------------------------------------
   R_eff (eq. 2) and gamma_s m_eff (eq. 3) of every flat pair, as the loop would compute them per contact;
   redone at each list build (ghost radii and masses are sent only then), or each step where a fix adapt
   may change radii or masses in between
------------------------------------------------------------------------- */

void PairGranHertzViscoelastic::pair_factors()
{
  const double *radius = atom->radius;
  const double *rmass = atom->rmass;
  const int *type = atom->type;
  const int *mask = atom->mask;
  const int wallbit = wall_mass_infinite ? wall_groupbit : 0;
  for (int p = 0; p < npairs; p++) {
    const int i = pairs[p].i;
    const int j = pairs[p].j;
    const double meff =
        HertzViscoelastic::effective_mass(rmass[i], rmass[j], (mask[i] & wallbit) != 0, (mask[j] & wallbit) != 0);
    pairs[p].reff = HertzViscoelastic::effective_radius(radius[i], radius[j]);
    pairs[p].viscous = gamma_s[type[i]][type[j]] * meff;
  }
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  for (int i = 1; i < n; i++)
    for (int j = i; j < n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(youngs, n, n, "pair:youngs");
  memory->create(poisson, n, n, "pair:poisson");
  memory->create(bdamp, n, n, "pair:bdamp");
  memory->create(gamma_s, n, n, "pair:gamma_s");
  memory->create(mu, n, n, "pair:mu");
  memory->create(y_reduced, n, n, "pair:y_reduced");
  maxrad = new double[n];
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::settings(int narg, char **arg)
{
  limit_damping = 0;
  wall_mass_infinite = 1;
  torque_paper = 0;
  wall_group.clear();

  int iarg = 0;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "limit_damping") == 0) {
      limit_damping = 1;
      iarg++;
    } else if (strcmp(arg[iarg], "wall") == 0) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "pair_style gran/hertz/viscoelastic wall", error);
      wall_group = arg[iarg + 1];
      iarg += 2;
    } else if (strcmp(arg[iarg], "wall_mass") == 0) {
      if (iarg + 2 > narg)
        utils::missing_cmd_args(FLERR, "pair_style gran/hertz/viscoelastic wall_mass", error);
      if (strcmp(arg[iarg + 1], "infinite") == 0)
        wall_mass_infinite = 1;
      else if (strcmp(arg[iarg + 1], "own") == 0)
        wall_mass_infinite = 0;
      else
        error->all(FLERR, "Pair gran/hertz/viscoelastic: wall_mass must be 'infinite' or 'own', not '{}'",
                   arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "torque") == 0) {
      if (iarg + 2 > narg)
        utils::missing_cmd_args(FLERR, "pair_style gran/hertz/viscoelastic torque", error);
      if (strcmp(arg[iarg + 1], "physical") == 0)
        torque_paper = 0;
      else if (strcmp(arg[iarg + 1], "paper") == 0)
        torque_paper = 1;
      else
        error->all(FLERR, "Pair gran/hertz/viscoelastic: torque must be 'physical' or 'paper', not '{}'",
                   arg[iarg + 1]);
      iarg += 2;
    } else {
      error->all(FLERR,
                 "Pair gran/hertz/viscoelastic: unknown keyword '{}' (expected limit_damping, wall "
                 "GROUP-ID, wall_mass infinite|own, torque physical|paper)",
                 arg[iarg]);
    }
  }
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::coeff(int narg, char **arg)
{
  if (narg != 7)
    error->all(FLERR, "Pair gran/hertz/viscoelastic: pair_coeff needs I J Y nu B gamma_s mu (got {} args)",
               narg);
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  const HertzViscoelastic::ContactCoefficients c =
      HertzViscoelastic::read_contact_coefficients(lmp, "Pair gran/hertz/viscoelastic", arg + 2);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      youngs[i][j] = c.youngs;
      poisson[i][j] = c.poisson;
      bdamp[i][j] = c.bdamp;
      gamma_s[i][j] = c.gamma_s;
      mu[i][j] = c.mu;
      y_reduced[i][j] = c.y_reduced();
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients" + utils::errorurl(21));
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR,
               "Pair gran/hertz/viscoelastic requires per-atom radius, rmass, omega and torque: use "
               "atom_style sphere");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair gran/hertz/viscoelastic requires ghost atoms to store velocity: add "
                      "'comm_modify vel yes'");

  wall_groupbit = 0;
  if (!wall_group.empty()) {
    const int igroup = group->find(wall_group);
    if (igroup < 0)
      error->all(FLERR, "Pair gran/hertz/viscoelastic: wall group '{}' does not exist", wall_group);
    wall_groupbit = group->bitmask[igroup];
  }

  neighbor->add_request(this, NeighConst::REQ_SIZE);

  // the loop loads the coefficients once if every type pair has the same (e.g. pair_coeff * *)
  uniform = 1;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++)
      if (!setflag[i][j] || y_reduced[i][j] != y_reduced[1][1] || bdamp[i][j] != bdamp[1][1] ||
          gamma_s[i][j] != gamma_s[1][1] || mu[i][j] != mu[1][1])
        uniform = 0;

  // the per-pair factors are kept from one list build to the next unless radii or masses may change in between
  static_atoms = modify->get_fix_by_style("^adapt").empty() ? 1 : 0;
  npairs = -1;
  planar_only = (domain->dimension == 2 && !torque_paper) ? 1 : 0;

  // largest radius of each type, for the force cutoff (radius sum) of each type pair
  const int ntypes = atom->ntypes;
  auto *onerad = new double[ntypes + 1];
  for (int i = 0; i <= ntypes; i++) onerad[i] = 0.0;
  const double *radius = atom->radius;
  const int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++) onerad[type[i]] = MAX(onerad[type[i]], radius[i]);
  MPI_Allreduce(onerad + 1, maxrad + 1, ntypes, MPI_DOUBLE, MPI_MAX, world);
  delete[] onerad;

  // types without atoms yet get the largest radius of all
  double biggest = 0.0;
  for (int i = 1; i <= ntypes; i++) biggest = MAX(biggest, maxrad[i]);
  for (int i = 1; i <= ntypes; i++)
    if (maxrad[i] == 0.0) maxrad[i] = biggest;
}

/* ---------------------------------------------------------------------- */

double PairGranHertzViscoelastic::init_one(int i, int j)
{
  if (setflag[i][j] == 0)
    error->all(FLERR, "Pair gran/hertz/viscoelastic: no pair_coeff for types {} {} (coefficients are "
               "not mixed)", i, j);

  youngs[j][i] = youngs[i][j];
  poisson[j][i] = poisson[i][j];
  bdamp[j][i] = bdamp[i][j];
  gamma_s[j][i] = gamma_s[i][j];
  mu[j][i] = mu[i][j];
  y_reduced[j][i] = y_reduced[i][j];

  return maxrad[i] + maxrad[j];
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  for (int i = 1; i <= atom->ntypes; i++) {
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        fwrite(&youngs[i][j], sizeof(double), 1, fp);
        fwrite(&poisson[i][j], sizeof(double), 1, fp);
        fwrite(&bdamp[i][j], sizeof(double), 1, fp);
        fwrite(&gamma_s[i][j], sizeof(double), 1, fp);
        fwrite(&mu[i][j], sizeof(double), 1, fp);
      }
    }
  }
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::read_restart(FILE *fp)
{
  read_restart_settings(fp);
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++) {
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        double buf[5];
        if (me == 0) utils::sfread(FLERR, buf, sizeof(double), 5, fp, nullptr, error);
        MPI_Bcast(buf, 5, MPI_DOUBLE, 0, world);
        youngs[i][j] = buf[0];
        poisson[i][j] = buf[1];
        bdamp[i][j] = buf[2];
        gamma_s[i][j] = buf[3];
        mu[i][j] = buf[4];
        y_reduced[i][j] = buf[0] / (1.0 - buf[1] * buf[1]);
      }
    }
  }
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::write_restart_settings(FILE *fp)
{
  // bit 0: wall_mass infinite, bit 1: torque paper (restart files without bit 1 read as torque physical)
  const int flags = wall_mass_infinite | (torque_paper << 1);
  fwrite(&limit_damping, sizeof(int), 1, fp);
  fwrite(&flags, sizeof(int), 1, fp);
  const int n = static_cast<int>(wall_group.size());
  fwrite(&n, sizeof(int), 1, fp);
  if (n > 0) fwrite(wall_group.data(), sizeof(char), n, fp);
}

/* ---------------------------------------------------------------------- */

void PairGranHertzViscoelastic::read_restart_settings(FILE *fp)
{
  int n = 0, flags = 1;
  if (comm->me == 0) {
    utils::sfread(FLERR, &limit_damping, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &flags, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &n, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&limit_damping, 1, MPI_INT, 0, world);
  MPI_Bcast(&flags, 1, MPI_INT, 0, world);
  wall_mass_infinite = flags & 1;
  torque_paper = (flags >> 1) & 1;
  MPI_Bcast(&n, 1, MPI_INT, 0, world);
  std::string name(n, '\0');
  if (n > 0) {
    if (comm->me == 0) utils::sfread(FLERR, name.data(), sizeof(char), n, fp, nullptr, error);
    MPI_Bcast(name.data(), n, MPI_CHAR, 0, world);
  }
  wall_group = name;
}

/* ----------------------------------------------------------------------
   planar_only (dim 0): 1 where compute() writes only the x, y forces and the z torques (dimension 2, torque
   physical: the z forces and x, y torques keep the zeros of the force clearing), valid after init
------------------------------------------------------------------------- */

void *PairGranHertzViscoelastic::extract(const char *name, int &dim)
{
  dim = 0;
  if (strcmp(name, "planar_only") == 0) return static_cast<void *>(&planar_only);
  return nullptr;
}

/* ---------------------------------------------------------------------- */

double PairGranHertzViscoelastic::memory_usage()
{
  const double n = atom->ntypes + 1;
  return 8.0 * n * n * sizeof(double) + n * sizeof(double) + static_cast<double>(maxpairs) * sizeof(FlatPair);
}
