// Hertz-Mindlin contact law with tangential history, Coulomb limit, restitution-based damping
// and rolling resistance (CDT, EPSD2), in the form of LIGGGHTS `model hertz tangential history`
// (normal_model_hertz.h, tangential_model_history.h, rolling_model_cdt.h / _epsd2.h), SPEC §2.
// One inline function of a pair's state, shared by the grain-grain and grain-wall loops.
#pragma once

#include <cmath>

#include "src/core_base/types.hpp"

namespace hdz {
namespace dem {

enum class RollingModel : int { none = 0, cdt = 1, epsd2 = 2 };

/// Material constants of one pair type (grain-grain or grain-wall), already mixed.
struct PairCoeff {
  double E_eff = 0;  ///< E*, 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2
  double G_eff = 0;  ///< G*, 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2
  double beta = 0;   ///< ln e / sqrt(ln^2 e + pi^2)  (negative for e < 1, 0 for e = 1)
  double mu = 0;     ///< sliding friction
  double mu_r = 0;   ///< rolling friction
};

inline double mixed_E(double E1, double nu1, double E2, double nu2) {
  return 1.0 / ((1 - nu1 * nu1) / E1 + (1 - nu2 * nu2) / E2);
}
inline double mixed_G(double E1, double nu1, double E2, double nu2) {
  return 1.0 / (2 * (2 - nu1) * (1 + nu1) / E1 + 2 * (2 - nu2) * (1 + nu2) / E2);
}
/// LIGGGHTS' damping coefficient from the restitution coefficient (Tsuji/Antypov form).
inline double restitution_beta(double e) {
  if (e >= 1.0) return 0.0;
  const double le = std::log(e);
  return le / std::sqrt(le * le + M_PI * M_PI);
}

/// Energy dissipated in one step by one contact [J].
struct Dissipation {
  double normal = 0, sliding = 0, rolling = 0;
};

/// Elastic energy stored in one contact [J] (docs/dem.md, "Energy").
struct ElasticEnergy {
  double normal = 0, tangential = 0, rolling = 0;
  KOKKOS_INLINE_FUNCTION double total() const { return normal + tangential + rolling; }
};

/// Hertz normal spring: the potential of the elastic force k_n delta = (4/3) E* sqrt(R*) delta^{3/2},
/// int_0^delta (4/3) E* sqrt(R*) s^{3/2} ds = (8/15) E* sqrt(R*) delta^{5/2} = (2/5) k_n delta^2.
KOKKOS_INLINE_FUNCTION double hertz_normal_energy(double E_eff, double reff, double delta) {
  if (!(delta > 0.0)) return 0.0;
  return (8.0 / 15.0) * E_eff * math::sqrt(reff * delta) * delta * delta;
}

/// Tangential spring xi (after the Coulomb rescaling of the step): |F_t,spring|^2 / (2 k_t) =
/// k_t |xi|^2 / 2 with k_t = 8 G* sqrt(R* delta) at the current overlap. The loss on the cone
/// is counted as sliding dissipation when it happens (hertz_mindlin), not here.
KOKKOS_INLINE_FUNCTION double tangential_spring_energy(double G_eff, double reff, double delta,
                                                       const Vec3& shear) {
  if (!(delta > 0.0)) return 0.0;
  const double kt = 8.0 * G_eff * math::sqrt(reff * delta);
  return 0.5 * kt * dot(shear, shear);
}

/// EPSD2 rolling spring (the stored torque M_r): |M_r|^2 / (2 k_r), k_r = k_t R*^2.
KOKKOS_INLINE_FUNCTION double rolling_spring_energy(double G_eff, double reff, double delta,
                                                    const Vec3& roll) {
  if (!(delta > 0.0)) return 0.0;
  const double kr = 8.0 * G_eff * math::sqrt(reff * delta) * reff * reff;
  return 0.5 * dot(roll, roll) / kr;
}

/// The three stored energies of one contact in touch; `roll` counts only for EPSD2 (CDT stores none).
KOKKOS_INLINE_FUNCTION ElasticEnergy contact_elastic_energy(const PairCoeff& c, double reff, double delta,
                                                            RollingModel rolling, const Vec3& shear,
                                                            const Vec3& roll) {
  ElasticEnergy e;
  e.normal = hertz_normal_energy(c.E_eff, reff, delta);
  e.tangential = tangential_spring_energy(c.G_eff, reff, delta, shear);
  if (rolling == RollingModel::epsd2) e.rolling = rolling_spring_energy(c.G_eff, reff, delta, roll);
  return e;
}

/// What one contact contributes: force on i (the force on j is -F), torques on i and j.
///
/// Dissipation is reported two ways. `diss` is the loss of the step evaluated with the
/// velocities the law sees (the half-step velocities of velocity Verlet: a rectangle rule, first
/// order in dt). The parts that are rate forces — `fn_damp`, `ft_damp`, `m_rate` — are also
/// returned as forces, so that the solver can count their work with the end-of-step velocities
/// (W = F . v_{n+1} dt is exactly the kinetic energy they remove over the step's two half kicks);
/// `cap` is the loss where a spring is cut back to its limit (the slip cone, the EPSD2 cap), which
/// is not a rate force.
struct ContactResult {
  Vec3 F, Ti, Tj;
  Dissipation diss;
  double fn_elastic = 0;  ///< k_n delta, the elastic normal force [N]
  double fn_damp = 0;     ///< normal damping force on i along en, -gamma_n v_n [N]
  Vec3 ft_damp;           ///< tangential damping force on i while sticking, -gamma_t v_t [N] (0 in slip)
  Vec3 m_rate;            ///< CDT rolling torque on i [N m] (0 for EPSD2, which is a spring)
  Dissipation cap;        ///< spring cut-back losses: sliding (slip cone), rolling (EPSD2 cap) [J]
};

/// The pair's kinematic state at the contact. en points from j to i (wall: from the wall
/// contact point to the grain centre); delta > 0 is the overlap. A wall is j with rj = 0,
/// vj = wj = 0 and reff = ri, meff = mi (infinite radius and mass).
struct ContactState {
  Vec3 en;
  double delta;
  double reff, meff;
  double ri, rj;
  Vec3 vi, vj, wi, wj;
};

/// Hertz-Mindlin force of one contact in touch (delta > 0). `shear` is the tangential spring
/// xi, `roll` the EPSD2 rolling spring torque; both updated in place (history slots).
// Force-inlined: it sits in the innermost loop (measured: a call costs ~20 % of the step).
KOKKOS_FORCEINLINE_FUNCTION ContactResult hertz_mindlin(const PairCoeff& c, const ContactState& s, double dt,
                                                        RollingModel rolling, Vec3& shear, Vec3& roll) {
  ContactResult out;
  const Vec3 en = s.en;
  // Stiffness and damping (SPEC §2; LIGGGHTS normal_model_hertz.h).
  const double sqrtval = math::sqrt(s.reff * s.delta);
  const double Sn = 2.0 * c.E_eff * sqrtval;
  const double St = 8.0 * c.G_eff * sqrtval;
  const double kn = (4.0 / 3.0) * c.E_eff * sqrtval;
  const double kt = St;
  constexpr double sqrt_five_sixths = 0.91287092917527685576;
  const double gamman = -2.0 * sqrt_five_sixths * c.beta * math::sqrt(Sn * s.meff);
  const double gammat = -2.0 * sqrt_five_sixths * c.beta * math::sqrt(St * s.meff);

  // Relative velocity of i with respect to j: at the centres, then at the contact point.
  const Vec3 vr = s.vi - s.vj;
  const double vn = dot(vr, en);
  const Vec3 vt = vr - vn * en;
  const Vec3 vtr = vt + cross(en, s.ri * s.wi + s.rj * s.wj);

  // Normal force: elastic + damping; no clamp of the (rare) attractive end, as LIGGGHTS'
  // default (limitForce off).
  const double fn_el = kn * s.delta;
  const double Fn = fn_el - gamman * vn;
  out.fn_elastic = fn_el;
  out.fn_damp = -gamman * vn;
  out.diss.normal = gamman * vn * vn * dt;

  // Tangential spring: integrate, then project onto the current tangent plane.
  shear = shear + dt * vtr;
  shear = shear - dot(shear, en) * en;
  const double shrmag = norm(shear);
  Vec3 Ft = -kt * shear;
  const double Ft_shear = kt * shrmag;
  const double Ft_friction = c.mu * math::fabs(Fn);
  if (Ft_shear > Ft_friction) {
    // Coulomb slip: force on the cone, spring rescaled so that it carries that force.
    if (shrmag != 0.0) {
      const double ratio = Ft_friction / Ft_shear;
      Ft = ratio * Ft;
      shear = (-1.0 / kt) * Ft;
      out.diss.sliding = Ft_friction * (Ft_shear - Ft_friction) / kt;
      out.cap.sliding = out.diss.sliding;
    } else {
      Ft = Vec3{};
    }
  } else {
    out.ft_damp = -gammat * vtr;
    Ft = Ft + out.ft_damp;
    out.diss.sliding = gammat * dot(vtr, vtr) * dt;  // tangential damping while sticking
  }

  out.F = Fn * en + Ft;
  // Torques of the tangential force about each centre: lever -ri en for i, +rj en for j.
  const Vec3 ent = cross(en, Ft);
  out.Ti = -s.ri * ent;
  out.Tj = -s.rj * ent;

  // Rolling resistance on the relative angular velocity, torsion removed.
  if (rolling == RollingModel::cdt) {
    // LIGGGHTS rolling_model_cdt.h: M_r = mu_r R* (k_n delta) w_rel/|w_rel|, tangential part.
    const Vec3 wr = s.wi - s.wj;
    const double wrmag = norm(wr);
    if (wrmag > 0.0) {
      Vec3 M = (c.mu_r * fn_el * s.reff / wrmag) * wr;
      M = M - dot(M, en) * en;
      out.Ti = out.Ti - M;
      out.Tj = out.Tj + M;
      out.m_rate = -1.0 * M;
      out.diss.rolling = dot(M, wr) * dt;
    }
  } else if (rolling == RollingModel::epsd2) {
    // Elastic-plastic spring-dashpot (Iwashita & Oda; LIGGGHTS epsd2): k_r = k_t R*^2,
    // torque capped at mu_r R* k_n delta.
    Vec3 wr = s.wi - s.wj;
    wr = wr - dot(wr, en) * en;
    const double kr = kt * s.reff * s.reff;
    roll = roll - dot(roll, en) * en;  // keep the spring in the tangent plane
    roll = roll - (kr * dt) * wr;
    const double Mmax = c.mu_r * fn_el * s.reff;
    const double Mmag = norm(roll);
    if (Mmag > Mmax) {
      const double ratio = Mmax / Mmag;
      out.diss.rolling = Mmax * (Mmag - Mmax) / kr;
      out.cap.rolling = out.diss.rolling;
      roll = ratio * roll;
    }
    out.Ti = out.Ti + roll;
    out.Tj = out.Tj - roll;
  }
  return out;
}

}  // namespace dem
}  // namespace hdz
