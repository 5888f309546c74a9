/* contact.c -- active-set bookkeeping, contact forces, pressures and contact lengths of
 * the node-to-plane contact (see bc.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bc.h"
#include "cw_err.h"

int bc_contact_create(int n, const int *node, bc_contact **out)
{
  bc_contact *c;
  CW_CALLOC(c, 1);
  *out = c;
  c->n = n;
  c->node = node;
  CW_CALLOC(c->tied[0], n);
  CW_CALLOC(c->tied[1], n);
  CW_CALLOC(c->blocked, n);
  CW_CALLOC(c->toggles, n);
  return 0;
}

void bc_contact_destroy(bc_contact **c)
{
  if (!*c) return;
  free((*c)->tied[0]);
  free((*c)->tied[1]);
  free((*c)->blocked);
  free((*c)->toggles);
  free(*c);
  *c = NULL;
}

void bc_contact_new_increment(bc_contact *c) { memset(c->toggles, 0, c->n * sizeof(int)); }

/* One change of state of candidate k.  A node that has changed max_toggles times in an
 * increment is caught between "tied with a slight tension" and "free with a slight
 * penetration" (both within the tolerances of a nearly force-free edge node): it is
 * frozen in the tied state for the rest of the increment (bc_release skips it), which
 * resolves the cycle; *cycled reports that this happened. */
static void toggle(bc_contact *c, int k, int max_toggles, int *cycled)
{
  if (++c->toggles[k] >= max_toggles) *cycled = 1;
}

int bc_activate(bc_contact *c, int pl, const bc_plane *p, const double *x, double tol,
                int max_toggles, int *cycled)
{
  if (p->control == BC_ABSENT) return 0;
  const double L = bc_plane_position(p);
  int count = 0;
  for (int k = 0; k < c->n; k++) {
    if (c->tied[pl][k] || c->blocked[k]) continue;
    double gap = L - x[2 * c->node[k] + p->comp];
    if (gap < -tol) {
      c->tied[pl][k] = 1;
      toggle(c, k, max_toggles, cycled);
      count++;
    }
  }
  return count;
}

int bc_release(bc_contact *c, int pl, const bc_plane *p, const double *lambda, double tol,
               int max_toggles, int *cycled)
{
  if (p->control == BC_ABSENT || !p->unilateral) return 0;
  int count = 0;
  for (int k = 0; k < c->n; k++) {
    if (c->tied[pl][k] && lambda[k] < -tol && c->toggles[k] < max_toggles) {
      c->tied[pl][k] = 0;
      toggle(c, k, max_toggles, cycled);
      count++;
    }
  }
  return count;
}

double bc_contact_forces(const bc_contact *c, int pl, const bc_plane *p, const double *fint,
                         double *lambda)
{
  double sum = 0;
  for (int k = 0; k < c->n; k++) {
    lambda[k] = c->tied[pl][k] ? -fint[2 * c->node[k] + p->comp] : 0;
    sum += lambda[k];
  }
  return sum;
}

void bc_pressure(const bc_contact *c, int pl, const double *x, const double *lambda,
                 cw_kind kind, double *coord, double *p)
{
  const int along = pl == BC_TOP ? 0 : 1; /* coordinate along the plane */
  for (int k = 0; k < c->n; k++) coord[k] = x[2 * c->node[k] + along];
  for (int k = 0; k < c->n; k++) {
    p[k] = 0;
    if (!c->tied[pl][k]) continue;
    /* tributary of node k: half of each arc segment to a neighbour, projected on the
     * plane; in axisymmetry int N_k 2 pi r ds = 2 pi L (2 r_k + r_j) / 6 per segment. */
    double area = 0;
    for (int j = k - 1; j <= k + 1; j += 2) {
      if (j < 0 || j >= c->n) continue;
      double L = fabs(coord[j] - coord[k]);
      if (kind == CW_AXISYMMETRIC) {
        /* r is the x coordinate on the top plane; on the side plane (x = Lx) r is the
         * constant Lx: there the tributary is 2 pi Lx L / 2 */
        double rk = x[2 * c->node[k]], rj = x[2 * c->node[j]];
        area += 2 * M_PI * L * (2 * rk + rj) / 6;
      } else {
        area += 0.5 * L;
      }
    }
    p[k] = area > 0 ? lambda[k] / area : 0;
  }
}

double bc_contact_length(const bc_contact *c, int pl, const bc_plane *p, const double *x,
                         const double *lambda, int *ntied)
{
  const int along = pl == BC_TOP ? 0 : 1;
  const int n = c->n;
  int cnt = 0;
  for (int k = 0; k < n; k++) cnt += c->tied[pl][k];
  *ntied = cnt;
  if (!cnt || p->control == BC_ABSENT) return 0;
  /* The patch starts at the symmetry axis: arc index n-1 for the top plane, 0 for the
   * side plane; step s walks away from the axis. */
  const int start = pl == BC_TOP ? n - 1 : 0, s = pl == BC_TOP ? -1 : 1;
  /* The patch runs from the axis to the last tied node that is followed by at most two
   * free nodes before the next tied one: an isolated free node inside a compressed
   * contact (a node whose force came out slightly tensile in the node-to-node scatter
   * of the contact forces, released by the unilateral contact) does not end it. */
  int last = -1, holes = 0;
  for (int k = start; k >= 0 && k < n; k += s) {
    if (c->tied[pl][k]) {
      last = k;
      holes = 0;
    } else if (last < 0 || ++holes > 2) {
      break;
    }
  }
  if (last < 0) {
    /* nothing tied at the axis: the patch is elsewhere (rare); report the extent of the
     * tied nodes farthest from the axis */
    double a = 0;
    for (int k = 0; k < n; k++)
      if (c->tied[pl][k]) a = fmax(a, fabs(x[2 * c->node[k] + along]));
    return a;
  }
  const int t = last, t1 = last - s, f = last + s, f1 = last + 2 * s;
  const double xt = x[2 * c->node[t] + along];
  if (f < 0 || f >= n) return fabs(xt);
  const double xf = x[2 * c->node[f] + along];
  /* The edge lies between the last tied node t and the first free node f:
   *   a = x_t + w (x_f - x_t),   w = r_l / (r_l + r_g),
   * r_l = lambda_t / lambda_{t-1} (how loaded the last tied node is, relative to its
   * inner neighbour) and r_g = g_f / g_{f+1} (how closed the first free gap is, relative
   * to the next one).  w = 0 when t has just touched (lambda_t = 0), w = 1 when f is
   * about to touch (g_f = 0), so a(W) is continuous as the front passes node after node:
   * the landings on a contact radius need that.  Accuracy: a fraction of the node
   * spacing (the tests quantify it against Hertz). */
  double rl = 1, rg = 1;
  if (t1 >= 0 && t1 < n && c->tied[pl][t1] && lambda[t1] > 0)
    rl = fmin(fmax(lambda[t] / lambda[t1], 0), 1);
  else
    rl = lambda[t] > 0 ? 1 : 0;
  const double L = bc_plane_position(p);
  double gf = fmax(L - x[2 * c->node[f] + p->comp], 0);
  if (f1 >= 0 && f1 < n && !c->tied[pl][f1]) {
    double gf1 = L - x[2 * c->node[f1] + p->comp];
    rg = gf1 > 0 ? fmin(gf / gf1, 1) : 1;
  }
  double w = rl + rg > 0 ? rl / (rl + rg) : 0.5;
  return fabs(xt + w * (xf - xt));
}
