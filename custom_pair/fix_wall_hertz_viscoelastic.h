/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: fix wall/hertz/viscoelastic

   Flat walls (planes) that may move with a sinusoidal drive and act on the
   grains with the contact law of the pair style gran/hertz/viscoelastic
   (Salueña & Pöschel 1999, eqs. 1-4) in the limit of a flat, infinitely
   heavy wall: R_eff = R_i, m_eff = m_i, wall spin 0. Syntax: see the .cpp.
------------------------------------------------------------------------- */

#ifndef LMP_FIX_WALL_HERTZ_VISCOELASTIC_H
#define LMP_FIX_WALL_HERTZ_VISCOELASTIC_H

#include "fix.h"

namespace LAMMPS_NS {

class FixWallHertzViscoelastic : public Fix {
 public:
  FixWallHertzViscoelastic(class LAMMPS *, int, char **);

  int setmask() override;
  void init() override;
  void setup(int) override;
  void min_setup(int) override;
  void post_force(int) override;
  void min_post_force(int) override;
  double compute_scalar() override;
  void write_restart(FILE *) override;
  void restart(char *) override;

 protected:
  // one plane: coordinate `axis` (0 = x, 1 = y) at `position` (box units, before the drive);
  // `side` = +1 for a lo wall (normal +axis, into the box), -1 for a hi wall
  struct Plane {
    int axis;
    double side;
    double position;
  };
  static constexpr int MAXPLANES = 4;
  Plane planes[MAXPLANES];
  int nplanes;

  double y_reduced, bdamp, gamma_s, mu;    // Y/(1-nu^2) (dyn/cm^2), B (s), gamma_s (1/s), mu
  int limit_damping;                       // 1: clamp the total normal force at >= 0

  int ymin_flag;    // 1: x walls act only on centres above y = ymin (moved by a y drive)
  double ymin;

  int wiggle_dim;    // -1: walls at rest; 0 / 1: drive along x / y
  double amplitude, period, omega;    // cm, s, 1/s
  bigint time_origin;                 // step of the drive's phase 0

  double energy_local, energy_all;    // elastic energy of the wall contacts (erg)
  int energy_summed;

  void parse_plane(int axis, const char *lo, const char *hi);
  void wall_state(double &displacement, double &velocity) const;
};

}    // namespace LAMMPS_NS

#endif
