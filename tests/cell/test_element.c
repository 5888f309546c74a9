/* test_element.c -- the F-bar quadrilateral alone: patch tests, tangent against central
 * finite differences, objectivity. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "element.h"
#include "mat.h"

static mat_props props(double sigma_y)
{
  mat_props p;
  memset(&p, 0, sizeof p);
  p.E = 100;
  p.nu = 0.3;
  p.sigma_y = sigma_y;
  p.dmax = 0.99;
  return p;
}

#define CHECK_CLOSE(got, want, tol)                                                        \
  do {                                                                                     \
    double g_ = (got), w_ = (want), t_ = (tol);                                            \
    if (!(fabs(g_ - w_) <= t_)) {                                                          \
      print_error("%s:%d: %s = %.17g, expected %.17g, tolerance %.3g\n", __FILE__, __LINE__, \
                  #got, g_, w_, t_);                                                       \
      fail();                                                                              \
    }                                                                                      \
  } while (0)

/* A 2x2 patch of distorted quads on [1, 2] x [0.5, 1.5] (away from the axis, so that the
 * same patch serves axisymmetry): nodes 0..8, the interior node 4 moved off centre. */
static const double PX[18] = {1.0, 0.5, 1.5, 0.5, 2.0, 0.5, 1.0, 1.0, 1.43, 1.11,
                              2.0, 1.0, 1.0, 1.5, 1.5, 1.5, 2.0, 1.5};
static const int PCONN[16] = {0, 1, 4, 3, 1, 2, 5, 4, 3, 4, 7, 6, 4, 5, 8, 7};

static void gather(const int *cn, const double *all, double *e)
{
  for (int I = 0; I < 4; I++) {
    e[2 * I] = all[2 * cn[I]];
    e[2 * I + 1] = all[2 * cn[I] + 1];
  }
}

/* Assemble the patch: f[18], K[18*18]. */
static int patch_assemble(const cell_elem_ctx *ec, const double *u, mat_state *st, double *f,
                          double *K, double sig[4][4][4])
{
  memset(f, 0, 18 * sizeof(double));
  if (K) memset(K, 0, 18 * 18 * sizeof(double));
  for (int e = 0; e < 4; e++) {
    double X[8], ue[8], fe[8], Ke[64], sf;
    gather(PCONN + 4 * e, PX, X);
    gather(PCONN + 4 * e, u, ue);
    mat_state trial[4];
    int rc = cell_element(ec, X, ue, st + 4 * e, trial, fe, K ? Ke : NULL, sig ? sig[e] : NULL, &sf);
    if (rc) return rc;
    for (int i = 0; i < 8; i++) {
      int gi = 2 * PCONN[4 * e + i / 2] + i % 2;
      f[gi] += fe[i];
      if (K)
        for (int j = 0; j < 8; j++) {
          int gj = 2 * PCONN[4 * e + j / 2] + j % 2;
          K[18 * gi + gj] += Ke[8 * i + j];
        }
    }
  }
  return 0;
}

/* Patch test: boundary nodes follow the homogeneous field u = (F - I) X; Newton on the
 * interior node must find the homogeneous position and a uniform stress. */
static void patch_test(cw_kind kind, const double F[4], double F33, double sigma_y)
{
  mat_props mp = props(sigma_y);
  cell_elem_ctx ec = {.kind = kind, .mat = &mp, .fbar = 1};
  ec.in.tangent = 1;
  mat_state st[16];
  for (int g = 0; g < 16; g++) mat_state_init(&st[g]);
  double u[18], uex[18];
  for (int n = 0; n < 9; n++) {
    double X = PX[2 * n], Y = PX[2 * n + 1];
    uex[2 * n] = (F[0] - 1) * X + F[1] * Y;
    uex[2 * n + 1] = F[2] * X + (F[3] - 1) * Y;
    u[2 * n] = uex[2 * n];
    u[2 * n + 1] = uex[2 * n + 1];
  }
  (void)F33; /* axisymmetric hoop stretch follows from u_r / r */
  u[8] += 0.01;
  u[9] -= 0.02; /* perturb the interior node */
  double f[18], K[18 * 18];
  for (int it = 0; it < 30; it++) {
    assert_int_equal(patch_assemble(&ec, u, st, f, K, NULL), 0);
    double a = K[18 * 8 + 8], b = K[18 * 8 + 9], c = K[18 * 9 + 8], d = K[18 * 9 + 9];
    double det = a * d - b * c;
    double du = -(d * f[8] - b * f[9]) / det, dv = -(-c * f[8] + a * f[9]) / det;
    u[8] += du;
    u[9] += dv;
    if (fabs(du) + fabs(dv) < 1e-15) break;
  }
  CHECK_CLOSE(u[8], uex[8], 1e-10);
  CHECK_CLOSE(u[9], uex[9], 1e-10);
  double sig[4][4][4];
  assert_int_equal(patch_assemble(&ec, u, st, f, NULL, sig), 0);
  for (int e = 0; e < 4; e++)
    for (int g = 0; g < 4; g++)
      for (int c = 0; c < 4; c++) CHECK_CLOSE(sig[e][g][c], sig[0][0][c], 1e-10 * (1 + fabs(sig[0][0][c])));
}

static void test_patch_plane_strain_stretch(void **state)
{
  (void)state;
  const double F[4] = {1.13, 0, 0, 0.91};
  patch_test(CW_PLANE_STRAIN, F, 1, 0);
  patch_test(CW_PLANE_STRAIN, F, 1, 1); /* plastic */
}

static void test_patch_plane_strain_shear(void **state)
{
  (void)state;
  const double F[4] = {1.02, 0.31, -0.07, 0.97};
  patch_test(CW_PLANE_STRAIN, F, 1, 0);
  patch_test(CW_PLANE_STRAIN, F, 1, 1);
}

static void test_patch_axisymmetric_stretch(void **state)
{
  (void)state;
  const double F[4] = {1.08, 0, 0, 0.87};
  patch_test(CW_AXISYMMETRIC, F, 1.08, 0);
  patch_test(CW_AXISYMMETRIC, F, 1.08, 1);
}

/* Current-area integral of each patch node's shape function, 2x2 Gauss on the current
 * (bilinear) geometry: the consistent load of a uniform body force per unit area. */
static void patch_shape_integrals(const double *u, double w[9])
{
  const double gp = 0.57735026918962576451, xs[4] = {-1, 1, 1, -1}, es[4] = {-1, -1, 1, 1};
  memset(w, 0, 9 * sizeof(double));
  for (int e = 0; e < 4; e++)
    for (int g = 0; g < 4; g++) {
      double xi = xs[g] * gp, eta = es[g] * gp, j11 = 0, j12 = 0, j21 = 0, j22 = 0, N[4];
      for (int I = 0; I < 4; I++) {
        int n = PCONN[4 * e + I];
        double x = PX[2 * n] + u[2 * n], y = PX[2 * n + 1] + u[2 * n + 1];
        double dxi = 0.25 * xs[I] * (1 + es[I] * eta), deta = 0.25 * es[I] * (1 + xs[I] * xi);
        N[I] = 0.25 * (1 + xs[I] * xi) * (1 + es[I] * eta);
        j11 += x * dxi;
        j12 += x * deta;
        j21 += y * dxi;
        j22 += y * deta;
      }
      for (int I = 0; I < 4; I++) w[PCONN[4 * e + I]] += N[I] * (j11 * j22 - j12 * j21);
    }
}

static void test_patch_axisymmetric_shear(void **state)
{
  (void)state;
  /* A homogeneous shear u_z = g r (hoop stretch F11) is not in equilibrium by itself in
   * axisymmetry: div sigma = ((sigma_rr - sigma_tt) e_r + sigma_rz e_z) / r.  With the
   * body force that balances it (per current volume), whose consistent nodal load is
   * -2 pi ((sigma_rr - sigma_tt), sigma_rz) int N_I da, the homogeneous field is the
   * exact solution, and the element must reproduce it. */
  const double F[4] = {1.04, 0, 0.23, 0.95};
  for (int plastic = 0; plastic < 2; plastic++) {
    mat_props mp = props(plastic ? 1 : 0);
    cell_elem_ctx ec = {.kind = CW_AXISYMMETRIC, .mat = &mp, .fbar = 1};
    ec.in.tangent = 1;
    mat_state st[16];
    for (int g = 0; g < 16; g++) mat_state_init(&st[g]);
    double u[18], uex[18], f[18], K[18 * 18], sig[4][4][4], w[9];
    for (int n = 0; n < 9; n++) {
      uex[2 * n] = (F[0] - 1) * PX[2 * n] + F[1] * PX[2 * n + 1];
      uex[2 * n + 1] = F[2] * PX[2 * n] + (F[3] - 1) * PX[2 * n + 1];
    }
    assert_int_equal(patch_assemble(&ec, uex, st, f, NULL, sig), 0);
    patch_shape_integrals(uex, w);
    const double fext_r = -2 * M_PI * (sig[0][0][0] - sig[0][0][3]) * w[4];
    const double fext_z = -2 * M_PI * sig[0][0][2] * w[4];
    assert_true(fabs(sig[0][0][0] - sig[0][0][3]) > 1e-3); /* the body force matters */
    memcpy(u, uex, sizeof u);
    u[8] += 0.01;
    u[9] -= 0.02;
    for (int it = 0; it < 30; it++) {
      assert_int_equal(patch_assemble(&ec, u, st, f, K, NULL), 0);
      f[8] -= fext_r;
      f[9] -= fext_z;
      double a = K[18 * 8 + 8], b = K[18 * 8 + 9], c = K[18 * 9 + 8], d = K[18 * 9 + 9];
      double det = a * d - b * c;
      double du = -(d * f[8] - b * f[9]) / det, dv = -(-c * f[8] + a * f[9]) / det;
      u[8] += du;
      u[9] += dv;
      if (fabs(du) + fabs(dv) < 1e-15) break;
    }
    CHECK_CLOSE(u[8], uex[8], 1e-10);
    CHECK_CLOSE(u[9], uex[9], 1e-10);
  }
}

/* Element tangent against central differences of the internal force. */
static void fd_tangent(cw_kind kind, double sigma_y, int fbar, double amp)
{
  mat_props mp = props(sigma_y);
  cell_elem_ctx ec = {.kind = kind, .mat = &mp, .fbar = fbar};
  ec.in.tangent = 1;
  const double X[8] = {0.3, 0.2, 0.71, 0.26, 0.8, 0.63, 0.35, 0.58};
  const double u0[8] = {0.031, -0.042, 0.057, -0.013, 0.022, -0.071, -0.018, -0.049};
  double u[8];
  for (int i = 0; i < 8; i++) u[i] = amp * u0[i];
  mat_state st[4], tr[4];
  for (int g = 0; g < 4; g++) mat_state_init(&st[g]);
  double f[8], K[64], sf;
  assert_int_equal(cell_element(&ec, X, u, st, tr, f, K, NULL, &sf), 0);
  double err = 0, nrm = 0;
  const double h = 1e-6;
  for (int j = 0; j < 8; j++) {
    double up[8], um[8], fp[8], fm[8];
    memcpy(up, u, sizeof up);
    memcpy(um, u, sizeof um);
    up[j] += h;
    um[j] -= h;
    ec.in.tangent = 0;
    assert_int_equal(cell_element(&ec, X, up, st, tr, fp, NULL, NULL, &sf), 0);
    assert_int_equal(cell_element(&ec, X, um, st, tr, fm, NULL, NULL, &sf), 0);
    ec.in.tangent = 1;
    for (int i = 0; i < 8; i++) {
      double fd = (fp[i] - fm[i]) / (2 * h);
      err = fmax(err, fabs(fd - K[8 * i + j]));
      nrm = fmax(nrm, fabs(K[8 * i + j]));
    }
  }
  if (!(err <= 1e-6 * nrm)) {
    print_error("kind %d sigma_y %g fbar %d amp %g: tangent error %.3g, |K| %.3g, tol 1e-6 relative\n",
                kind, sigma_y, fbar, amp, err, nrm);
    fail();
  }
}

/* The tangent with damage active, per point and per element (the element couples its
 * points through one damage state), from an initiated, plastic state. */
static void fd_tangent_damage(cw_kind kind, int element_damage)
{
  mat_props mp = props(1);
  mp.n_init = 2;
  mp.init_eta[0] = -0.34, mp.init_eps0[0] = 1;
  mp.init_eta[1] = 0.34, mp.init_eps0[1] = 0.01;
  mp.G = 0.05;
  mp.dmax = 0.99;
  cell_elem_ctx ec = {.kind = kind, .mat = &mp, .fbar = 1, .element_damage = element_damage};
  ec.in.tangent = 1;
  ec.in.damage = 1;
  ec.in.length = 0.1;
  ec.in.dt = 0.01;
  const double X[8] = {0.3, 0.2, 0.71, 0.26, 0.8, 0.63, 0.35, 0.58};
  const double u1[8] = {0.031, -0.042, 0.057, -0.013, 0.022, -0.071, -0.018, -0.049};
  double u[8];
  mat_state st[4], tr[4];
  for (int g = 0; g < 4; g++) mat_state_init(&st[g]);
  double f[8], K[64], sf;
  /* a first plastic step, committed, then initiated by hand */
  assert_int_equal(cell_element(&ec, X, u1, st, tr, f, K, NULL, &sf), 0);
  for (int g = 0; g < 4; g++) {
    st[g] = tr[g];
    st[g].omega = 1.2;
    /* already damaged (D = 0.3, its plastic displacement to match), so that the
     * tangent's (1 - Dv) scaling and its damage term act at a damaged state */
    st[g].upl = -mp.G / mp.sigma_y * log(1 - 0.3);
    st[g].D = st[g].Dv = 0.3;
    assert_true(st[g].eqps > 0);
  }
  for (int i = 0; i < 8; i++) u[i] = 1.3 * u1[i] + 0.004 * (i % 3);
  assert_int_equal(cell_element(&ec, X, u, st, tr, f, K, NULL, &sf), 0);
  assert_true(tr[0].Dv > st[0].Dv && tr[0].Dv < 0.9); /* damage grows in this step */
  if (element_damage)
    for (int g = 1; g < 4; g++) assert_true(tr[g].Dv == tr[0].Dv);
  double err = 0, nrm = 0;
  const double h = 1e-7;
  for (int j = 0; j < 8; j++) {
    double up[8], um[8], fp[8], fm[8];
    memcpy(up, u, sizeof up);
    memcpy(um, u, sizeof um);
    up[j] += h;
    um[j] -= h;
    ec.in.tangent = 0;
    assert_int_equal(cell_element(&ec, X, up, st, tr, fp, NULL, NULL, &sf), 0);
    assert_int_equal(cell_element(&ec, X, um, st, tr, fm, NULL, NULL, &sf), 0);
    ec.in.tangent = 1;
    for (int i = 0; i < 8; i++) {
      double fd = (fp[i] - fm[i]) / (2 * h);
      err = fmax(err, fabs(fd - K[8 * i + j]));
      nrm = fmax(nrm, fabs(K[8 * i + j]));
    }
  }
  if (!(err <= 1e-6 * nrm)) {
    print_error("damage (kind %d, element damage %d): tangent error %.3g, |K| %.3g, tol 1e-6 relative\n",
                kind, element_damage, err, nrm);
    fail();
  }
  if (!element_damage) return;
  /* the gradient of the element's plastic-displacement increment (path following) */
  double up[9], g0[9];
  ec.upl = g0;
  assert_int_equal(cell_element(&ec, X, u, st, tr, f, K, NULL, &sf), 0);
  assert_true(g0[8] > 0);
  double gerr = 0, gn = 0;
  ec.in.tangent = 0;
  for (int j = 0; j < 8; j++) {
    double u1p[8], u1m[8], a, b;
    memcpy(u1p, u, sizeof u1p);
    memcpy(u1m, u, sizeof u1m);
    u1p[j] += h;
    u1m[j] -= h;
    ec.upl = up;
    assert_int_equal(cell_element(&ec, X, u1p, st, tr, f, NULL, NULL, &sf), 0);
    a = up[8];
    assert_int_equal(cell_element(&ec, X, u1m, st, tr, f, NULL, NULL, &sf), 0);
    b = up[8];
    gerr = fmax(gerr, fabs((a - b) / (2 * h) - g0[j]));
    gn = fmax(gn, fabs(g0[j]));
  }
  ec.upl = NULL;
  if (!(gerr <= 1e-6 * gn)) {
    print_error("kind %d: gradient of the plastic displacement: error %.3g, |g| %.3g\n", kind,
                gerr, gn);
    fail();
  }
}

static void test_tangent_fd_damage(void **state)
{
  (void)state;
  for (int kind = 0; kind < 2; kind++)
    for (int e = 0; e < 2; e++) fd_tangent_damage((cw_kind)kind, e);
}

/* One layer element in uniaxial tension with damage (issue 4): the energy dissipated
 * after initiation, per unit area of the band, equals G.  A square element of side h
 * (plane strain, element damage, characteristic length sqrt(area) = h) is pulled along
 * x, its lateral faces free, to failure.  The work done on it after initiation,
 *   W = int F du (from initiation to failure),
 * is the energy the softening dissipates: on the yield surface the elastic strain stays
 * what it was at initiation, and the elastic energy that the degrading stiffness
 * releases, (D E_el), is dissipated by the damage as it is released (Y dD with
 * Y = E_el), so W = int (1 - D) sigma_y d upl h = G h (ABAQUS's fracture energy
 * definition, energy-based evolution).  dmax = 0.999: the element fails with
 * (1 - dmax) G not yet dissipated, which the 1 % tolerance covers.  With viscous
 * regularization the dissipated energy tends to G as mu -> 0. */
static double band_energy(double viscosity, int nsteps)
{
  mat_props mp = props(1);
  mp.n_init = 1;
  mp.init_eta[0] = 0;
  mp.init_eps0[0] = 0.02;
  mp.G = 0.002;
  mp.dmax = 0.999;
  mp.viscosity = viscosity;
  const double h = 0.05;
  cell_elem_ctx ec = {.kind = CW_PLANE_STRAIN, .mat = &mp, .fbar = 1, .element_damage = 1};
  ec.in.tangent = 1;
  ec.in.damage = 1;
  ec.in.length = h;
  const double X[8] = {0, 0, h, 0, h, h, 0, h};
  double u[8] = {0};
  mat_state st[4], tr[4];
  for (int g = 0; g < 4; g++) mat_state_init(&st[g]);
  double f[8], K[64], sf, sg[4][4];
  const double umax = 0.5 * h;
  double work = 0, Fprev = 0, work0 = -1;
  ec.in.dt = umax / h / nsteps; /* pseudo-time: the strain */
  for (int i = 1; i <= nsteps; i++) {
    double ux = umax * i / nsteps;
    u[2] = u[4] = ux; /* nodes 2, 3 pulled; 1, 4 at x = 0; 1, 2 on y = 0 */
    /* Newton on the lateral dofs u3y, u4y (indices 5, 7) */
    for (int it = 0; it < 40; it++) {
      assert_int_equal(cell_element(&ec, X, u, st, tr, f, K, sg, &sf), 0);
      double a = K[8 * 5 + 5], b = K[8 * 5 + 7], c = K[8 * 7 + 5], d = K[8 * 7 + 7];
      double det = a * d - b * c;
      double d5 = -(d * f[5] - b * f[7]) / det, d7 = -(-c * f[5] + a * f[7]) / det;
      u[5] += d5;
      u[7] += d7;
      if (fabs(d5) + fabs(d7) < 1e-14 * h) break;
    }
    assert_int_equal(cell_element(&ec, X, u, st, tr, f, K, sg, &sf), 0);
    double F = f[2] + f[4]; /* the force on the pulled face */
    work += 0.5 * (F + Fprev) * (umax / nsteps);
    if (tr[0].omega >= 1 && work0 < 0) {
      /* the step that initiates: count the work from its start on a linear split */
      double frac = (1 - st[0].omega) / (tr[0].omega - st[0].omega);
      work0 = work - (1 - frac) * 0.5 * (F + Fprev) * (umax / nsteps);
    }
    Fprev = F;
    for (int g = 0; g < 4; g++) st[g] = tr[g];
    if (tr[0].failed) return (work - work0) / h / mp.G;
  }
  return -1; /* did not fail */
}

static void test_band_energy(void **state)
{
  (void)state;
  double e = band_energy(0, 4000);
  if (getenv("CW_TEST_VERBOSE")) fprintf(stderr, "band energy / G = %.6f (rate independent)\n", e);
  if (!(fabs(e - 1) <= 0.01)) {
    print_error("energy dissipated after initiation per unit band area: %.6f G, expected G "
                "within 1 %%\n", e);
    fail();
  }
  /* viscous regularization: the error shrinks as mu -> 0 (first order) */
  double prev = INFINITY;
  for (double mu = 1e-2; mu >= 0.99e-5; mu /= 10) {
    double ev = band_energy(mu, 8000);
    if (getenv("CW_TEST_VERBOSE")) fprintf(stderr, "band energy / G = %.6f (mu %g)\n", ev, mu);
    assert_true(ev > 0);
    if (!(fabs(ev - 1) < prev)) {
      print_error("viscous band energy does not converge: |%.6f - 1| at mu %g, previous %.6f\n",
                  ev, mu, prev);
      fail();
    }
    prev = fabs(ev - 1);
  }
  if (!(prev <= 0.01)) {
    print_error("viscous band energy at mu 1e-5: off by %.4f of G, expected within 1 %%\n", prev);
    fail();
  }
}

static void test_tangent_fd(void **state)
{
  (void)state;
  for (int kind = 0; kind < 2; kind++)
    for (int fbar = 0; fbar < 2; fbar++) {
      fd_tangent((cw_kind)kind, 0, fbar, 1);    /* elastic, moderate */
      fd_tangent((cw_kind)kind, 0, fbar, 4);    /* elastic, large */
      fd_tangent((cw_kind)kind, 1, fbar, 4);    /* plastic, large */
    }
}

/* Superposed rigid rotation (plane strain): forces rotate node by node, the stress
 * rotates, the state does not change. */
static void test_rotation(void **state)
{
  (void)state;
  mat_props mp = props(1);
  cell_elem_ctx ec = {.kind = CW_PLANE_STRAIN, .mat = &mp, .fbar = 1};
  ec.in.tangent = 0;
  const double X[8] = {0.3, 0.2, 0.71, 0.26, 0.8, 0.63, 0.35, 0.58};
  const double u[8] = {0.12, -0.17, 0.23, -0.05, 0.09, -0.28, -0.07, -0.2};
  const double th = 0.7, c = cos(th), s = sin(th);
  double ur[8];
  for (int I = 0; I < 4; I++) {
    double x = X[2 * I] + u[2 * I], y = X[2 * I + 1] + u[2 * I + 1];
    ur[2 * I] = c * x - s * y - X[2 * I];
    ur[2 * I + 1] = s * x + c * y - X[2 * I + 1];
  }
  mat_state st[4], t1[4], t2[4];
  for (int g = 0; g < 4; g++) mat_state_init(&st[g]);
  double f1[8], f2[8], s1[4][4], s2[4][4], sf;
  assert_int_equal(cell_element(&ec, X, u, st, t1, f1, NULL, s1, &sf), 0);
  assert_int_equal(cell_element(&ec, X, ur, st, t2, f2, NULL, s2, &sf), 0);
  for (int I = 0; I < 4; I++) {
    CHECK_CLOSE(f2[2 * I], c * f1[2 * I] - s * f1[2 * I + 1], 1e-12);
    CHECK_CLOSE(f2[2 * I + 1], s * f1[2 * I] + c * f1[2 * I + 1], 1e-12);
  }
  for (int g = 0; g < 4; g++) {
    double a = s1[g][0], b = s1[g][1], d = s1[g][2];
    CHECK_CLOSE(s2[g][0], c * c * a - 2 * c * s * d + s * s * b, 1e-12);
    CHECK_CLOSE(s2[g][1], s * s * a + 2 * c * s * d + c * c * b, 1e-12);
    CHECK_CLOSE(s2[g][2], c * s * (a - b) + (c * c - s * s) * d, 1e-12);
    CHECK_CLOSE(s2[g][3], s1[g][3], 1e-12);
    CHECK_CLOSE(t2[g].eqps, t1[g].eqps, 1e-12);
    assert_true(t1[g].eqps > 0); /* the test is in the plastic range */
  }
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_patch_plane_strain_stretch),
      cmocka_unit_test(test_patch_plane_strain_shear),
      cmocka_unit_test(test_patch_axisymmetric_stretch),
      cmocka_unit_test(test_patch_axisymmetric_shear),
      cmocka_unit_test(test_tangent_fd),
      cmocka_unit_test(test_tangent_fd_damage),
      cmocka_unit_test(test_band_energy),
      cmocka_unit_test(test_rotation),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
