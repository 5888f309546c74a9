/* test_linsolve.c -- the linear solvers against each other and against a known solution:
 * LDLT (GMRES on the LDL' of the symmetric part) on a nearly symmetric and on an
 * indefinite matrix, its hand-over to LU on a strongly unsymmetric one, and the refresh
 * policy.  The matrices are 5-point Laplacians on a k x k grid (the pattern of a
 * scalar FE mesh), with a skew part of chosen strength and a chosen diagonal shift. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "linsolve.h"

typedef struct {
  int n, *Ap, *Ai;
  double *Ax;
} csc;

/* A = L + shift I + skew S on a k x k grid; L the Laplacian (4 on the diagonal, -1 to each
 * neighbour), S_ij = +1 to the right and upper neighbour, -1 to the left and lower one
 * (S' = -S).  Sorted rows, both triangles stored. */
static csc grid(int k, double shift, double skew)
{
  csc A = {.n = k * k};
  A.Ap = calloc(A.n + 1, sizeof(int));
  A.Ai = calloc(5 * A.n, sizeof(int));
  A.Ax = calloc(5 * A.n, sizeof(double));
  assert_true(A.Ap && A.Ai && A.Ax);
  int nz = 0;
  for (int j = 0; j < A.n; j++) {
    const int jx = j % k;
    /* rows in increasing order: below, left, self, right, above */
    const int dr[5] = {-k, -1, 0, 1, k};
    for (int t = 0; t < 5; t++) {
      const int i = j + dr[t];
      if (i < 0 || i >= A.n) continue;
      if ((t == 1 && jx == 0) || (t == 3 && jx == k - 1)) continue;
      A.Ai[nz] = i;
      /* entry (i, j): the skew sign is that of the row's offset from the column */
      A.Ax[nz] = t == 2 ? 4 + shift : -1 + skew * (i > j ? -1 : 1);
      nz++;
    }
    A.Ap[j + 1] = nz;
  }
  return A;
}

static void csc_free(csc *A)
{
  free(A->Ap);
  free(A->Ai);
  free(A->Ax);
}

/* |b - A x| / |b| */
static double rel_residual(const csc *A, const double *x, const double *b)
{
  double *r = malloc(A->n * sizeof(double));
  assert_non_null(r);
  memcpy(r, b, A->n * sizeof(double));
  for (int j = 0; j < A->n; j++)
    for (int p = A->Ap[j]; p < A->Ap[j + 1]; p++) r[A->Ai[p]] -= A->Ax[p] * x[j];
  double rn = 0, bn = 0;
  for (int i = 0; i < A->n; i++) rn += r[i] * r[i], bn += b[i] * b[i];
  free(r);
  return sqrt(rn / bn);
}

/* Solve A x = b with the given method and policy; returns the stats. */
static cell_ls_stats solve_with(const csc *A, cell_ls_kind kind, const cell_ls_policy *pol,
                                double *x, const double *b, int expect)
{
  cell_linsolve *ls = NULL;
  assert_int_equal(cell_linsolve_create(A->n, A->Ap, A->Ai, kind, &ls), 0);
  assert_int_equal(cell_linsolve_system(ls, A->Ax, b, x, pol), expect);
  cell_ls_stats st;
  cell_linsolve_stats(ls, &st);
  cell_linsolve_destroy(&ls);
  assert_null(ls);
  return st;
}

static double *rhs(int n)
{
  double *b = malloc(n * sizeof(double));
  assert_non_null(b);
  for (int i = 0; i < n; i++) b[i] = sin(0.37 * i) + 0.1 * (i % 7);
  return b;
}

/* A nearly symmetric matrix (skew 1e-3 of the off-diagonal entries): LDLT solves it in a
 * few GMRES iterations to the tolerance asked, with one factorization, and agrees with LU. */
static void test_ldlt_nearly_symmetric(void **state)
{
  (void)state;
  csc A = grid(30, 0, 1e-3);
  double *b = rhs(A.n), *x = calloc(A.n, sizeof(double)), *y = calloc(A.n, sizeof(double));
  cell_ls_policy pol = {.rtol = 1e-12, .maxit = 30, .refresh = 12};
  cell_ls_stats st = solve_with(&A, CELL_LS_LDLT, &pol, x, b, CELL_LS_OK);
  assert_true(rel_residual(&A, x, b) <= 1e-12);
  assert_int_equal(st.numeric, 1);
  assert_int_equal(st.lu_fallbacks, 0);
  assert_int_equal(st.kind, CELL_LS_LDLT);
  print_message("GMRES iterations %d\n", st.krylov_iterations);
  assert_true(st.krylov_iterations >= 1 && st.krylov_iterations <= 8);
  pol.maxit = 0;
  solve_with(&A, CELL_LS_UMFPACK, &pol, y, b, CELL_LS_OK);
  double d = 0, s = 0;
  for (int i = 0; i < A.n; i++) d = fmax(d, fabs(x[i] - y[i])), s = fmax(s, fabs(y[i]));
  assert_true(d <= 1e-9 * s);
  free(b), free(x), free(y);
  csc_free(&A);
}

/* An indefinite symmetric part (the Laplacian shifted by -1: its eigenvalues span
 * (-0.98, 6.98), about 8 % of them negative): LDL' needs no positive definiteness, where
 * Cholesky fails. */
static void test_ldlt_indefinite(void **state)
{
  (void)state;
  csc A = grid(30, -1.0, 1e-3);
  double *b = rhs(A.n), *x = calloc(A.n, sizeof(double));
  cell_ls_policy pol = {.rtol = 1e-11, .maxit = 30, .refresh = 12};
  cell_ls_stats st = solve_with(&A, CELL_LS_LDLT, &pol, x, b, CELL_LS_OK);
  assert_true(rel_residual(&A, x, b) <= 1e-11);
  assert_int_equal(st.lu_fallbacks, 0);
  assert_int_equal(st.kind, CELL_LS_LDLT);
  free(b), free(x);
  csc_free(&A);
}

/* A strongly unsymmetric matrix (skew part as large as the off-diagonal entries, no
 * shift: convection-dominated): GMRES on the symmetric part does not reach the tolerance
 * in 5 iterations; the system goes to LU and is solved exactly. */
static void test_ldlt_hands_over_to_lu(void **state)
{
  (void)state;
  csc A = grid(30, 0, 1.5);
  double *b = rhs(A.n), *x = calloc(A.n, sizeof(double));
  cell_ls_policy pol = {.rtol = 1e-12, .maxit = 5, .refresh = 12};
  cell_ls_stats st = solve_with(&A, CELL_LS_LDLT, &pol, x, b, CELL_LS_OK);
  assert_int_equal(st.lu_fallbacks, 1);
  assert_int_equal(st.kind, CELL_LS_UMFPACK);
  assert_true(rel_residual(&A, x, b) <= 1e-12);
  free(b), free(x);
  csc_free(&A);
}

/* The refresh policy: a sequence of systems whose matrix drifts away from the factored
 * one.  With refresh = maxit the factorization is renewed only when GMRES fails; with a
 * small refresh it is renewed sooner, and every solve meets the tolerance either way. */
static void test_refresh_policy(void **state)
{
  (void)state;
  csc A = grid(20, 0, 1e-2);
  double *b = rhs(A.n), *x = calloc(A.n, sizeof(double)), *A0 = malloc(A.Ap[A.n] * sizeof(double));
  memcpy(A0, A.Ax, A.Ap[A.n] * sizeof(double));
  int numeric[2];
  for (int r = 0; r < 2; r++) {
    cell_ls_policy pol = {.rtol = 1e-10, .maxit = 30, .refresh = r == 0 ? 30 : 3};
    cell_linsolve *ls = NULL;
    assert_int_equal(cell_linsolve_create(A.n, A.Ap, A.Ai, CELL_LS_LDLT, &ls), 0);
    for (int step = 0; step < 12; step++) {
      /* the diagonal grows by 8 % a step: the first factorization ages */
      for (int j = 0; j < A.n; j++)
        for (int p = A.Ap[j]; p < A.Ap[j + 1]; p++)
          A.Ax[p] = A0[p] * (A.Ai[p] == j ? 1 + 0.08 * step : 1);
      assert_int_equal(cell_linsolve_system(ls, A.Ax, b, x, &pol), CELL_LS_OK);
      assert_true(rel_residual(&A, x, b) <= 1e-10);
    }
    cell_ls_stats st;
    cell_linsolve_stats(ls, &st);
    numeric[r] = st.numeric;
    cell_linsolve_destroy(&ls);
  }
  assert_true(numeric[1] > numeric[0]);
  free(b), free(x), free(A0);
  csc_free(&A);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ldlt_nearly_symmetric),
      cmocka_unit_test(test_ldlt_indefinite),
      cmocka_unit_test(test_ldlt_hands_over_to_lu),
      cmocka_unit_test(test_refresh_policy),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
