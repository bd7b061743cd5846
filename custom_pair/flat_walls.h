/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: flat walls (planes) of the contact law of gran/hertz/viscoelastic, shared by
   fix wall/hertz/viscoelastic and fix shaker/integrate

   Each wall is a half-space: a grain i of radius R_i whose centre lies a signed distance d from the
   plane (d > 0 on the box side) is compressed by xi = R_i - d > 0 (a grain wholly beyond the plane,
   xi >= 2 R_i, e.g. one that passed below ymin, is left alone). With the wall normal n (into the box)
   and v_w the wall velocity, eqs. (1)-(4) apply with R_eff = R_i, m_eff = m_i (the wall is infinitely
   heavy), dxi/dt = -(v_i - v_w).n, and the sliding velocity of the contact point r_i - R_i n relative
   to the wall (wall spin 0); the shear force gives the torque -R_i n x F_S on i. The formulas are those
   of hertz_viscoelastic_kernel.h; this header only walks the planes.
------------------------------------------------------------------------- */

#ifndef SHAKERDECK_FLAT_WALLS_H
#define SHAKERDECK_FLAT_WALLS_H

#include "hertz_viscoelastic_kernel.h"

namespace HertzViscoelastic {

struct FlatWalls {
  // one plane: coordinate `axis` (0 = x, 1 = y, 2 = z) at `position` (box units, before the drive);
  // `side` = +1 for a lo wall (normal +axis, into the box), -1 for a hi wall
  struct Plane {
    int axis;
    double side;
    double position;
  };
  static constexpr int MAXPLANES = 6;
  Plane planes[MAXPLANES];
  int nplanes = 0;

  double y_reduced = 0.0, bdamp = 0.0, gamma_s = 0.0, mu = 0.0;    // Y/(1-nu^2), B, gamma_s, mu
  int limit_damping = 0;                                            // 1: clamp the normal force at >= 0
  int ymin_flag = 0;    // 1: x walls act only on centres above y = ymin (moved by a y drive); z walls always act
  double ymin = 0.0;

  // plane positions and ymin displaced by `displacement` along `dim` (-1: walls at rest)
  void displaced(int dim, double displacement, double *position, double &ymin_now) const
  {
    ymin_now = ymin + (dim == 1 ? displacement : 0.0);
    for (int k = 0; k < nplanes; k++)
      position[k] = planes[k].position + (planes[k].axis == dim ? displacement : 0.0);
  }

  // the box inside which a grain of radius <= rmax touches no plane (see clear_of for ymin); a margin
  // of 1e-9 rmax keeps round-off in the planes' own test from ever mattering
  void clear_box(double rmax, const double *position, double *lo, double *hi) const
  {
    const double reach = rmax * (1.0 + 1e-9);
    lo[0] = lo[1] = lo[2] = -HUGE_VAL;
    hi[0] = hi[1] = hi[2] = HUGE_VAL;
    for (int k = 0; k < nplanes; k++) {
      const int axis = planes[k].axis;
      if (planes[k].side > 0.0)
        lo[axis] = std::fmax(lo[axis], position[k] + reach);
      else
        hi[axis] = std::fmin(hi[axis], position[k] - reach);
    }
  }

  // whether a grain centred at x is inside that box, i.e. no plane can touch it
  bool clear_of(const double *x, const double *lo, const double *hi, double ymin_now) const
  {
    if (x[1] <= lo[1] || x[1] >= hi[1]) return false;
    if (x[2] <= lo[2] || x[2] >= hi[2]) return false;
    if (ymin_flag && x[1] <= ymin_now) return true;
    return x[0] > lo[0] && x[0] < hi[0];
  }

  // add the forces and torques of every plane on one grain (x, v, omega, radius, mass); planes at
  // `position`, walls moving with `vwall`; adds the elastic energy of its wall contacts to `energy`
  void apply(const double *x, const double *v, const double *omega, double radi, double massi, double *f,
             double *torque, const double *position, double ymin_now, const double *vwall,
             double &energy) const
  {
    static constexpr double NO_SPIN[3] = {0.0, 0.0, 0.0};
    for (int k = 0; k < nplanes; k++) {
      const int axis = planes[k].axis;
      const double side = planes[k].side;
      if (axis == 0 && ymin_flag && x[1] <= ymin_now) continue;

      const double xi = radi - side * (x[axis] - position[k]);
      if (xi <= 0.0 || xi >= 2.0 * radi) continue;

      // as in the pair style, n points from the grain to the other body: here n = -side e_axis
      double n[3] = {0.0, 0.0, 0.0};
      n[axis] = -side;

      // dxi/dt = (v_i - v_wall) . n
      const double vr[3] = {v[0] - vwall[0], v[1] - vwall[1], v[2] - vwall[2]};
      const double vnn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];

      // eq. (1) with R_eff = R_i
      const double a = contact_radius(radi, xi);
      double fn = normal_force(y_reduced, a, xi, vnn, bdamp);
      if (limit_damping && fn < 0.0) fn = 0.0;

      // eqs. (4) and (3): the wall does not spin, m_eff = m_i (infinitely heavy wall)
      double vt[3];
      const double vt_sq = sliding_velocity(vr, omega, NO_SPIN, radi, 0.0, n, vt);
      const double s = shear_factor(gamma_s, massi, vt_sq, mu, fn);
      const double fs[3] = {s * vt[0], s * vt[1], s * vt[2]};

      // normal part along -n (repulsion), plus shear; torque of the shear force at r_i + R_i n
      double tori[3], torwall[3];
      contact_torques(radi, 0.0, n, fs, tori, torwall);
      f[0] += -fn * n[0] + fs[0];
      f[1] += -fn * n[1] + fs[1];
      f[2] += -fn * n[2] + fs[2];
      torque[0] += tori[0];
      torque[1] += tori[1];
      torque[2] += tori[2];

      energy += elastic_energy(y_reduced, a, xi);
    }
  }
};

}    // namespace HertzViscoelastic

#endif
