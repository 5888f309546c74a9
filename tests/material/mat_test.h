/* mat_test.h -- what the material-point tests share: the verbose note, CHECK_CLOSE, the
 * properties with distinct digits, and the finite-difference check of the consistent
 * tangent (at any step, and at a step that must flow).  Include after <cmocka.h> and "mat.h". */
#ifndef MAT_TEST_H
#define MAT_TEST_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* printed only with CELLWORK_TEST_VERBOSE set */
static inline void note(const char *fmt, ...)
{
  if (!getenv("CELLWORK_TEST_VERBOSE")) return;
  va_list ap;
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
}

/* |computed - expected| <= tol * scale, else print and fail */
#define CHECK_CLOSE(c, e, scale, tol, what)                                              \
  check_close_((c), (e), (scale), (tol), (what), __FILE__, __LINE__)
static inline void check_close_(double c, double e, double scale, double tol,
                                const char *what, const char *file, int line)
{
  const double err = fabs(c - e) / scale;
  if (!(err <= tol)) {
    print_error("%s:%d: %s: computed %.17g, expected %.17g, error %.3g (relative to %.3g) "
                "> tolerance %.3g\n",
                file, line, what, c, e, err, scale, tol);
    _fail(file, line);
  }
}

/* Properties with distinct digits; the damage part is the SPEC default table. */
static inline mat_props mat_test_props(double sigma_y)
{
  mat_props p;
  memset(&p, 0, sizeof p);
  p.E = 173.0;
  p.nu = 0.31;
  p.sigma_y = sigma_y;
  p.n_init = 3;
  p.init_eta[0] = -1.0 / 3, p.init_eta[1] = 0, p.init_eta[2] = 1.0 / 3;
  p.init_eps0[0] = 10, p.init_eps0[1] = 0.1, p.init_eps0[2] = 0.01;
  p.G = 0.0006;
  p.dmax = 0.99;
  return p;
}

/* max |K - K_fd| / max |K| over the 4x5 tangent.  K_fd: central differences of steps h
 * and h/2, Richardson-extrapolated (truncation O(h^4), rounding ~ 1e-16/h). */
static inline double tangent_error(const mat_props *p, const mat_state *old,
                                   const double F[5], const mat_input *in)
{
  double tau[4], K[4][5], sf, kmax = 0, emax = 0;
  mat_state s;
  assert_int_equal(mat_update(p, old, F, in, &s, tau, K, &sf), MAT_OK);
  mat_input in0 = *in;
  in0.tangent = 0;
  const double h = 2e-5;
  for (int j = 0; j < 5; j++) {
    double d[2][4];
    for (int r = 0; r < 2; r++) {
      double Fp[5], Fm[5], tp[4], tm[4];
      memcpy(Fp, F, sizeof Fp);
      memcpy(Fm, F, sizeof Fm);
      Fp[j] += h / (1 + r), Fm[j] -= h / (1 + r);
      assert_int_equal(mat_update(p, old, Fp, &in0, &s, tp, NULL, &sf), MAT_OK);
      assert_int_equal(mat_update(p, old, Fm, &in0, &s, tm, NULL, &sf), MAT_OK);
      for (int i = 0; i < 4; i++) d[r][i] = (tp[i] - tm[i]) / (2 * h / (1 + r));
    }
    for (int i = 0; i < 4; i++) {
      const double fd = (4 * d[1][i] - d[0][i]) / 3;
      emax = fmax(emax, fabs(K[i][j] - fd));
      kmax = fmax(kmax, fabs(K[i][j]));
    }
  }
  return emax / kmax;
}

/* The tangent of a step that flows: the update at F must be plastic (eqps grows) and the
 * tangent's finite-difference error within 1e-6.  Returns the error. */
static inline double plastic_tangent_error(const mat_props *p, const mat_state *old,
                                           const double F[5], const mat_input *in,
                                           const char *what)
{
  double tau[4], sf;
  mat_state s;
  assert_int_equal(mat_update(p, old, F, in, &s, tau, NULL, &sf), MAT_OK);
  assert_true(s.eqps > old->eqps); /* really plastic */
  const double e = tangent_error(p, old, F, in);
  CHECK_CLOSE(e, 0, 1, 1e-6, what);
  return e;
}

#endif
