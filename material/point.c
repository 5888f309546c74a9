/* point.c -- the material point of cellwork (mat.h): Hencky elasticity, von Mises perfect
 * plasticity integrated by the exponential map, ductile damage.
 *
 * mat_update is one straight pipeline; each stage is a static function below:
 *   1. kinematics    J = det F; trial elastic b = F Cp^{-1} F^T (Cp^{-1} of the old state)
 *   2. log strain    eps = 1/2 ln b and A = d eps / dF, eigenvector free (log2x2)
 *   3. Hencky        tau_bar = K tr(eps) I + 2G dev(eps)
 *   4. return map    radial in log strain, on the Cauchy Mises stress q/J = sigma_y
 *   5. tangent       d tau_bar/dF = (d tau/d eps) A + (d tau/dJ) (x) dJ/dF
 *   6. damage        omega, upl, D, Dv and dDv/dF; tau = (1 - Dv) tau_bar
 * References: de Souza Neto, Peric & Owen (SdN), Computational Methods for Plasticity
 * (2008), ch. 14 (finite strain elastoplasticity: logarithmic elastic strain, exponential
 * map, the small-strain return of the von Mises model applied to log strains); Simo,
 * CMAME 99 (1992) 61-112.  SPEC section 4 for the damage law.
 *
 * Storage.  Symmetric block-diagonal tensors are t[4] = {11, 22, 12, 33} (mat.h).  Every
 * derivative here is taken with respect to these four independent components (a change of
 * the 12 component changes 12 and 21 together), so a chain rule is a plain matrix product
 * and the 12 component counts twice only where a full contraction is written out, through
 * the weights W: a : b = sum_i W[i] a[i] b[i]. */
#include <math.h>
#include <string.h>

#include "mat.h"

static const double ID[4] = {1, 1, 0, 1}; /* the identity tensor */
static const double W[4] = {1, 1, 2, 1};  /* contraction weights (12 appears twice) */

/* Series branches.  g(s) = atanh(sqrt s)/sqrt s is summed for s < G_SERIES_S (13 terms:
 * truncation < s^13/27 < 1e-18), because its derivative's closed form cancels for small s;
 * sinh(r)/r is summed for r^2 < SINHC_SERIES_R2 (through r^12/13!: truncation < 1e-21). */
#define G_SERIES_S 0.05
#define SINHC_SERIES_R2 0.05

/* step_factor (mat.h): a step is large for this point when the plastic strain increment
 * exceeds in->step_deqps or the damage grows by more than in->step_dD (the softening then
 * outruns the global Newton); 0 switches a criterion off.  The radial return itself is
 * exact for proportional paths at any step size, so the strain criterion is off by
 * default in the cell.  The suggestion is limit / increment, never below STEP_MIN. */
#define STEP_MIN 0.1

/* g(s) = atanh(sqrt s)/sqrt s = sum_k s^k/(2k+1), and g'(s) = (1/(1-s) - g)/(2s), for
 * 0 <= s < 1 (s = (rho/m)^2 < 1 for an SPD matrix). */
static void atanh_ratio(double s, double *g, double *dg)
{
  /* c[k] = 1/(2k+1), d[k] = (k+1)/(2k+3): coefficients of s^k in g and g' */
  static const double c[13] = {1.0,      1.0 / 3,  1.0 / 5,  1.0 / 7,  1.0 / 9,
                               1.0 / 11, 1.0 / 13, 1.0 / 15, 1.0 / 17, 1.0 / 19,
                               1.0 / 21, 1.0 / 23, 1.0 / 25};
  static const double d[12] = {1.0 / 3,   2.0 / 5,   3.0 / 7,   4.0 / 9,
                               5.0 / 11,  6.0 / 13,  7.0 / 15,  8.0 / 17,
                               9.0 / 19,  10.0 / 21, 11.0 / 23, 12.0 / 25};
  if (s < G_SERIES_S) {
    double a = c[12], b = d[11];
    for (int k = 11; k >= 0; k--) a = a * s + c[k];
    for (int k = 10; k >= 0; k--) b = b * s + d[k];
    *g = a;
    *dg = b;
  } else {
    const double x = sqrt(s);
    *g = atanh(x) / x;
    *dg = (1.0 / (1.0 - s) - *g) / (2.0 * s);
  }
}

/* eps = 1/2 ln b of the in-plane block b = {b11, b22, b12} (SPD), without eigenvectors:
 * with m = tr b/2, D = b - m I (traceless), rho^2 = D11^2 + D12^2 (b has eigenvalues
 * m +- rho) and s = rho^2/m^2,
 *     ln b = 1/2 ln(det b) I + h D,   h = atanh(rho/m)/rho = g(s)/m,
 * which is smooth at rho = 0.  lndet = ln det b comes from the caller, formed accurately
 * near F = I.  If de != NULL, de[i][k] = d eps_i / d b_k, from d ln det b = b^{-1} : db,
 * dD = db - (tr db/2) I, d rho^2 = D : db and dh = h_m dm + h_r d rho^2 with
 * h_m = -(g + 2 s g')/m^2, h_r = g'/m^3. */
static void log2x2(const double b[3], double lndet, double eps[3], double de[3][3])
{
  const double m = 0.5 * (b[0] + b[1]), D11 = 0.5 * (b[0] - b[1]), D12 = b[2];
  const double s = (D11 * D11 + D12 * D12) / (m * m);
  double g, dg;
  atanh_ratio(s, &g, &dg);
  const double h = g / m;
  eps[0] = 0.25 * lndet + 0.5 * h * D11;
  eps[1] = 0.25 * lndet - 0.5 * h * D11;
  eps[2] = 0.5 * h * D12;
  if (!de) return;
  const double det = b[0] * b[1] - b[2] * b[2];
  const double dlndet[3] = {b[1] / det, b[0] / det, -2.0 * b[2] / det};
  const double hm = -(g + 2.0 * s * dg) / (m * m), hr = dg / (m * m * m);
  /* dm/db = {1/2, 1/2, 0}; d rho^2/db = {D11, -D11, 2 D12} (D : db, 12 twice) */
  const double dh[3] = {0.5 * hm + hr * D11, 0.5 * hm - hr * D11, 2.0 * hr * D12};
  const double dD11[3] = {0.5, -0.5, 0.0}, dD12[3] = {0.0, 0.0, 1.0};
  for (int k = 0; k < 3; k++) {
    const double t = 0.5 * (dh[k] * D11 + h * dD11[k]);
    de[0][k] = 0.25 * dlndet[k] + t;
    de[1][k] = 0.25 * dlndet[k] - t;
    de[2][k] = 0.5 * (dh[k] * D12 + h * dD12[k]);
  }
}

/* exp of the in-plane block a = {a11, a22, a12}: with mu = tr a/2, Delta = a - mu I and
 * r^2 = Delta11^2 + Delta12^2 (Delta has eigenvalues +- r),
 *     exp(a) = e^mu [cosh r I + (sinh r / r) Delta]. */
static void exp2x2(const double a[3], double out[3])
{
  const double mu = 0.5 * (a[0] + a[1]), d11 = 0.5 * (a[0] - a[1]), d12 = a[2];
  const double r2 = d11 * d11 + d12 * d12, r = sqrt(r2);
  double shr; /* sinh r / r = sum_k r^2k / (2k+1)! */
  if (r2 < SINHC_SERIES_R2)
    shr = 1 + r2 / 6 * (1 + r2 / 20 * (1 + r2 / 42 * (1 + r2 / 72 * (1 + r2 / 110 *
                                                                     (1 + r2 / 156)))));
  else
    shr = sinh(r) / r;
  const double em = exp(mu), ch = cosh(r);
  out[0] = em * (ch + shr * d11);
  out[1] = em * (ch - shr * d11);
  out[2] = em * shr * d12;
}

/* Stages 1-2: trial elastic log strain eps = 1/2 ln(F Cp^{-1} F^T) and, if A != NULL,
 * A[i][j] = d eps_i / d F_j.  J2m1 = det(in-plane F) - 1.  Returns 1 if b is not SPD. */
static int trial_strain(const double F[5], double J2m1, const double c[4], double eps[4],
                        double A[4][5])
{
  /* b = H F^T with H = F C (in-plane blocks) */
  const double H11 = F[0] * c[0] + F[1] * c[2], H12 = F[0] * c[2] + F[1] * c[1];
  const double H21 = F[2] * c[0] + F[3] * c[2], H22 = F[2] * c[2] + F[3] * c[1];
  const double b[3] = {H11 * F[0] + H12 * F[1], H21 * F[2] + H22 * F[3],
                       H11 * F[2] + H12 * F[3]};
  const double detc = c[0] * c[1] - c[2] * c[2];
  /* a 2x2 symmetric matrix is SPD iff its trace and determinant are positive */
  if (!(b[0] + b[1] > 0) || !(b[0] * b[1] - b[2] * b[2] > 0) || !(detc > 0) || !(c[3] > 0))
    return 1;
  /* ln det b = 2 ln det F + ln det C, with log1p so that small strains keep their digits */
  const double lndet = 2.0 * log1p(J2m1) + log(detc);
  double de[3][3];
  log2x2(b, lndet, eps, A ? de : NULL);
  eps[3] = log1p(F[4] - 1.0) + 0.5 * log(c[3]); /* 1/2 ln(F33^2 c33) */
  if (!A) return 0;
  /* db/dF over {F11, F12, F21, F22}: db_ij = dF_ik H_jk + H_ik dF_jk */
  const double db[3][4] = {{2 * H11, 2 * H12, 0, 0}, {0, 0, 2 * H21, 2 * H22},
                           {H21, H22, H11, H12}};
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 4; j++)
      A[i][j] = de[i][0] * db[0][j] + de[i][1] * db[1][j] + de[i][2] * db[2][j];
    A[i][4] = 0;
  }
  for (int j = 0; j < 4; j++) A[3][j] = 0;
  A[3][4] = 1.0 / F[4];
  return 0;
}

/* The plastic state after a radial return: eps_e = eps - (1 - ratio) dev eps (the flow
 * direction is dev eps itself), b_e = exp(2 eps_e), Cp^{-1} = F^{-1} b_e F^{-T} (SdN ch.
 * 14: the exponential map keeps det Cp^{-1} = 1 because the flow is deviatoric). */
static void plastic_state(const double F[5], double J2, const double eps[4],
                          const double dev[4], double ratio, double c[4])
{
  const double a[3] = {2 * (eps[0] - (1 - ratio) * dev[0]), 2 * (eps[1] - (1 - ratio) * dev[1]),
                       2 * (eps[2] - (1 - ratio) * dev[2])};
  double be[3];
  exp2x2(a, be);
  const double be33 = exp(2 * (eps[3] - (1 - ratio) * dev[3]));
  const double i11 = F[3] / J2, i12 = -F[1] / J2, i21 = -F[2] / J2, i22 = F[0] / J2;
  const double M11 = i11 * be[0] + i12 * be[2], M12 = i11 * be[2] + i12 * be[1];
  const double M21 = i21 * be[0] + i22 * be[2], M22 = i21 * be[2] + i22 * be[1];
  c[0] = M11 * i11 + M12 * i12;
  c[1] = M21 * i21 + M22 * i22;
  c[2] = M11 * i21 + M12 * i22;
  c[3] = be33 / (F[4] * F[4]);
}

/* ---- Path integration (mat_step_path) ----------------------------------------------
 * In the normalized deviator s = dev(tau)/J the yield surface is the sphere |s| = R,
 * R = sqrt(2/3) sigma_y (q/J = sigma_y), and perfect plasticity moves s by
 *     ds = du - (du . n) n  on the sphere (n = s/R, du . n > 0),  ds = du inside,
 * where u is the elastic trial deviator.  Along a straight du this has a closed form
 * (Krieg & Krieg, J. Pressure Vessel Technol. 99 (1977) 510; in log strain by the same
 * argument as SdN ch. 14): s stays in the plane of n0 and du, and the angle psi between
 * du and n obeys psi' = -(|du|/R) sin psi, so tan(psi/2) = tan(theta/2) e^{-c/R}.  The
 * radial return is its limit for a du along n0; off it, the radial return is first order
 * in the step.  Measured (compaction N = 360, RD 0.90, 217 increments, against the
 * parabola at an eighth of the steps): the surface layer's plastic strain is 3.8 % short
 * with the radial return, 2.1 % exactly along the chord and 0.4 % along the parabola in
 * four chords (README, "The path of an increment"). */

static double dotw(const double a[4], const double b[4])
{
  return a[0] * b[0] + a[1] * b[1] + 2 * a[2] * b[2] + a[3] * b[3];
}

/* chord_exact's elastic outcome: so = s + u = e, identity derivatives */
static int chord_elastic(const double e[4], int deriv, double so[4], double *L, double P[4][4],
                         double Q[4][4], double Ls[4], double Lu[4])
{
  memcpy(so, e, 4 * sizeof *e);
  *L = 0;
  if (deriv)
    for (int i = 0; i < 4; i++) {
      for (int j = 0; j < 4; j++) P[i][j] = Q[i][j] = i == j;
      Ls[i] = Lu[i] = 0;
    }
  return 0;
}

/* One chord: from the stress s (|s| <= R) along the trial increment u.  Out: the stress
 * so, L = int du . n over the plastic part (the plastic strain increment is
 * sqrt(2/3) J L / (2G)), and P = dso/ds, Ls = dL/ds if deriv & 1, Q = dso/du, Lu = dL/du
 * if deriv & 2.
 * Returns 1 if the chord leaves the elastic ball.
 * In terms of the exit point s^ = s + a^ u (|s^| = R, a^ the larger root, 0 if s is on
 * the sphere and u points out), the plastic part ur = (1 - a^) u, a = ur . s^/R and
 * c = |ur|, with w = c - a, p = c + a, k = e^{-c/R} and T = k^2 w/p = tan^2(psi_1/2):
 *     so = A s^ + B ur,  A = cos phi - a sin(phi)/b,  B = R sin(phi)/b  (b = |ur x n0|),
 *     cos phi = (a (1 - T) + 2 k w) / (c (1 + T)),
 *     sin(phi)/b = (1 - k) (w (1 + k) + 2 a) / (p c (1 + T)),
 *     L = c + R log1p(-w (1 - k)(1 + k) / (2c)),
 * all smooth at b = 0 (a proportional step: A = k, B = R (1 - k)/c, L = c); 1 - k is
 * formed by expm1, so small steps (c << R) keep their digits. */
static int chord_exact(double R, const double s_in[4], const double u[4], int deriv,
                       double so[4], double *L, double P[4][4], double Q[4][4], double Ls[4],
                       double Lu[4])
{
  double s[4], e[4];
  memcpy(s, s_in, sizeof s);
  const double ss = dotw(s, s);
  if (ss > R * R) /* a start off the sphere by rounding: back onto it */
    for (int i = 0; i < 4; i++) s[i] *= R / sqrt(ss);
  for (int i = 0; i < 4; i++) e[i] = s[i] + u[i];
  /* |s + u|^2 - R^2, with a start outside the sphere by rounding counted as on it: a
   * zero u (an assembly at the committed state) stays elastic */
  const double su = dotw(s, u), uu = dotw(u, u), s2 = dotw(s, s);
  const double out = 2 * su + uu + fmin(s2 - R * R, 0);
  if (!(out > 0 && uu > 0)) {
    return chord_elastic(e, deriv, so, L, P, Q, Ls, Lu);
  }
  double disc = su * su - uu * (s2 - R * R);
  if (disc < 0) disc = 0;
  double at = (-su + sqrt(disc)) / uu;
  if (at < 0) at = 0;
  double st[4], ur[4];
  for (int i = 0; i < 4; i++) st[i] = s[i] + at * u[i], ur[i] = (1 - at) * u[i];
  double a = dotw(ur, st) / R, c = sqrt(dotw(ur, ur));
  if (!(c > 1e-300 * R)) { /* the exit at the very end (by rounding): elastic */
    return chord_elastic(e, deriv, so, L, P, Q, Ls, Lu);
  }
  if (a > c) a = c;
  if (a < 0) a = 0;
  const double w = c - a, p = c + a, k = exp(-c / R), m1 = -expm1(-c / R);
  const double T = k * k * w / p, D1 = c * (1 + T);
  const double N1 = a * (1 - T) + 2 * k * w, Z = w * (1 + k) + 2 * a, N2 = m1 * Z / p;
  const double cphi = N1 / D1, sphi = N2 / D1;
  const double A = cphi - a * sphi, B = R * sphi;
  const double Lam = -w * m1 * (1 + k) / (2 * c);
  *L = c + R * log1p(Lam);
  for (int i = 0; i < 4; i++) so[i] = A * st[i] + B * ur[i];
  if (!deriv) return 1;

  /* the scalars' partial derivatives by a and c */
  const double kc = -k / R, m1c = k / R;
  const double Ta = -2 * c * k * k / (p * p);
  const double Tc = -2 * k * k * w / (R * p) + 2 * a * k * k / (p * p);
  const double D1a = c * Ta, D1c = 1 + T + c * Tc;
  const double N1a = 1 - T - a * Ta - 2 * k, N1c = -a * Tc + 2 * kc * w + 2 * k;
  const double Za = m1, Zc = 1 + k + w * kc;
  const double N2a = (m1 * Za - N2) / p, N2c = (m1c * Z + m1 * Zc - N2) / p;
  const double cpa = (N1a - cphi * D1a) / D1, cpc = (N1c - cphi * D1c) / D1;
  const double spa = (N2a - sphi * D1a) / D1, spc = (N2c - sphi * D1c) / D1;
  const double Aa = cpa - sphi - a * spa, Ac = cpc - a * spc, Ba = R * spa, Bc = R * spc;
  const double Lama = m1 * (1 + k) / (2 * c);
  const double Lamc = -((1 + k) * m1 + w * m1c * (1 + k) + w * m1 * kc) / (2 * c) - Lam / c;
  const double La = R * Lama / (1 + Lam), Lc = 1 + R * Lamc / (1 + Lam);

  /* the exit point's derivatives: |s + a^ u|^2 = R^2, so
   * da^ = -(s^ . ds + a^ s^ . du) / (s^ . u) (0 when a^ is clipped at 0) */
  double gs[4] = {0}, gu[4] = {0}; /* da^/ds, da^/du (row vectors) */
  if (at > 0) {
    const double stu = dotw(st, u);
    for (int j = 0; j < 4; j++) {
      const double wj = j == 2 ? 2 : 1;
      gs[j] = -wj * st[j] / stu;
      gu[j] = -at * wj * st[j] / stu;
    }
  }
  /* For x = s (deriv & 1) and x = u (deriv & 2): d s^/dx = sg I + u (x) g and
   * d ur/dx = rh I - u (x) g, with (sg, rh) = (1, 0) for s and (a^, 1 - a^) for u.  Then
   *   da = (rh W s^ + sg W ur + (ur . u - s^ . u) g) / R,  dc = (rh W ur - (ur . u) g) / c,
   *   dso/dx = (A sg + B rh) I + (A - B) u (x) g + s^ (x) dA + ur (x) dB,
   * an identity plus three outer products (W: the weights of the 12 component). */
  const double uru = dotw(ur, u), stu = dotw(st, u);
  for (int x = 0; x < 2; x++) {
    if (!(deriv & (1 << x))) continue;
    const double *g = x == 0 ? gs : gu, sg = x == 0 ? 1 : at, rh = x == 0 ? 0 : 1 - at;
    double da[4], dc[4];
    for (int j = 0; j < 4; j++) {
      const double wj = j == 2 ? 2 : 1;
      da[j] = (wj * (rh * st[j] + sg * ur[j]) + (uru - stu) * g[j]) / R;
      dc[j] = (wj * rh * ur[j] - uru * g[j]) / c;
    }
    double(*M)[4] = x == 0 ? P : Q;
    double *Lx = x == 0 ? Ls : Lu;
    const double dI = A * sg + B * rh, AB = A - B;
    for (int j = 0; j < 4; j++) {
      const double dA = Aa * da[j] + Ac * dc[j], dB = Ba * da[j] + Bc * dc[j];
      for (int i2 = 0; i2 < 4; i2++)
        M[i2][j] = (i2 == j) * dI + AB * u[i2] * g[j] + st[i2] * dA + ur[i2] * dB;
      Lx[j] = La * da[j] + Lc * dc[j];
    }
  }
  return 1;
}

/* The normalized trial deviator s(e) = 2G dev(e) e^{-tr e} of an elastic log strain e
 * (e^{tr e} = J: the plastic flow is isochoric), and e^{-tr e} into *xo (path_return's
 * ds/de = 2G e^{-tr} I_dev - s (x) 1 needs it). */
static void trial_deviator(double G, const double e[4], double s[4], double *xo)
{
  const double tr = e[0] + e[1] + e[3], x = exp(-tr);
  *xo = x;
  for (int i = 0; i < 4; i++) s[i] = 2 * G * (e[i] - tr / 3 * ID[i]) * x;
}

/* The path of the step (mat_step_path): e(alpha) = cm em + c0 e0 + c1 e1 at alpha in
 * [0, 1], the Lagrange parabola through alpha = -r, 0, 1 (or the chord). */
static void path_coeffs(const mat_step_path *pa, double al, double c[3])
{
  if (!(pa->start->has_m && pa->r > 0)) {
    c[0] = 0, c[1] = 1 - al, c[2] = al;
    return;
  }
  const double r = pa->r;
  c[0] = al * (al - 1) / (r * (r + 1));
  c[1] = -(al + r) * (al - 1) / r;
  c[2] = al * (al + r) / (1 + r);
}

#define PATH_MAX_SUB 16

/* The polar rotation of the in-plane block of F (F = Rot U): Rot is proportional to
 * F + cof F = [[a, -b], [b, a]], a = F11 + F22, b = F21 - F12, so cos th = a/n and
 * sin th = b/n with n = |(a, b)|; d receives dth/dF. */
static void polar_rot(const double F[5], double *c, double *s, double d[5])
{
  const double a = F[0] + F[3], b = F[2] - F[1], n2 = a * a + b * b, n = sqrt(n2);
  *c = a / n, *s = b / n;
  if (!d) return;
  d[0] = d[3] = -b / n2;
  d[1] = -a / n2;
  d[2] = a / n2;
  d[4] = 0;
}

/* Q t Q^T of a symmetric t[4] for the in-plane rotation Q = [[c, -s], [s, c]] (in place
 * allowed; the transpose with -s) */
static void rot_sym(double c, double s, const double t[4], double o[4])
{
  const double t0 = t[0], t1 = t[1], t2 = t[2];
  o[0] = c * c * t0 - 2 * c * s * t2 + s * s * t1;
  o[1] = s * s * t0 + 2 * c * s * t2 + c * c * t1;
  o[2] = c * s * (t0 - t1) + (c * c - s * s) * t2;
  o[3] = t[3];
}

/* d(Q X Q^T)/dth at Q X Q^T = X: W X - X W, W the unit spin */
static void spin_sym(const double X[4], double o[4])
{
  o[0] = -2 * X[2];
  o[1] = 2 * X[2];
  o[2] = X[0] - X[1];
  o[3] = 0;
}

/* The log strains of the path's start, rotated back by their polar rotations so that a
 * superposed rotation changes nothing: the spatial components of strains at three times
 * mix three frames (measured: the chord's plastic strain moved by 3e-5 relative per 1e-3
 * rad of rotation superposed on the end alone) */
static int start_strain(const mat_state *old, const double F[5], double e[4])
{
  double c, sn;
  if (trial_strain(F, (F[0] - 1) + (F[3] - 1) + (F[0] - 1) * (F[3] - 1) - F[1] * F[2],
                   old->cpinv, e, NULL))
    return 1;
  polar_rot(F, &c, &sn, NULL);
  rot_sym(c, -sn, e, e);
  return 0;
}

int mat_path_start_init(const mat_props *p, const mat_state *old, const double F0[5],
                        const double Fm[5], mat_path_start *ps)
{
  memset(ps, 0, sizeof *ps);
  if (start_strain(old, F0, ps->e0)) return 1;
  if (Fm && !start_strain(old, Fm, ps->em)) ps->has_m = 1;
  /* the path's first point, the same at every iterate: path_return's e(0) is e0 to the
   * bit (its coefficients at alpha = 0 are 0, 1 and 0) */
  const double G = p->E / (2 * (1 + p->nu)), R = sqrt(2.0 / 3) * p->sigma_y;
  double x0;
  trial_deviator(G, ps->e0, ps->s0, &x0);
  ps->out0 = dotw(ps->s0, ps->s0) > R * R;
  return 0;
}

/* Steps 4-5 along the path: e1 = eps (the trial at F_{n+1}) with A = d eps/dF, J, dJ.
 * Returns -1 if the path is elastic all along (the caller's elastic branch then holds),
 * else 0 with tb, dtb (if tangent), ns->eqps, ns->cpinv and the flow (not eta). */
static int path_return(const mat_props *p, const mat_state *old, const mat_step_path *pa,
                       const double F[5], double J2, double J, const double dJ[5],
                       const double eps[4], double A[4][5], int tangent, mat_state *ns,
                       double tb[4], double dtb[4][5], mat_flow *fl)
{
  const double K = p->E / (3 * (1 - 2 * p->nu)), G = p->E / (2 * (1 + p->nu));
  const double R = sqrt(2.0 / 3) * p->sigma_y;
  const mat_path_start *ps = pa->start;
  const double *e0 = ps->e0, *em = ps->em;
  /* the end's log strain in the frame of its right stretch, like the start's */
  double rc, rs, dth[5], e1[4];
  polar_rot(F, &rc, &rs, tangent ? dth : NULL);
  rot_sym(rc, -rs, eps, e1);

  /* the trial deviator at the ends of the chords; elastic all along if they all lie in
   * the ball (each chord then does: the ball is convex) */
  const int m = pa->sub < 1 ? 1 : pa->sub > PATH_MAX_SUB ? PATH_MAX_SUB : pa->sub;
  double str[PATH_MAX_SUB + 1][4], c1[PATH_MAX_SUB + 1];
  double xj[PATH_MAX_SUB + 1]; /* e^{-tr e} at the chords' ends */
  int outside = ps->out0;
  memcpy(str[0], ps->s0, sizeof str[0]);
  xj[0] = c1[0] = 0; /* not used: the chain rule starts at the first chord's end */
  for (int j = 1; j <= m; j++) {
    double c[3], pe[4];
    path_coeffs(pa, (double)j / m, c);
    for (int i = 0; i < 4; i++) pe[i] = c[0] * em[i] + c[1] * e0[i] + c[2] * e1[i];
    trial_deviator(G, pe, str[j], xj + j);
    c1[j] = c[2];
    if (dotw(str[j], str[j]) > R * R) outside = 1;
  }
  if (!outside) return -1;

  /* the chords; with the tangent, forward in e1 (the rotated end strain): ds_j/de1 =
   * N_j = P_j N_{j-1} + Q_j (M_j - M_{j-1}), with M_j = d s_trial(alpha_j)/de1 =
   * c1_j S(e(alpha_j)), S = ds/de = 2G e^{-tr} I_dev - s (x) 1 (trial_deviator), and
   * N_0 = M_0 = 0; dL_j/de1 likewise.  The chain to F (A1) comes once, at the end. */
  double s[4], N[4][4] = {{0}}, Mp[4][4] = {{0}}, sumL = 0, lsum[4] = {0};
  int any = 0, nnz = 0; /* nnz: N is not zero yet */
  memcpy(s, str[0], sizeof s);
  for (int j = 1; j <= m; j++) {
    double u[4], so[4], L, P[4][4], Q[4][4], Ls[4], Lu[4];
    for (int i = 0; i < 4; i++) u[i] = str[j][i] - str[j - 1][i];
    const int pl = chord_exact(R, s, u, tangent ? (nnz ? 3 : 2) : 0, so, &L, P, Q, Ls, Lu);
    any |= pl;
    sumL += L;
    if (tangent) {
      double Mj[4][4], dM[4][4];
      const double x = 2 * G * c1[j] * xj[j];
      for (int i = 0; i < 4; i++)
        for (int l = 0; l < 4; l++) {
          Mj[i][l] = x * ((i == l) - ID[i] * ID[l] / 3) - c1[j] * str[j][i] * ID[l];
          dM[i][l] = Mj[i][l] - Mp[i][l];
        }
      if (pl) {
        double Nn[4][4];
        for (int l = 0; l < 4; l++) {
          double t = 0;
          for (int q = 0; q < 4; q++) t += Lu[q] * dM[q][l];
          if (nnz)
            for (int q = 0; q < 4; q++) t += Ls[q] * N[q][l];
          lsum[l] += t;
        }
        for (int i = 0; i < 4; i++)
          for (int l = 0; l < 4; l++) {
            double t = 0;
            for (int q = 0; q < 4; q++) t += Q[i][q] * dM[q][l];
            if (nnz)
              for (int q = 0; q < 4; q++) t += P[i][q] * N[q][l];
            Nn[i][l] = t;
          }
        memcpy(N, Nn, sizeof N);
      } else
        for (int i = 0; i < 4; i++)
          for (int l = 0; l < 4; l++) N[i][l] += dM[i][l];
      nnz = 1;
      memcpy(Mp, Mj, sizeof Mp);
    }
    memcpy(s, so, sizeof s);
  }
  if (!any) return -1; /* inside all along (from a start on the sphere, unloading) */

  /* back to the spatial frame: X = Rot s Rot^T, dX = Rot ds Rot^T + spin(X) dth */
  double X[4], Xs[4];
  rot_sym(rc, rs, s, X);
  spin_sym(X, Xs);
  const double tr = eps[0] + eps[1] + eps[3];
  double ee[4];
  for (int i = 0; i < 4; i++) {
    tb[i] = K * tr * ID[i] + J * X[i];
    ee[i] = tr / 3 * ID[i] + J * X[i] / (2 * G);
  }
  const double kq = sqrt(2.0 / 3) / (2 * G);
  const double d_eqps = kq * J * sumL;
  ns->eqps = old->eqps + d_eqps;
  plastic_state(F, J2, ee, ee, 1.0, ns->cpinv);
  fl->deqps = d_eqps;
  if (tangent) {
    /* A1 = d e1/dF: the rotated A and the frame's turn; then ds/dF = N A1 */
    double Es[4];
    spin_sym(e1, Es);
    for (int k = 0; k < 5; k++) {
      double a[4] = {A[0][k], A[1][k], A[2][k], A[3][k]}, a1[4], d[4], dr[4], dl = 0;
      rot_sym(rc, -rs, a, a1);
      for (int l = 0; l < 4; l++) a1[l] -= Es[l] * dth[k];
      for (int i = 0; i < 4; i++) d[i] = N[i][0] * a1[0] + N[i][1] * a1[1] + N[i][2] * a1[2] +
                                         N[i][3] * a1[3];
      for (int l = 0; l < 4; l++) dl += lsum[l] * a1[l];
      rot_sym(rc, rs, d, dr);
      const double dtr = A[0][k] + A[1][k] + A[3][k];
      for (int i = 0; i < 4; i++)
        dtb[i][k] = K * ID[i] * dtr + X[i] * dJ[k] + J * (dr[i] + Xs[i] * dth[k]);
      fl->ddeqps[k] = kq * (sumL * dJ[k] + J * dl);
    }
  }
  return 0;
}

/* Stage 6: damage of one step (SPEC 4; ABAQUS ductile initiation, energy-based exponential
 * evolution after Hillerborg).  In: d_eqps and eta of this step and, if dd != NULL, their
 * derivatives dd, deta with respect to F.  Out: omega, upl, D, Dv of ns; dDv = dDv/dF.
 *   omega += d_eqps / eps0(eta);
 *   d_after = the part of d_eqps after omega reached 1 (all of it once omega_old >= 1);
 *   upl += L d_after;  D = 1 - exp(-sigma_y upl / G), so that int (1-D) sigma_y d upl -> G;
 *   Dv = (Dv_old + (dt/mu) D) / (1 + dt/mu)  (backward Euler of dDv/dt = (D - Dv)/mu).
 * D and Dv never decrease (they cannot except by rounding: upl grows, and Dv_new is a convex
 * combination of Dv_old <= D_old <= D_new and D_new). */
static void damage_step(const mat_props *p, const mat_input *in, const mat_state *old,
                        double d_eqps, double eta, mat_state *ns, double *c_deqps,
                        double *c_eta, double *u_deqps, double *u_eta)
{
  double de0;
  const double e0 = mat_init_strain(p, eta, &de0);
  double d_after = 0, a_dd = 0, a_de = 0; /* d(d_after) = a_dd d(d_eqps) + a_de d(eta) */
  ns->omega = old->omega + d_eqps / e0;
  if (old->omega >= 1) {
    d_after = d_eqps;
    a_dd = 1;
  } else if (ns->omega >= 1) { /* initiation inside this step: eps0(eta) matters */
    d_after = d_eqps - (1 - old->omega) * e0;
    a_dd = 1;
    a_de = -(1 - old->omega) * de0;
  }
  double dD = 0; /* dD / d(d_after) */
  *u_deqps = *u_eta = 0;
  if (d_after > 0) {
    *u_deqps = in->length * a_dd; /* d upl = L d(d_after) */
    *u_eta = in->length * a_de;
    ns->upl = old->upl + in->length * d_after;
    const double x = p->sigma_y * ns->upl / p->G;
    ns->D = -expm1(-x);
    dD = p->sigma_y / p->G * exp(-x) * in->length;
    if (ns->D < old->D) ns->D = old->D, dD = 0;
  }
  /* the viscous Dv relaxes towards D in every step, plastic or not */
  double Dv = ns->D, a = 1; /* a = dDv/dD */
  if (p->viscosity > 0) {
    const double r = in->dt / p->viscosity;
    a = r / (1 + r);
    Dv = (old->Dv + r * ns->D) / (1 + r);
  }
  if (Dv < old->Dv) Dv = old->Dv, a = 0;
  ns->Dv = Dv;
  *c_deqps = a * dD * a_dd;
  *c_eta = a * dD * a_de;
}

void mat_damage_evolve(const mat_props *p, const mat_input *in, const mat_state *old,
                       double d_eqps, double eta, mat_state *ns, double *dDv_ddeqps,
                       double *dDv_deta, double dupl[2])
{
  double u_d = 0, u_e = 0;
  if (dupl) dupl[0] = dupl[1] = 0;
  if (!in->damage) {
    *dDv_ddeqps = *dDv_deta = 0;
    return;
  }
  damage_step(p, in, old, d_eqps, eta, ns, dDv_ddeqps, dDv_deta, &u_d, &u_e);
  if (dupl) dupl[0] = u_d, dupl[1] = u_e;
  if (ns->Dv >= p->dmax) { /* failed (see mat_update) */
    ns->failed = 1;
    ns->Dv = p->dmax;
    if (ns->D > p->dmax) ns->D = p->dmax;
    *dDv_ddeqps = *dDv_deta = 0;
  }
}

static double step_suggestion(const mat_input *in, double d_eqps, double dDv)
{
  double f = 1;
  if (in->step_deqps > 0 && d_eqps > in->step_deqps) f = fmin(f, in->step_deqps / d_eqps);
  if (in->step_dD > 0 && dDv > in->step_dD) f = fmin(f, in->step_dD / dDv);
  return fmax(f, STEP_MIN);
}

static void zero_out(double tau[4], double dtau_dF[4][5])
{
  memset(tau, 0, 4 * sizeof *tau);
  if (dtau_dF) memset(dtau_dF, 0, 4 * sizeof *dtau_dF);
}

/* Steps 1-5: the effective (undamaged) update, with the flow quantities that drive the
 * damage.  Damage fields of ns are copied from old. */
static mat_status effective_update(const mat_props *p, const mat_state *old, const double F[5],
                                   const mat_input *in, mat_state *ns, double tb[4],
                                   double dtb[4][5], mat_flow *fl)
{
  const int tangent = in->tangent && dtb;
  *ns = *old;
  memset(fl, 0, sizeof *fl);

  /* 1. J, with det(in-plane F) - 1 formed without cancellation near F = I.  F33 is a
   * stretch (1 or r/R): F33 <= 0 is inadmissible even if J > 0. */
  const double J2m1 = (F[0] - 1) + (F[3] - 1) + (F[0] - 1) * (F[3] - 1) - F[1] * F[2];
  const double J2 = 1 + J2m1, J = J2 * F[4];
  if (!(J2 > 0) || !(F[4] > 0)) return MAT_CUT;
  const double dJ[5] = {F[3] * F[4], -F[2] * F[4], -F[1] * F[4], F[0] * F[4], J2};

  /* 2. trial log strain and A = d eps/dF */
  double eps[4], A[4][5];
  if (trial_strain(F, J2m1, old->cpinv, eps, tangent ? A : NULL)) return MAT_CUT;

  /* 3. Hencky: tau = K tr eps I + 2G dev eps; q = sqrt(3/2) |2G dev eps| = sqrt6 G |dev| */
  const double K = p->E / (3 * (1 - 2 * p->nu)), G = p->E / (2 * (1 + p->nu));
  const double sy = p->sigma_y, tr = eps[0] + eps[1] + eps[3];
  double dev[4], nn = 0;
  for (int i = 0; i < 4; i++) {
    dev[i] = eps[i] - tr / 3 * ID[i];
    nn += W[i] * dev[i] * dev[i];
  }
  const double n = sqrt(nn), q_tr = sqrt(6.0) * G * n;

  /* 4. radial return on the Cauchy yield q/J <= sigma_y (SdN ch. 14 with the small-strain
   * von Mises return of ch. 7 in log strain): dev tau = ratio dev tau_trial,
   * ratio = J sigma_y/q_trial, pressure unchanged, d eqps = (q_trial - J sigma_y)/(3G).
   * J is the same before and after the return: the plastic flow is isochoric. */
  if (in->path && in->path->start && sy > 0) {
    const int pr = path_return(p, old, in->path, F, J2, J, dJ, eps, tangent ? A : NULL,
                               tangent, ns, tb, dtb, fl);
    if (pr == 0) {
      const double qb = J * sy;
      ns->eta = fl->eta = K * tr / qb;
      if (tangent)
        for (int k = 0; k < 5; k++)
          fl->deta[k] = (K * (A[0][k] + A[1][k] + A[3][k]) - ns->eta * sy * dJ[k]) / qb;
      return MAT_OK;
    }
  }
  const int plastic = sy > 0 && q_tr > J * sy;
  const double ratio = plastic ? J * sy / q_tr : 1;
  const double d_eqps = plastic ? (q_tr - J * sy) / (3 * G) : 0;
  for (int i = 0; i < 4; i++) tb[i] = K * tr * ID[i] + 2 * G * ratio * dev[i];
  ns->eqps = old->eqps + d_eqps;
  if (plastic) plastic_state(F, J2, eps, dev, ratio, ns->cpinv);
  const double pm = K * tr, qb = plastic ? J * sy : q_tr; /* Kirchhoff mean and Mises */
  ns->eta = qb > 0 ? pm / qb : 0; /* = sigma_m/q of the Cauchy stress too */
  fl->deqps = d_eqps;
  fl->eta = ns->eta;

  /* 5. tangent of tau_bar: d tau/d eps = K I(x)I + 2G ratio (I_dev - N (x) N) with
   * N = dev/|dev| (the radial return's tangent, SdN ch. 7, in log strain), times A; plus
   * d tau/dJ (x) dJ/dF = (sigma_y/q_trial) 2G dev (x) dJ/dF from ratio's J (the Cauchy
   * yield, which makes the tangent unsymmetric).  And the derivatives of d eqps and eta
   * (plastic steps only: elastic ones have d eqps = 0 and do not evolve damage). */
  if (tangent) {
    double C[4][4];
    for (int i = 0; i < 4; i++)
      for (int j = 0; j < 4; j++)
        C[i][j] = K * ID[i] * ID[j] + 2 * G * ratio * ((i == j) - ID[i] * ID[j] / 3);
    if (plastic)
      for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) C[i][j] -= 2 * G * ratio * dev[i] * W[j] * dev[j] / nn;
    const double cj = plastic ? 2 * G * sy / q_tr : 0;
    for (int i = 0; i < 4; i++)
      for (int k = 0; k < 5; k++)
        dtb[i][k] = C[i][0] * A[0][k] + C[i][1] * A[1][k] + C[i][2] * A[2][k] +
                    C[i][3] * A[3][k] + cj * dev[i] * dJ[k];
    if (plastic)
      for (int k = 0; k < 5; k++) {
        double dq = 0;
        for (int j = 0; j < 4; j++) dq += sqrt(6.0) * G * W[j] * dev[j] / n * A[j][k];
        fl->ddeqps[k] = (dq - sy * dJ[k]) / (3 * G);
        const double dpm = K * (A[0][k] + A[1][k] + A[3][k]);
        fl->deta[k] = (dpm - ns->eta * sy * dJ[k]) / qb;
      }
  }
  return MAT_OK;
}

mat_status mat_update_effective(const mat_props *p, const mat_state *old, const double F[5],
                                const mat_input *in, mat_state *new_state, double tau_bar[4],
                                double dtau_dF[4][5], mat_flow *flow)
{
  if (old->failed) {
    *new_state = *old;
    memset(flow, 0, sizeof *flow);
    zero_out(tau_bar, in->tangent ? dtau_dF : NULL);
    return MAT_OK;
  }
  return effective_update(p, old, F, in, new_state, tau_bar, in->tangent ? dtau_dF : NULL, flow);
}

mat_status mat_update(const mat_props *p, const mat_state *old, const double F[5],
                      const mat_input *in, mat_state *ns, double tau[4],
                      double dtau_dF[4][5], double *step_factor)
{
  const int tangent = in->tangent && dtau_dF;
  *step_factor = 1;
  if (old->failed) { /* carries nothing, whatever F is (it has left the assembly) */
    *ns = *old;
    zero_out(tau, tangent ? dtau_dF : NULL);
    return MAT_OK;
  }
  double tb[4], dtb[4][5];
  mat_flow fl;
  mat_status st = effective_update(p, old, F, in, ns, tb, tangent ? dtb : NULL, &fl);
  if (st != MAT_OK) return st;

  /* 6. damage: tau = (1 - Dv) tau_bar; a damaged point keeps its Dv when damage is off.
   * A point fails at Dv >= dmax: in the step where it fails it still carries (1 - dmax)
   * of the effective stress, with Dv frozen at dmax (no derivative): the element then
   * leaves the assembly when the increment is committed (SPEC 4), so the system never
   * loses the stiffness of a node inside an iteration.  From the next update on it
   * carries nothing (old->failed above). */
  double c_d = 0, c_e = 0;
  mat_damage_evolve(p, in, old, fl.deqps, fl.eta, ns, &c_d, &c_e, NULL);
  const double Dv = ns->Dv;
  *step_factor = step_suggestion(in, fl.deqps, Dv - old->Dv);
  for (int i = 0; i < 4; i++) tau[i] = (1 - Dv) * tb[i];
  if (tangent)
    for (int i = 0; i < 4; i++)
      for (int k = 0; k < 5; k++)
        dtau_dF[i][k] = (1 - Dv) * dtb[i][k] - tb[i] * (c_d * fl.ddeqps[k] + c_e * fl.deta[k]);
  return MAT_OK;
}
