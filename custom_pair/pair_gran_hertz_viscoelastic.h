/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: pair style gran/hertz/viscoelastic

   The exact contact law of Salueña & Pöschel (1999), "Convection in horizontally shaken granular material":
   viscoelastic Hertz normal force (eq. 1) and history-free Haff-Werner
   shear force (eq. 3) with the contact-point velocity of eq. (4). Keyword torque paper: a diagnostic
   with the torques as the paper prints them (see the .cpp).
------------------------------------------------------------------------- */

#ifndef LMP_PAIR_GRAN_HERTZ_VISCOELASTIC_H
#define LMP_PAIR_GRAN_HERTZ_VISCOELASTIC_H

#include "pair.h"

#include <string>

namespace LAMMPS_NS {

class PairGranHertzViscoelastic : public Pair {
 public:
  PairGranHertzViscoelastic(class LAMMPS *);
  ~PairGranHertzViscoelastic() override;

  void compute(int, int) override;
  void settings(int, char **) override;
  void coeff(int, char **) override;
  void init_style() override;
  double init_one(int, int) override;
  void write_restart(FILE *) override;
  void read_restart(FILE *) override;
  void write_restart_settings(FILE *) override;
  void read_restart_settings(FILE *) override;
  double memory_usage() override;
  void *extract(const char *, int &) override;

 protected:
  int limit_damping;        // 1: clamp the total normal force at >= 0
  int wall_mass_infinite;   // 1: wall particles have infinite mass in m_eff
  int torque_paper;         // 1: DIAGNOSTIC, the paper's printed torques (M_i = F R_i, M_j = -F R_j)
  std::string wall_group;   // group of driven wall particles ("" = none)
  int wall_groupbit;

  double **youngs, **poisson, **bdamp, **gamma_s, **mu;    // pair_coeff values
  double **y_reduced;                                      // Y / (1 - nu^2)
  double *maxrad;                                          // largest radius per type

  // one pair (i, j) of the neighbour list with the factors of eqs. (1) and (3) that depend only on the two
  // atoms' radii, masses, types and groups: R_eff and gamma_s m_eff (the same expressions the loop would
  // evaluate for each contact, computed once per list build)
  struct FlatPair {
    int i, j;
    double reff;       // eq. (2)
    double viscous;    // gamma_s m_eff of eq. (3)
  };
  FlatPair *pairs;            // the neighbour list as flat pairs, in its own order
  int npairs, maxpairs;       // its length (-1: not built yet), its capacity
  int uniform;                // 1: every type pair has the same coefficients (hoisted out of the loop)
  int static_atoms;           // 1: radii and masses change only between list builds (no fix adapt)
  int planar_only;            // 1: forces only along x, y and torques only along z are written (compute_2d)

  void allocate();
  void compute_2d(int eflag);    // dimension 2, torque physical: the loop without its zero z terms
  template <int UNIFORM> void loop_2d(int eflag);
  void flatten_list();           // pairs from the neighbour list
  void pair_factors();           // reff, viscous of every flat pair from the atoms' current values
};

}    // namespace LAMMPS_NS

#endif
