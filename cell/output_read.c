/* output_read.c -- reading an output file back into records and checkpoints (restarts,
 * the results of a restarted run; see output.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "cw_err.h"
#include "h5io.h"
#include "output_impl.h"
#include "stage.h"

/* ---- reading back ------------------------------------------------------------------- */

/* A value read back must be finite: the writer never writes NaN or Inf, so one in a file
 * is damage (or an edit), and a restart must not carry it into a new run (issue 13,
 * defect 7: a NaN in the source checkpoint ran, one in its history was copied). */
static int finite_in(const char *path, hid_t loc, const char *name, const double *v, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(v[i])) {
      char b[640];
      return CW_ERROR(CW_ERR_INPUT, "%s: %s[%zu] = %g: NaN or Inf, a damaged file", path,
                      cell_h5_name(loc, name, b, sizeof(b)), i, v[i]);
    }
  return 0;
}

static int read_checkpoint(const char *path, const char *stage, const cell_mesh *m,
                           cell_checkpoint *ck)
{
  int rc = 0;
  hid_t f = -1, g = -1, c = -1, mt = -1;
  hsize_t nnode = 0, nelem = 0, n_arc = 0, d2[2], n;
  CW_CHECK(path && stage && m && ck, CW_ERR_INTERNAL, "cell_output_read_checkpoint: NULL argument");
  memset(ck, 0, sizeof(*ck));
  TRY(cell_out_open(path, 0, &f));
  TRY(cell_out_mesh_dims(path, f, &nnode, &nelem, &n_arc, NULL));
  if (nnode != (hsize_t)m->nnode || nelem != (hsize_t)m->nelem || n_arc != (hsize_t)m->n_arc)
    FAIL(CW_ERROR(CW_ERR_INPUT,
                  "%s: the file's mesh (%llu nodes, %llu elements, %llu arc nodes) is not the "
                  "run's (%d, %d, %d): a restart needs the same mesh", path,
                  (unsigned long long)nnode, (unsigned long long)nelem,
                  (unsigned long long)n_arc, m->nnode, m->nelem, m->n_arc));
  TRY(cell_out_open_stage(path, f, stage, &g));
  if (!cell_h5_has(g, "checkpoint"))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: stage \"%s\" has no checkpoint", path, stage));
  TRY(cell_h5_open(path, g, "checkpoint", 1, &c));
  TRY(cell_checkpoint_alloc(ck, m->nnode, m->nelem, m->n_arc));
  TRY(cell_h5_read_double(path, c, "time", &ck->time));
  TRY(cell_h5_read_attr(path, c, "W", H5T_NATIVE_DOUBLE, 2, ck->W));
  TRY(cell_h5_read_attr(path, c, "F_start", H5T_NATIVE_DOUBLE, 2, ck->F_start));
  TRY(cell_h5_read_int(path, c, "damage_on", &ck->damage_on));
  d2[0] = nnode;
  d2[1] = 2;
  TRY(cell_h5_read(path, c, "u", H5T_NATIVE_DOUBLE, 2, d2, ck->u));
  if ((mt = cell_out_gp_type(0)) < 0) FAIL(H5ERR(path, c, "gp", "make the compound type of"));
  n = (hsize_t)ck->ngp;
  TRY(cell_h5_read(path, c, "gp", mt, 1, &n, ck->gp));
  d2[0] = (hsize_t)ck->ngp;
  d2[1] = 4;
  TRY(cell_h5_read(path, c, "sig", H5T_NATIVE_DOUBLE, 2, d2, ck->sig));
  TRY(cell_h5_read(path, c, "efailed", H5T_NATIVE_UCHAR, 1, &nelem, ck->efailed));
  TRY(cell_h5_read(path, c, "tied_top", H5T_NATIVE_UCHAR, 1, &n_arc, ck->tied[0]));
  TRY(cell_h5_read(path, c, "tied_side", H5T_NATIVE_UCHAR, 1, &n_arc, ck->tied[1]));
  TRY(finite_in(path, c, "time", &ck->time, 1));
  TRY(finite_in(path, c, "W", ck->W, 2));
  TRY(finite_in(path, c, "F_start", ck->F_start, 2));
  TRY(finite_in(path, c, "u", ck->u, 2 * (size_t)nnode));
  TRY(finite_in(path, c, "sig", ck->sig, 4 * (size_t)ck->ngp));
  for (int k = 0; k < ck->ngp; k++) {
    const mat_state *st = &ck->gp[k];
    const double v[10] = {st->cpinv[0], st->cpinv[1], st->cpinv[2], st->cpinv[3], st->eqps,
                          st->omega, st->upl, st->D, st->Dv, st->eta};
    TRY(finite_in(path, c, "gp", v, 10));
  }
done:
  CLOSE(mt);
  CLOSE(c);
  CLOSE(g);
  CLOSE(f);
  if (rc < 0) cell_checkpoint_free(ck);
  return rc;
}

int cell_output_read_checkpoint(const char *path, const char *stage, const cell_mesh *m,
                                cell_checkpoint *ck)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = read_checkpoint(path, stage, m, ck);
  cell_h5_quiet_end(&q);
  return rc;
}

static int read_stage(const char *path, const char *stage, cell_stage_record *r)
{
  int rc = 0;
  hid_t f = -1, g = -1, p = -1;
  cell_out_table t = {0};
  char *s = NULL;
  CW_CHECK(path && stage && r, CW_ERR_INTERNAL, "cell_output_read_stage: NULL argument");
  memset(r, 0, sizeof(*r));
  int id = -1;
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    const char *nm = cell_stage_name((cell_stage_id)i);
    if (nm && strcmp(nm, stage) == 0) id = i;
  }
  if (id < 0) return CW_ERROR(CW_ERR_INPUT, "%s: \"%s\" is not a stage name", path, stage);
  TRY(cell_out_open(path, 0, &f));
  char sp[CELL_OUT_NAME_MAX + 16];
  snprintf(sp, sizeof(sp), "stages/%s", stage);
  if (!cell_h5_has(f, "stages") || !cell_h5_has(f, sp)) {
    rc = 1;
    goto done;
  }
  TRY(cell_h5_open(path, f, sp, 1, &g));
  TRY(cell_out_read_history(path, g, &t));
  TRY(finite_in(path, g, "history", t.v, (size_t)t.nrow * (size_t)t.ncol));
  hsize_t d2[2] = {0, 0};
  int n_arc = 0;
  if (cell_h5_has(g, "profiles")) {
    TRY(cell_h5_open(path, g, "profiles", 1, &p));
    TRY(cell_h5_dims(path, p, "top_x", 2, d2));
    if (d2[0] != (hsize_t)t.nrow)
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s/profiles have %llu rows, the history %d", path, sp,
                    (unsigned long long)d2[0], t.nrow));
    n_arc = (int)d2[1];
  }
  TRY(cell_record_init(r, (cell_stage_id)id, n_arc));
  size_t nr = (size_t)t.nrow, na = (size_t)n_arc;
  r->rows = calloc(nr * CELL_H_NCOL + 1, sizeof(double));
  r->top_x = calloc(nr * na + 1, sizeof(double));
  r->top_p = calloc(nr * na + 1, sizeof(double));
  r->side_y = calloc(nr * na + 1, sizeof(double));
  r->side_p = calloc(nr * na + 1, sizeof(double));
  if (!r->rows || !r->top_x || !r->top_p || !r->side_y || !r->side_p)
    FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%zu history rows)", nr));
  r->nrow = r->cap = t.nrow;
  for (int c = 0; c < CELL_H_NCOL; c++) {
    int j = cell_out_table_col(&t, cell_hcol_name((cell_hcol)c));
    if (j < 0) continue; /* a column the file does not have reads as 0 */
    for (size_t i = 0; i < nr; i++) r->rows[i * CELL_H_NCOL + c] = t.v[i * (size_t)t.ncol + j];
  }
  if (p >= 0) {
    TRY(cell_h5_read(path, p, "top_x", H5T_NATIVE_DOUBLE, 2, d2, r->top_x));
    TRY(cell_h5_read(path, p, "top_p", H5T_NATIVE_DOUBLE, 2, d2, r->top_p));
    TRY(cell_h5_read(path, p, "side_y", H5T_NATIVE_DOUBLE, 2, d2, r->side_y));
    TRY(cell_h5_read(path, p, "side_p", H5T_NATIVE_DOUBLE, 2, d2, r->side_p));
    const size_t np = nr * na;
    TRY(finite_in(path, p, "top_x", r->top_x, np));
    TRY(finite_in(path, p, "top_p", r->top_p, np));
    TRY(finite_in(path, p, "side_y", r->side_y, np));
    TRY(finite_in(path, p, "side_p", r->side_p, np));
  }
  TRY(cell_h5_read_str(path, g, "status", &s));
  r->status = strcmp(s, "converged") == 0 ? 0 : 1;
  free(s);
  s = NULL;
  TRY(cell_h5_read_str(path, g, "reason", &s));
  snprintf(r->reason, sizeof(r->reason), "%s", s);
  /* files written before issue 11 say neither how the stage ended in a word nor what the
   * stepper did: 0 */
  if (H5Aexists(g, "end") > 0) {
    free(s);
    s = NULL;
    TRY(cell_h5_read_str(path, g, "end", &s));
    r->end = cell_stage_reason_by_name(s);
  }
  for (int c = 0; c < CELL_COUNT_N; c++) {
    const char *cn = cell_step_count_name((cell_step_count)c);
    if (H5Aexists(g, cn) > 0) TRY(cell_h5_read_int(path, g, cn, &r->counts[c]));
  }
  r->tip_shares = NAN;
  if (H5Aexists(g, "crack_tip_shares") > 0)
    TRY(cell_h5_read_double(path, g, "crack_tip_shares", &r->tip_shares));
  TRY(cell_h5_read_int(path, g, "increments", &r->increments));
  TRY(cell_h5_read_int(path, g, "iterations", &r->iterations));
  TRY(cell_h5_read_int(path, g, "cuts", &r->cuts));
  TRY(cell_h5_read_int(path, g, "factorizations", &r->factorizations));
  TRY(cell_h5_read_int(path, g, "symbolic", &r->symbolic));
  TRY(cell_h5_read_double(path, g, "t_assembly", &r->t_assembly));
  TRY(cell_h5_read_double(path, g, "t_factor", &r->t_factor));
  TRY(cell_h5_read_double(path, g, "t_solve", &r->t_solve));
  TRY(cell_h5_read_double(path, g, "t_wall", &r->t_wall));
done:
  free(s);
  cell_out_table_free(&t);
  CLOSE(p);
  CLOSE(g);
  CLOSE(f);
  if (rc < 0) cell_record_free(r);
  return rc;
}

int cell_output_read_stage(const char *path, const char *stage, cell_stage_record *r)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = read_stage(path, stage, r);
  cell_h5_quiet_end(&q);
  return rc;
}
