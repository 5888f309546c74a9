/* test_mat_path.c -- the path integration of mat_update (mat_step_path): the consistent
 * tangent against finite differences, the radial return recovered on proportional paths,
 * exactness of one chord on a straight trial path, and the order of convergence on a
 * curved strain path (1 for the radial return and the chord, 2 for the parabola).
 *
 * Silent on success; a failure prints computed, expected and tolerance.  With
 * CELLWORK_TEST_VERBOSE set, each test also prints its measured errors. */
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

/* Rotate in plane: F -> Q F. */
static void rot_F(double th, const double F[5], double QF[5])
{
  const double c = cos(th), s = sin(th);
  QF[0] = c * F[0] - s * F[2], QF[1] = c * F[1] - s * F[3];
  QF[2] = s * F[0] + c * F[2], QF[3] = s * F[1] + c * F[3];
  QF[4] = F[4];
}

/* A curved path: stretches with rotating principal axes and a volume change,
 * F(t) = Q(w t) diag(e^{a t}, e^{b t}) Q(w t)^T, F33 = e^{c t}, then a fixed rotation. */
static void curved_F(double t, double F[5])
{
  const double q = 1.9 * t, c = cos(q), s = sin(q), l1 = exp(0.031 * t), l2 = exp(-0.027 * t);
  const double V[5] = {c * c * l1 + s * s * l2, c * s * (l1 - l2), c * s * (l1 - l2),
                       s * s * l1 + c * c * l2, exp(-0.004 * t)};
  rot_F(0.3, V, F);
}

/* A proportional path: fixed principal axes, log strains linear in t. */
static void straight_F(double t, double F[5])
{
  const double q = 0.53, c = cos(q), s = sin(q), l1 = exp(0.031 * t), l2 = exp(-0.022 * t);
  F[0] = c * c * l1 + s * s * l2, F[1] = F[2] = c * s * (l1 - l2);
  F[3] = s * s * l1 + c * c * l2, F[4] = exp(0.005 * t);
}

typedef enum { RADIAL, CHORD, PARABOLA } scheme;

/* Drive one point over t in [0, T] in n equal steps of the scheme; out: the state and
 * the stress at the end. */
static void drive(const mat_props *p, void (*path)(double, double[5]), double T, int n,
                  scheme sc, int sub, mat_state *out, double tau[4])
{
  mat_state old, s;
  mat_state_init(&old);
  double Fm[5], F0[5], F[5], sf;
  path(0, F0);
  memcpy(Fm, F0, sizeof Fm);
  for (int k = 1; k <= n; k++) {
    path(T * k / n, F);
    mat_path_start ps;
    assert_int_equal(mat_path_start_init(p, &old, F0, sc == PARABOLA && k > 1 ? Fm : NULL, &ps), 0);
    mat_step_path pa = {.start = &ps, .r = 1, .sub = sub};
    const mat_input in = {.path = sc == RADIAL ? NULL : &pa};
    assert_int_equal(mat_update(p, &old, F, &in, &s, tau, NULL, &sf), MAT_OK);
    old = s;
    memcpy(Fm, F0, sizeof Fm);
    memcpy(F0, F, sizeof F0);
  }
  *out = old;
}

/* An update (t, s) against a reference (tr, sr): tau within tol sigma_y, Cp^{-1} within
 * tol, eqps within tol_eqps relative; returns max |t - tr| / sigma_y. */
static double same_update(const mat_props *p, const double t[4], const mat_state *s,
                          const double tr[4], const mat_state *sr, double tol, double tol_eqps,
                          const char *ref)
{
  char what[3][96];
  snprintf(what[0], sizeof what[0], "tau against %s", ref);
  snprintf(what[1], sizeof what[1], "Cp^{-1} against %s", ref);
  snprintf(what[2], sizeof what[2], "eqps against %s", ref);
  double worst = 0;
  for (int i = 0; i < 4; i++) {
    CHECK_CLOSE(t[i], tr[i], p->sigma_y, tol, what[0]);
    CHECK_CLOSE(s->cpinv[i], sr->cpinv[i], 1, tol, what[1]);
    worst = fmax(worst, fabs(t[i] - tr[i]) / p->sigma_y);
  }
  CHECK_CLOSE(s->eqps, sr->eqps, sr->eqps, tol_eqps, what[2]);
  return worst;
}

/* The tangent of the path update, chord and parabola, 1 and 4 chords, from a plastic
 * state (a start on the yield surface) and from the virgin state (the path leaves the
 * elastic ball inside the step), with the step large enough to turn the flow. */
static void test_tangent(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  double worst = 0;
  const double t0s[2] = {0, 1.1};
  for (int a = 0; a < 2; a++) {
    /* the committed state at t0 (through 40 radial steps from the virgin state) */
    mat_state old;
    double tau[4], F0[5], Fm[5], F[5];
    if (t0s[a] > 0) drive(&p, curved_F, t0s[a], 40, RADIAL, 1, &old, tau);
    else mat_state_init(&old);
    curved_F(t0s[a], F0);
    curved_F(t0s[a] - 0.07, Fm);
    const double hs[2] = {0.05, 0.4};
    for (int b = 0; b < 2; b++) {
      curved_F(t0s[a] + hs[b] * (a ? 1 : 8), F);
      for (int c = 0; c < 4; c++) {
        mat_path_start ps;
        assert_int_equal(mat_path_start_init(&p, &old, F0, c >= 2 ? Fm : NULL, &ps), 0);
        mat_step_path pa = {.start = &ps, .r = 0.07 / hs[b], .sub = c % 2 ? 4 : 1};
        const mat_input in = {.tangent = 1, .path = &pa};
        worst = fmax(worst, plastic_tangent_error(&p, &old, F, &in, "path tangent"));
      }
    }
  }
  note("path tangent: worst relative FD error %.3g\n", worst);
}

/* With damage evolving (element damage uses the flow's derivatives: mat_flow): the
 * tangent of mat_update along the parabola. */
static void test_tangent_damage(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state old;
  double tau[4], F0[5], Fm[5], F[5];
  drive(&p, curved_F, 1.1, 40, RADIAL, 1, &old, tau);
  old.omega = 1.3, old.upl = 1e-4, old.D = old.Dv = -expm1(-p.sigma_y * old.upl / p.G);
  curved_F(1.1, F0);
  curved_F(1.05, Fm);
  curved_F(1.3, F);
  mat_path_start ps;
  assert_int_equal(mat_path_start_init(&p, &old, F0, Fm, &ps), 0);
  mat_step_path pa = {.start = &ps, .r = 0.25, .sub = 4};
  const mat_input in = {.damage = 1, .length = 0.002, .dt = 0.1, .tangent = 1, .path = &pa};
  mat_state s;
  double sf;
  assert_int_equal(mat_update(&p, &old, F, &in, &s, tau, NULL, &sf), MAT_OK);
  const double e = tangent_error(&p, &old, F, &in);
  assert_true(s.D > old.D && !s.failed);
  CHECK_CLOSE(e, 0, 1, 1e-6, "path tangent with damage");
  note("path tangent with damage: relative FD error %.3g\n", e);
}

/* On a proportional path the flow direction never turns: the radial return is exact,
 * and so are the chord and the parabola (one step and 200 give the same answer). */
static void test_proportional(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state sr, s;
  double tr[4], t[4], worst = 0;
  drive(&p, straight_F, 1.7, 1, RADIAL, 1, &sr, tr);
  assert_true(sr.eqps > 0.02);
  const scheme sc[2] = {CHORD, PARABOLA};
  const int n[2] = {1, 200};
  for (int a = 0; a < 2; a++)
    for (int b = 0; b < 2; b++) {
      drive(&p, straight_F, 1.7, n[b], sc[a], 4, &s, t);
      worst = fmax(worst, same_update(&p, t, &s, tr, &sr, 1e-10, 1e-10, "the radial return"));
    }
  note("proportional path: worst |tau - tau_radial| / sigma_y %.3g\n", worst);
}

/* A volume-preserving straight path of the trial deviator: one chord integrates it
 * exactly, so 1 chord and 16 give the same step. */
static void test_chord_exact(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state old;
  double tau[4];
  drive(&p, curved_F, 1.1, 40, RADIAL, 1, &old, tau);
  double F0[5], F[5];
  curved_F(1.1, F0);
  /* F = S F0 with S a simple shear (det S = 1): the log strain of the chord path moves
   * at constant trace, so the trial deviator s(e) = 2G dev(e) e^{-tr e} moves along a
   * straight line, which is not along the committed stress */
  const double g = 0.02;
  F[0] = F0[0] + g * F0[2], F[1] = F0[1] + g * F0[3], F[2] = F0[2], F[3] = F0[3], F[4] = F0[4];
  double t1[4], t16[4], sf;
  mat_state s1, s16;
  mat_path_start ps;
  assert_int_equal(mat_path_start_init(&p, &old, F0, NULL, &ps), 0);
  mat_step_path p1 = {.start = &ps, .sub = 1}, p16 = {.start = &ps, .sub = 16};
  const mat_input i1 = {.path = &p1}, i16 = {.path = &p16};
  assert_int_equal(mat_update(&p, &old, F, &i1, &s1, t1, NULL, &sf), MAT_OK);
  assert_int_equal(mat_update(&p, &old, F, &i16, &s16, t16, NULL, &sf), MAT_OK);
  assert_true(s1.eqps > old.eqps);
  double worst = 0;
  for (int i = 0; i < 4; i++) {
    CHECK_CLOSE(t1[i], t16[i], p.sigma_y, 1e-8, "1 chord against 16");
    worst = fmax(worst, fabs(t1[i] - t16[i]) / p.sigma_y);
  }
  CHECK_CLOSE(s1.eqps - old.eqps, s16.eqps - old.eqps, s16.eqps - old.eqps, 1e-7,
              "eqps increment: 1 chord against 16");
  note("straight chord: |tau_1 - tau_16| / sigma_y %.3g, eqps increment %.17g %.17g\n", worst,
       s1.eqps - old.eqps, s16.eqps - old.eqps);
}

/* The order of convergence on the curved path, against 4000 steps of the parabola: the
 * radial return converges with order 1, the parabola (4 chords) with order 2, measured on
 * the plastic strain and the stress between 25 and 100 steps.  The chord is at least
 * first order (on this smooth path it measures 1.9: its error is the path's curvature
 * within the step, where the radial return's is the turn of the flow; in the cell,
 * where contact and yield fronts kink the paths, it measured first order). */
static void test_order(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  const double T = 2.0;
  mat_state ref, s;
  double tref[4], t[4];
  drive(&p, curved_F, T, 4000, PARABOLA, 4, &ref, tref);
  assert_true(ref.eqps > 0.05);
  const int n[2] = {25, 100};
  const char *name[3] = {"radial", "chord", "parabola"};
  double err[3][2];
  for (int a = 0; a < 3; a++)
    for (int b = 0; b < 2; b++) {
      drive(&p, curved_F, T, n[b], (scheme)a, 4, &s, t);
      double e = fabs(s.eqps - ref.eqps) / ref.eqps;
      for (int i = 0; i < 4; i++) e = fmax(e, fabs(t[i] - tref[i]) / p.sigma_y);
      err[a][b] = e;
    }
  double order[3];
  for (int a = 0; a < 3; a++) {
    order[a] = log(err[a][0] / err[a][1]) / log(4.0);
    note("%-8s error %.3g (25 steps) %.3g (100 steps): order %.2f\n", name[a], err[a][0],
         err[a][1], order[a]);
  }
  CHECK_CLOSE(order[0], 1, 1, 0.3, "radial return: order 1");
  assert_true(order[1] > 0.7);
  assert_true(order[2] > 1.7);
  assert_true(err[2][0] < 0.2 * err[0][0]);
}

/* t -> Q t Q^T for the in-plane rotation Q of rot_F. */
static void rot_t(double th, const double t[4], double Qt[4])
{
  const double c = cos(th), s = sin(th);
  Qt[0] = c * c * t[0] - 2 * c * s * t[2] + s * s * t[1];
  Qt[1] = s * s * t[0] + 2 * c * s * t[2] + c * c * t[1];
  Qt[2] = c * s * (t[0] - t[1]) + (c * c - s * s) * t[2];
  Qt[3] = t[3];
}

/* Objectivity: a rigid rotation superposed on the end of the step (F -> Q F, F0 and Fm
 * kept) gives Q tau Q^T and the same plastic strain and Cp^{-1}; so does one superposed
 * on all three gradients.  The path is integrated in the frame of the right stretch. */
static void test_objectivity(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state old, s, sq;
  double tau[4], tq[4], te[4], sf, F0[5], Fm[5], F[5], QF[5], QF0[5], QFm[5], worst = 0;
  drive(&p, curved_F, 1.1, 40, RADIAL, 1, &old, tau);
  curved_F(1.1, F0);
  curved_F(1.05, Fm);
  curved_F(1.2, F);
  mat_path_start ps, pq0;
  assert_int_equal(mat_path_start_init(&p, &old, F0, Fm, &ps), 0);
  mat_step_path pa = {.start = &ps, .r = 0.5, .sub = 4};
  const mat_input in = {.path = &pa};
  assert_int_equal(mat_update(&p, &old, F, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps > old.eqps);
  const double th[3] = {0.4, 2.3, -1.7};
  for (int k = 0; k < 3; k++)
    for (int all = 0; all < 2; all++) {
      rot_F(th[k], F, QF);
      rot_F(th[k], F0, QF0);
      rot_F(th[k], Fm, QFm);
      assert_int_equal(mat_path_start_init(&p, &old, all ? QF0 : F0, all ? QFm : Fm, &pq0), 0);
      mat_step_path pq = {.start = &pq0, .r = 0.5, .sub = 4};
      const mat_input iq = {.path = &pq};
      assert_int_equal(mat_update(&p, &old, QF, &iq, &sq, tq, NULL, &sf), MAT_OK);
      rot_t(th[k], tau, te);
      worst = fmax(worst, same_update(&p, tq, &sq, te, &s, 1e-12, 1e-13, "Q tau Q^T"));
    }
  note("path objectivity: worst |tau(QF) - Q tau Q^T| / sigma_y = %.3g\n", worst);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_tangent),
    cmocka_unit_test(test_tangent_damage),
    cmocka_unit_test(test_objectivity),
    cmocka_unit_test(test_proportional),
    cmocka_unit_test(test_chord_exact),
    cmocka_unit_test(test_order),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
