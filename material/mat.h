/* mat.h -- constitutive laws of cellwork: the material point as a pure function.
 *
 * One entry point, mat_update: (deformation gradient F_{n+1}, committed state) ->
 * (Kirchhoff stress, consistent tangent dtau/dF, trial state, status).  The committed
 * state is never written; the caller commits the trial state when the global increment
 * converges, or throws it away.  No globals, no allocation.
 *
 * Kinematics are always the 2D ones of cellwork: F is block diagonal,
 *     F = [[F11, F12, 0], [F21, F22, 0], [0, 0, F33]],
 * stored as F[5] = {F11, F12, F21, F22, F33}; F33 = 1 in plane strain, the hoop stretch
 * r/R in axisymmetry.  Stresses are symmetric and block diagonal too, stored as
 * t[4] = {t11, t22, t12, t33}.
 *
 * Models (de Souza Neto, Peric & Owen, Computational Methods for Plasticity, 2008, ch. 14;
 * Simo, CMAME 99 (1992) 61-112):
 *   - Hencky elasticity: tau = K tr(eps_e) I + 2 G dev(eps_e), eps_e = 1/2 ln(b_e);
 *   - von Mises perfect plasticity, F = Fe Fp, exponential-map return mapping (closed
 *     form radial return in logarithmic strain), yield on the Cauchy Mises stress
 *     q(sigma) = sigma_y with sigma = tau / J (ABAQUS's convention; the Kirchhoff form
 *     would shift the plane-strain flow stress by the elastic volume change);
 *   - ductile damage of the degradation layer (ABAQUS "ductile" initiation, energy based
 *     exponential evolution, Hillerborg), sigma = (1 - D) sigma_bar, optional viscous
 *     regularization.
 */
#ifndef MAT_H
#define MAT_H

#define MAT_MAX_INIT 16 /* entries of the damage-initiation table */

/* Material properties: read-only, shared by many points. */
typedef struct {
  double E, nu;      /* Young's modulus, Poisson's ratio */
  double sigma_y;    /* yield stress; 0 means elastic (no plasticity) */
  /* Damage (used only when the caller switches damage on, see mat_update). */
  int n_init;                        /* entries in the initiation table */
  double init_eta[MAT_MAX_INIT];     /* triaxiality eta = sigma_m / q, increasing */
  double init_eps0[MAT_MAX_INIT];    /* equivalent plastic strain at initiation, > 0 */
  double G;                          /* fracture energy per unit area (length in 2D) */
  double dmax;                       /* D at which a point has failed, e.g. 0.99 */
  double viscosity;                  /* viscous regularization time mu, 0 = off */
} mat_props;

/* State of one integration point.  A point starts from mat_state_init. */
typedef struct {
  double cpinv[4]; /* Cp^{-1} = Fp^{-1} Fp^{-T}: {11, 22, 12, 33}; det = 1 (isochoric) */
  double eqps;     /* equivalent plastic strain, accumulated over the whole life */
  double omega;    /* damage-initiation indicator, int deps_p / eps0(eta) since damage on */
  double upl;      /* plastic displacement after initiation, L * deps_p */
  double D;        /* rate-independent damage, 1 - exp(-sigma_y upl / G); never decreases */
  double Dv;       /* damage used in the stress: = D, or its viscous regularization */
  double eta;      /* triaxiality at the end of the last update (output only) */
  int failed;      /* 1 once Dv >= dmax (Dv is then capped at dmax): the point carries
                    * (1 - dmax) of its stress in that update, nothing afterwards */
} mat_state;

/* The deformation path of one step, for the path integration of mat_update.  Without it
 * (mat_input.path NULL) the step is the radial return at F_{n+1} alone (SdN ch. 14), which
 * is exact only when the elastic trial deviator keeps its direction over the step.  With
 * it the trial elastic log strain is interpolated over the step, through F0 = F_n and
 * F_{n+1} (a chord) or, with Fm, through F_{n-1}, F_n and F_{n+1} (a parabola in the
 * step's pseudo-time, the previous step r times as long as this one), and the flow is
 * integrated exactly along `sub` chords of that path (point.c, path_return).  All three
 * gradients meet the committed Cp^{-1}: the path is that of the step, not of the history.
 * What the path needs of F_n and F_{n-1} is fixed over the Newton iterations of an
 * increment: mat_path_start_init prepares it once. */
typedef struct {
  double e0[4], em[4]; /* elastic trial log strains at F_n, F_{n-1} with the committed
                          Cp^{-1}, each in the frame of its right stretch */
  double s0[4];        /* the normalized trial deviator at F_n, the path's first point */
  int out0;            /* s0 lies outside the yield sphere (by rounding, at most) */
  int has_m;           /* em is there (F_{n-1} was given) */
} mat_path_start;

typedef struct {
  const mat_path_start *start;
  double r;          /* (t_n - t_{n-1}) / (t_{n+1} - t_n); the parabola if r > 0 and
                        start->has_m, else the chord */
  int sub;           /* chords the path is cut into, 1-16 (a chord path needs one but for
                        tests: its trial deviator is straight at constant volume) */
} mat_step_path;

/* The start of a step's path from the committed state old of a point of material p at
 * F0 = F_n and Fm = F_{n-1} (NULL: a chord only).  Returns 0, or 1 if a gradient is
 * inadmissible with old's Cp^{-1} (the caller then integrates without a path). */
int mat_path_start_init(const mat_props *p, const mat_state *old, const double F0[5],
                        const double Fm[5], mat_path_start *ps);

/* What the caller wants from one update. */
typedef struct {
  int damage;      /* 1: damage initiation/evolution active (decohesion switched on) */
  double length;   /* characteristic length L of the element (plastic displacement) */
  double dt;       /* pseudo-time increment, used only by the viscous regularization */
  int tangent;     /* 1: compute dtau_dF */
  /* Step suggestions (see step_factor of mat_update): a step is "large" for the point
   * when its plastic strain increment exceeds step_deqps, or its damage grows by more
   * than step_dD; 0 switches that suggestion off. */
  double step_deqps, step_dD;
  const mat_step_path *path; /* the step's path, or NULL: the radial return at F */
} mat_input;

/* Outcome of an update (not an error: the stepping driver acts on it). */
typedef enum {
  MAT_OK = 0,
  MAT_CUT = 1 /* inadmissible deformation (J <= 0, non-positive b_e): cut the step */
} mat_status;

/* Check properties; returns 0 or a negative cellwork error code with a message that
 * names the offending property. */
int mat_props_check(const mat_props *p);

/* The virgin state: Cp^{-1} = I, everything else 0. */
void mat_state_init(mat_state *s);

/* The material point.  Inputs: p, old (committed, read-only), F[5] (F_{n+1}), in.
 * Outputs: new_state (trial state at F), tau[4] (Kirchhoff stress),
 * dtau_dF[4][5] (only if in->tangent; the exact derivative of tau[i] with respect to
 * F[j] of the algorithm, i.e. the consistent tangent), step_factor (suggested
 * multiplier for the next load step, 1 = fine, < 1 = the step was large for this point).
 * Returns MAT_OK or MAT_CUT; on MAT_CUT the outputs are unspecified. */
mat_status mat_update(const mat_props *p, const mat_state *old, const double F[5],
                      const mat_input *in, mat_state *new_state, double tau[4],
                      double dtau_dF[4][5], double *step_factor);

/* The quantities of an update that drive damage: the plastic strain increment and the
 * triaxiality of the effective stress, with their derivatives with respect to F[5]
 * (zero in elastic steps). */
typedef struct {
  double deqps, eta;
  double ddeqps[5], deta[5];
} mat_flow;

/* The undamaged part of mat_update (elasticity and the return mapping): the effective
 * Kirchhoff stress tau_bar, its tangent (if in->tangent), the trial state with the
 * damage fields unchanged, and the flow.  For damage driven by an element average (the
 * cell's layer elements, like ABAQUS's one-point elements): the element combines the
 * flows of its points and calls mat_damage_evolve once. */
mat_status mat_update_effective(const mat_props *p, const mat_state *old, const double F[5],
                                const mat_input *in, mat_state *new_state, double tau_bar[4],
                                double dtau_dF[4][5], mat_flow *flow);

/* Damage evolution (SPEC 4) of the damage fields of old (omega, upl, D, Dv, failed),
 * driven by the plastic strain increment d_eqps at triaxiality eta, into ns (other fields
 * of ns untouched); does nothing when in->damage is 0.  dDv_ddeqps and dDv_deta receive
 * the partial derivatives of Dv (0 once the state has failed: Dv is capped at dmax);
 * dupl (may be NULL) those of the plastic displacement upl, {d/d d_eqps, d/d eta}. */
void mat_damage_evolve(const mat_props *p, const mat_input *in, const mat_state *old,
                       double d_eqps, double eta, mat_state *ns, double *dDv_ddeqps,
                       double *dDv_deta, double dupl[2]);

/* Cauchy stress sigma = tau / J and the von Mises equivalent q of a stress t[4]. */
double mat_mises(const double t[4]);
double mat_det5(const double F[5]);

/* The damage-initiation strain eps0(eta): piecewise linear in the table, constant beyond
 * its ends.  deps0 (may be NULL) receives d eps0 / d eta. */
double mat_init_strain(const mat_props *p, double eta, double *deps0);

#endif
