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
#include "flat_walls.h"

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
  HertzViscoelastic::FlatWalls walls;    // planes, material, ymin (flat_walls.h)

  int wiggle_dim;    // -1: walls at rest; 0 / 1: drive along x / y
  double amplitude, period, omega;    // cm, s, 1/s
  bigint time_origin;                 // step of the drive's phase 0

  double energy_local, energy_all;    // elastic energy of the wall contacts (erg)
  int energy_summed;

  void wall_state(double &displacement, double &velocity) const;
};

}    // namespace LAMMPS_NS

#endif
