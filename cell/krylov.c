/* krylov.c -- right-preconditioned restarted GMRES on a CSC matrix, with the last sparse
 * factorization as the preconditioner (part of the cell module, used by linsolve.c).
 *
 * Why: within a load step, and from one step to the next, the Newton tangent changes
 * little (a few elements cross the yield surface, a few nodes touch).  A factorization of
 * an earlier tangent is then an excellent preconditioner for the current one: GMRES
 * reaches the accuracy of a direct solve in a handful of iterations, each a
 * matrix-vector product and two triangular solves, which costs a small fraction of a new
 * factorization.  How accurately each system is solved is the caller's choice: position
 * control solves to a tolerance relative to Newton's residual (an Eisenstat-Walker
 * forcing term, solver_opts.c: forcing), the arc and the fracture process to
 * solver.krylov_rtol.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "krylov.h"

int cell_gmres_create(int n, int m, cell_gmres **out)
{
  cell_gmres *g;
  CW_CALLOC(g, 1);
  *out = g;
  g->n = n;
  g->m = m;
  CW_CALLOC(g->V, (size_t)(m + 1) * n);
  CW_CALLOC(g->Z, (size_t)m * n);
  CW_CALLOC(g->H, (size_t)(m + 1) * m);
  CW_CALLOC(g->cs, m);
  CW_CALLOC(g->sn, m);
  CW_CALLOC(g->s, m + 1);
  CW_CALLOC(g->w, n);
  return 0;
}

void cell_gmres_destroy(cell_gmres **pg)
{
  cell_gmres *g = *pg;
  if (!g) return;
  free(g->V);
  free(g->Z);
  free(g->H);
  free(g->cs);
  free(g->sn);
  free(g->s);
  free(g->w);
  free(g);
  *pg = NULL;
}

static void matvec(int n, const int *Ap, const int *Ai, const double *Ax, const double *x,
                   double *y)
{
  memset(y, 0, n * sizeof(double));
  for (int j = 0; j < n; j++) {
    double xj = x[j];
    if (xj == 0) continue;
    for (int k = Ap[j]; k < Ap[j + 1]; k++) y[Ai[k]] += Ax[k] * xj;
  }
}

static double nrm2(int n, const double *x)
{
  double s = 0;
  for (int i = 0; i < n; i++) s += x[i] * x[i];
  return sqrt(s);
}

int cell_gmres_solve(cell_gmres *g, const int *Ap, const int *Ai, const double *Ax,
                     const double *b, double *x, double rtol, int maxit,
                     int (*prec)(void *, const double *, double *), void *pctx, int *iters)
{
  const int n = g->n, m = g->m;
  double *V = g->V, *Z = g->Z, *H = g->H, *w = g->w;
  const double bn = nrm2(n, b);
  *iters = 0;
  memset(x, 0, n * sizeof(double));
  if (bn == 0) return 0;
  int total = 0;
  for (;;) {
    /* r = b - A x */
    matvec(n, Ap, Ai, Ax, x, w);
    for (int i = 0; i < n; i++) V[i] = b[i] - w[i];
    double beta = nrm2(n, V);
    if (beta <= rtol * bn) {
      *iters = total;
      return 0;
    }
    for (int i = 0; i < n; i++) V[i] /= beta;
    memset(g->s, 0, (m + 1) * sizeof(double));
    g->s[0] = beta;
    int j;
    for (j = 0; j < m && total < maxit; j++, total++) {
      /* z_j = M^-1 v_j, w = A z_j, modified Gram-Schmidt */
      CW_CALL(prec(pctx, V + (size_t)j * n, Z + (size_t)j * n));
      matvec(n, Ap, Ai, Ax, Z + (size_t)j * n, w);
      for (int i = 0; i <= j; i++) {
        const double *vi = V + (size_t)i * n;
        double h = 0;
        for (int k = 0; k < n; k++) h += w[k] * vi[k];
        H[i * m + j] = h;
        for (int k = 0; k < n; k++) w[k] -= h * vi[k];
      }
      double hn = nrm2(n, w);
      H[(j + 1) * m + j] = hn;
      if (hn > 0)
        for (int k = 0; k < n; k++) V[(size_t)(j + 1) * n + k] = w[k] / hn;
      /* Givens rotations keep H upper triangular; |s[j+1]| is the residual norm */
      for (int i = 0; i < j; i++) {
        double a = H[i * m + j], c = H[(i + 1) * m + j];
        H[i * m + j] = g->cs[i] * a + g->sn[i] * c;
        H[(i + 1) * m + j] = -g->sn[i] * a + g->cs[i] * c;
      }
      double a = H[j * m + j], c = H[(j + 1) * m + j], r = hypot(a, c);
      g->cs[j] = r > 0 ? a / r : 1;
      g->sn[j] = r > 0 ? c / r : 0;
      H[j * m + j] = r;
      H[(j + 1) * m + j] = 0;
      g->s[j + 1] = -g->sn[j] * g->s[j];
      g->s[j] = g->cs[j] * g->s[j];
      if (fabs(g->s[j + 1]) <= rtol * bn || hn == 0) {
        j++;
        total++;
        break;
      }
    }
    /* x += Z y, H y = s (back substitution) */
    for (int i = j - 1; i >= 0; i--) {
      double t = g->s[i];
      for (int k = i + 1; k < j; k++) t -= H[i * m + k] * g->s[k];
      g->s[i] = H[i * m + i] != 0 ? t / H[i * m + i] : 0;
    }
    for (int i = 0; i < j; i++) {
      const double *zi = Z + (size_t)i * n;
      for (int k = 0; k < n; k++) x[k] += g->s[i] * zi[k];
    }
    if (total >= maxit) {
      matvec(n, Ap, Ai, Ax, x, w);
      double rn = 0;
      for (int i = 0; i < n; i++) rn += (b[i] - w[i]) * (b[i] - w[i]);
      *iters = total;
      return sqrt(rn) <= rtol * bn ? 0 : 1;
    }
  }
}
