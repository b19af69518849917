/* ----------------------------------------------------------------------
   cohesion model bagheri: pendular liquid bridges with the capillary force
   of Bagheri, Roy & Poeschel, Comput. Part. Mech. 11, 2179 (2024), eqs.
   24-30, Willett's rupture distance (Willett et al., Langmuir 16, 9396,
   2000, eq. 15) and a lasting rupture. Part of the cascade-chain project
   (SPEC.md sections 3, 4 and 6; docs/liggghts.md is the manual), for
   LIGGGHTS 3.8.0; written by the project in the form of LIGGGHTS's own
   cohesion_model_*.h headers. Distributed under the GPL, version 2 or
   later, as LIGGGHTS.

   The laws are those of the project's contact-laws/capillary.py, written
   in the same order of operations (the same rounding), on the Derjaguin
   radius R = 2 r_i r_j / (r_i + r_j) (r_i when r_i == r_j), V the bridge
   volume, theta the mean contact angle of the two types, gamma the surface
   tension, S = r - r_i - r_j the gap:

     rupture   S_r = (1 + theta/2) (V^(1/3) + V^(2/3) / (10 R))   (Willett)
               S_r = (1 + theta/2) V^(1/3)                 (ruptureLian on)
     force     F(S) = F(0) (1 + a_s s) / (1 + c b_s a_s s + c b_s s^2), s = S/S_r
               F(0) = gamma R 2 pi (1 - 0.3823 v^0.2586) (1 - a sin(theta)^b)
               (v = V/R^3; a, b, a_s, b_s, c as capillary.bagheri_coefficients)
               willettAnalytic on: 2 pi R gamma cos(theta) / (1 + 2.1 s' + 10 s'^2),
                                   s' = (S/2) sqrt(R/V)
               rabinovich on:      Rabinovich et al. 2005 (capillary.py)
     contact   S <= 0: F(0), frozen (the normal model adds the contact force)

   The force attracts along the line of centres. Every pair keeps two
   history values: bridgeState (0 no bridge yet, 1 intact, 2 ruptured,
   3 cut) and bridgeForce (the capillary force applied at the last step,
   N, > 0 attracts). A bridge is formed
     - at the first force evaluation (the setup of the first run) for every
       pair with S < preformGap (m), unless the pair is listed in the
       property/global vector liquidBridgeCut (atom ids in pairs: those
       start cut);
     - otherwise when its spheres touch (S <= 0), unless formAtContact off.
   It breaks the first time S > S_r and stays broken; with reformBridges on
   a ruptured or cut bridge re-forms when its spheres touch again.
   Decisions depend only on the pair (symmetric in i and j) and its
   history, so with newton off a pair computed on two MPI ranks is decided
   the same way on both.

   Properties (fix property/global, SI units, `units si` required):
     surfaceTension scalar (N/m), contactAngle peratomtype (degrees, < 90),
     liquidBridgeVolume scalar (m^3), liquidBridgeCut vector (optional).
   Settings (pair_style ... cohesion bagheri <settings>):
     preformGap <m> (0), formAtContact on|off (on), reformBridges on|off
     (off), ruptureLian on|off (off), willettAnalytic on|off (off),
     rabinovich on|off (off), extrapolate on|off (off: outside the Bagheri
     fit domain 1e-6 <= V/R^3 <= 0.1, theta <= 50 deg, the run stops).
   Walls are dry: no bridge with a wall.
------------------------------------------------------------------------- */

#ifdef COHESION_MODEL
COHESION_MODEL(COHESION_BAGHERI,bagheri,3)
#else
#ifndef COHESION_MODEL_BAGHERI_H_
#define COHESION_MODEL_BAGHERI_H_
#include "contact_models.h"
#include "cohesion_model_base.h"
#include "global_properties.h"
#include "fix_property_global.h"
#include "atom.h"
#include "comm.h"
#include "error.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"
#include <mpi.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

namespace MODEL_PARAMS
{
  inline static ScalarProperty* createLiquidBridgeVolumeBagheri(PropertyRegistry & registry,
                                                                const char * caller, bool)
  {
    ScalarProperty * s = MODEL_PARAMS::createScalarProperty(registry, "liquidBridgeVolume", caller);
    if (!(s->data > 0.0 && s->data < 1e300))
      registry.getLAMMPS()->error->all(FLERR, "cohesion bagheri: liquidBridgeVolume must be "
                                       "finite and > 0 (m^3)");
    return s;
  }

  inline static ScalarProperty* createSurfaceTensionBagheri(PropertyRegistry & registry,
                                                            const char * caller, bool)
  {
    ScalarProperty * s = MODEL_PARAMS::createScalarProperty(registry, "surfaceTension", caller);
    if (!(s->data >= 0.0 && s->data < 1e300))
      registry.getLAMMPS()->error->all(FLERR, "cohesion bagheri: surfaceTension must be "
                                       "finite and >= 0 (N/m)");
    return s;
  }

  // the contact angle of each type in radians, as the project converts degrees
  // (Python's math.radians: deg * (pi / 180)); 0 <= theta < 90 degrees
  inline static VectorProperty* createContactAngleBagheri(PropertyRegistry & registry,
                                                          const char * caller, bool)
  {
    const int max_type = registry.max_type();
    VectorProperty * vec = new VectorProperty(max_type + 1);
    FixPropertyGlobal * ca = registry.getGlobalProperty("contactAngle", "property/global",
                                                        "peratomtype", max_type, 0, caller);
    for (int i = 1; i <= max_type; i++) {
      const double deg = ca->compute_vector(i - 1);
      if (!(deg >= 0.0 && deg < 90.0))
        registry.getLAMMPS()->error->all(FLERR, "cohesion bagheri: contactAngle must be "
                                         "0 <= theta < 90 (degrees)");
      vec->data[i] = deg * (M_PI / 180.0);
    }
    return vec;
  }
}

namespace LIGGGHTS {
namespace ContactModels {

  template<>
  class CohesionModel<COHESION_BAGHERI> : public CohesionModelBase
  {
  public:
    enum { NONE = 0, INTACT = 1, RUPTURED = 2, CUT = 3 };
    enum { LAW_BAGHERI = 0, LAW_WILLETT_ANALYTIC = 1, LAW_RABINOVICH = 2 };

    CohesionModel(LAMMPS * lmp, IContactHistorySetup * hsetup, class ContactModelBase * cmb) :
      CohesionModelBase(lmp, hsetup, cmb),
      state_offset(0), force_offset(0), is_wall(cmb->is_wall()),
      gamma(0.0), volume(0.0), angle(NULL),
      preform_gap(0.0), form_at_contact(true), reform(false), lian(false),
      willett_analytic(false), rabinovich(false), extrapolate(false), law(LAW_BAGHERI),
      preforming(true), cached_R(-1.0), cached_theta(-1.0)
    {
      state_offset = hsetup->add_history_value("bridgeState", "0");
      force_offset = hsetup->add_history_value("bridgeForce", "0");
      if (is_wall && comm->me == 0)
        error->warning(FLERR, "cohesion bagheri: walls are dry (no liquid bridge with a wall)");
    }

    void registerSettings(Settings & settings)
    {
      settings.registerDoubleSetting("preformGap", preform_gap, 0.0);
      settings.registerOnOff("formAtContact", form_at_contact, true);
      settings.registerOnOff("reformBridges", reform, false);
      settings.registerOnOff("ruptureLian", lian, false);
      settings.registerOnOff("willettAnalytic", willett_analytic, false);
      settings.registerOnOff("rabinovich", rabinovich, false);
      settings.registerOnOff("extrapolate", extrapolate, false);
    }

    inline void postSettings(IContactHistorySetup *, ContactModelBase *)
    {
      if (willett_analytic && rabinovich)
        error->all(FLERR, "cohesion bagheri: willettAnalytic and rabinovich are exclusive");
      if (!(preform_gap >= 0.0 && preform_gap < 1e300))
        error->all(FLERR, "cohesion bagheri: preformGap must be finite and >= 0 (m)");
      law = willett_analytic ? LAW_WILLETT_ANALYTIC : (rabinovich ? LAW_RABINOVICH : LAW_BAGHERI);
    }

    void connectToProperties(PropertyRegistry & registry)
    {
      if (strcmp(update->unit_style, "si") != 0)
        error->all(FLERR, "cohesion bagheri: requires units si (every parameter is in SI units)");
      registry.registerProperty("surfaceTension@bagheri", &MODEL_PARAMS::createSurfaceTensionBagheri);
      registry.registerProperty("contactAngle@bagheri", &MODEL_PARAMS::createContactAngleBagheri);
      registry.registerProperty("liquidBridgeVolume", &MODEL_PARAMS::createLiquidBridgeVolumeBagheri);
      registry.connect("surfaceTension@bagheri", gamma, "cohesion_model bagheri");
      registry.connect("contactAngle@bagheri", angle, "cohesion_model bagheri");
      registry.connect("liquidBridgeVolume", volume, "cohesion_model bagheri");
      read_cut_pairs();

      // the largest gap a bridge can have: S_r grows as R shrinks and theta grows
      const int max_type = atom->ntypes;
      double theta_max = 0.0;
      for (int t = 1; t <= max_type; t++) theta_max = std::max(theta_max, angle[t]);
      double rlo = 1e300, rhi = 0.0, glo, ghi;
      for (int i = 0; i < atom->nlocal; i++) {
        rlo = std::min(rlo, atom->radius[i]);
        rhi = std::max(rhi, atom->radius[i]);
      }
      MPI_Allreduce(&rlo, &glo, 1, MPI_DOUBLE, MPI_MIN, world);
      MPI_Allreduce(&rhi, &ghi, 1, MPI_DOUBLE, MPI_MAX, world);
      if (ghi > 0.0) {
        if (law == LAW_BAGHERI && !extrapolate) {
          const double vmax = volume / pow(glo, 3.0), vmin = volume / pow(ghi, 3.0);
          if (vmin < 1e-6 * (1 - 1e-9) || vmax > 0.1 * (1 + 1e-9) || theta_max > 50.0 * (M_PI / 180.0) * (1 + 1e-9))
            error->all(FLERR, "cohesion bagheri: V/R^3 or theta outside the fit domain of the "
                       "Bagheri law (1e-6 <= V/R^3 <= 0.1, theta <= 50 deg); add the setting "
                       "'extrapolate on' to run anyway");
        }
        const double gap = std::max(rupture_distance(glo, theta_max), preform_gap);
        // 5 % beyond the largest gap, as the project's YADE engine (detection_factor)
        neighbor->register_contact_dist_factor(1.0 + 1.05 * gap / (2.0 * glo));
      } else if (comm->me == 0) {
        error->warning(FLERR, "cohesion bagheri: no atoms yet; set neigh_modify "
                       "contact_distance_factor >= 1 + max(S_r, preformGap) / (2 r_min)");
      }
    }

    inline void beginPass(SurfacesIntersectData &, ForceData &, ForceData &) {}
    // the first force evaluation that counts (not compute pair/gran/local's extra pass) ends
    // the pre-forming: pairs met later form a bridge only at contact
    inline void endPass(SurfacesIntersectData & sidata, ForceData &, ForceData &)
    {
      if (sidata.computeflag) preforming = false;
    }
    inline void endSurfacesIntersect(SurfacesIntersectData &, ForceData &, ForceData &) {}

    // touching (S <= 0): the frozen contact value of an intact bridge
    void surfacesIntersect(SurfacesIntersectData & sidata, ForceData & i_forces, ForceData & j_forces)
    {
      if (is_wall || !sidata.contact_history) return;
      double * const hist = sidata.contact_history;
      int state = decide(static_cast<int>(hist[state_offset]), -sidata.deltan, sidata.i, sidata.j);
      if (state == NONE && form_at_contact)
        state = INTACT;                                    // formed at contact
      else if (reform && (state == RUPTURED || state == CUT))
        state = INTACT;                                    // re-formed at contact
      const Coefficients & c = coefficients(sidata.radi, sidata.radj, sidata.itype, sidata.jtype);
      const double F = state == INTACT ? c.contact : 0.0;
      finish(sidata, hist, state, F, sidata.r, i_forces, j_forces);
    }

    // apart (S > 0) but within the neighbour distance: the law, or the rupture
    void surfacesClose(SurfacesCloseData & scdata, ForceData & i_forces, ForceData & j_forces)
    {
      if (is_wall || !scdata.contact_history) return;
      double * const hist = scdata.contact_history;
      const double r = sqrt(scdata.rsq);
      const double S = r - scdata.radsum;
      int state = decide(static_cast<int>(hist[state_offset]), S, scdata.i, scdata.j);
      double F = 0.0;
      if (state == INTACT) {
        const Coefficients & c = coefficients(scdata.radi, scdata.radj, scdata.itype, scdata.jtype);
        if (S > c.s_r)
          state = RUPTURED;                // the first step beyond S_r: no force from now on
        else
          F = S > 0.0 ? force(S, c) : c.contact;
      }
      finish(scdata, hist, state, F, r, i_forces, j_forces);
    }

  private:
    // the state of a pair at gap S before this step's contact and rupture rules: at the
    // first force evaluation a pair without a bridge is cut (liquidBridgeCut) or pre-formed
    // (S < preformGap)
    inline int decide(int state, double S, int i, int j) const
    {
      if (state != NONE || !preforming) return state;
      if (is_cut(i, j)) return CUT;
      return S < preform_gap ? INTACT : NONE;
    }

    struct Coefficients {
      double c[6];      // as capillary.prepare
      double contact;   // F(0), N
      double s_r;       // rupture distance, m
    };

    int state_offset, force_offset;
    bool is_wall;
    double gamma, volume;
    double * angle;
    double preform_gap;
    bool form_at_contact, reform, lian, willett_analytic, rabinovich, extrapolate;
    int law;
    bool preforming;      // until the end of the first force evaluation
    std::vector<std::pair<int, int> > cut_pairs;   // (smaller id, larger id), sorted
    double cached_R, cached_theta;
    Coefficients cached;

    // record the new state and the applied force; apply it (attractive) along the line of centres
    inline void finish(SurfacesCloseData & data, double * hist, int state, double F, double r,
                       ForceData & i_forces, ForceData & j_forces)
    {
      if (data.computeflag) {           // not in compute pair/gran/local's extra pass
        hist[state_offset] = static_cast<double>(state);
        hist[force_offset] = F;
      }
      if (data.contact_flags) {
        // the flag keeps the pair's history across re-neighbouring
        if (state == NONE) *data.contact_flags &= ~CONTACT_COHESION_MODEL;
        else *data.contact_flags |= CONTACT_COHESION_MODEL;
      }
      if (state != INTACT) return;
      data.has_force_update = true;
      // delta / r: the unit vector from j to i, exactly +-1 along an axis
      const double fx = -F * (data.delta[0] / r);
      const double fy = -F * (data.delta[1] / r);
      const double fz = -F * (data.delta[2] / r);
      i_forces.delta_F[0] += fx;
      i_forces.delta_F[1] += fy;
      i_forces.delta_F[2] += fz;
      j_forces.delta_F[0] -= fx;
      j_forces.delta_F[1] -= fy;
      j_forces.delta_F[2] -= fz;
    }

    inline double rupture_distance(double R, double theta) const
    {
      const double cube = cbrt(volume);
      if (lian) return (1.0 + 0.5 * theta) * cube;
      return (1.0 + 0.5 * theta) * (cube + cube * cube / (10.0 * R));
    }

    // the law at S > 0 (capillary.separated_kernel)
    inline double force(double S, const Coefficients & k) const
    {
      const double * c = k.c;
      if (law == LAW_BAGHERI) {
        const double s = S / c[1];
        return c[0] * (1.0 + c[2] * s) / (1.0 + c[3] * s + c[4] * s * s);
      }
      if (law == LAW_WILLETT_ANALYTIC) {
        const double sp = (S / 2.0) / c[1];
        return c[0] / (1.0 + 2.1 * sp + 10.0 * sp * sp);
      }
      const double u = c[1] / (sqrt(S * S + c[1]) + S);
      const double fill = sqrt(u / c[2]);
      return c[0] * cos(c[3]) / (1.0 + S / u) + c[0] * sin(fill) * sin(c[3] + fill);
    }

    // per-pair coefficients (capillary.prepare), cached for the last (R, theta)
    const Coefficients & coefficients(double ri, double rj, int itype, int jtype)
    {
      const double R = ri == rj ? ri : 2.0 * ri * rj / (ri + rj);
      const double theta = itype == jtype ? angle[itype] : 0.5 * (angle[itype] + angle[jtype]);
      if (R == cached_R && theta == cached_theta) return cached;
      Coefficients & k = cached;
      const double V = volume;
      const double v = V / pow(R, 3.0);
      for (int i = 0; i < 6; i++) k.c[i] = 0.0;
      k.s_r = rupture_distance(R, theta);
      if (law == LAW_BAGHERI) {
        const double a = 0.4158 * pow(v, 0.2835) + 0.6474;
        const double b = -0.2087 * pow(v, 0.3113) + 2.267;
        const double f0 = 2 * M_PI * (1 - 0.3823 * pow(v, 0.2586)) * (1 - a * pow(sin(theta), b));
        const double a_s = -0.3319 * pow(v, 0.4974) + 0.6717 * pow(v, 0.1995);
        const double b_s = 13.84 * pow(v, -0.3909) - 12.11 * pow(v, -0.3945);
        const double lnv = log(v);
        const double cc = (-0.007815 * lnv * lnv - 0.2105 * lnv - 1.426) * pow(theta, 3.0)
                          + (-1.78 * pow(v, 0.8351) + 0.6669 * pow(v, -0.01391)) * theta + 1;
        k.c[0] = f0 * gamma * R;
        k.c[1] = k.s_r;
        k.c[2] = a_s;
        k.c[3] = cc * b_s * a_s;
        k.c[4] = cc * b_s;
        k.contact = k.c[0];
      } else if (law == LAW_WILLETT_ANALYTIC) {
        k.c[0] = 2 * M_PI * R * gamma * cos(theta);
        k.c[1] = sqrt(V / R);
        k.contact = k.c[0];
      } else {
        k.c[0] = 2 * M_PI * R * gamma;
        k.c[1] = 2 * V / (M_PI * R);
        k.c[2] = R;
        k.c[3] = theta;
        const double fill0 = pow(2 * V / (M_PI * pow(R, 3.0)), 0.25);
        k.contact = k.c[0] * (cos(theta) + sin(fill0) * sin(theta + fill0));
      }
      if (!(std::isfinite(k.contact) && std::isfinite(k.s_r) && k.s_r > 0.0))
        error->one(FLERR, "cohesion bagheri: the law is not finite for this pair (radius, "
                   "liquidBridgeVolume, contactAngle)");
      cached_R = R;
      cached_theta = theta;
      return k;
    }

    void read_cut_pairs()
    {
      cut_pairs.clear();
      FixPropertyGlobal * f = static_cast<FixPropertyGlobal*>(modify->find_fix_property(
          "liquidBridgeCut", "property/global", "vector", 0, 0, "cohesion_model bagheri", false));
      if (!f) return;
      const int n = f->size_vector;
      if (n % 2)
        error->all(FLERR, "cohesion bagheri: liquidBridgeCut needs atom ids in pairs");
      for (int k = 0; k < n; k += 2) {
        const double a = f->compute_vector(k), b = f->compute_vector(k + 1);
        if (a != floor(a) || b != floor(b) || a < 1 || b < 1 || a == b)
          error->all(FLERR, "cohesion bagheri: liquidBridgeCut: ids must be distinct positive integers");
        cut_pairs.push_back(std::make_pair(static_cast<int>(std::min(a, b)), static_cast<int>(std::max(a, b))));
      }
      std::sort(cut_pairs.begin(), cut_pairs.end());
    }

    inline bool is_cut(int i, int j) const
    {
      if (cut_pairs.empty()) return false;
      const int a = atom->tag[i], b = atom->tag[j];
      return std::binary_search(cut_pairs.begin(), cut_pairs.end(),
                                std::make_pair(std::min(a, b), std::max(a, b)));
    }
  };

}
}
#endif // COHESION_MODEL_BAGHERI_H_
#endif
