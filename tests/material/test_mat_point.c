/* test_mat_point.c -- Hencky elasticity and von Mises plasticity of mat_update: limits and
 * closed forms, consistent tangent against finite differences, objectivity, step-size
 * independence, large-strain paths through the point driver.
 *
 * Silent on success; a failure prints computed, expected and tolerance.  With
 * CELLWORK_TEST_VERBOSE set, each test also prints its measured worst error. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "mat.h"
#include "mat_test.h"
#include "mat_driver.h"

/* ---- helpers (with the shared ones of mat_test.h) ---------------------------------- */

static double lame_G(const mat_props *p) { return p->E / (2 * (1 + p->nu)); }
static double lame_l(const mat_props *p) { return p->E * p->nu / ((1 + p->nu) * (1 - 2 * p->nu)); }

static const mat_input IN_T = {.damage = 0, .length = 0, .dt = 0, .tangent = 1};

/* Rotate in plane: F -> Q F, t -> Q t Q^T. */
static void rot_F(double th, const double F[5], double QF[5])
{
  const double c = cos(th), s = sin(th);
  QF[0] = c * F[0] - s * F[2], QF[1] = c * F[1] - s * F[3];
  QF[2] = s * F[0] + c * F[2], QF[3] = s * F[1] + c * F[3];
  QF[4] = F[4];
}
static void rot_t(double th, const double t[4], double Qt[4])
{
  const double c = cos(th), s = sin(th);
  Qt[0] = c * c * t[0] - 2 * c * s * t[2] + s * s * t[1];
  Qt[1] = s * s * t[0] + 2 * c * s * t[2] + c * c * t[1];
  Qt[2] = c * s * (t[0] - t[1]) + (c * c - s * s) * t[2];
  Qt[3] = t[3];
}

/* High-entropy deformation gradients (five distinct entries). */
static const double F_A[5] = {1.13, 0.27, -0.19, 0.91, 1.07};  /* plastic from virgin */
static const double F_PRE[5] = {1.07, -0.12, 0.21, 0.96, 1.02}; /* gives a plastic state */

/* A state with a non-trivial Cp^{-1}: one plastic step from the virgin state. */
static mat_state plastic_state(const mat_props *p)
{
  mat_state v, s;
  double tau[4], sf;
  mat_state_init(&v);
  assert_int_equal(mat_update(p, &v, F_PRE, &IN_T, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps > 0.01);
  return s;
}

static double det_cpinv(const mat_state *s)
{
  return (s->cpinv[0] * s->cpinv[1] - s->cpinv[2] * s->cpinv[2]) * s->cpinv[3];
}

/* report callback: keep the last row: d[0..4] = F, d[5..8] = tau */
static int save(const mat_drive_row *r, void *ctx)
{
  double *d = ctx;
  memcpy(d, r->F, 5 * sizeof *d);
  memcpy(d + 5, r->tau, 4 * sizeof *d);
  return 0;
}

/* ---- elasticity ---------------------------------------------------------------------- */

/* F = I + d H: tau = lambda tr(e) I + 2 G e + O(d^2), e = sym(H) d; and at F = I the
 * tangent is exactly the isotropic elasticity tensor. */
static void test_small_strain_limit(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  const double H[5] = {0.83, -0.41, 0.57, -0.29, 0.66}, d = 1e-7;
  const double F[5] = {1 + d * H[0], d * H[1], d * H[2], 1 + d * H[3], 1 + d * H[4]};
  mat_state v, s;
  mat_state_init(&v);
  double tau[4], K[4][5], sf;
  assert_int_equal(mat_update(&p, &v, F, &IN_T, &s, tau, K, &sf), MAT_OK);
  const double l = lame_l(&p), G = lame_G(&p);
  const double e[4] = {d * H[0], d * H[3], 0.5 * d * (H[1] + H[2]), d * H[4]};
  const double tr = e[0] + e[1] + e[3];
  const double lin[4] = {l * tr + 2 * G * e[0], l * tr + 2 * G * e[1], 2 * G * e[2],
                         l * tr + 2 * G * e[3]};
  const double scale = p.E * d;
  double worst = 0;
  for (int i = 0; i < 4; i++) {
    CHECK_CLOSE(tau[i], lin[i], scale, 10 * d, "tau vs linear elasticity");
    worst = fmax(worst, fabs(tau[i] - lin[i]) / scale);
  }
  const double I5[5] = {1, 0, 0, 1, 1};
  assert_int_equal(mat_update(&p, &v, I5, &IN_T, &s, tau, K, &sf), MAT_OK);
  const double C[4][5] = {{l + 2 * G, 0, 0, l, l},
                          {l, 0, 0, l + 2 * G, l},
                          {0, G, G, 0, 0},
                          {l, 0, 0, l, l + 2 * G}};
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 5; j++) CHECK_CLOSE(K[i][j], C[i][j], p.E, 1e-14, "tangent at F = I");
  note("small strain: |tau - linear| / (E d) = %.3g at d = %g\n", worst, d);
}

/* Hencky uniaxial: F = Q1 diag(l, l^-nu) Q2^T, F33 = l^-nu gives
 * tau = Q1 diag(E ln l, 0) Q1^T, tau33 = 0 (Kirchhoff stress), for any Q2. */
static void test_hencky_uniaxial_closed_form(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(0);
  const double l = 1.8, lt = pow(l, -p.nu), t1 = 0.37, t2 = -1.21;
  const double D[5] = {l, 0, 0, lt, lt};
  double F[5], tau[4], sf;
  /* F = Q1 D Q2^T: rotate D^T by Q2 to get (D Q2^T)^T, then Q1 */
  const double c2 = cos(t2), s2 = sin(t2);
  const double DQ[5] = {D[0] * c2, D[0] * s2, -D[3] * s2, D[3] * c2, lt}; /* D Q2^T */
  rot_F(t1, DQ, F);
  mat_state v, s;
  mat_state_init(&v);
  assert_int_equal(mat_update(&p, &v, F, &IN_T, &s, tau, NULL, &sf), MAT_OK);
  const double t0[4] = {p.E * log(l), 0, 0, 0};
  double te[4];
  rot_t(t1, t0, te);
  for (int i = 0; i < 4; i++)
    CHECK_CLOSE(tau[i], te[i], p.E * log(l), 1e-13, "Hencky uniaxial (rotated)");

  /* the same through the driver's Newton on F22, F33 */
  mat_drive_opts o;
  mat_drive_opts_default(&o);
  o.to = l;
  o.steps = 7;
  double last[9];
  assert_int_equal(mat_drive(&p, &o, save, last), 0);
  CHECK_CLOSE(last[3], lt, 1, 1e-13, "uniaxial driver F22 = l^-nu");
  CHECK_CLOSE(last[4], lt, 1, 1e-13, "uniaxial driver F33 = l^-nu");
  CHECK_CLOSE(last[5], p.E * log(l), p.E * log(l), 1e-13, "uniaxial driver tau11");
}

/* ---- consistent tangent ---------------------------------------------------------------- */

static void test_tangent_elastic(void **st)
{
  (void)st;
  const mat_props pe = mat_test_props(0), pp = mat_test_props(1.27);
  mat_state v;
  mat_state_init(&v);
  const mat_state pl = plastic_state(&pp);
  double worst = 0, e;
  /* large-strain Hencky, virgin and with a plastic Cp^{-1} */
  e = tangent_error(&pe, &v, F_A, &IN_T), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "elastic tangent, F_A");
  e = tangent_error(&pe, &pl, F_A, &IN_T), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "elastic tangent, F_A, plastic Cp");
  /* repeated in-plane eigenvalues of b (rho = 0: the series branch) and nearly repeated */
  double F[5];
  const double Fr[5] = {1.2, 0, 0, 1.2, 0.93}, Fn[5] = {1.2, 0.011, 0, 1.193, 0.93};
  rot_F(0.71, Fr, F);
  e = tangent_error(&pe, &v, F, &IN_T), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "elastic tangent, repeated eigenvalues");
  rot_F(0.71, Fn, F);
  e = tangent_error(&pe, &v, F, &IN_T), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "elastic tangent, nearly repeated eigenvalues");
  /* elastic step of an elastic-plastic material from a plastic state: F near F_PRE */
  const double Fu[5] = {1.0683, -0.1189, 0.2093, 0.9611, 1.0197};
  double tau[4], sf;
  mat_state s;
  assert_int_equal(mat_update(&pp, &pl, Fu, &IN_T, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps == pl.eqps); /* really elastic */
  e = tangent_error(&pp, &pl, Fu, &IN_T), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "elastic unloading tangent");
  note("tangent, elastic: worst relative FD error %.3g\n", worst);
}

static void test_tangent_plastic(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state v;
  mat_state_init(&v);
  const mat_state pl = plastic_state(&p);
  const double Fb[5] = {0.87, 0.33, 0.12, 1.19, 0.96}, Fc[5] = {1.021, 0.013, -0.008, 0.984, 1.003};
  const mat_state *olds[2] = {&v, &pl};
  const double *Fs[3] = {F_A, Fb, Fc};
  double worst = 0;
  for (int a = 0; a < 2; a++)
    for (int b = 0; b < 3; b++)
      worst = fmax(worst, plastic_tangent_error(&p, olds[a], Fs[b], &IN_T, "plastic tangent"));
  note("tangent, plastic: worst relative FD error %.3g\n", worst);
}

/* ---- objectivity ------------------------------------------------------------------------ */

/* tau(Q F) = Q tau(F) Q^T and the new state is the same, for an in-plane rotation Q,
 * elastic-plastic with damage evolving. */
static void test_objectivity(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state old = plastic_state(&p);
  old.omega = 1.3, old.upl = 1e-4, old.D = old.Dv = -expm1(-p.sigma_y * old.upl / p.G);
  const mat_input in = {.damage = 1, .length = 0.002, .dt = 0.1, .tangent = 1};
  double tau[4], tq[4], te[4], sf, QF[5], worst = 0;
  mat_state s, sq;
  assert_int_equal(mat_update(&p, &old, F_A, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.D > old.D && !s.failed);
  const double th[3] = {0.4, 2.3, -1.7};
  for (int k = 0; k < 3; k++) {
    rot_F(th[k], F_A, QF);
    assert_int_equal(mat_update(&p, &old, QF, &in, &sq, tq, NULL, &sf), MAT_OK);
    rot_t(th[k], tau, te);
    for (int i = 0; i < 4; i++) {
      CHECK_CLOSE(tq[i], te[i], p.sigma_y, 1e-12, "tau(QF) = Q tau Q^T");
      worst = fmax(worst, fabs(tq[i] - te[i]) / p.sigma_y);
    }
    for (int i = 0; i < 4; i++) CHECK_CLOSE(sq.cpinv[i], s.cpinv[i], 1, 1e-13, "Cp^{-1}");
    CHECK_CLOSE(sq.eqps, s.eqps, s.eqps, 1e-13, "eqps");
    CHECK_CLOSE(sq.omega, s.omega, s.omega, 1e-13, "omega");
    CHECK_CLOSE(sq.D, s.D, s.D, 1e-13, "D");
    CHECK_CLOSE(sq.Dv, s.Dv, s.Dv, 1e-13, "Dv");
  }
  note("objectivity: worst |tau(QF) - Q tau Q^T| / sigma_y = %.3g\n", worst);
}

/* ---- step size ------------------------------------------------------------------------- */

/* Proportional path with fixed (rotated) principal axes, monotone:
 * F(t) = R0 Q diag(e^{a t}, e^{b t}) Q^T, F33 = e^{c t}.  The exponential-map return is
 * exact on it, so one step and 1000 steps give the same stress, eqps and Cp^{-1}. */
static void path_F(double t, double F[5])
{
  const double q = 0.53, c = cos(q), s = sin(q), l1 = exp(0.31 * t), l2 = exp(-0.22 * t);
  const double V[5] = {c * c * l1 + s * s * l2, c * s * (l1 - l2), c * s * (l1 - l2),
                       s * s * l1 + c * c * l2, exp(0.05 * t)};
  rot_F(-0.37, V, F);
}

static void test_step_size_independence(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  const int ns[2] = {1, 1000};
  double tau[2][4], eqps[2], cp[2][4];
  for (int r = 0; r < 2; r++) {
    mat_state old, s;
    mat_state_init(&old);
    double sf, F[5];
    for (int k = 1; k <= ns[r]; k++) {
      path_F(1.7 * k / ns[r], F);
      assert_int_equal(mat_update(&p, &old, F, &IN_T, &s, tau[r], NULL, &sf), MAT_OK);
      old = s;
    }
    eqps[r] = old.eqps;
    memcpy(cp[r], old.cpinv, sizeof cp[r]);
  }
  assert_true(eqps[0] > 0.3);
  double worst = fabs(eqps[0] - eqps[1]) / eqps[0];
  for (int i = 0; i < 4; i++) {
    CHECK_CLOSE(tau[0][i], tau[1][i], p.sigma_y, 1e-10, "tau: 1 step vs 1000");
    CHECK_CLOSE(cp[0][i], cp[1][i], 1, 1e-10, "Cp^{-1}: 1 step vs 1000");
    worst = fmax(worst, fabs(tau[0][i] - tau[1][i]) / p.sigma_y);
  }
  CHECK_CLOSE(eqps[0], eqps[1], eqps[0], 1e-10, "eqps: 1 step vs 1000");

  /* the same through the driver: uniaxial to stretch 2 in 1 step and in 400 */
  mat_drive_opts o;
  mat_drive_opts_default(&o);
  o.to = 2;
  double last[2][9];
  for (int r = 0; r < 2; r++) {
    o.steps = r ? 400 : 1;
    assert_int_equal(mat_drive(&p, &o, save, last[r]), 0);
  }
  for (int j = 0; j < 9; j++) {
    CHECK_CLOSE(last[0][j], last[1][j], 1, 1e-10, "uniaxial driver: 1 step vs 400");
    worst = fmax(worst, fabs(last[0][j] - last[1][j]));
  }
  note("large vs small steps: worst difference %.3g\n", worst);
}

/* ---- large-strain paths (driver) ------------------------------------------------------ */

typedef struct {
  double sy, eqps, q_err, det_err, s22_err;
  int plastic_steps, max_iter;
} path_ctx;

/* after every plastic step: Cauchy q = sigma_y; always: det Cp^{-1} = 1 */
static int check_row(const mat_drive_row *r, void *ctx)
{
  path_ctx *c = ctx;
  if (r->state.eqps > c->eqps) {
    c->q_err = fmax(c->q_err, fabs(r->q - c->sy) / c->sy);
    c->plastic_steps++;
  }
  c->eqps = r->state.eqps;
  c->det_err = fmax(c->det_err, fabs(det_cpinv(&r->state) - 1));
  c->max_iter = r->iterations > c->max_iter ? r->iterations : c->max_iter;
  /* plane-strain compression: |sigma22| = 2 sigma_y/sqrt 3 once the strain exceeds 0.2 */
  if (-log(r->F[3]) > 0.2)
    c->s22_err = fmax(c->s22_err, fabs(fabs(r->sigma[1]) - 2 * c->sy / sqrt(3.0)) / c->sy);
  return 0;
}

static void run_path(mat_path path, double to, int steps, path_ctx *c)
{
  const mat_props p = mat_test_props(1.27);
  mat_drive_opts o;
  mat_drive_opts_default(&o);
  o.path = path, o.to = to, o.steps = steps;
  memset(c, 0, sizeof *c);
  c->sy = p.sigma_y;
  assert_int_equal(mat_drive(&p, &o, check_row, c), 0);
  assert_true(c->plastic_steps > steps / 2);
  CHECK_CLOSE(c->q_err, 0, 1, 1e-10, "Cauchy q = sigma_y after plastic steps");
  CHECK_CLOSE(c->det_err, 0, 1, 1e-12, "det Cp^{-1} = 1");
}

static void test_uniaxial_large_strain(void **st)
{
  (void)st;
  path_ctx c;
  run_path(MAT_PATH_UNIAXIAL, 2.0, 200, &c);
  assert_true(c.max_iter <= 6); /* quadratic convergence on the consistent tangent */
  note("uniaxial to 2: q error %.3g, det error %.3g, max Newton iterations %d\n", c.q_err,
       c.det_err, c.max_iter);
}

static void test_shear_large_strain(void **st)
{
  (void)st;
  path_ctx c;
  run_path(MAT_PATH_SHEAR, 2.0, 200, &c);
  note("shear to 2: q error %.3g, det error %.3g\n", c.q_err, c.det_err);
}

static void test_ps_compression(void **st)
{
  (void)st;
  path_ctx c;
  run_path(MAT_PATH_PS_COMPRESSION, 0.6, 200, &c);
  CHECK_CLOSE(c.s22_err, 0, 1, 1e-6, "plane-strain flow stress 2 sigma_y / sqrt 3");
  assert_true(c.max_iter <= 6);
  note("ps-compression to 0.6: q error %.3g, det error %.3g, |s22| - 2sy/sqrt3 %.3g, "
       "max Newton iterations %d\n",
       c.q_err, c.det_err, c.s22_err, c.max_iter);
}

/* ---- inadmissible input ----------------------------------------------------------------- */

static void test_cut(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state v, s;
  mat_state_init(&v);
  double tau[4], K[4][5], sf;
  const double Fneg[5] = {0.3, 1.1, 0.9, 0.2, 1.0};  /* J2 < 0 */
  const double F33[5] = {1.1, 0.1, 0.2, 0.9, -1.0};  /* F33 < 0 */
  const double Fsng[5] = {1.0, 2.0, 0.5, 1.0, 1.0};  /* J = 0 */
  assert_int_equal(mat_update(&p, &v, Fneg, &IN_T, &s, tau, K, &sf), MAT_CUT);
  assert_int_equal(mat_update(&p, &v, F33, &IN_T, &s, tau, K, &sf), MAT_CUT);
  assert_int_equal(mat_update(&p, &v, Fsng, &IN_T, &s, tau, K, &sf), MAT_CUT);
  mat_state bad = v;
  bad.cpinv[2] = 1.5; /* Cp^{-1} not positive definite: b_e is not */
  assert_int_equal(mat_update(&p, &bad, F_A, &IN_T, &s, tau, K, &sf), MAT_CUT);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_small_strain_limit),
    cmocka_unit_test(test_hencky_uniaxial_closed_form),
    cmocka_unit_test(test_tangent_elastic),
    cmocka_unit_test(test_tangent_plastic),
    cmocka_unit_test(test_objectivity),
    cmocka_unit_test(test_step_size_independence),
    cmocka_unit_test(test_uniaxial_large_strain),
    cmocka_unit_test(test_shear_large_strain),
    cmocka_unit_test(test_ps_compression),
    cmocka_unit_test(test_cut),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
