/* ----------------------------------------------------------------------
   normal model hertz/brilliantov: viscoelastic Hertz contact (Brilliantov,
   Spahn, Hertzsch & Poeschel, Phys. Rev. E 53, 5382, 1996), clipped so that
   it never pulls. Part of the cascade-chain project (docs/liggghts.md), for
   LIGGGHTS 3.8.0; written by the project, in the form of LIGGGHTS's own
   normal_model_*.h headers. Distributed under the GPL, version 2 or later,
   as LIGGGHTS.

   With the overlap xi = r_i + r_j - r and its rate xi_dot = -v_n:

       F_n = max(0, rho xi^(3/2) + (3/2) A rho sqrt(xi) xi_dot)   (repulsive)
       rho = (4/3) E* sqrt(R_eff),  1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j
       R_eff = r_i r_j / (r_i + r_j)  (a wall: r_i)

   For one material rho = 2 E sqrt(R_eff) / (3 (1 - nu^2)), evaluated in
   that form (the project's contact-laws/hertz.py, the same rounding).
   Properties (fix property/global, SI): youngsModulus, poissonsRatio
   (peratomtype) and dissipativeConstant (peratomtypepair, A in s). The
   tangential stiffness for a tangential model with history is Mindlin's
   k_t = 8 G* sqrt(R_eff xi), without tangential damping.
------------------------------------------------------------------------- */

#ifdef NORMAL_MODEL
NORMAL_MODEL(HERTZ_BRILLIANTOV,hertz/brilliantov,5)
#else
#ifndef NORMAL_MODEL_HERTZ_BRILLIANTOV_H_
#define NORMAL_MODEL_HERTZ_BRILLIANTOV_H_
#include "contact_models.h"
#include "normal_model_base.h"
#include "global_properties.h"
#include "error.h"
#include <algorithm>
#include <cmath>

namespace MODEL_PARAMS
{
  // A (s) of every pair of atom types; finite and >= 0
  inline static MatrixProperty* createDissipativeConstantBrilliantov(PropertyRegistry & registry,
                                                                     const char * caller, bool)
  {
    MatrixProperty * m = MODEL_PARAMS::createPerTypePairProperty(registry, "dissipativeConstant", caller);
    const int max_type = registry.max_type();
    for (int i = 1; i <= max_type; i++)
      for (int j = 1; j <= max_type; j++)
        if (!(m->data[i][j] >= 0.0 && m->data[i][j] < 1e300))
          registry.getLAMMPS()->error->all(FLERR, "model hertz/brilliantov: dissipativeConstant "
                                           "must be finite and >= 0 (s)");
    return m;
  }
}

namespace LIGGGHTS {
namespace ContactModels
{
  template<>
  class NormalModel<HERTZ_BRILLIANTOV> : public NormalModelBase
  {
  public:
    NormalModel(LAMMPS * lmp, IContactHistorySetup * hsetup, class ContactModelBase * c) :
      NormalModelBase(lmp, hsetup, c),
      youngs(NULL), poisson(NULL), Geff(NULL), dissipation(NULL)
    {}

    void registerSettings(Settings &) {}
    inline void postSettings(IContactHistorySetup *, ContactModelBase *) {}

    void connectToProperties(PropertyRegistry & registry)
    {
      registry.registerProperty("youngsModulus", &MODEL_PARAMS::createYoungsModulus, "model hertz/brilliantov");
      registry.registerProperty("poissonsRatio", &MODEL_PARAMS::createPoissonsRatio, "model hertz/brilliantov");
      registry.registerProperty("Geff", &MODEL_PARAMS::createGeff, "model hertz/brilliantov");
      registry.registerProperty("dissipativeConstant", &MODEL_PARAMS::createDissipativeConstantBrilliantov,
                                "model hertz/brilliantov");
      registry.connect("youngsModulus", youngs, "model hertz/brilliantov");
      registry.connect("poissonsRatio", poisson, "model hertz/brilliantov");
      registry.connect("Geff", Geff, "model hertz/brilliantov");
      registry.connect("dissipativeConstant", dissipation, "model hertz/brilliantov");
    }

    inline double stressStrainExponent() { return 1.5; }

    // rho (N m^-3/2) of a pair of types with effective radius reff
    inline double stiffness(int itype, int jtype, double reff) const
    {
      const double Ei = youngs[itype], Ej = youngs[jtype];
      const double ni = poisson[itype], nj = poisson[jtype];
      if (Ei == Ej && ni == nj)
        return 2.0 * Ei * sqrt(reff) / (3.0 * (1.0 - ni * ni));
      const double Estar = 1.0 / ((1.0 - ni * ni) / Ei + (1.0 - nj * nj) / Ej);
      return 4.0 / 3.0 * Estar * sqrt(reff);
    }

    inline void surfacesIntersect(SurfacesIntersectData & sidata, ForceData & i_forces, ForceData & j_forces)
    {
      if (sidata.contact_flags) *sidata.contact_flags |= CONTACT_NORMAL_MODEL;
      const int itype = sidata.itype, jtype = sidata.jtype;
      const double reff = sidata.is_wall ? sidata.radi : sidata.radi * sidata.radj / (sidata.radi + sidata.radj);
      const double xi = sidata.deltan;             // overlap (m), radsum - r
      // the unit normal from j to i as delta / r: exactly +-1 along an axis
      double en[3];
      if (sidata.is_wall) {
        en[0] = sidata.en[0]; en[1] = sidata.en[1]; en[2] = sidata.en[2];
      } else {
        en[0] = sidata.delta[0] / sidata.r;
        en[1] = sidata.delta[1] / sidata.r;
        en[2] = sidata.delta[2] / sidata.r;
      }
      double vn;                                    // dr/dt: > 0 while separating
      if (sidata.is_wall)
        vn = sidata.vn;
      else
        vn = (sidata.v_i[0] - sidata.v_j[0]) * en[0] + (sidata.v_i[1] - sidata.v_j[1]) * en[1]
           + (sidata.v_i[2] - sidata.v_j[2]) * en[2];
      const double xi_dot = -vn;
      const double rho = stiffness(itype, jtype, reff);
      const double damp = 1.5 * dissipation[itype][jtype] * rho;
      const double root = sqrt(xi);
      // the project's sign (positive pulls together), as contact-laws/hertz.py contact_kernel
      const double pull = std::min(0.0, -(rho * xi * root) - damp * root * xi_dot);
      const double Fn = -pull;                      // repulsive magnitude, >= 0

      sidata.Fn = Fn;
      sidata.kn = rho * root;                       // secant stiffness F/xi of the elastic part
      sidata.kt = 8.0 * Geff[itype][jtype] * sqrt(reff * xi);
      sidata.gamman = damp * root;
      sidata.gammat = 0.0;

      if (sidata.is_wall) {
        const double f = Fn * sidata.area_ratio;
        i_forces.delta_F[0] += f * en[0];
        i_forces.delta_F[1] += f * en[1];
        i_forces.delta_F[2] += f * en[2];
      } else {
        const double fx = Fn * en[0], fy = Fn * en[1], fz = Fn * en[2];
        i_forces.delta_F[0] += fx;
        i_forces.delta_F[1] += fy;
        i_forces.delta_F[2] += fz;
        j_forces.delta_F[0] -= fx;
        j_forces.delta_F[1] -= fy;
        j_forces.delta_F[2] -= fz;
      }
    }

    inline void surfacesClose(SurfacesCloseData & scdata, ForceData &, ForceData &)
    {
      if (scdata.contact_flags) *scdata.contact_flags &= ~CONTACT_NORMAL_MODEL;
    }

    inline void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {}
    inline void endPass(SurfacesIntersectData &, ForceData &, ForceData &) {}

  private:
    double * youngs;
    double * poisson;
    double ** Geff;
    double ** dissipation;
  };
}
}
#endif // NORMAL_MODEL_HERTZ_BRILLIANTOV_H_
#endif
