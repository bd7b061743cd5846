/* -*- c++ -*- ----------------------------------------------------------
   shakerdeck: the contact law of Salueña & Pöschel (1999), eqs. (1)-(4),
   as inline functions shared by every code path. cgs units.

   Normal (eq. 1):  F_N = Y/(1-nu^2) sqrt(R_eff) (2/3 xi^{3/2} + B sqrt(xi) dxi/dt)
   R_eff (eq. 2):   R_i R_j / (R_i + R_j)
   Shear (eq. 3):   |F_S| = min(gamma_s m_eff |v_rel|, mu |F_N|), opposing v_rel
   v_rel (eq. 4):   tangential velocity of the contact point, both spins included
   Torques:         R_i n x F_S on i, R_j n x F_S on j (n: unit normal from i to j)
   Paper torques:   DIAGNOSTIC ONLY (paper_torques): M_i = F R_i, M_j = -F R_j as the paper prints them,
                    the second sphere's torque negated (anti-damps its spin, depends on pair order)

   The Python twin is shakerdeck/model/contact.py; the pair style only loops and accumulates.
------------------------------------------------------------------------- */

#ifndef SHAKERDECK_HERTZ_VISCOELASTIC_KERNEL_H
#define SHAKERDECK_HERTZ_VISCOELASTIC_KERNEL_H

#include <cmath>

namespace HertzViscoelastic {

// eq. (2)
inline double effective_radius(double ri, double rj)
{
  return ri * rj / (ri + rj);
}

// m_eff of eq. (3); a particle with infinite mass (a driven wall particle) gives the other one's mass
inline double effective_mass(double mi, double mj, bool i_infinite, bool j_infinite)
{
  if (i_infinite && !j_infinite) return mj;
  if (j_infinite && !i_infinite) return mi;
  return mi * mj / (mi + mj);
}

// Hertz contact radius a = sqrt(R_eff xi); eq. (1) is Y* a (2/3 xi + B dxi/dt)
inline double contact_radius(double reff, double xi)
{
  return std::sqrt(reff * xi);
}

// eq. (1): normal force (positive = repulsive) from the contact radius a, compression xi > 0 and its rate
inline double normal_force(double y_reduced, double a, double xi, double xidot, double b)
{
  return y_reduced * a * (2.0 / 3.0 * xi + b * xidot);
}

// elastic energy whose derivative is the elastic part of eq. (1): 4/15 Y* sqrt(R_eff) xi^{5/2} = 4/15 Y* a xi^2
inline double elastic_energy(double y_reduced, double a, double xi)
{
  return 4.0 / 15.0 * y_reduced * a * xi * xi;
}

// eq. (3) as a factor s with F_S = s v_t (v_t: sliding velocity vector, |v_t|^2 = vt_sq):
// s = -gamma_s m_eff while gamma_s m_eff |v_t| <= mu |F_N| (viscous), else -mu |F_N| / |v_t| (Coulomb)
// (shear_factor_viscous: the same from viscous = gamma_s m_eff, for a loop that has it at hand)
inline double shear_factor_viscous(double viscous, double vt_sq, double mu, double fn)
{
  const double coulomb = mu * std::fabs(fn);
  if (viscous * viscous * vt_sq <= coulomb * coulomb) return -viscous;
  return -coulomb / std::sqrt(vt_sq);
}

inline double shear_factor(double gamma_s, double meff, double vt_sq, double mu, double fn)
{
  return shear_factor_viscous(gamma_s * meff, vt_sq, mu, fn);
}

// c = a x b
inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// eq. (4): vt = tangential part of the velocity of the contact point of i relative to that of j,
// vr + (R_i w_i + R_j w_j) x n, with vr = v_i - v_j and n the unit normal from i to j; returns |vt|^2
inline double sliding_velocity(const double *vr, const double *omegai, const double *omegaj, double radi,
                               double radj, const double *n, double *vt)
{
  const double w[3] = {radi * omegai[0] + radj * omegaj[0], radi * omegai[1] + radj * omegaj[1],
                       radi * omegai[2] + radj * omegaj[2]};
  double wxn[3];
  cross3(w, n, wxn);
  const double vc[3] = {vr[0] + wxn[0], vr[1] + wxn[1], vr[2] + wxn[2]};
  const double vcn = vc[0] * n[0] + vc[1] * n[1] + vc[2] * n[2];
  vt[0] = vc[0] - vcn * n[0];
  vt[1] = vc[1] - vcn * n[1];
  vt[2] = vc[2] - vcn * n[2];
  return vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
}

// eq. (4) in 2D (everything in the xy plane, spins along z): vr = (vr0, vr1), w = R_i w_i + R_j w_j (z
// components), n = (n0, n1); the same arithmetic as sliding_velocity without its terms that are zero in 2D
inline double sliding_velocity_2d(double vr0, double vr1, double w, double n0, double n1, double &vt0,
                                  double &vt1)
{
  const double vc0 = vr0 + -(w * n1);
  const double vc1 = vr1 + w * n0;
  const double vcn = vc0 * n0 + vc1 * n1;
  vt0 = vc0 - vcn * n0;
  vt1 = vc1 - vcn * n1;
  return vt0 * vt0 + vt1 * vt1;
}

// z component of n x fs in 2D: the torque of contact_torques is R_i times it on i and R_j times it on j
inline double contact_torque_2d(double n0, double n1, double fs0, double fs1)
{
  return n0 * fs1 - n1 * fs0;
}

// torques of the shear force fs (acting on i) about the centres: R_i n x fs on i and R_j n x fs on j
// (j's contact point is at -R_j n and it feels -fs, so both have the same sign)
inline void contact_torques(double radi, double radj, const double *n, const double *fs, double *torquei,
                            double *torquej)
{
  double t[3];
  cross3(n, fs, t);
  for (int k = 0; k < 3; k++) {
    torquei[k] = radi * t[k];
    torquej[k] = radj * t[k];
  }
}

// DIAGNOSTIC, not the physical law: the torques as the paper prints them, M_i = F R_i and M_j = -F R_j.
// Sphere i (the "first" one) gets its physical torque R_i n x fs, sphere j the opposite of its physical one.
inline void paper_torques(double radi, double radj, const double *n, const double *fs, double *torquei,
                          double *torquej)
{
  double t[3];
  cross3(n, fs, t);
  for (int k = 0; k < 3; k++) {
    torquei[k] = radi * t[k];
    torquej[k] = -radj * t[k];
  }
}

}    // namespace HertzViscoelastic

#endif
