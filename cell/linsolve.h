/* linsolve.h -- sparse direct solves of the Newton systems (part of the cell module).
 *
 * The matrix has one fixed compressed-column pattern for the whole life of a model
 * (contact and failure change values, never the pattern: see assemble.c), so the
 * symbolic analysis is done once and every Newton iteration only refactorizes
 * numerically (CHOLMOD: "the analysis can be re-used simply by calling this routine a
 * second time with another matrix").  Three methods:
 *   - UMFPACK (LU) for unsymmetric tangents;
 *   - CHOLMOD (supernodal Cholesky, upper triangle) for symmetric ones, handing over to
 *     UMFPACK when the matrix turns out not to be positive definite;
 *   - LDLT for nearly symmetric ones (the plastic tangent: yield on the Cauchy stress,
 *     F-bar): GMRES preconditioned by a CHOLMOD LDL' factorization of the symmetric part
 *     (A + A')/2, with UMFPACK for a system that GMRES does not solve on it.
 */
#ifndef CELL_LINSOLVE_H
#define CELL_LINSOLVE_H

typedef enum { CELL_LS_UMFPACK = 1, CELL_LS_CHOLMOD = 2, CELL_LS_LDLT = 3 } cell_ls_kind;

enum { CELL_LS_OK = 0, CELL_LS_SINGULAR = 1 };

typedef struct cell_linsolve cell_linsolve;

/* The pattern (n, Ap, Ai: sorted row indices, both triangles) is borrowed and must stay
 * valid and unchanged while the solver lives. */
int cell_linsolve_create(int n, const int *Ap, const int *Ai, cell_ls_kind kind,
                         cell_linsolve **out);
void cell_linsolve_destroy(cell_linsolve **ls);

/* Factorize the matrix with values Ax (symbolic analysis on the first call, and again
 * only after a change of method); LDLT factorizes its symmetric part, and LU when that
 * has a zero pivot.  Returns CELL_LS_OK, CELL_LS_SINGULAR (an outcome: the step is
 * cut), or a negative error. */
int cell_linsolve_factor(cell_linsolve *ls, const double *Ax);

/* Solve with the last factorization: x = A^-1 b (LDLT: the symmetric part's inverse,
 * a preconditioner; cell_linsolve_system solves A itself). */
int cell_linsolve_solve(cell_linsolve *ls, const double *b, double *x);

/* How cell_linsolve_system solves: GMRES to |b - A x| <= rtol |b| within maxit
 * iterations on the last factorization (maxit = 0: a new factorization and a direct
 * solve every time, LU for LDLT); a solve that took more than
 * refresh iterations makes the next system factorize anew. */
typedef struct {
  double rtol;
  int maxit, refresh;
} cell_ls_policy;

/* Solve A x = b for the current values Ax: GMRES preconditioned by the last
 * factorization when there is one (krylov.c explains why), a new factorization when
 * GMRES does not reach rtol within maxit iterations, when the last solve was long
 * (policy), or when there is none yet.  LDLT: GMRES also on a new factorization, and if
 * that fails too, LU for this system (its factorization then preconditions the next
 * systems until they need a new one).  Returns CELL_LS_OK, CELL_LS_SINGULAR, or a
 * negative error. */
int cell_linsolve_system(cell_linsolve *ls, const double *Ax, const double *b, double *x,
                         const cell_ls_policy *pol);

/* Forget the factorization (the next cell_linsolve_system factorizes). */
void cell_linsolve_invalidate(cell_linsolve *ls);

typedef struct {
  int symbolic, numeric, solves;     /* counts */
  int krylov_solves, krylov_iterations, krylov_failures;
  int lu_fallbacks;                  /* LDLT: systems handed to LU */
  double t_symbolic, t_numeric, t_solve; /* seconds */
  cell_ls_kind kind;                 /* the method in use now */
} cell_ls_stats;
void cell_linsolve_stats(const cell_linsolve *ls, cell_ls_stats *st);

/* What a resumed run needs of the solver to continue bit for bit (cell_stage_resume):
 * whether the next system reuses the factorization, which method made it, and the values
 * it factorized (and those UMFPACK's symbolic analysis saw: its ordering depends on
 * them), to be factorized again.  The arrays belong to the solver (get) or the caller
 * (set); NULL when there is none. */
typedef struct {
  int have_factor, use_lu, chol_failures, nnz;
  const double *factor_values;   /* [nnz] */
  const double *symbolic_values; /* [nnz] */
} cell_ls_state;
int cell_linsolve_get_state(const cell_linsolve *ls, cell_ls_state *st);
/* Rebuild that state: analysis and factorization of the saved values (counted in the
 * statistics like any other). */
int cell_linsolve_set_state(cell_linsolve *ls, const cell_ls_state *st);

/* Monotonic wall clock in seconds (used for every timing of the program). */
double cell_clock(void);

#endif
