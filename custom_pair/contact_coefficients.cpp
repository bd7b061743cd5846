/* ----------------------------------------------------------------------
   shakerdeck: the contact coefficients' reading and checks (see contact_coefficients.h)
------------------------------------------------------------------------- */

#include "contact_coefficients.h"

#include "error.h"
#include "lammps.h"
#include "utils.h"

using namespace LAMMPS_NS;

namespace HertzViscoelastic {

ContactCoefficients read_contact_coefficients(LAMMPS *lmp, const std::string &style, char **arg)
{
  Error *error = lmp->error;
  ContactCoefficients c;
  c.youngs = utils::numeric(FLERR, arg[0], false, lmp);
  c.poisson = utils::numeric(FLERR, arg[1], false, lmp);
  c.bdamp = utils::numeric(FLERR, arg[2], false, lmp);
  c.gamma_s = utils::numeric(FLERR, arg[3], false, lmp);
  c.mu = utils::numeric(FLERR, arg[4], false, lmp);
  if (c.youngs <= 0.0) error->all(FLERR, "{}: Young modulus Y must be > 0, got {}", style, c.youngs);
  if (c.poisson <= -1.0 || c.poisson >= 0.5)
    error->all(FLERR, "{}: Poisson ratio nu must be in (-1, 0.5), got {}", style, c.poisson);
  if (c.bdamp < 0.0) error->all(FLERR, "{}: damping constant B must be >= 0, got {}", style, c.bdamp);
  if (c.gamma_s < 0.0) error->all(FLERR, "{}: shear damping gamma_s must be >= 0, got {}", style, c.gamma_s);
  if (c.mu < 0.0) error->all(FLERR, "{}: friction mu must be >= 0, got {}", style, c.mu);
  return c;
}

}    // namespace HertzViscoelastic
