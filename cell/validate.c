/* validate.c -- FE contact against Hertz and against Mesarovic & Johnson (see validate.h).
 *
 * Models: bc_analytic.h (Hertz; M&J non-adhesive unloading), whose formulas are those of
 * /work/shared/CONTACT-MODELS.md and of Mesarovic & Johnson, "Adhesive contact of
 * elastic-plastic spheres", J. Mech. Phys. Solids 48 (2000) 2009-2033.  The thesis (Wang
 * 2007, section 4.4.2, Figs. 4.10-4.12) compares the cohesionless FE unloading with the
 * M&J "singular" solution; with no work of adhesion (w = 0) that is the non-adhesive
 * solution used here, p(r)/p0 = (2/pi) atan sqrt((c^2 - r^2)/(a0^2 - c^2)).
 *
 * The group /validation that `cellwork compare` writes (plots/fig_validation.py draws the
 * model subgroups; it ignores attributes of /validation):
 *
 *   /validation                   attributes: the comparison
 *     program ("cellwork compare"), version, kind ("axisymmetric" | "plane_strain"),
 *     cohesion_model, N (int), R, E_star, sigma_y, a0, Fy0, P0 (the full load: Fy0 in
 *     axisymmetry, 2 Fy0 in plane strain), p0 (P0/(pi a0^2), P0/(2 a0)), p0_definition
 *     (text); the start of unloading over r <= 0.8 a0: inner_fraction (0.8), start_nodes,
 *     inner_nodes (int), inner_p_max_over_p0, inner_p_min_over_p0, inner_max_over_min
 *     (absent if min <= 0), inner_rms_dev (RMS of p/p0 - 1), inner_mean_over_p0; over the
 *     whole contact: start_p_max_over_p0, start_r_p_max_over_a0, edge_p_over_p0,
 *     edge_r_over_a0 (the outermost contact node); stage_status ("converged" | "stopped"),
 *     missing_targets ([j], only when an unloading.at value has no landed row), level_kinds
 *     (text);
 *     one value per compared row ([k'] each, in history order): level_kind (int: 0 start,
 *     1 landed on unloading.at, 2 end of unloading), target, row, increment (int),
 *     P_over_P0, c_over_a0, c_mj_over_a0, dc_over_a0, P_mj_over_P0 (M&J at the FE c),
 *     dP_over_P0, rms_mj, rms_mj_at_load, rms_hertz, nodes (int), p_min_over_p0,
 *     r_p_min_over_a0, p_max_over_p0, r_p_max_over_a0, failed (int)
 *   /validation/mj_nonadhesive    attribute label; the M&J non-adhesive solution
 *     profiles/P_over_P0 [k]      FE P/P0 of the start and landed rows (not the end row)
 *     profiles/r_over_a0 [n]      0 ... 1
 *     profiles/p_over_p0 [k][n]   at M&J's c(P/P0) for that load, 0 outside the contact
 *     load/c_over_a0, load/P_over_P0 [m]   P/P0 against c/a0
 *   /validation/hertz             attribute label; Hertz profiles with the FE load and the
 *     profiles/...                FE contact size (no load curve: the plastic FE load has
 *                                 no Hertzian P(c))
 */
#include "validate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "bc_analytic.h"
#include "cell.h"
#include "cw_err.h"
#include "h5io.h"
#include "output.h"
#include "output_impl.h"

int cell_hertz_compare(const cell_scene *sc, const cell_stage_record *r, int row,
                       cell_hertz_cmp *out)
{
  CW_CHECK(row >= 0 && row < r->nrow, CW_ERR_INPUT, "row %d outside the history (%d rows)",
           row, r->nrow);
  const int axi = sc->kind == CW_AXISYMMETRIC;
  const double *h = r->rows + (size_t)row * CELL_H_NCOL;
  bc_hertz_params hp = {.dim = axi ? 3 : 2, .R = sc->radius, .Estar = bc_estar(sc->E, sc->nu)};
  bc_hertz_state hs;
  /* plane strain: Hertz's load per unit length counts the full width 2a, the quarter
   * cell carries the half 0 <= x <= a */
  out->P = axi ? h[CELL_H_FY] : 2 * h[CELL_H_FY];
  CW_CALL(bc_hertz_from_load(&hp, out->P, &hs));
  out->a_fe = h[CELL_H_A_TOP];
  out->a_hertz = hs.a;
  out->err_a = (out->a_fe - hs.a) / hs.a;
  out->pmax = hs.pmax;
  const double *x = r->top_x + (size_t)row * r->n_arc, *p = r->top_p + (size_t)row * r->n_arc;
  double s = 0;
  int n = 0;
  for (int k = 0; k < r->n_arc; k++) {
    if (p[k] == 0) continue;
    double d = p[k] - bc_hertz_pressure(&hs, x[k]);
    s += d * d;
    n++;
  }
  out->nodes = n;
  out->rms_p = n ? sqrt(s / n) / hs.pmax : 0;
  return 0;
}

/* ---- the unloading comparison ------------------------------------------------------- */

enum { NPROF = 401, NLOAD = 201 }; /* points of the analytic profiles and load curve */

static double clamp01(double x) { return x < 0 ? 0 : x > 1 ? 1 : x; }

static int not_validation(cell_validation *v, const char *why)
{
  snprintf(v->why, sizeof(v->why), "%s", why);
  return CELL_VAL_NOT_VALIDATION;
}

/* Hertz with the FE load P (full width in 2D) spread over the FE contact c. */
static bc_hertz_state hertz_at(int dim, double P, double c)
{
  bc_hertz_state hs = {.a = c, .P = P, .pmax = 0};
  if (c > 0) hs.pmax = dim == 3 ? 3 * P / (2 * M_PI * c * c) : 2 * P / (M_PI * c);
  return hs;
}

/* M&J non-adhesive contact radius c/a0 at the load ratio Pt (clamped to [0, 1]). */
static int mj_c_at(bc_mj *mj, double a0, double Pt, double *c_hat)
{
  bc_mj_state st;
  Pt = clamp01(Pt);
  int rc = bc_mj_at_load(mj, Pt, &st);
  CW_CALL(rc);
  if (rc > 0) /* outside [0, 1]: cannot happen after the clamp */
    return CW_ERROR(CW_ERR_INTERNAL, "bc_mj_at_load(%.17g) returned %d", Pt, rc);
  *c_hat = clamp01(st.c / a0);
  return 0;
}

static int level_compute(bc_mj *mj, const cell_validation *v, const cell_stage_record *r,
                         int row, cell_val_kind kind, double target, cell_val_level *L)
{
  const double *h = r->rows + (size_t)row * CELL_H_NCOL;
  memset(L, 0, sizeof(*L));
  L->kind = kind;
  L->target = target;
  L->row = row;
  L->increment = (int)h[CELL_H_INCREMENT];
  L->P_over_P0 = h[CELL_H_FY] / v->Fy0;
  L->c_over_a0 = h[CELL_H_A_TOP] / v->a0;
  L->failed = (int)h[CELL_H_FAILED];
  CW_CALL(mj_c_at(mj, v->a0, L->P_over_P0, &L->c_mj_over_a0));
  if (kind == CELL_VAL_START) L->c_mj_over_a0 = 1; /* by definition: c = a0 at P0 */
  L->dc = L->c_over_a0 - L->c_mj_over_a0;
  const double P = v->dim == 3 ? h[CELL_H_FY] : 2 * h[CELL_H_FY];
  const bc_hertz_state hs = hertz_at(v->dim, P, h[CELL_H_A_TOP]);
  const double c_fe = clamp01(L->c_over_a0); /* M&J holds for c <= a0 */
  L->P_mj_over_P0 = bc_mj_nonadh_load_hat(v->dim, c_fe);
  L->dP = L->P_over_P0 - L->P_mj_over_P0;
  const double *x = r->top_x + (size_t)row * r->n_arc, *p = r->top_p + (size_t)row * r->n_arc;
  double s1 = 0, s2 = 0, s3 = 0;
  int n = 0;
  for (int k = 0; k < r->n_arc; k++) {
    if (p[k] == 0) continue;
    const double xa = fabs(x[k]), ph = p[k] / v->p0, rh = xa / v->a0;
    double d1 = ph - bc_mj_nonadh_pressure_hat(c_fe, rh);
    double d2 = ph - bc_mj_nonadh_pressure_hat(L->c_mj_over_a0, rh);
    double d3 = ph - bc_hertz_pressure(&hs, xa) / v->p0;
    s1 += d1 * d1;
    s2 += d2 * d2;
    s3 += d3 * d3;
    if (n == 0 || ph < L->p_min) {
      L->p_min = ph;
      L->r_p_min = rh;
    }
    if (n == 0 || ph > L->p_max) {
      L->p_max = ph;
      L->r_p_max = rh;
    }
    n++;
  }
  L->nodes = n;
  if (n) {
    L->rms_mj = sqrt(s1 / n);
    L->rms_mj_load = sqrt(s2 / n);
    L->rms_hertz = sqrt(s3 / n);
  }
  return 0;
}

/* The FE pressure at the start of unloading: how far from uniform. */
static void start_stats(const cell_stage_record *r, cell_validation *v)
{
  const double *x = r->top_x, *p = r->top_p;
  double s = 0, sm = 0, xmax = -1;
  int n = 0, ni = 0;
  for (int k = 0; k < r->n_arc; k++) {
    if (p[k] == 0) continue;
    const double ph = p[k] / v->p0, rh = fabs(x[k]) / v->a0;
    if (n == 0 || ph > v->start_max) {
      v->start_max = ph;
      v->r_start_max = rh;
    }
    if (rh > xmax) {
      xmax = rh;
      v->edge_p = ph;
      v->r_edge = rh;
    }
    n++;
    if (rh > CELL_VAL_INNER) continue;
    if (ni == 0 || ph > v->inner_max) v->inner_max = ph;
    if (ni == 0 || ph < v->inner_min) v->inner_min = ph;
    s += (ph - 1) * (ph - 1);
    sm += ph;
    ni++;
  }
  v->start_nodes = n;
  v->inner_nodes = ni;
  v->inner_rms = ni ? sqrt(s / ni) : 0;
  v->inner_mean = ni ? sm / ni : 0;
}

int cell_validation_compute(const cell_scene *sc, const cell_stage_record *unl,
                            cell_validation *v)
{
  CW_CHECK(sc && unl && v, CW_ERR_INTERNAL, "cell_validation_compute: NULL argument");
  memset(v, 0, sizeof(*v));
  if (!(sc->contact_radius > 0))
    return not_validation(v, "compaction.contact_radius is not set (the compaction target "
                             "is a relative density)");
  if (sc->side_wall)
    return not_validation(v, "compaction.side is wall (the validation cell has no side plane)");
  if (unl->id != CELL_STAGE_UNLOADING)
    return not_validation(v, "the record is not an unloading stage");
  if (unl->nrow < 1) return not_validation(v, "the unloading stage has no rows");
  if (unl->n_arc < 1 || !unl->top_x || !unl->top_p)
    return not_validation(v, "the unloading stage has no contact pressure profiles");
  const double *h0 = unl->rows;
  v->dim = sc->kind == CW_AXISYMMETRIC ? 3 : 2;
  v->cohesion = sc->cohesion;
  v->N = sc->hoop_elements;
  v->R = sc->radius;
  v->E = sc->E;
  v->nu = sc->nu;
  v->Estar = bc_estar(sc->E, sc->nu);
  v->sigma_y = sc->sigma_y;
  v->Fy0 = h0[CELL_H_FY];
  v->a0 = h0[CELL_H_A_TOP];
  if (!(v->Fy0 > 0) || !(v->a0 > 0))
    return not_validation(v, "no top load or no top contact at the start of unloading");
  /* CONTACT-MODELS.md: P0 = pi a0^2 p0 (3D), P0 = 2 a0 p0 (2D, over the full width 2 a0);
   * the quarter cell of the plane-strain cylinder carries half of it */
  v->P0 = v->dim == 3 ? v->Fy0 : 2 * v->Fy0;
  v->p0 = v->dim == 3 ? v->P0 / (M_PI * v->a0 * v->a0) : v->P0 / (2 * v->a0);
  v->stage_status = unl->status;
  snprintf(v->stage_reason, sizeof(v->stage_reason), "%s", unl->reason);

  bc_mj_params mp = {.model = BC_MJ_NONADHESIVE, .dim = v->dim, .p0 = v->p0, .a0 = v->a0,
                     .Estar = v->Estar};
  bc_mj *mj = NULL;
  CW_CALL(bc_mj_create(&mp, &mj));
  int rc = 0;
  /* the two normalizations must agree (the plane-strain factor 2 above) */
  if (!(fabs(bc_mj_P0(mj) - v->P0) <= 1e-12 * v->P0)) {
    rc = CW_ERROR(CW_ERR_INTERNAL, "P0 = %.17g, but bc_mj_P0 = %.17g", v->P0, bc_mj_P0(mj));
    goto done;
  }
  start_stats(unl, v);

  /* the rows: the start, every landed unloading.at fraction, the end */
  int rows[CELL_VAL_MAX_LEVELS];
  cell_val_kind kinds[CELL_VAL_MAX_LEVELS];
  double targets[CELL_VAL_MAX_LEVELS];
  int nl = 0;
  rows[nl] = 0;
  kinds[nl] = CELL_VAL_START;
  targets[nl++] = 1;
  for (int i = 0; i < sc->n_unload_at; i++) {
    const double t = sc->unload_at[i];
    int best = -1;
    double dbest = INFINITY;
    for (int j = 1; j < unl->nrow; j++) {
      double d = fabs(unl->rows[(size_t)j * CELL_H_NCOL + CELL_H_FY] / v->Fy0 - t);
      if (d < dbest) {
        dbest = d;
        best = j;
      }
    }
    if (best < 0 || dbest > CELL_VAL_LAND_TOL) {
      v->missing[v->nmissing++] = t;
      continue;
    }
    rows[nl] = best;
    kinds[nl] = CELL_VAL_LANDED;
    targets[nl++] = t;
  }
  if (unl->nrow > 1 && rows[nl - 1] != unl->nrow - 1) {
    rows[nl] = unl->nrow - 1;
    kinds[nl] = CELL_VAL_END;
    targets[nl++] = 0;
  }
  for (int i = 0; i < nl; i++) {
    rc = level_compute(mj, v, unl, rows[i], kinds[i], targets[i], &v->lev[i]);
    if (rc < 0) goto done;
  }
  v->nlevel = nl;
done:
  bc_mj_destroy(&mj);
  return rc;
}

/* The analytic curves of /validation (see the top comment).  r[n], p_mj and p_hz
 * [CELL_VAL_MAX_LEVELS][n], P_lev[CELL_VAL_MAX_LEVELS], load_c and load_P [m]. */
static int validation_curves(const cell_validation *v, int n, double *r, double *p_mj,
                             double *p_hz, double *P_lev, int *k, int m, double *load_c,
                             double *load_P)
{
  for (int i = 0; i < n; i++) r[i] = (double)i / (n - 1);
  *k = 0;
  for (int l = 0; l < v->nlevel; l++) {
    const cell_val_level *L = &v->lev[l];
    if (L->kind == CELL_VAL_END) continue;
    const double P = L->P_over_P0 * v->P0; /* the full load (2D: over 2c) */
    const bc_hertz_state hs = hertz_at(v->dim, P, L->c_over_a0 * v->a0);
    double *pm = p_mj + (size_t)*k * n, *ph = p_hz + (size_t)*k * n;
    for (int i = 0; i < n; i++) {
      pm[i] = bc_mj_nonadh_pressure_hat(L->c_mj_over_a0, r[i]);
      ph[i] = bc_hertz_pressure(&hs, r[i] * v->a0) / v->p0;
    }
    P_lev[(*k)++] = L->P_over_P0;
  }
  for (int i = 0; i < m; i++) {
    load_c[i] = (double)i / (m - 1);
    load_P[i] = bc_mj_nonadh_load_hat(v->dim, load_c[i]);
  }
  return 0;
}

/* ---- HDF5 ------------------------------------------------------------------------------ */

static const char *cohesion_name(cell_cohesion c)
{
  return c == CELL_FULL ? "full" : c == CELL_PARTIAL ? "partial" : "cohesionless";
}

/* One model subgroup: label, profiles (k levels of n points), optionally the load curve. */
static int write_model(const char *path, hid_t vg, const char *name, const char *label,
                       const char *profiles_at, int k, const double *P_lev, int n,
                       const double *r, const double *p, int m, const double *load_c,
                       const double *load_P)
{
  int rc = 0;
  hid_t g = -1, pg = -1, lg = -1;
  TRY(cell_h5_group(path, vg, name, 1, &g));
  TRY(cell_h5_attr_str(path, g, "label", label));
  TRY(cell_h5_attr_str(path, g, "profiles_at", profiles_at));
  TRY(cell_h5_group(path, g, "profiles", 1, &pg));
  hsize_t dk = (hsize_t)k, dn = (hsize_t)n, d2[2] = {dk, dn};
  TRY(cell_h5_doubles(path, pg, "P_over_P0", 1, &dk, P_lev));
  TRY(cell_h5_doubles(path, pg, "r_over_a0", 1, &dn, r));
  TRY(cell_h5_doubles(path, pg, "p_over_p0", 2, d2, p));
  if (m > 0) {
    hsize_t dm = (hsize_t)m;
    TRY(cell_h5_group(path, g, "load", 1, &lg));
    TRY(cell_h5_doubles(path, lg, "c_over_a0", 1, &dm, load_c));
    TRY(cell_h5_doubles(path, lg, "P_over_P0", 1, &dm, load_P));
  }
done:
  cell_h5_close(lg);
  cell_h5_close(pg);
  cell_h5_close(g);
  return rc;
}

static int write_group(const char *path, hid_t vg, const cell_validation *v)
{
  int rc = 0;
  const int nl = v->nlevel;
  double *buf = calloc((size_t)(2 * CELL_VAL_MAX_LEVELS * NPROF + NPROF + 2 * NLOAD +
                                CELL_VAL_MAX_LEVELS * 16), sizeof(double));
  int *ibuf = calloc((size_t)CELL_VAL_MAX_LEVELS * 5, sizeof(int));
  if (!buf || !ibuf) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (/validation)"));
  TRY(cell_h5_attr_str(path, vg, "program", "cellwork compare"));
  TRY(cell_h5_attr_str(path, vg, "version", CELLWORK_VERSION));
  TRY(cell_h5_attr_str(path, vg, "kind", v->dim == 3 ? "axisymmetric" : "plane_strain"));
  TRY(cell_h5_attr_str(path, vg, "cohesion_model", cohesion_name(v->cohesion)));
  TRY(cell_h5_attr_int(path, vg, "N", v->N));
  TRY(cell_h5_attr_double(path, vg, "R", v->R));
  TRY(cell_h5_attr_double(path, vg, "E_star", v->Estar));
  TRY(cell_h5_attr_double(path, vg, "sigma_y", v->sigma_y));
  TRY(cell_h5_attr_double(path, vg, "a0", v->a0));
  TRY(cell_h5_attr_double(path, vg, "Fy0", v->Fy0));
  TRY(cell_h5_attr_double(path, vg, "P0", v->P0));
  TRY(cell_h5_attr_double(path, vg, "p0", v->p0));
  TRY(cell_h5_attr_str(path, vg, "p0_definition",
              v->dim == 3 ? "p0 = P0/(pi a0^2), P0 = Fy0 (the whole force)"
                          : "p0 = P0/(2 a0), P0 = 2 Fy0 (full width 2 a0; the quarter cell "
                            "carries half)"));
  TRY(cell_h5_attr_double(path, vg, "inner_fraction", CELL_VAL_INNER));
  TRY(cell_h5_attr_int(path, vg, "start_nodes", v->start_nodes));
  TRY(cell_h5_attr_int(path, vg, "inner_nodes", v->inner_nodes));
  TRY(cell_h5_attr_double(path, vg, "inner_p_max_over_p0", v->inner_max));
  TRY(cell_h5_attr_double(path, vg, "inner_p_min_over_p0", v->inner_min));
  if (v->inner_min > 0) /* absent when undefined (as every undefined value of the file) */
    TRY(cell_h5_attr_double(path, vg, "inner_max_over_min", v->inner_max / v->inner_min));
  TRY(cell_h5_attr_double(path, vg, "inner_rms_dev", v->inner_rms));
  TRY(cell_h5_attr_double(path, vg, "inner_mean_over_p0", v->inner_mean));
  TRY(cell_h5_attr_double(path, vg, "start_p_max_over_p0", v->start_max));
  TRY(cell_h5_attr_double(path, vg, "start_r_p_max_over_a0", v->r_start_max));
  TRY(cell_h5_attr_double(path, vg, "edge_p_over_p0", v->edge_p));
  TRY(cell_h5_attr_double(path, vg, "edge_r_over_a0", v->r_edge));
  TRY(cell_h5_attr_str(path, vg, "stage_status", v->stage_status ? "stopped" : "converged"));
  if (v->nmissing) TRY(cell_h5_attr_doubles(path, vg, "missing_targets", (hsize_t)v->nmissing, v->missing));
  TRY(cell_h5_attr_str(path, vg, "level_kinds", "0 start of unloading, 1 landed on unloading.at, "
                                       "2 end of unloading"));
  /* per-level arrays */
  const hsize_t k = (hsize_t)nl;
  int *ik = ibuf, *ir = ibuf + nl, *ii = ibuf + 2 * nl, *in = ibuf + 3 * nl, *ifl = ibuf + 4 * nl;
  for (int l = 0; l < nl; l++) {
    ik[l] = (int)v->lev[l].kind;
    ir[l] = v->lev[l].row;
    ii[l] = v->lev[l].increment;
    in[l] = v->lev[l].nodes;
    ifl[l] = v->lev[l].failed;
  }
  TRY(cell_h5_attr_ints(path, vg, "level_kind", k, ik));
  static const char *const DN[] = {"target", "P_over_P0", "c_over_a0", "c_mj_over_a0",
                                   "dc_over_a0", "P_mj_over_P0", "dP_over_P0", "rms_mj", "rms_mj_at_load", "rms_hertz",
                                   "p_min_over_p0", "r_p_min_over_a0", "p_max_over_p0",
                                   "r_p_max_over_a0"};
  for (int c = 0; c < (int)(sizeof(DN) / sizeof(DN[0])); c++) {
    double *col = buf;
    for (int l = 0; l < nl; l++) {
      const cell_val_level *L = &v->lev[l];
      const double val[] = {L->target, L->P_over_P0, L->c_over_a0, L->c_mj_over_a0, L->dc,
                            L->P_mj_over_P0, L->dP,
                            L->rms_mj, L->rms_mj_load, L->rms_hertz, L->p_min, L->r_p_min,
                            L->p_max, L->r_p_max};
      col[l] = val[c];
    }
    TRY(cell_h5_attr_doubles(path, vg, DN[c], k, col));
    if (c == 0) {
      TRY(cell_h5_attr_ints(path, vg, "row", k, ir));
      TRY(cell_h5_attr_ints(path, vg, "increment", k, ii));
    }
  }
  TRY(cell_h5_attr_ints(path, vg, "nodes", k, in));
  TRY(cell_h5_attr_ints(path, vg, "failed", k, ifl));

  /* the curves */
  double *r = buf, *p_mj = r + NPROF, *p_hz = p_mj + (size_t)CELL_VAL_MAX_LEVELS * NPROF,
         *P_lev = p_hz + (size_t)CELL_VAL_MAX_LEVELS * NPROF, *lc = P_lev + CELL_VAL_MAX_LEVELS,
         *lP = lc + NLOAD;
  int kp = 0;
  TRY(validation_curves(v, NPROF, r, p_mj, p_hz, P_lev, &kp, NLOAD, lc, lP));
  TRY(write_model(path, vg, "mj_nonadhesive", "M&J non-adhesive (singular, w = 0)",
                  "M&J contact radius c(P/P0) at the FE load of each row", kp, P_lev, NPROF,
                  r, p_mj, NLOAD, lc, lP));
  TRY(write_model(path, vg, "hertz", "Hertz (FE load and contact size)",
                  "the FE load P and the FE contact radius c of each row", kp, P_lev, NPROF, r,
                  p_hz, 0, NULL, NULL));
done:
  free(buf);
  free(ibuf);
  return rc;
}

static int validation_write(const char *path, const cell_validation *v)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  cell_out_txn t = {.f = -1};
  CW_CALL(cell_out_txn_begin(path, 0, &t));
  f = t.f;
  if (H5Lexists(f, "validation.partial", H5P_DEFAULT) > 0 &&
      H5Ldelete(f, "validation.partial", H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, -1, "validation.partial", "remove the group"));
  TRY(cell_h5_group(path, f, "validation.partial", 1, &g));
  TRY(write_group(path, g, v));
  cell_h5_close(g);
  g = -1;
  TRY(cell_h5_replace(path, f, "validation.partial", "validation"));
done:
  cell_h5_close(g);
  return rc == 0 ? cell_out_txn_commit(&t) : (cell_out_txn_abort(&t), rc);
}

int cell_validation_write(const char *path, const cell_validation *v)
{
  CW_CHECK(path && v, CW_ERR_INTERNAL, "cell_validation_write: NULL argument");
  H5E_auto2_t fn = NULL;
  void *data = NULL;
  H5Eget_auto2(H5E_DEFAULT, &fn, &data);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  int rc = validation_write(path, v);
  H5Eset_auto2(H5E_DEFAULT, fn, data);
  return rc;
}

/* ---- the scene of a file ---------------------------------------------------------------- */

typedef struct {
  const char *path;
  char **sets;
  int n, cap, rc;
} scene_sets;

static herr_t collect_attr(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
  (void)info;
  scene_sets *s = data;
  char *str = NULL;
  if (s->n == s->cap) {
    int cap = s->cap ? 2 * s->cap : 64;
    char **v = realloc(s->sets, (size_t)cap * sizeof(*v));
    if (!v) goto mem;
    s->sets = v;
    s->cap = cap;
  }
  /* the checked reader: one string of sane length, whatever the file holds */
  if ((s->rc = cell_h5_read_str(s->path, loc, name, &str)) < 0) return -1;
  size_t len = strlen(name) + strlen(str) + 2;
  char *e = malloc(len);
  if (!e) goto mem;
  snprintf(e, len, "%s=%s", name, str);
  s->sets[s->n++] = e;
  free(str);
  return 0;
mem:
  free(str);
  s->rc = CW_ERROR(CW_ERR_MEM, "out of memory (scene of %s)", s->path);
  return -1;
}

static int read_scene(const char *path, cell_scene *sc)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  scene_sets s = {.path = path};
  /* the one opener of output files: missing, not HDF5, damaged, not cellwork's */
  TRY(cell_out_open(path, 0, &f));
  TRY(cell_h5_open(path, f, "scene", 1, &g));
  hsize_t idx = 0;
  if (H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_attr, &s) < 0)
    FAIL(s.rc < 0 ? s.rc : H5BAD(path, f, "scene", "list the attributes of"));
  /* every key of the file's scene as an override of the defaults (the scene was valid
   * when the run wrote it; cell_scene_check validates it again) */
  if (cell_scene_load(sc, NULL, s.n, s.sets) != 0)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: the /scene of the file does not load as a scene", path));
  snprintf(sc->path, sizeof(sc->path), "%s", path);
done:
  for (int i = 0; i < s.n; i++) free(s.sets[i]);
  free(s.sets);
  cell_h5_close(g);
  cell_h5_close(f);
  return rc;
}

int cell_validation_read_scene(const char *path, cell_scene *sc)
{
  CW_CHECK(path && sc, CW_ERR_INTERNAL, "cell_validation_read_scene: NULL argument");
  H5E_auto2_t fn = NULL;
  void *data = NULL;
  H5Eget_auto2(H5E_DEFAULT, &fn, &data);
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  int rc = read_scene(path, sc);
  H5Eset_auto2(H5E_DEFAULT, fn, data);
  return rc;
}

/* ---- printing ---------------------------------------------------------------------------- */

/* The shortest %g form of v that reads back as exactly v. */
static void jnum(FILE *o, double v)
{
  char b[32];
  if (!isfinite(v)) {
    fputs("null", o);
    return;
  }
  for (int p = 1; p <= 17; p++) {
    snprintf(b, sizeof(b), "%.*g", p, v);
    if (strtod(b, NULL) == v) break;
  }
  fputs(b, o);
}

static void jstr(FILE *o, const char *s)
{
  fputc('"', o);
  for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
    if (*p == '"' || *p == '\\') fprintf(o, "\\%c", *p);
    else if (*p < 0x20) fprintf(o, "\\u%04x", *p);
    else fputc(*p, o);
  }
  fputc('"', o);
}

static const char *kind_name(cell_val_kind k)
{
  return k == CELL_VAL_START ? "start" : k == CELL_VAL_LANDED ? "landed" : "end";
}

static void print_json(const cell_validation *v, const char *path, FILE *o)
{
  fputs("{\"file\": ", o);
  jstr(o, path ? path : "");
  fputs(", \"kind\": ", o);
  jstr(o, v->dim == 3 ? "axisymmetric" : "plane_strain");
  fputs(", \"cohesion_model\": ", o);
  jstr(o, cohesion_name(v->cohesion));
  fprintf(o, ", \"N\": %d", v->N);
#define JF(name, val)                                                              \
  do {                                                                             \
    fputs(", \"" name "\": ", o);                                                  \
    jnum(o, (val));                                                                \
  } while (0)
  JF("R", v->R);
  JF("E_star", v->Estar);
  JF("sigma_y", v->sigma_y);
  JF("a0", v->a0);
  JF("Fy0", v->Fy0);
  JF("P0", v->P0);
  JF("p0", v->p0);
  fputs(", \"p0_definition\": ", o);
  jstr(o, v->dim == 3 ? "P0/(pi a0^2), P0 = Fy0" : "P0/(2 a0), P0 = 2 Fy0");
  fputs(", \"stage_status\": ", o);
  jstr(o, v->stage_status ? "stopped" : "converged");
  fputs(",\n \"start\": {", o);
  fprintf(o, "\"nodes\": %d, \"inner_nodes\": %d", v->start_nodes, v->inner_nodes);
  JF("inner_fraction", CELL_VAL_INNER);
  JF("inner_p_max_over_p0", v->inner_max);
  JF("inner_p_min_over_p0", v->inner_min);
  if (v->inner_min > 0) JF("inner_max_over_min", v->inner_max / v->inner_min);
  else fputs(", \"inner_max_over_min\": null", o);
  JF("inner_rms_dev", v->inner_rms);
  JF("inner_mean_over_p0", v->inner_mean);
  JF("p_max_over_p0", v->start_max);
  JF("r_p_max_over_a0", v->r_start_max);
  JF("edge_p_over_p0", v->edge_p);
  JF("edge_r_over_a0", v->r_edge);
  fputs("},\n \"missing_targets\": [", o);
  for (int i = 0; i < v->nmissing; i++) {
    if (i) fputs(", ", o);
    jnum(o, v->missing[i]);
  }
  fputs("],\n \"levels\": [", o);
  for (int l = 0; l < v->nlevel; l++) {
    const cell_val_level *L = &v->lev[l];
    fputs(l ? ",\n  {" : "\n  {", o);
    fputs("\"kind\": ", o);
    jstr(o, kind_name(L->kind));
    fprintf(o, ", \"row\": %d, \"increment\": %d", L->row, L->increment);
    JF("target", L->target);
    JF("P_over_P0", L->P_over_P0);
    JF("c_over_a0", L->c_over_a0);
    JF("c_mj_over_a0", L->c_mj_over_a0);
    JF("dc_over_a0", L->dc);
    JF("P_mj_over_P0", L->P_mj_over_P0);
    JF("dP_over_P0", L->dP);
    JF("rms_mj", L->rms_mj);
    JF("rms_mj_at_load", L->rms_mj_load);
    JF("rms_hertz", L->rms_hertz);
    fprintf(o, ", \"nodes\": %d", L->nodes);
    JF("p_min_over_p0", L->p_min);
    JF("r_p_min_over_a0", L->r_p_min);
    JF("p_max_over_p0", L->p_max);
    JF("r_p_max_over_a0", L->r_p_max);
    fprintf(o, ", \"failed\": %d}", L->failed);
  }
#undef JF
  fputs("]}\n", o);
}

static void print_text(const cell_validation *v, const char *path, FILE *o)
{
  const int coh = v->cohesion != CELL_COHESIONLESS;
  fprintf(o, "contact validation: %s\n", path ? path : "");
  fprintf(o, "  %s, cohesion %s, N = %d, R = %g, E* = %.6g%s\n",
          v->dim == 3 ? "axisymmetric sphere" : "plane-strain cylinder",
          cohesion_name(v->cohesion), v->N, v->R, v->Estar,
          v->stage_status ? "  (the unloading stage STOPPED)" : "");
  if (v->dim == 3)
    fprintf(o, "  start of unloading: a0 = %.6g R, P0 = Fy = %.6g, p0 = P0/(pi a0^2) = %.6g%s\n",
            v->a0 / v->R, v->P0, v->p0, v->sigma_y > 0 ? " sigma_y" : "");
  else
    fprintf(o, "  start of unloading: a0 = %.6g R, P0 = 2 Fy = %.6g (full width 2 a0), "
               "p0 = P0/(2 a0) = %.6g%s\n",
            v->a0 / v->R, v->P0, v->p0, v->sigma_y > 0 ? " sigma_y" : "");
  fprintf(o, "  FE pressure at the start, inner %.0f %% (r <= %.1f a0, %d of %d contact nodes):\n"
             "    max/p0 %.4f, min/p0 %.4f, max/min %.4f, mean/p0 %.4f, RMS(p/p0 - 1) %.4f\n",
          100 * CELL_VAL_INNER, CELL_VAL_INNER, v->inner_nodes, v->start_nodes, v->inner_max,
          v->inner_min, v->inner_min > 0 ? v->inner_max / v->inner_min : 0, v->inner_mean,
          v->inner_rms);
  fprintf(o, "    whole contact: max/p0 %.4f at r/a0 = %.3f; outermost node p/p0 %.4f at r/a0 = %.3f\n",
          v->start_max, v->r_start_max, v->edge_p, v->r_edge);
  fprintf(o, "  M&J = non-adhesive (singular, w = 0).  dc: FE c minus M&J c(P/P0); dP: FE P/P0 minus\n"
             "  M&J P(c FE)/P0.  RMS of p/p0 over the FE contact nodes against M&J at the FE c, M&J at\n"
             "  its own c(P/P0), and Hertz with the FE load and c:\n");
  fprintf(o, "    %-6s %7s  %7s %8s %8s %8s  %8s %8s %8s %5s", "row", "P/P0", "c/a0 FE",
          "c/a0 M&J", "dc/a0", "dP/P0", "RMS M&J", "M&J(P)", "Hertz", "nodes");
  if (coh) fprintf(o, "  %8s %6s %6s", "min p/p0", "at r/a0", "failed");
  fputc('\n', o);
  for (int l = 0; l < v->nlevel; l++) {
    const cell_val_level *L = &v->lev[l];
    fprintf(o, "    %-6s %7.4f  %7.4f %8.4f %+8.4f %+8.4f  %8.4f %8.4f %8.4f %5d",
            L->kind == CELL_VAL_START ? "start" : L->kind == CELL_VAL_END ? "end" : "landed",
            L->P_over_P0, L->c_over_a0, L->c_mj_over_a0, L->dc, L->dP, L->rms_mj, L->rms_mj_load,
            L->rms_hertz, L->nodes);
    if (coh) fprintf(o, "  %8.4f %6.3f %6d", L->p_min, L->r_p_min, L->failed);
    fputc('\n', o);
  }
  if (v->nmissing) {
    fprintf(o, "  no landed row for unloading.at =");
    for (int i = 0; i < v->nmissing; i++) fprintf(o, " %g", v->missing[i]);
    fputc('\n', o);
  }
}

int cell_validation_print(const cell_validation *v, const char *path, int json, FILE *out)
{
  CW_CHECK(v && out, CW_ERR_INTERNAL, "cell_validation_print: NULL argument");
  if (json) print_json(v, path, out);
  else print_text(v, path, out);
  if (fflush(out) != 0 || ferror(out)) return CW_ERROR(CW_ERR_IO, "could not write the comparison");
  return 0;
}

/* ---- the command --------------------------------------------------------------------------- */

static int exit_of(int rc) { return rc == 0 ? CELL_EXIT_OK : rc == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR; }

int cell_cmd_compare(int argc, char **argv, FILE *out)
{
  const char *path = NULL;
  int json = 0;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--json")) json = 1;
    else if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      fprintf(out, "usage: cellwork compare OUT.h5 [--json]\n"
                   "  compares the unloading stage of a contact-validation run with the\n"
                   "  Mesarovic-Johnson non-adhesive solution and Hertz, prints the table\n"
                   "  (or one JSON object) and writes the group /validation into OUT.h5\n");
      return CELL_EXIT_OK;
    } else if (argv[i][0] == '-' && argv[i][1]) {
      fprintf(stderr, "cellwork: compare: unknown option '%s'\n", argv[i]);
      return CELL_EXIT_INPUT;
    } else if (!path) path = argv[i];
    else {
      fprintf(stderr, "cellwork: compare: unexpected argument '%s'\n", argv[i]);
      return CELL_EXIT_INPUT;
    }
  }
  if (!path) {
    fprintf(stderr, "usage: cellwork compare OUT.h5 [--json]\n");
    return CELL_EXIT_INPUT;
  }
  cell_scene sc;
  int rc = cell_validation_read_scene(path, &sc);
  if (rc) return exit_of(rc);
  cell_stage_record r;
  memset(&r, 0, sizeof(r));
  rc = cell_output_read_stage(path, "unloading", &r);
  if (rc < 0) return exit_of(rc);
  if (rc > 0) {
    fprintf(stderr, "cellwork: compare: %s: not a contact-validation run: the file has no "
                    "unloading stage\n", path);
    return CELL_EXIT_INPUT;
  }
  cell_validation *v = malloc(sizeof(*v));
  if (!v) {
    cell_record_free(&r);
    fprintf(stderr, "cellwork: compare: out of memory\n");
    return CELL_EXIT_ERROR;
  }
  rc = cell_validation_compute(&sc, &r, v);
  cell_record_free(&r);
  if (rc == CELL_VAL_NOT_VALIDATION) {
    fprintf(stderr, "cellwork: compare: %s: not a contact-validation run: %s\n", path, v->why);
    free(v);
    return CELL_EXIT_INPUT;
  }
  /* print first: a read-only file still gets its table (and exit status 1) */
  if (rc == 0) rc = cell_validation_print(v, path, json, out);
  if (rc == 0) {
    /* the file's one writer for the time of the write: not while a run writes it */
    cell_out_lock_t lk;
    rc = cell_out_lock(path, &lk);
    if (rc == 0) {
      rc = cell_validation_write(path, v);
      cell_out_unlock(&lk);
    }
  }
  free(v);
  return exit_of(rc);
}
