/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: the five coefficients Y nu B gamma_s mu of eqs. (1)-(4), read and checked in one place for
   the pair style's pair_coeff and the flat walls of fix wall/hertz/viscoelastic and fix shaker/integrate
   (the same limits and the same error messages, each naming its command)
------------------------------------------------------------------------- */

#ifndef SHAKERDECK_CONTACT_COEFFICIENTS_H
#define SHAKERDECK_CONTACT_COEFFICIENTS_H

#include <string>

namespace LAMMPS_NS {
class LAMMPS;
}

namespace HertzViscoelastic {

struct ContactCoefficients {
  double youngs;     // Young's modulus Y (dyn/cm^2), > 0
  double poisson;    // Poisson's ratio nu, in (-1, 0.5)
  double bdamp;      // dissipative constant B (s), >= 0
  double gamma_s;    // shear damping (1/s), >= 0
  double mu;         // Coulomb friction coefficient, >= 0

  // Y* = Y / (1 - nu^2) of eq. (1)
  double y_reduced() const { return youngs / (1.0 - poisson * poisson); }
};

// Y nu B gamma_s mu at arg[0..4], checked (one LAMMPS error naming `style`, e.g. "Pair gran/hertz/viscoelastic")
ContactCoefficients read_contact_coefficients(LAMMPS_NS::LAMMPS *lmp, const std::string &style, char **arg);

}    // namespace HertzViscoelastic

#endif
