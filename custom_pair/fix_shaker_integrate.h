/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: fix shaker/integrate

   One fix for the whole per-step bookkeeping of a shaken granular bed: velocity-Verlet of the grains
   (as fix nve/sphere, optionally its disc inertia, or fix nve), gravity (as fix gravity), the 2D
   constraint (as fix enforce2d), flat walls of the contact law of gran/hertz/viscoelastic (as fix
   wall/hertz/viscoelastic, same code: flat_walls.h) and the sinusoidal drive of the wall particles (as
   fix move wiggle). Syntax: see the .cpp.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_SHAKER_INTEGRATE_H
#define LMP_FIX_SHAKER_INTEGRATE_H

#include "fix.h"
#include "flat_walls.h"

#include <cstring>
#include <string>

namespace LAMMPS_NS {

class FixShakerIntegrate : public Fix {
 public:
  FixShakerIntegrate(class LAMMPS *, int, char **);
  ~FixShakerIntegrate() override;

  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  double compute_scalar() override;
  double memory_usage() override;

  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int maxsize_restart() override;
  int size_restart(int) override;

 protected:
  double dtv, dtf;      // dt and dt/2 (ftm2v included)
  double inertia;       // moment of inertia prefactor: 0.4 (sphere) or 0.5 (disc)
  int spin;             // 1: integrate omega (nve/sphere), 0: translation only (nve)
  int gravity_flag;     // 1: gravity along -y
  double yacc;          // gravity's y acceleration (cm/s^2, negative)
  int planar;           // 1: 2D constraint on the grains (dimension 2)

  int wall_flag;                          // 1: flat walls given
  HertzViscoelastic::FlatWalls walls;     // planes, material, ymin (flat_walls.h)

  int wiggle_flag;             // 1: drive the wall particles and the flat walls
  std::string wiggle_group;    // group of the driven wall particles
  int wiggle_groupbit;
  int wiggle_dim;              // 0 / 1: drive along x / y
  double amplitude, period, omega_drive;    // cm, s, 1/s
  bigint time_origin;                       // step of the drive's phase 0

  double **xoriginal;    // unwrapped positions of the driven atoms when this fix was defined

  // the local grains and driven atoms in the order of the atom arrays, and dt/2 / m and dt/2 / (inertia r^2 m)
  // of each grain (by its place in grain_index): the same divisions fix nve/sphere performs each step, done
  // once per neighbour-list build (atoms are reordered and migrate only then); no mask test in the loops
  int *grain_index, *driven_index;
  int *deferred_index;    // scratch: the grains near a wall, in final_merged_2d / _3d
  int ngrain, ndriven;
  double *dtfm_cache, *dtirotate_cache;
  double *gforce_cache;    // the force fix gravity adds to f_y of each grain (m g_y; -0.0 without gravity)
  double *rmass_seen, *radius_seen;    // the mass and radius the factors of each slot were computed from
  // the grains as runs of consecutive atom indices: run r starts at atom run_atom[r], grain slot run_grain[r],
  // and ends before slot run_grain[r + 1]
  int *run_atom, *run_grain;
  int nrun_;
  int ncache, maxcache;
  double rmax_local;    // largest radius of the local grains (at the last cache_factors)
  void cache_factors();
  void remap_driven(int, double, double, double);

  // 1: no other fix acts between the pair forces and the second half-step, so final_integrate applies
  // the per-grain forces itself in its loop (the same operations in the same order, one pass fewer)
  int merged;

  // 1: the last final_integrate also did this step's first half-step of the grains, in the same loop (the
  // same operations on the same forces; allowed where nothing reads or changes the atoms in between)
  int ahead;
  int ahead_allowed() const;

  // 1 (2D, merged): v_z, f_z, omega_x,y and torque_x,y of every grain are zero (+0.0) at each post_force
  // without the 2D constraint's stores (see setup), which are then left out
  int planar_quiet;

  struct WallState {
    double position[HertzViscoelastic::FlatWalls::MAXPLANES];
    double ymin_now;
    double vwall[3];
    double clear_lo[3], clear_hi[3];    // grains centred inside touch no flat wall
  };
  void wall_state(WallState &) const;

  // the per-atom arrays, flat (nmax x 3 contiguous), fetched once per loop
  struct GrainArrays {
    double *x, *v, *f, *omega, *torque;
    const double *radius, *rmass;
  };
  GrainArrays grain_arrays() const;
  inline void grain_forces(int, const WallState &, const GrainArrays &);
  void wall_contacts(int, const WallState &, const GrainArrays &);
  template <int AHEAD, int CONSTRAIN, int SPIN> void final_merged_2d(const WallState &, const GrainArrays &);
  template <int AHEAD, int SPIN> void wall_grains_2d(int, const WallState &, const GrainArrays &);
  template <int AHEAD, int SPIN> void final_merged_3d(const WallState &, const GrainArrays &);
  template <int AHEAD, int SPIN> void wall_grains_3d(int, const WallState &, const GrainArrays &);

  // two doubles as one SIMD value (GCC/Clang vector extension: SSE2 on x86-64, NEON on aarch64); each
  // arithmetic operation acts on both halves as the scalar operation does
  typedef double Pair2 __attribute__((vector_size(16)));
  static inline Pair2 load2(const double *p)
  {
    Pair2 r;
    std::memcpy(&r, p, sizeof(r));
    return r;
  }
  static inline void store2(double *p, Pair2 r) { std::memcpy(p, &r, sizeof(r)); }

  // the second half-step of one 2D grain (x, y of its velocity from the force f), in final_merged_2d; AHEAD = 1:
  // then the next step's first half-step too (velocity, position, spin), on the same forces; dtv2 = {dt, dt}
  template <int AHEAD, int SPIN>
  static inline void verlet_2d(double *xi, double *vi, double *omegai, const double *torquei, Pair2 f,
                               double dtfm, double dtirotate, Pair2 dtv2)
  {
    const Pair2 kick = dtfm * f;
    const Pair2 v = load2(vi) + kick;
    if (AHEAD) {
      const Pair2 u = v + kick;
      const Pair2 x = load2(xi) + dtv2 * u;
      store2(vi, u);
      store2(xi, x);
      if (SPIN) {
        const double t2 = torquei[2];
        const double w2 = omegai[2] + dtirotate * t2;
        omegai[2] = w2 + dtirotate * t2;
      }
    } else {
      store2(vi, v);
      if (SPIN) omegai[2] += dtirotate * torquei[2];
    }
  }

  // the same for a 3D grain: x and y as a Pair (f01), z (f2) alone; dtv = dt
  template <int AHEAD, int SPIN>
  static inline void verlet_3d(double *xi, double *vi, double *omegai, const double *torquei, Pair2 f01, double f2,
                               double dtfm, double dtirotate, double dtv)
  {
    const Pair2 kick01 = dtfm * f01;
    const double kick2 = dtfm * f2;
    const Pair2 v01 = load2(vi) + kick01;
    const double v2 = vi[2] + kick2;
    if (AHEAD) {
      const Pair2 u01 = v01 + kick01;
      const double u2 = v2 + kick2;
      const Pair2 x01 = load2(xi) + dtv * u01;
      const double x2 = xi[2] + dtv * u2;
      store2(vi, u01);
      vi[2] = u2;
      store2(xi, x01);
      xi[2] = x2;
      if (SPIN) {
        kick_spin(omegai, torquei, dtirotate);
        kick_spin(omegai, torquei, dtirotate);
      }
    } else {
      store2(vi, v01);
      vi[2] = v2;
      if (SPIN) kick_spin(omegai, torquei, dtirotate);
    }
  }

  // omega += dt/2 torque / I (fix nve/sphere), loads before stores
  static inline void kick_spin(double *omegai, const double *torquei, double dtirotate)
  {
    const double w0 = omegai[0] + dtirotate * torquei[0];
    const double w1 = omegai[1] + dtirotate * torquei[1];
    const double w2 = omegai[2] + dtirotate * torquei[2];
    omegai[0] = w0;
    omegai[1] = w1;
    omegai[2] = w2;
  }

  double energy_local, energy_all;    // elastic energy of the flat-wall contacts (erg)
  int energy_summed;
};

}    // namespace LAMMPS_NS

#endif
