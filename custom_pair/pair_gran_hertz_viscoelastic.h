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

 protected:
  int limit_damping;        // 1: clamp the total normal force at >= 0
  int wall_mass_infinite;   // 1: wall particles have infinite mass in m_eff
  int torque_paper;         // 1: DIAGNOSTIC, the paper's printed torques (M_i = F R_i, M_j = -F R_j)
  std::string wall_group;   // group of driven wall particles ("" = none)
  int wall_groupbit;

  double **youngs, **poisson, **bdamp, **gamma_s, **mu;    // pair_coeff values
  double **y_reduced;                                      // Y / (1 - nu^2)
  double *maxrad;                                          // largest radius per type
  int *pair_ij;                                            // the neighbour list as flat pairs (i, j)
  int npairs, maxpairs;                                    // its length (-1: not built yet), its capacity

  void allocate();
  void compute_2d(int eflag);    // dimension 2, torque physical: the loop without its zero z terms
  void flatten_list();           // pair_ij from the neighbour list
};

}    // namespace LAMMPS_NS

#endif
