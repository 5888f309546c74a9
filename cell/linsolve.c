/* linsolve.c -- UMFPACK / CHOLMOD behind one small interface (see linsolve.h).
 *
 * Why LDLT (the default for plastic scenes): the plastic tangent is unsymmetric only
 * slightly (1.8e-3 of its largest entry at N = 360: the yield function is written in the
 * Cauchy stress, and the F-bar term), and indefinite at some points in compaction
 * (perfect plasticity under compressive stress).  GMRES preconditioned by an LDL'
 * factorization of its symmetric part solves it in a few iterations, and both the
 * factorization and the triangular solves are cheaper than UMFPACK's: a perf profile of
 * the default compaction (N = 360) on UMFPACK spent 45 % of the run in UMFPACK's
 * triangular solves inside GMRES.  Simplicial LDL' rather than supernodal Cholesky: it
 * needs no positive definiteness (a shifted Cholesky needed 1-5 extra factorizations at
 * 90 of 807 iterations, and was slower overall).  Measured, compaction to RD 0.90 at
 * N = 360, both runs side by side: 42.6 s on UMFPACK, 23.4 s on LDLT. */
#include "linsolve.h"

#include <cholmod.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <umfpack.h>

#include "cw_err.h"
#include "krylov.h"

struct cell_linsolve {
  int n;
  const int *Ap, *Ai;
  cell_ls_kind kind;
  /* UMFPACK */
  void *sym, *num;
  double control[UMFPACK_CONTROL], info[UMFPACK_INFO];
  const double *Ax; /* values of the last factorization (UMFPACK's solve needs them) */
  /* CHOLMOD */
  cholmod_common cc;
  int cc_started;
  cholmod_factor *L;
  cholmod_sparse A;
  cholmod_dense *X, *Y, *E;
  int chol_failures; /* consecutive failed Cholesky factorizations */
  int use_lu;        /* the last factorization is UMFPACK's */
  int have_factor;   /* a factorization (of some earlier matrix) exists */
  cell_gmres *gm;
  cell_ls_stats st;
  /* LDLT: the symmetric part's values and, for each entry, the position of its transpose */
  double *Sx;
  int *T;
  /* For a resumed run (cell_linsolve_get_state): the values of the last factorization
   * when they are not Sx (LU, or CHOLMOD of the matrix itself), and the values UMFPACK's
   * symbolic analysis saw (its ordering depends on them, UMFPACK_STRATEGY_SYMMETRIC's
   * diagonal preference) */
  double *Fx, *Qx;
  int fx_valid;      /* Fx holds the last factorization's values (else Sx does) */
};

double cell_clock(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int cell_linsolve_create(int n, const int *Ap, const int *Ai, cell_ls_kind kind,
                         cell_linsolve **out)
{
  cell_linsolve *ls;
  CW_CALLOC(ls, 1);
  *out = ls;
  ls->n = n;
  ls->Ap = Ap;
  ls->Ai = Ai;
  ls->kind = kind;
  umfpack_di_defaults(ls->control);
  /* FE tangents have a symmetric pattern and a nearly symmetric, diagonally strong
   * value structure: AMD on A + A' and diagonal pivoting preference, instead of the
   * unsymmetric COLAMD strategy (several times less fill here) */
  ls->control[UMFPACK_STRATEGY] = UMFPACK_STRATEGY_SYMMETRIC;
  if (kind == CELL_LS_LDLT) {
    const int nz = Ap[n];
    CW_CALLOC(ls->Sx, nz);
    CW_CALLOC(ls->T, nz);
    for (int j = 0; j < n; j++)
      for (int k = Ap[j]; k < Ap[j + 1]; k++) {
        const int i = Ai[k];
        int lo = Ap[i], hi = Ap[i + 1] - 1, pos = -1;
        while (lo <= hi && pos < 0) {
          int mid = (lo + hi) / 2;
          if (Ai[mid] == j) pos = mid;
          else if (Ai[mid] < j) lo = mid + 1;
          else hi = mid - 1;
        }
        if (pos < 0) return CW_ERROR(CW_ERR_INTERNAL, "LDLT needs a symmetric pattern");
        ls->T[k] = pos;
      }
  }
  if (kind == CELL_LS_CHOLMOD || kind == CELL_LS_LDLT) {
    cholmod_start(&ls->cc);
    ls->cc_started = 1;
    ls->cc.print = 0;
    if (kind == CELL_LS_LDLT) { /* simplicial LDL': no positive definiteness needed */
      ls->cc.supernodal = CHOLMOD_SIMPLICIAL;
      ls->cc.final_ll = 0;
    }
    /* The wrapper of our arrays: upper triangle used, lower ignored (stype = 1). */
    ls->A.nrow = ls->A.ncol = n;
    ls->A.nzmax = Ap[n];
    ls->A.p = (void *)Ap;
    ls->A.i = (void *)Ai;
    ls->A.stype = 1;
    ls->A.itype = CHOLMOD_INT;
    ls->A.xtype = CHOLMOD_REAL;
    ls->A.dtype = CHOLMOD_DOUBLE;
    ls->A.sorted = 1;
    ls->A.packed = 1;
  }
  return 0;
}

static void free_factors(cell_linsolve *ls)
{
  if (ls->num) umfpack_di_free_numeric(&ls->num);
  if (ls->sym) umfpack_di_free_symbolic(&ls->sym);
  if (ls->cc_started) {
    if (ls->L) cholmod_free_factor(&ls->L, &ls->cc);
    if (ls->X) cholmod_free_dense(&ls->X, &ls->cc);
    if (ls->Y) cholmod_free_dense(&ls->Y, &ls->cc);
    if (ls->E) cholmod_free_dense(&ls->E, &ls->cc);
  }
}

void cell_linsolve_destroy(cell_linsolve **pls)
{
  cell_linsolve *ls = *pls;
  if (!ls) return;
  free_factors(ls);
  if (ls->cc_started) cholmod_finish(&ls->cc);
  cell_gmres_destroy(&ls->gm);
  free(ls->Sx);
  free(ls->T);
  free(ls->Fx);
  free(ls->Qx);
  free(ls);
  *pls = NULL;
}

/* Keep the values of a factorization (or of UMFPACK's analysis) in *dst: the state a
 * resumed run refactorizes from, so that it continues with the same factor bit for bit.
 * One copy of the matrix per factorization: a few per mille of the factorization. */
static int keep_values(cell_linsolve *ls, double **dst, const double *Ax)
{
  const size_t nz = (size_t)ls->Ap[ls->n];
  if (!*dst && !(*dst = malloc((nz ? nz : 1) * sizeof(double))))
    return CW_ERROR(CW_ERR_MEM, "out of memory (%zu matrix values)", nz);
  if (*dst != Ax) memcpy(*dst, Ax, nz * sizeof(double));
  return 0;
}

static int factor_umfpack(cell_linsolve *ls, const double *Ax)
{
  double t0 = cell_clock();
  CW_CALL(keep_values(ls, &ls->Fx, Ax));
  ls->fx_valid = 1;
  if (!ls->sym) {
    CW_CALL(keep_values(ls, &ls->Qx, Ax));
    int rc = umfpack_di_symbolic(ls->n, ls->n, ls->Ap, ls->Ai, Ax, &ls->sym, ls->control,
                                 ls->info);
    if (rc != UMFPACK_OK) return CW_ERROR(CW_ERR_LIB, "UMFPACK symbolic analysis failed (%d)", rc);
    ls->st.symbolic++;
    ls->st.t_symbolic += cell_clock() - t0;
    t0 = cell_clock();
  }
  if (ls->num) umfpack_di_free_numeric(&ls->num);
  int rc = umfpack_di_numeric(ls->Ap, ls->Ai, Ax, ls->sym, &ls->num, ls->control, ls->info);
  ls->st.numeric++;
  ls->st.t_numeric += cell_clock() - t0;
  ls->Ax = Ax;
  if (rc == UMFPACK_WARNING_singular_matrix) return CELL_LS_SINGULAR;
  if (rc != UMFPACK_OK) {
    if (rc == UMFPACK_ERROR_out_of_memory) return CW_ERROR(CW_ERR_MEM, "UMFPACK: out of memory");
    return CW_ERROR(CW_ERR_LIB, "UMFPACK numeric factorization failed (%d)", rc);
  }
  return CELL_LS_OK;
}

static int factor_cholmod(cell_linsolve *ls, const double *Ax)
{
  double t0 = cell_clock();
  if (Ax != ls->Sx) CW_CALL(keep_values(ls, &ls->Fx, Ax));
  ls->fx_valid = Ax != ls->Sx;
  ls->A.x = (void *)Ax;
  if (!ls->L) {
    ls->L = cholmod_analyze(&ls->A, &ls->cc);
    if (!ls->L) return CW_ERROR(CW_ERR_LIB, "CHOLMOD analysis failed (status %d)", ls->cc.status);
    ls->st.symbolic++;
    ls->st.t_symbolic += cell_clock() - t0;
    t0 = cell_clock();
  }
  int ok = cholmod_factorize(&ls->A, ls->L, &ls->cc);
  ls->st.numeric++;
  ls->st.t_numeric += cell_clock() - t0;
  if (ls->cc.status == CHOLMOD_NOT_POSDEF) return CELL_LS_SINGULAR;
  if (!ok || ls->cc.status < 0)
    return CW_ERROR(CW_ERR_LIB, "CHOLMOD factorization failed (status %d)", ls->cc.status);
  return CELL_LS_OK;
}

int cell_linsolve_factor(cell_linsolve *ls, const double *Ax)
{
  if (ls->kind == CELL_LS_LDLT) {
    /* the upper triangle only: CHOLMOD reads no other entry (stype = 1) */
    for (int j = 0; j < ls->n; j++)
      for (int k = ls->Ap[j]; k < ls->Ap[j + 1] && ls->Ai[k] <= j; k++)
        ls->Sx[k] = 0.5 * (Ax[k] + Ax[ls->T[k]]);
    int rc = factor_cholmod(ls, ls->Sx);
    if (rc != CELL_LS_SINGULAR) {
      ls->use_lu = 0;
      return rc;
    }
    /* a zero pivot of the symmetric part: LU of the matrix itself */
  }
  if (ls->kind == CELL_LS_CHOLMOD && ls->chol_failures < 3) {
    int rc = factor_cholmod(ls, Ax);
    if (rc != CELL_LS_SINGULAR) {
      ls->chol_failures = 0;
      ls->use_lu = 0;
      return rc;
    }
    /* Not positive definite (a badly distorted predictor, softening, a limit point):
     * LU with pivoting for this matrix; Cholesky is tried again on the next one, until
     * it has failed three times in a row. */
    ls->chol_failures++;
  }
  ls->use_lu = 1;
  return factor_umfpack(ls, Ax);
}

int cell_linsolve_solve(cell_linsolve *ls, const double *b, double *x)
{
  double t0 = cell_clock();
  ls->st.solves++;
  if (!ls->use_lu) {
    cholmod_dense B = {0};
    B.nrow = ls->n;
    B.ncol = 1;
    B.nzmax = ls->n;
    B.d = ls->n;
    B.x = (void *)b;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    if (!cholmod_solve2(CHOLMOD_A, ls->L, &B, NULL, &ls->X, NULL, &ls->Y, &ls->E, &ls->cc))
      return CW_ERROR(CW_ERR_LIB, "CHOLMOD solve failed (status %d)", ls->cc.status);
    memcpy(x, ls->X->x, ls->n * sizeof(double));
  } else {
    /* no iterative refinement: Newton corrects what the solve leaves */
    ls->control[UMFPACK_IRSTEP] = 0;
    int rc = umfpack_di_solve(UMFPACK_A, ls->Ap, ls->Ai, ls->Ax, x, b, ls->num, ls->control,
                              ls->info);
    if (rc != UMFPACK_OK && rc != UMFPACK_WARNING_singular_matrix)
      return CW_ERROR(CW_ERR_LIB, "UMFPACK solve failed (%d)", rc);
  }
  ls->st.t_solve += cell_clock() - t0;
  return 0;
}

void cell_linsolve_stats(const cell_linsolve *ls, cell_ls_stats *st)
{
  *st = ls->st;
  st->kind = ls->use_lu ? CELL_LS_UMFPACK : ls->kind;
}

static int prec_apply(void *ctx, const double *v, double *z)
{
  return cell_linsolve_solve((cell_linsolve *)ctx, v, z);
}

/* GMRES on the last factorization: 0 solved (a long solve marks the factorization
 * stale), 1 not solved, negative on error. */
static int krylov(cell_linsolve *ls, const double *Ax, const double *b, double *x,
                  const cell_ls_policy *pol)
{
  if (!ls->gm) CW_CALL(cell_gmres_create(ls->n, pol->maxit, &ls->gm));
  int its = 0;
  int rc = cell_gmres_solve(ls->gm, ls->Ap, ls->Ai, Ax, b, x, pol->rtol, pol->maxit, prec_apply,
                            ls, &its);
  if (rc < 0) return rc;
  ls->st.krylov_solves++;
  ls->st.krylov_iterations += its;
  if (rc) ls->st.krylov_failures++;
  else if (its > pol->refresh) ls->have_factor = 0;
  return rc;
}

int cell_linsolve_system(cell_linsolve *ls, const double *Ax, const double *b, double *x,
                         const cell_ls_policy *pol)
{
  if (ls->kind == CELL_LS_LDLT && pol->maxit < 1) { /* direct solves asked for: LU */
    ls->use_lu = 1;
    int rc = factor_umfpack(ls, Ax);
    ls->have_factor = rc == CELL_LS_OK;
    return rc != CELL_LS_OK ? rc : cell_linsolve_solve(ls, b, x);
  }
  if (ls->have_factor && pol->maxit > 0) {
    int rc = krylov(ls, Ax, b, x, pol);
    if (rc <= 0) return rc;
  }
  int rc = cell_linsolve_factor(ls, Ax);
  if (rc != CELL_LS_OK) {
    ls->have_factor = 0;
    return rc;
  }
  ls->have_factor = 1;
  if (ls->kind != CELL_LS_LDLT || ls->use_lu) return cell_linsolve_solve(ls, b, x);
  /* the symmetric part's factorization is a preconditioner, not a solver */
  rc = krylov(ls, Ax, b, x, pol);
  if (rc <= 0) {
    ls->have_factor = 1; /* fresh: a long solve here is the matrix, not staleness */
    return rc;
  }
  /* GMRES fails even on a fresh factorization of the symmetric part (a strongly
   * unsymmetric tangent): LU for this system, which then preconditions the next ones */
  ls->st.lu_fallbacks++;
  ls->use_lu = 1;
  rc = factor_umfpack(ls, Ax);
  if (rc != CELL_LS_OK) {
    ls->have_factor = 0;
    return rc;
  }
  return cell_linsolve_solve(ls, b, x);
}

void cell_linsolve_invalidate(cell_linsolve *ls) { ls->have_factor = 0; }

int cell_linsolve_get_state(const cell_linsolve *ls, cell_ls_state *st)
{
  memset(st, 0, sizeof *st);
  st->have_factor = ls->have_factor;
  st->use_lu = ls->use_lu;
  st->chol_failures = ls->chol_failures;
  st->nnz = ls->Ap[ls->n];
  /* a factorization exists once the values of one are kept */
  if (ls->fx_valid) st->factor_values = ls->Fx;
  else if (ls->L && ls->Sx && ls->st.numeric > 0) st->factor_values = ls->Sx;
  st->symbolic_values = ls->sym ? ls->Qx : NULL;
  return 0;
}

int cell_linsolve_set_state(cell_linsolve *ls, const cell_ls_state *st)
{
  CW_CHECK(st->nnz == ls->Ap[ls->n], CW_ERR_INPUT,
           "the saved solver state has %d matrix values, this matrix %d", st->nnz, ls->Ap[ls->n]);
  CW_CHECK(!st->have_factor || st->factor_values, CW_ERR_INPUT,
           "the saved solver state reuses a factorization it does not hold");
  free_factors(ls);
  ls->sym = ls->num = NULL;
  ls->L = NULL;
  ls->X = ls->Y = ls->E = NULL;
  ls->fx_valid = 0;
  /* UMFPACK's analysis first, of the values it saw in the interrupted run */
  if (st->symbolic_values) {
    CW_CALL(keep_values(ls, &ls->Qx, st->symbolic_values));
    int rc = umfpack_di_symbolic(ls->n, ls->n, ls->Ap, ls->Ai, ls->Qx, &ls->sym, ls->control,
                                 ls->info);
    if (rc != UMFPACK_OK) return CW_ERROR(CW_ERR_LIB, "UMFPACK symbolic analysis failed (%d)", rc);
    ls->st.symbolic++;
  }
  /* the factorization, if the next system reuses it (else it factorizes anew anyway) */
  if (st->have_factor) {
    int rc;
    if (st->use_lu) rc = factor_umfpack(ls, st->factor_values);
    else if (ls->kind == CELL_LS_LDLT) {
      memcpy(ls->Sx, st->factor_values, (size_t)st->nnz * sizeof(double));
      rc = factor_cholmod(ls, ls->Sx);
    } else rc = factor_cholmod(ls, st->factor_values);
    if (rc != CELL_LS_OK)
      return rc < 0 ? rc : CW_ERROR(CW_ERR_INPUT, "the saved factorization is singular");
    if (st->use_lu) ls->Ax = ls->Fx;
  }
  ls->use_lu = st->use_lu;
  ls->chol_failures = st->chol_failures;
  ls->have_factor = st->have_factor;
  return 0;
}
