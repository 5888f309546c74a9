/* element.c -- four-node F-bar quadrilateral, total Lagrangian (see element.h).
 *
 * Notation.  Deformation gradients are block diagonal and stored in five components
 * {11, 12, 21, 22, 33}; G_a = dF/du_a is the (constant) gradient of the a-th nodal
 * degree of freedom, H_a = F^-1 G_a.  The volumetric part of F is taken from the
 * element's volume ratio Jm = v/V = int J dV0 / V0 (in plane strain this is exactly the
 * centre value J0 of de Souza Neto et al. for a bilinear quad; in axisymmetry the
 * volume average is what makes the variational form pass the patch test -- it is the
 * finite-strain mean-dilatation element, Q1/P0, written as an F-bar):
 *   Fbar = alpha F^s,  alpha = (Jm / J)^(1/d)  (F^s: the part that is scaled -- the
 *   in-plane block in plane strain, all of F in axisymmetry),
 *   m_a    = d ln Jm / du_a = int J tr H_a dV0 / v,
 *   M_ab   = d m_a / du_b  = int J (tr H_a tr H_b - tr(H_b H_a)) dV0 / v - m_a m_b,
 *   beta_a = m_a - tr H_a,     beta_ab = M_ab + tr(H_b H_a),
 *   dFbar/du_a  = D_a = alpha G_a + alpha_a F^s,          alpha_a = (alpha/d) beta_a,
 *   d2Fbar/du_a du_b = alpha_b G_a + alpha_a G_b + alpha_ab F^s,
 *   alpha_ab = (alpha/d^2) beta_a beta_b + (alpha/d) beta_ab.
 * Residual  f_a  = int P : D_a dV0,
 * Tangent   K_ab = int D_a : A : D_b + P : d2Fbar/du_a du_b dV0,  A = dP/dFbar,
 * with P = tau Fbar^-T from the material's Kirchhoff stress and
 *   dP_ij/dF_kl = dtau_im/dF_kl Finv_jm - tau_im Finv_jk Finv_lm.
 *
 * Evaluation.  This runs for every element at every Newton iteration, so the sums above
 * are regrouped (same values up to rounding) rather than formed as written:
 *  - G_a is sparse.  With g_I = grad_X N_I, the x-dof of node I has the components
 *    {11, 12} = g_I and 33 = N_I / R (axisymmetry only), its y-dof {21, 22} = g_I.  So
 *    H_a = F^-1 G_a = c_i (x) g_I (+ the hoop part), c_i the i-th column of F^-1, and
 *    for a = (I, i), b = (J, j), with n_I = F^-T g_I and r the current radius,
 *        tr H_a = n_Ii (+ N_I / r for x-dofs),
 *        tr(H_b H_a) = n_Ji n_Ij (+ N_I N_J / r^2 for two x-dofs) = G_a : T : G_b,
 *        T_ijkl = Finv_jk Finv_li  (F^-1 of the point, not Fbar^-1).
 *  - No 8x8 M.  The weights w'_g = J dV0 / v of m_a = sum_g w'_g tr H_a add up to one, so
 *        M_ab = sum_g w'_g (beta_a beta_b - tr(H_b H_a)),
 *    and as M_ab is the same at every point, its part of K_ab, c_M M_ab with
 *    c_M = sum_g w_g (alpha/d) P:F^s (w_g = dV0 at g), is shared out over the points.
 *  - No D_a.  Expanding D_a = alpha G_a + alpha_a F^s, with (alpha/d^2) beta_a beta_b =
 *    alpha_a alpha_b / alpha, the part of one point in K_ab is
 *        G_a : Ae : G_b + alpha_b G_a : Y + alpha_a G_b : Z + c alpha_a alpha_b,
 *        Ae = w alpha^2 A + (w (alpha/d) P:F^s - c_M w') T,
 *        Y  = w (alpha A : F^s + P),   Z = w (alpha F^s : A + P),
 *        c  = w (F^s:A:F^s + P:F^s / alpha) + c_M w' d^2 / alpha^2,
 *    i.e. K_ab += G_a : R_b + alpha_a s_b with R_b = Ae : G_b + alpha_b Y and
 *    s_b = G_b : Z + c alpha_b formed once per dof: three or four products per pair and
 *    point, instead of some twenty-five for the literal form.  Without F-bar, alpha = 1,
 *    alpha_a = 0, and the T term goes (d2F/du_a du_b = 0).
 */
#include "element.h"

#include <math.h>
#include <string.h>

#define GP_VALUE 0.57735026918962576451 /* 1/sqrt(3) */
static const double GP = GP_VALUE;
static const double XI[4] = {-1, 1, 1, -1};
static const double ETA[4] = {-1, -1, 1, 1};

/* N_I at the Gauss points, NG[g][I]: shape()'s values, formed by the same operations
 * (XI[I] XI[g] GP is +-GP exactly), as constants -- kinematics() needs them at every
 * point of every assembly (1 % of the default life's samples went to shape() there) */
#define NQ(a, b) (0.25 * (1 a GP_VALUE) * (1 b GP_VALUE))
static const double NG[4][4] = {
    {NQ(+, +), NQ(-, +), NQ(-, -), NQ(+, -)},
    {NQ(-, +), NQ(+, +), NQ(+, -), NQ(-, -)},
    {NQ(-, -), NQ(+, -), NQ(+, +), NQ(-, +)},
    {NQ(+, -), NQ(-, -), NQ(-, +), NQ(+, +)}};
#undef NQ

/* Shape functions and their parent derivatives at (xi, eta). */
static void shape(double xi, double eta, double N[4], double dNxi[4], double dNeta[4])
{
  for (int I = 0; I < 4; I++) {
    N[I] = 0.25 * (1 + XI[I] * xi) * (1 + ETA[I] * eta);
    dNxi[I] = 0.25 * XI[I] * (1 + ETA[I] * eta);
    dNeta[I] = 0.25 * ETA[I] * (1 + XI[I] * xi);
  }
}

int cell_element_reference(cw_kind kind, const double X[8], cell_elem_ref *r)
{
  const int axi = kind == CW_AXISYMMETRIC;
  int rc = CELL_ELEM_OK;
  for (int g = 0; g < 4; g++) {
    double N[4], dNxi[4], dNeta[4];
    shape(XI[g] * GP, ETA[g] * GP, N, dNxi, dNeta);
    double J11 = 0, J12 = 0, J21 = 0, J22 = 0, R = 0;
    for (int I = 0; I < 4; I++) {
      J11 += X[2 * I] * dNxi[I];
      J12 += X[2 * I] * dNeta[I];
      J21 += X[2 * I + 1] * dNxi[I];
      J22 += X[2 * I + 1] * dNeta[I];
      R += X[2 * I] * N[I];
    }
    double det = J11 * J22 - J12 * J21;
    if (!(det > 0)) {
      memset(r->gx[g], 0, sizeof r->gx[g]), memset(r->gy[g], 0, sizeof r->gy[g]);
      memset(r->g3[g], 0, sizeof r->g3[g]);
      r->rR[g] = r->dV[g] = 0;
      rc = CELL_ELEM_CUT;
      continue;
    }
    const double rdet = 1 / det, rR = axi ? 1 / R : 0;
    for (int I = 0; I < 4; I++) {
      /* dN/dX = J^-T dN/dxi */
      r->gx[g][I] = (J22 * dNxi[I] - J21 * dNeta[I]) * rdet;
      r->gy[g][I] = (-J12 * dNxi[I] + J11 * dNeta[I]) * rdet;
      r->g3[g][I] = N[I] * rR;
    }
    r->rR[g] = rR;
    r->dV[g] = axi ? 2 * M_PI * R * det : det;
  }
  r->ok = rc == CELL_ELEM_OK;
  return rc;
}

/* Kinematics at point g.  G_a is kept by its nonzeros (see "Evaluation" above); dof
 * a = 2 I + i is direction i of node I.  The parts that depend on the reference
 * coordinates only are the element's reference data (total Lagrangian: formed once). */
typedef struct {
  double F[5], Fi[5];         /* F and F^-1 */
  double J;                   /* det F */
  double dV;                  /* reference volume factor without the quadrature weight */
  double gx[4], gy[4], g3[4]; /* G_a: grad_X N_I, and N_I / R (0 in plane strain) */
  double trH[8];              /* tr H_a */
} kin;

static void kinematics(cw_kind kind, const cell_elem_ref *r, int g, const double u[8], kin *k)
{
  const int axi = kind == CW_AXISYMMETRIC;
  const double *N = NG[g];
  const double rR = r->rR[g];
  double H[4] = {0, 0, 0, 0}; /* displacement gradient, in-plane */
  double ur = 0;
  for (int I = 0; I < 4; I++) {
    const double dX = r->gx[g][I], dY = r->gy[g][I];
    H[0] += u[2 * I] * dX;
    H[1] += u[2 * I] * dY;
    H[2] += u[2 * I + 1] * dX;
    H[3] += u[2 * I + 1] * dY;
    ur += u[2 * I] * N[I];
    k->gx[I] = dX;
    k->gy[I] = dY;
    k->g3[I] = r->g3[g][I];
  }
  double *F = k->F, *Fi = k->Fi;
  F[0] = 1 + H[0];
  F[1] = H[1];
  F[2] = H[2];
  F[3] = 1 + H[3];
  F[4] = axi ? 1 + ur * rR : 1;
  k->dV = r->dV[g];

  const double d2 = F[0] * F[3] - F[1] * F[2], r2 = 1 / d2;
  Fi[0] = F[3] * r2;
  Fi[1] = -F[1] * r2;
  Fi[2] = -F[2] * r2;
  Fi[3] = F[0] * r2;
  Fi[4] = 1 / F[4];
  k->J = d2 * F[4];
  for (int I = 0; I < 4; I++) {
    /* the spatial gradient n_I = F^-T g_I, and N_I / r for the x-dof */
    k->trH[2 * I] = (k->gx[I] * Fi[0] + k->gy[I] * Fi[2]) + Fi[4] * k->g3[I];
    k->trH[2 * I + 1] = k->gx[I] * Fi[1] + k->gy[I] * Fi[3];
  }
}

/* G_a : v */
static inline double gdot(const kin *k, int a, const double v[5])
{
  const int I = a / 2;
  return a % 2 == 0 ? k->gx[I] * v[0] + k->gy[I] * v[1] + k->g3[I] * v[4]
                    : k->gx[I] * v[2] + k->gy[I] * v[3];
}

static double dot5(const double a[5], const double b[5])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4];
}

/* First Piola stress P = tau Fbar^-T in five components, from the Kirchhoff stress
 * t[4] = {11, 22, 12, 33} and Fi = Fbar^-1. */
static inline void piola_stress(const double t[4], const double Fi[5], double P[5])
{
  P[0] = t[0] * Fi[0] + t[2] * Fi[1];
  P[1] = t[0] * Fi[2] + t[2] * Fi[3];
  P[2] = t[2] * Fi[0] + t[1] * Fi[1];
  P[3] = t[2] * Fi[2] + t[1] * Fi[3];
  P[4] = t[3] * Fi[4];
}

/* A = dP/dFbar in five components, from the Kirchhoff stress derivative dt[4][5], P and
 * Fbar^-1.  In
 *   dP_ij/dF_kl = dtau_im/dF_kl Finv_jm - Finv_jk P_il
 * the first term is the Piola transform of each column dtau/dF_kl (piola_stress, row by
 * row); the second vanishes between the in-plane block and 33. */
static void piola_tangent(const double dt[4][5], const double P[5], const double Fi[5],
                          double A[5][5])
{
  for (int q = 0; q < 5; q++) {
    A[0][q] = dt[0][q] * Fi[0] + dt[2][q] * Fi[1];
    A[1][q] = dt[0][q] * Fi[2] + dt[2][q] * Fi[3];
    A[2][q] = dt[2][q] * Fi[0] + dt[1][q] * Fi[1];
    A[3][q] = dt[2][q] * Fi[2] + dt[1][q] * Fi[3];
    A[4][q] = dt[3][q] * Fi[4];
  }
  const double Finv[2][2] = {{Fi[0], Fi[1]}, {Fi[2], Fi[3]}}, P2[2][2] = {{P[0], P[1]}, {P[2], P[3]}};
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++)
      for (int k = 0; k < 2; k++)
        for (int l = 0; l < 2; l++) A[2 * i + j][2 * k + l] -= Finv[j][k] * P2[i][l];
  A[4][4] -= Fi[4] * P[4];
}

/* The geometry of an element at u: the kinematics of its points, the volume ratio and
 * the F-bar factors (pass 1 of the evaluation). */
typedef struct {
  kin k[4];
  double V, wv[4], m[8];   /* reference volume; w' = J dV / v; m_a */
  double alpha[4], al[4][8], Fs[4][5], Fb[4][5];
} elem_geo;

static int geometry(const cell_elem_ctx *ec, const cell_elem_ref *r, const double u[8],
                    elem_geo *G)
{
  const int axi = ec->kind == CW_AXISYMMETRIC;
  const double d = axi ? 3.0 : 2.0;
  kin *k = G->k;
  double v = 0, V = 0;
  for (int g = 0; g < 4; g++) {
    kinematics(ec->kind, r, g, u, &k[g]);
    if (!(k[g].J > 0)) return CELL_ELEM_CUT;
    v += k[g].J * k[g].dV; /* the 2x2 Gauss weights are 1 */
    V += k[g].dV;
  }
  const double Jm = v / V;
  G->V = V;
  memset(G->m, 0, sizeof G->m);
  for (int g = 0; g < 4; g++) {
    G->wv[g] = k[g].J * k[g].dV / v;
    for (int a = 0; a < 8; a++) G->m[a] += G->wv[g] * k[g].trH[a];
  }
  for (int g = 0; g < 4; g++) {
    const double *F = k[g].F;
    /* (Jm / J)^(1/d).  sqrt in plane strain: correctly rounded and much cheaper than
     * pow.  Not cbrt in axisymmetry: glibc's is no faster than pow and up to 3 ulp off
     * (pow 0.52), which the volumetric stress at small strains would show. */
    G->alpha[g] = !ec->fbar ? 1 : axi ? pow(Jm / k[g].J, 1 / d) : sqrt(Jm / k[g].J);
    memcpy(G->Fs[g], F, sizeof G->Fs[g]);
    if (!axi) G->Fs[g][4] = 0; /* plane strain: only the in-plane block is scaled */
    for (int c = 0; c < 5; c++) G->Fb[g][c] = G->alpha[g] * G->Fs[g][c];
    if (!axi) G->Fb[g][4] = 1;
    const double ad = ec->fbar ? G->alpha[g] / d : 0; /* alpha_a = (alpha/d) beta_a */
    for (int a = 0; a < 8; a++) G->al[g][a] = ad * (G->m[a] - k[g].trH[a]);
  }
  return CELL_ELEM_OK;
}

/* Pass 3: from the points' Kirchhoff stresses t, Fbar^-1, P, P:F^s, c_M and the internal
 * force f_a = sum_g w P : D_a; the Cauchy stresses into sig (if not NULL). */
typedef struct {
  double Fbi[4][5], P[4][5], PFs[4], cM;
} elem_stress;

static void stresses(const cell_elem_ctx *ec, const elem_geo *G, const double t[4][4],
                     elem_stress *S, double f[8], double sig[4][4])
{
  const double d = ec->kind == CW_AXISYMMETRIC ? 3.0 : 2.0;
  memset(f, 0, 8 * sizeof(double));
  S->cM = 0;
  for (int g = 0; g < 4; g++) {
    const double *Fbg = G->Fb[g];
    const double db = Fbg[0] * Fbg[3] - Fbg[1] * Fbg[2], rdb = 1 / db;
    double *Fbi = S->Fbi[g];
    Fbi[0] = Fbg[3] * rdb;
    Fbi[1] = -Fbg[1] * rdb;
    Fbi[2] = -Fbg[2] * rdb;
    Fbi[3] = Fbg[0] * rdb;
    Fbi[4] = 1 / Fbg[4];
    if (sig) {
      const double rJb = 1 / (db * Fbg[4]);
      for (int c = 0; c < 4; c++) sig[g][c] = t[g][c] * rJb;
    }
    piola_stress(t[g], Fbi, S->P[g]);
    const double w = G->k[g].dV;
    S->PFs[g] = dot5(S->P[g], G->Fs[g]);
    for (int a = 0; a < 8; a++)
      f[a] += w * (G->alpha[g] * gdot(&G->k[g], a, S->P[g]) + G->al[g][a] * S->PFs[g]);
    S->cM += w * G->alpha[g] / d * S->PFs[g];
  }
}

/* sum_g alpha G_a : e_g + alpha_a e_g : F^s, the derivative by the dofs of a scalar whose
 * derivatives by Fbar at the points are e_g, added into out[8] */
static void add_gradient(const elem_geo *G, const double e[4][5], double out[8])
{
  for (int g = 0; g < 4; g++) {
    const double eFs = dot5(e[g], G->Fs[g]);
    for (int a = 0; a < 8; a++)
      out[a] += G->alpha[g] * gdot(&G->k[g], a, e[g]) + G->al[g][a] * eFs;
  }
}

int cell_element_residual(const cell_elem_ctx *ec, const cell_elem_ref *ref, const double u[8],
                          const mat_state old[4], mat_state trial[4], double f[8],
                          double sig[4][4], double *step_factor, cell_elem_tan *tan)
{
  *step_factor = 1;
  memset(f, 0, 8 * sizeof(double));
  elem_geo G;
  if (!ref->ok || geometry(ec, ref, u, &G)) return CELL_ELEM_CUT;
  const kin *k = G.k;
  const double V = G.V;

  /* Pass 2: the material at every point.  With element damage (layer elements, like
   * the one-point elements of the thesis's ABAQUS model, and consistent with the
   * characteristic length sqrt(area)) the points return their effective stress and
   * flow, and one damage state driven by the element's mean plastic strain increment
   * scales all four: tau_g = (1 - Dv) tau_bar_g. */
  mat_input in = ec->in;
  in.tangent = tan != NULL;
  const int edam = ec->element_damage && in.damage;
  double t[4][4], dt_scratch[4][4][5];
  double(*dt)[4][5] = tan ? tan->dt : dt_scratch;
  mat_flow fl[4];
  for (int g = 0; g < 4; g++) {
    double sf = 1;
    /* the chord in one: its trial log strain is straight (the trial deviator nearly, through
     * e^{-tr e}: second order in the step's volume change) */
    const int parabola = ec->path && ec->path[g].has_m && ec->path_r > 0;
    const mat_step_path pa = {.start = ec->path ? ec->path + g : NULL, .r = ec->path_r,
                              .sub = parabola ? ec->path_chords : 1};
    in.path = ec->path ? &pa : NULL;
    mat_status ms = edam ? mat_update_effective(ec->mat, &old[g], G.Fb[g], &in, &trial[g], t[g],
                                                dt[g], &fl[g])
                         : mat_update(ec->mat, &old[g], G.Fb[g], &in, &trial[g], t[g], dt[g], &sf);
    if (ms != MAT_OK) return CELL_ELEM_CUT;
    if (sf < *step_factor) *step_factor = sf;
  }

  double Dv = 0; /* element damage */
  if (tan) tan->coupled = tan->upl = 0;
  if (edam && !old[0].failed) {
    double de = 0, eta = 0;
    for (int g = 0; g < 4; g++) {
      de += k[g].dV / V * fl[g].deqps;
      eta += k[g].dV / V * fl[g].eta;
    }
    mat_state ds = old[0];
    double cd, ce, cu[2];
    mat_damage_evolve(ec->mat, &in, &old[0], de, eta, &ds, &cd, &ce, cu);
    Dv = ds.Dv;
    if (ec->upl) {
      /* the plastic displacement of the element's fracture process and (by the tangent
       * pass) its gradient: the constraint of fracture-process controlled path following,
       * constraint.c */
      memset(ec->upl, 0, 9 * sizeof(double));
      ec->upl[8] = ds.upl - old[0].upl;
      if (tan) {
        tan->upl = 1;
        for (int g = 0; g < 4; g++)
          for (int c = 0; c < 5; c++)
            tan->eU[g][c] = k[g].dV / V * (cu[0] * fl[g].ddeqps[c] + cu[1] * fl[g].deta[c]);
      }
    }
    for (int g = 0; g < 4; g++) {
      trial[g].omega = ds.omega;
      trial[g].upl = ds.upl;
      trial[g].D = ds.D;
      trial[g].Dv = ds.Dv;
      trial[g].failed = ds.failed;
    }
    if (in.step_dD > 0 && Dv - old[0].Dv > in.step_dD)
      *step_factor = fmin(*step_factor, fmax(in.step_dD / (Dv - old[0].Dv), 0.1));
    if (tan)
      /* dV/V dDv/dFbar at every point: with f_bar = f / (1 - Dv), the tangent pass adds
       * K -= f_bar (x) dDv/du */
      for (int g = 0; g < 4; g++)
        for (int c = 0; c < 5; c++)
          tan->eD[g][c] = k[g].dV / V * (cd * fl[g].ddeqps[c] + ce * fl[g].deta[c]);
    for (int g = 0; g < 4; g++) {
      for (int c = 0; c < 4; c++) t[g][c] *= 1 - Dv;
      if (tan)
        for (int c = 0; c < 4; c++)
          for (int q = 0; q < 5; q++) dt[g][c][q] *= 1 - Dv;
    }
    if (tan) tan->coupled = Dv > 0;
  } else if (edam) {
    for (int g = 0; g < 4; g++) memset(t[g], 0, sizeof t[g]), memset(dt[g], 0, sizeof dt[g]);
  }
  if (tan) {
    memcpy(tan->t, t, sizeof tan->t);
    tan->Dv = Dv;
  }

  elem_stress S;
  stresses(ec, &G, (const double(*)[4])t, &S, f, sig);
  return CELL_ELEM_OK;
}

int cell_element_path_start(const cell_elem_ctx *ec, const cell_elem_ref *ref,
                            const double u0[8], const double um[8], const mat_state old[4],
                            mat_path_start ps[4])
{
  elem_geo G0, Gm;
  if (!ref->ok || geometry(ec, ref, u0, &G0)) return CELL_ELEM_CUT;
  const int m = um && !geometry(ec, ref, um, &Gm);
  for (int g = 0; g < 4; g++)
    if (mat_path_start_init(ec->mat, &old[g], G0.Fb[g], m ? Gm.Fb[g] : NULL, &ps[g]))
      return CELL_ELEM_CUT;
  return CELL_ELEM_OK;
}

void cell_element_tangent(const cell_elem_ctx *ec, const cell_elem_ref *ref, const double u[8],
                          const cell_elem_tan *tan, double *K)
{
  const double d = ec->kind == CW_AXISYMMETRIC ? 3.0 : 2.0;
  const int fbar = ec->fbar;
  memset(K, 0, 64 * sizeof(double));
  elem_geo G;
  if (geometry(ec, ref, u, &G)) return; /* not reached: the residual pass accepted u */
  double f[8];
  elem_stress S;
  stresses(ec, &G, tan->t, &S, f, NULL);
  const double cM = S.cM;

  /* Pass 4: the tangent, point by point (see "Evaluation" above). */
  for (int g = 0; g < 4; g++) {
    const kin *kg = &G.k[g];
    const double w = kg->dV, ag = G.alpha[g], *alg = G.al[g], *Fsg = G.Fs[g], *Pg = S.P[g];
    double Ag[5][5];
    piola_tangent(tan->dt[g], Pg, S.Fbi[g], Ag);

    /* Ae = w alpha^2 A + kT T */
    const double kT = fbar ? w * ag / d * S.PFs[g] - cM * G.wv[g] : 0, wa2 = w * ag * ag;
    double Ae[5][5];
    for (int p = 0; p < 5; p++)
      for (int q = 0; q < 5; q++) Ae[p][q] = wa2 * Ag[p][q];
    const double *Fi = kg->Fi, Finv[2][2] = {{Fi[0], Fi[1]}, {Fi[2], Fi[3]}};
    for (int i = 0; i < 2; i++)
      for (int j = 0; j < 2; j++)
        for (int kk = 0; kk < 2; kk++)
          for (int l = 0; l < 2; l++) Ae[2 * i + j][2 * kk + l] += kT * Finv[j][kk] * Finv[l][i];
    Ae[4][4] += kT * Fi[4] * Fi[4];

    /* Y, Z and c */
    double Y[5], Z[5], FsAFs = 0;
    for (int p = 0; p < 5; p++) {
      double AF = 0, FA = 0;
      for (int q = 0; q < 5; q++) {
        AF += Ag[p][q] * Fsg[q];
        FA += Fsg[q] * Ag[q][p];
      }
      FsAFs += Fsg[p] * AF;
      Y[p] = w * (ag * AF + Pg[p]);
      Z[p] = w * (ag * FA + Pg[p]);
    }
    const double c = w * (FsAFs + S.PFs[g] / ag) + (fbar ? cM * G.wv[g] * (d * d) / (ag * ag) : 0);

    /* R_b = Ae : G_b + alpha_b Y, by component so that the pair loop runs along b;
     * s_b = G_b : Z + c alpha_b */
    double R[5][8], s[8];
    for (int J = 0; J < 4; J++) {
      const double gx = kg->gx[J], gy = kg->gy[J], g3 = kg->g3[J];
      const double alx = alg[2 * J], aly = alg[2 * J + 1];
      for (int p = 0; p < 5; p++) {
        R[p][2 * J] = Ae[p][0] * gx + Ae[p][1] * gy + Ae[p][4] * g3 + alx * Y[p];
        R[p][2 * J + 1] = Ae[p][2] * gx + Ae[p][3] * gy + aly * Y[p];
      }
      s[2 * J] = gx * Z[0] + gy * Z[1] + g3 * Z[4] + c * alx;
      s[2 * J + 1] = gx * Z[2] + gy * Z[3] + c * aly;
    }

    /* K_ab += G_a : R_b + alpha_a s_b */
    for (int I = 0; I < 4; I++) {
      const double gx = kg->gx[I], gy = kg->gy[I], g3 = kg->g3[I];
      const double alx = alg[2 * I], aly = alg[2 * I + 1];
      double *Kx = K + 16 * I, *Ky = Kx + 8;
      for (int b = 0; b < 8; b++) {
        Kx[b] += gx * R[0][b] + gy * R[1][b] + g3 * R[4][b] + alx * s[b];
        Ky[b] += gx * R[2][b] + gy * R[3][b] + aly * s[b];
      }
    }
  }
  if (tan->upl && ec->upl) add_gradient(&G, tan->eU, ec->upl);
  /* the element damage couples all points: K -= f_bar (x) dDv/du, f_bar = f / (1 - Dv) */
  if (tan->coupled) {
    double gD[8] = {0};
    add_gradient(&G, tan->eD, gD);
    const double Dv = tan->Dv;
    for (int a = 0; a < 8; a++)
      for (int b = 0; b < 8; b++) K[8 * a + b] -= f[a] / (1 - Dv) * gD[b];
  }
}

int cell_element(const cell_elem_ctx *ec, const double X[8], const double u[8],
                 const mat_state old[4], mat_state trial[4], double f[8], double *K,
                 double sig[4][4], double *step_factor)
{
  const int tangent = ec->in.tangent && K;
  cell_elem_tan tan;
  cell_elem_ref ref;
  cell_element_reference(ec->kind, X, &ref);
  int rc = cell_element_residual(ec, &ref, u, old, trial, f, sig, step_factor,
                                 tangent ? &tan : NULL);
  if (rc == CELL_ELEM_OK && tangent) cell_element_tangent(ec, &ref, u, &tan, K);
  return rc;
}

double cell_element_centroid_x(const double X[8])
{
  /* the area centroid of the quadrilateral: x_c = sum (x_i + x_j) c_ij / (6 A),
   * c_ij = x_i y_j - x_j y_i */
  double A = 0, cx = 0;
  for (int I = 0; I < 4; I++) {
    const int J = (I + 1) % 4;
    const double c = X[2 * I] * X[2 * J + 1] - X[2 * J] * X[2 * I + 1];
    A += 0.5 * c;
    cx += (X[2 * I] + X[2 * J]) * c;
  }
  return A != 0 ? cx / (6 * A) : 0.25 * (X[0] + X[2] + X[4] + X[6]);
}

double cell_element_area(const double X[8], const double u[8])
{
  /* shoelace formula on the current nodal positions */
  double x[8];
  for (int i = 0; i < 8; i++) x[i] = X[i] + (u ? u[i] : 0);
  double A = 0;
  for (int I = 0; I < 4; I++) {
    int J = (I + 1) % 4;
    A += x[2 * I] * x[2 * J + 1] - x[2 * J] * x[2 * I + 1];
  }
  return 0.5 * A;
}
