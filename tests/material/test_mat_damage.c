/* test_mat_damage.c -- ductile damage of mat_update: the initiation table, the consistent
 * tangent with damage (before, at and after initiation, viscous), the fracture energy of
 * the exponential law (rate independent and as mu -> 0), monotone damage on reversal,
 * failed points, and the step-size suggestion.
 *
 * Silent on success; a failure prints computed, expected and tolerance.  With
 * CELLWORK_TEST_VERBOSE set, each test also prints its measured values. */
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

/* ---- helpers (the shared ones: mat_test.h) -------------------------------------------- */

static const double F_A[5] = {1.13, 0.27, -0.19, 0.91, 1.07};
static const double F_PRE[5] = {1.07, -0.12, 0.21, 0.96, 1.02};

static mat_state plastic_state(const mat_props *p)
{
  mat_state v, s;
  double tau[4], sf;
  const mat_input in = {.tangent = 0};
  mat_state_init(&v);
  assert_int_equal(mat_update(p, &v, F_PRE, &in, &s, tau, NULL, &sf), MAT_OK);
  return s;
}

/* In-plane F_B with F33 set so that the pressure gives triaxiality ~ eta_target on the
 * yield surface (eta = K ln J / (J sigma_y), det Cp^{-1} = 1). */
static void F_with_eta(const mat_props *p, double eta_target, double F[5])
{
  const double K = p->E / (3 * (1 - 2 * p->nu)), J2 = 1.13 * 0.83 + 0.27 * 0.19;
  F[0] = 1.13, F[1] = 0.27, F[2] = -0.19, F[3] = 0.83;
  F[4] = exp(eta_target * p->sigma_y / K) / J2;
}

/* ---- the initiation table --------------------------------------------------------------- */

static void test_init_strain(void **st)
{
  (void)st;
  mat_props p = mat_test_props(1.27);
  double d;
  CHECK_CLOSE(mat_init_strain(&p, -2.0, &d), 10, 1, 0, "eps0 below the table");
  CHECK_CLOSE(d, 0, 1, 0, "deps0 below the table");
  CHECK_CLOSE(mat_init_strain(&p, 5.0, &d), 0.01, 1, 0, "eps0 above the table");
  CHECK_CLOSE(d, 0, 1, 0, "deps0 above the table");
  CHECK_CLOSE(mat_init_strain(&p, 0.1, &d), 0.1 - 0.27 * 0.1, 1, 1e-15, "eps0(0.1)");
  CHECK_CLOSE(d, -0.27, 1, 1e-14, "deps0(0.1)");
  CHECK_CLOSE(mat_init_strain(&p, -0.2, &d), 0.1 + 29.7 * 0.2, 1, 1e-14, "eps0(-0.2)");
  CHECK_CLOSE(d, -29.7, 1, 1e-13, "deps0(-0.2)");
  CHECK_CLOSE(mat_init_strain(&p, 0.0, NULL), 0.1, 1, 0, "eps0 at a node");
  p.n_init = 1;
  CHECK_CLOSE(mat_init_strain(&p, 0.7, &d), 10, 1, 0, "one entry: constant");
  p.n_init = 0;
  assert_true(isinf(mat_init_strain(&p, 0.7, &d))); /* no table: never initiates */
}

/* ---- consistent tangent with damage ---------------------------------------------------- */

static void test_tangent_damage(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_props pv = p;
  pv.viscosity = 0.05;
  mat_state v, s;
  mat_state_init(&v);
  const mat_state pl = plastic_state(&p);
  const mat_input in = {.damage = 1, .length = 0.002, .dt = 0.02, .tangent = 1};
  double tau[4], sf, F[5], e, worst = 0;

  /* before initiation: damage on, plastic, omega stays < 1 (a large eps0) */
  mat_props pb = p;
  pb.init_eps0[0] = pb.init_eps0[1] = pb.init_eps0[2] = 50;
  assert_int_equal(mat_update(&pb, &pl, F_A, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps > pl.eqps && s.omega > 0 && s.omega < 1 && s.Dv == 0);
  e = tangent_error(&pb, &pl, F_A, &in), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "tangent before initiation");

  /* initiation inside the step, eta inside both sloped segments of the table (the
   * tangent then depends on eta through eps0(eta)), rate independent and viscous */
  const double eta_t[2] = {0.2, -0.1}, omega0[2] = {0.3, 0.97};
  for (int k = 0; k < 2; k++) {
    mat_state o = v;
    o.omega = omega0[k];
    F_with_eta(&p, eta_t[k], F);
    for (int vis = 0; vis < 2; vis++) {
      const mat_props *pp = vis ? &pv : &p;
      assert_int_equal(mat_update(pp, &o, F, &in, &s, tau, NULL, &sf), MAT_OK);
      assert_true(o.omega < 1 && s.omega >= 1 && s.D > 0 && s.Dv < p.dmax);
      assert_true(fabs(s.eta - eta_t[k]) < 0.01);
      e = tangent_error(pp, &o, F, &in), worst = fmax(worst, e);
      CHECK_CLOSE(e, 0, 1, 1e-6, "tangent in the initiation step");
    }
  }

  /* after initiation, rate independent and viscous (Dv lagging behind D) */
  mat_state o = pl;
  o.omega = 1.4, o.upl = 1e-4, o.D = -expm1(-p.sigma_y * o.upl / p.G), o.Dv = o.D;
  assert_int_equal(mat_update(&p, &o, F_A, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.D > o.D && s.Dv < p.dmax);
  e = tangent_error(&p, &o, F_A, &in), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "tangent after initiation");
  o.Dv = 0.5 * o.D;
  assert_int_equal(mat_update(&pv, &o, F_A, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.Dv > o.Dv && s.Dv < s.D);
  e = tangent_error(&pv, &o, F_A, &in), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "tangent after initiation, viscous");

  /* elastic step of a damaged point, with damage on and off: (1 - Dv) times elastic */
  const double Fu[5] = {1.0683, -0.1189, 0.2093, 0.9611, 1.0197};
  o.Dv = o.D;
  assert_int_equal(mat_update(&p, &o, Fu, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps == o.eqps && s.D == o.D);
  e = tangent_error(&p, &o, Fu, &in), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "tangent, elastic step of a damaged point");
  const mat_input off = {.damage = 0, .length = 0.002, .dt = 0.02, .tangent = 1};
  e = tangent_error(&p, &o, F_A, &off), worst = fmax(worst, e);
  CHECK_CLOSE(e, 0, 1, 1e-6, "tangent, damaged point with damage off (plastic)");
  note("tangent with damage: worst relative FD error %.3g\n", worst);
}

/* ---- fracture energy --------------------------------------------------------------------- */

/* Work after initiation per unit area of the band, L * int q d eqps (trapezoid over the
 * steps; the initiation point is placed inside its step at omega = 1, where q = sigma_y),
 * up to the last step before failure. */
typedef struct {
  const mat_props *p;
  double L, W, q_prev, eqps_prev, omega_prev, Dv_last;
  int initiated, failed;
} energy_ctx;

static int energy_row(const mat_drive_row *r, void *ctx)
{
  energy_ctx *c = ctx;
  const mat_state *s = &r->state;
  if (c->failed || s->failed) {
    c->failed = 1;
    return 0;
  }
  if (c->initiated)
    c->W += c->L * 0.5 * (c->q_prev + r->q) * (s->eqps - c->eqps_prev);
  else if (s->omega >= 1) {
    const double e_init = c->eqps_prev + (1 - c->omega_prev) * mat_init_strain(c->p, s->eta, NULL);
    c->W += c->L * 0.5 * (c->p->sigma_y + r->q) * (s->eqps - e_init);
    c->initiated = 1;
  }
  c->q_prev = r->q, c->eqps_prev = s->eqps, c->omega_prev = s->omega, c->Dv_last = s->Dv;
  return 0;
}

/* Uniaxial tension to failure; returns W and the damage of the last step before failure. */
static void energy_run(double mu, int steps, double *W, double *Dv_last)
{
  mat_props p = mat_test_props(1.27);
  p.viscosity = mu;
  mat_drive_opts o;
  mat_drive_opts_default(&o);
  o.to = 1.4, o.steps = steps, o.damage = 1, o.length = 0.01, o.time = 1;
  energy_ctx c = {.p = &p, .L = o.length};
  assert_int_equal(mat_drive(&p, &o, energy_row, &c), 0);
  assert_true(c.initiated && c.failed);
  *W = c.W, *Dv_last = c.Dv_last;
}

/* Rate independent: int (1-D) sigma_y d upl = G D exactly, so W = G D_last; the failure
 * cut-off at dmax discards the exponential tail G (1 - D_last) (~1% of G), which is added
 * back analytically: W + G (1 - D_last) = G. */
static void test_fracture_energy(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  double W, D;
  energy_run(0, 20000, &W, &D);
  CHECK_CLOSE(W, p.G * D, p.G, 1e-4, "W = G D_last (work up to failure)");
  CHECK_CLOSE(W + p.G * (1 - D), p.G, p.G, 0.01, "W + G (1 - D_last) = G");
  note("fracture energy: W/G = %.6f, D_last = %.6f, (W + G(1-D_last))/G - 1 = %.3g\n", W / p.G,
       D, (W + p.G * (1 - D)) / p.G - 1);
}

/* Viscous: the same with mu -> 0 (time of the path 1, dt = 2e-5 << mu). */
static void test_fracture_energy_viscous(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  const double mu[4] = {0.01, 0.003, 0.001, 0.0003};
  double prev = INFINITY;
  for (int k = 0; k < 4; k++) {
    double W, Dv;
    energy_run(mu[k], 50000, &W, &Dv);
    const double err = fabs(W + p.G * (1 - Dv) - p.G) / p.G;
    note("fracture energy, mu = %g: W/G = %.6f, Dv_last = %.6f, |W + G(1-Dv_last) - G|/G = "
         "%.3g\n",
         mu[k], W / p.G, Dv, err);
    assert_true(err < prev); /* converges as mu -> 0 */
    prev = err;
  }
  CHECK_CLOSE(prev, 0, 1, 0.01, "viscous energy error at mu = 0.0003");
}

/* ---- monotone damage, failed points, damage off ----------------------------------------- */

typedef struct {
  double D, Dv, eqps, s12_min, s12_max;
  int rows, drops;
} mono_ctx;

static int mono_row(const mat_drive_row *r, void *ctx)
{
  mono_ctx *c = ctx;
  if (r->state.D < c->D || r->state.Dv < c->Dv || r->state.eqps < c->eqps) c->drops++;
  c->D = r->state.D, c->Dv = r->state.Dv, c->eqps = r->state.eqps;
  c->s12_min = fmin(c->s12_min, r->sigma[2]), c->s12_max = fmax(c->s12_max, r->sigma[2]);
  c->rows++;
  return 0;
}

/* A reversing path F = I + g(t) H, g: 0 -> 1 -> -1 -> 0.5: D, Dv never decrease. */
static void test_damage_monotone_on_reversal(void **st)
{
  (void)st;
  mat_props p = mat_test_props(1.27);
  p.G = 0.01; /* slow damage: the point survives the whole path */
  const double H[5] = {0.13, 0.47, -0.21, -0.08, 0.05};
  enum { N = 600 };
  static double Fs[N][5];
  for (int k = 0; k < N; k++) {
    const double t = 3.5 * (k + 1) / N;
    const double g = t < 1 ? t : t < 3 ? 2 - t : t - 4;
    for (int j = 0; j < 5; j++) Fs[k][j] = (j == 0 || j == 3 || j == 4) + g * H[j];
  }
  mat_drive_opts o;
  mat_drive_opts_default(&o);
  o.path = MAT_PATH_FILE, o.F = (const double(*)[5])Fs, o.n_F = N;
  o.damage = 1, o.length = 0.01;
  for (int vis = 0; vis < 2; vis++) {
    p.viscosity = vis ? 0.2 : 0;
    mono_ctx c = {.s12_min = INFINITY, .s12_max = -INFINITY};
    assert_int_equal(mat_drive(&p, &o, mono_row, &c), 0);
    assert_int_equal(c.rows, N + 1);
    assert_int_equal(c.drops, 0);
    assert_true(c.D > 0.1 && c.D < p.dmax);       /* damage did evolve ... */
    assert_true(c.s12_min < 0 && c.s12_max > 0); /* ... along a reversing path */
    note("reversal (viscosity %g): final D = %.4f, Dv = %.4f, no decrease\n", p.viscosity, c.D,
         c.Dv);
  }
}

static int same_state(const mat_state *a, const mat_state *b)
{
  return !memcmp(a->cpinv, b->cpinv, sizeof a->cpinv) && a->eqps == b->eqps &&
         a->omega == b->omega && a->upl == b->upl && a->D == b->D && a->Dv == b->Dv &&
         a->eta == b->eta && a->failed == b->failed;
}

/* Drive a point to failure; afterwards it carries nothing, whatever F, damage on or off. */
static void test_failed_point(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state old, s;
  mat_state_init(&old);
  const mat_input in = {.damage = 1, .length = 0.01, .dt = 0.01, .tangent = 1};
  double tau[4], K[4][5], sf, F[5];
  int k;
  for (k = 1; k <= 1000 && !old.failed; k++) {
    for (int j = 0; j < 5; j++) {
      const double I = (j == 0 || j == 3 || j == 4);
      F[j] = I + 0.002 * k * (F_A[j] - I); /* towards F_A and beyond */
    }
    assert_int_equal(mat_update(&p, &old, F, &in, &s, tau, K, &sf), MAT_OK);
    old = s;
  }
  assert_true(old.failed && old.Dv == p.dmax); /* capped at dmax */
  /* in the failing step the point carries (1 - dmax) of its effective stress, so that
   * the element keeps a little stiffness until it leaves the assembly at the commit */
  const double q = mat_mises(tau) / mat_det5(F);
  if (!(q > 0 && fabs(q - (1 - p.dmax) * p.sigma_y) <= 1e-12)) {
    print_error("failing step: q = %.17g, expected (1 - dmax) sigma_y = %.17g\n", q,
                (1 - p.dmax) * p.sigma_y);
    fail();
  }
  const double Fx[3][5] = {{1.31, 0.42, -0.27, 0.88, 1.12},
                           {0.3, 1.1, 0.9, 0.2, 1.0}, /* J < 0: still no cut */
                           {1, 0, 0, 1, 1}};
  for (int d = 0; d < 2; d++) {
    mat_input in2 = in;
    in2.damage = d;
    for (int x = 0; x < 3; x++) {
      memset(K, 0x7f, sizeof K);
      assert_int_equal(mat_update(&p, &old, Fx[x], &in2, &s, tau, K, &sf), MAT_OK);
      assert_true(same_state(&s, &old));
      for (int i = 0; i < 4; i++) {
        assert_true(tau[i] == 0);
        for (int j = 0; j < 5; j++) assert_true(K[i][j] == 0);
      }
    }
  }
}

/* Damage off: omega, upl, D, Dv stay; a damaged point keeps its (1 - Dv) scaling. */
static void test_damage_off(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state o = plastic_state(&p);
  o.omega = 1.2, o.upl = 2e-4, o.D = 0.41, o.Dv = 0.37;
  mat_state und = o, s, su;
  und.D = und.Dv = 0;
  const mat_input off = {.damage = 0, .tangent = 0};
  double tau[4], tu[4], sf;
  assert_int_equal(mat_update(&p, &o, F_A, &off, &s, tau, NULL, &sf), MAT_OK);
  assert_int_equal(mat_update(&p, &und, F_A, &off, &su, tu, NULL, &sf), MAT_OK);
  assert_true(s.omega == o.omega && s.upl == o.upl && s.D == o.D && s.Dv == o.Dv);
  assert_true(s.eqps > o.eqps && s.eqps == su.eqps);
  for (int i = 0; i < 4; i++) CHECK_CLOSE(tau[i], (1 - o.Dv) * tu[i], p.sigma_y, 1e-15, "tau");
}

/* Viscous: Dv relaxes towards D in every step, also in an elastic one (backward Euler of
 * dDv/dt = (D - Dv)/mu), and the tangent is then (1 - Dv) times the elastic one. */
static void test_viscous_relaxation(void **st)
{
  (void)st;
  mat_props p = mat_test_props(1.27);
  p.viscosity = 0.05;
  mat_state o = plastic_state(&p), s, su;
  o.omega = 1.4, o.upl = 1e-4, o.D = 0.3, o.Dv = 0.1;
  mat_state und = o;
  und.D = und.Dv = 0;
  const double Fu[5] = {1.0683, -0.1189, 0.2093, 0.9611, 1.0197};
  const mat_input in = {.damage = 1, .length = 0.002, .dt = 0.02, .tangent = 1};
  const mat_input off = {.damage = 0, .tangent = 0};
  double tau[4], tu[4], sf;
  assert_int_equal(mat_update(&p, &o, Fu, &in, &s, tau, NULL, &sf), MAT_OK);
  assert_int_equal(mat_update(&p, &und, Fu, &off, &su, tu, NULL, &sf), MAT_OK);
  const double r = in.dt / p.viscosity, Dv = (o.Dv + r * o.D) / (1 + r);
  assert_true(s.eqps == o.eqps && s.D == o.D && s.upl == o.upl);
  CHECK_CLOSE(s.Dv, Dv, 1, 1e-15, "Dv after an elastic viscous step");
  for (int i = 0; i < 4; i++) CHECK_CLOSE(tau[i], (1 - Dv) * tu[i], p.sigma_y, 1e-14, "tau");
  const double e = tangent_error(&p, &o, Fu, &in);
  CHECK_CLOSE(e, 0, 1, 1e-6, "tangent, elastic viscous step");
  note("viscous relaxation: tangent FD error %.3g\n", e);
}

/* step_factor: 1 for small steps; < 1 for a large plastic increment or damage jump. */
static void test_step_factor(void **st)
{
  (void)st;
  const mat_props p = mat_test_props(1.27);
  mat_state v, s;
  mat_state_init(&v);
  const mat_input in = {.damage = 1, .length = 0.01, .dt = 0.01, .tangent = 0,
                        .step_deqps = 0.05, .step_dD = 0.2};
  double tau[4], sf;
  const double Fs[5] = {1.004, 0.001, -0.002, 0.998, 1.0};
  assert_int_equal(mat_update(&p, &v, Fs, &in, &s, tau, NULL, &sf), MAT_OK);
  CHECK_CLOSE(sf, 1, 1, 0, "step factor, small step");
  const mat_input nodmg = {.damage = 0, .step_deqps = 0.05, .step_dD = 0.2};
  assert_int_equal(mat_update(&p, &v, F_A, &nodmg, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps > 0.05);
  CHECK_CLOSE(sf, fmax(0.1, 0.05 / s.eqps), 1, 1e-15, "step factor, large plastic step");
  const mat_input off = {.damage = 0};
  assert_int_equal(mat_update(&p, &v, F_A, &off, &s, tau, NULL, &sf), MAT_OK);
  CHECK_CLOSE(sf, 1, 1, 0, "step factor, criteria switched off");
  mat_state o = plastic_state(&p);
  o.omega = 1.5;
  const double Fd[5] = {1.075, -0.125, 0.215, 0.955, 1.02};
  const mat_input in_l = {.damage = 1, .length = 0.03, .dt = 0.01, .tangent = 0,
                          .step_deqps = 0.05, .step_dD = 0.2};
  assert_int_equal(mat_update(&p, &o, Fd, &in_l, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps - o.eqps < 0.05 && s.Dv > 0.2);
  CHECK_CLOSE(sf, fmax(0.1, 0.2 / s.Dv), 1, 1e-15, "step factor, damage jump");
}

int main(void)
{
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_init_strain),
    cmocka_unit_test(test_tangent_damage),
    cmocka_unit_test(test_fracture_energy),
    cmocka_unit_test(test_fracture_energy_viscous),
    cmocka_unit_test(test_damage_monotone_on_reversal),
    cmocka_unit_test(test_failed_point),
    cmocka_unit_test(test_damage_off),
    cmocka_unit_test(test_viscous_relaxation),
    cmocka_unit_test(test_step_factor),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
