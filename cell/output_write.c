/* output_write.c -- writing the output file: creation, one stage at a time (history,
 * profiles, frames, checkpoint), the results, and the copy of a stage for restarts (see
 * output.h; the layout in output_file.c). */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <hdf5.h>

#include "cell.h"
#include "cw_err.h"
#include "h5io.h"
#include "output_impl.h"
#include "stage.h"

/* ---- create ------------------------------------------------------------------------ */

typedef struct {
  const char *file;
  hid_t g;
} scene_ctx;

static int scene_attr(const char *section, const char *key, const char *value, void *ctx)
{
  const scene_ctx *c = ctx;
  char name[CELL_OUT_NAME_MAX];
  int w = snprintf(name, sizeof(name), "%s.%s", section, key);
  if (w < 0 || (size_t)w >= sizeof(name))
    return CW_ERROR(CW_ERR_INTERNAL, "%s: scene key %s.%s too long", c->file, section, key);
  return cell_h5_attr_str(c->file, c->g, name, value);
}

static int write_mesh(const char *file, hid_t f, const cell_mesh *m)
{
  int rc = 0;
  hid_t g = -1, sets = -1;
  hsize_t d2[2];
  hsize_t n;
  TRY(cell_h5_group(file, f, "mesh", 0, &g));
  TRY(cell_h5_attr_double(file, g, "radius", m->radius));
  TRY(cell_h5_attr_double(file, g, "thickness", m->thickness));
  d2[0] = (hsize_t)m->nnode;
  d2[1] = 2;
  TRY(cell_h5_doubles(file, g, "nodes", 2, d2, m->X));
  d2[0] = (hsize_t)m->nelem;
  d2[1] = 4;
  TRY(cell_h5_ints(file, g, "elements", 2, d2, m->conn));
  n = (hsize_t)m->nelem;
  TRY(cell_h5_ints(file, g, "element_set", 1, &n, m->eset));
  n = (hsize_t)m->n_layer;
  TRY(cell_h5_ints(file, g, "layer", 1, &n, m->layer));
  TRY(cell_h5_group(file, g, "sets", 0, &sets));
  n = (hsize_t)m->n_arc;
  TRY(cell_h5_ints(file, sets, "arc", 1, &n, m->arc));
  n = (hsize_t)m->n_axis_x;
  TRY(cell_h5_ints(file, sets, "axis_x", 1, &n, m->axis_x));
  n = (hsize_t)m->n_axis_y;
  TRY(cell_h5_ints(file, sets, "axis_y", 1, &n, m->axis_y));
done:
  CLOSE(sets);
  CLOSE(g);
  return rc;
}

static int check_mesh(const cell_mesh *m)
{
  CW_CHECK(m, CW_ERR_INTERNAL, "output: NULL mesh");
  CW_CHECK(m->nnode > 0 && m->nelem > 0 && m->X && m->conn && m->eset, CW_ERR_INTERNAL,
           "output: empty mesh (%d nodes, %d elements)", m->nnode, m->nelem);
  CW_CHECK(m->n_arc >= 0 && m->n_layer >= 0 && m->n_axis_x >= 0 && m->n_axis_y >= 0 &&
               (m->n_arc == 0 || m->arc) && (m->n_layer == 0 || m->layer) &&
               (m->n_axis_x == 0 || m->axis_x) && (m->n_axis_y == 0 || m->axis_y),
           CW_ERR_INTERNAL, "output: inconsistent mesh node sets");
  return 0;
}

static int output_create(const char *path, const cell_scene *s, const cell_mesh *m,
                         const char *version, const char *from_stage, const char *run_id)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  cell_out_txn t = {.f = -1};
  CW_CHECK(path && s, CW_ERR_INTERNAL, "cell_output_create: NULL argument");
  CW_CALL(check_mesh(m));
  CW_CALL(cell_out_txn_begin(path, 1, &t));
  f = t.f;
  char created[32] = "";
  time_t now = time(NULL);
  struct tm tmv;
  if (gmtime_r(&now, &tmv)) strftime(created, sizeof(created), "%Y-%m-%dT%H:%M:%SZ", &tmv);
  TRY(cell_h5_attr_str(path, f, "program", "cellwork"));
  TRY(cell_h5_attr_str(path, f, "version", version ? version : "unknown"));
  TRY(cell_h5_attr_str(path, f, "commit", cell_commit()));
  TRY(cell_h5_attr_int(path, f, "format_version", CELL_OUT_FORMAT_VERSION));
  TRY(cell_h5_attr_str(path, f, "scene_path", s->path));
  TRY(cell_h5_attr_str(path, f, "kind", s->kind == CW_AXISYMMETRIC ? "axisymmetric" : "plane_strain"));
  TRY(cell_h5_attr_str(path, f, "created", created));
  if (from_stage) TRY(cell_h5_attr_str(path, f, "restart_from", from_stage));
  if (run_id) TRY(cell_h5_attr_str(path, f, "run_id", run_id));
  TRY(cell_h5_group(path, f, "scene", 1, &g));
  scene_ctx sc = {path, g};
  rc = cell_scene_foreach(s, scene_attr, &sc);
  if (rc != 0) {
    if (rc > 0) rc = CW_ERROR(CW_ERR_INTERNAL, "%s: cell_scene_foreach returned %d", path, rc);
    goto done;
  }
  CLOSE(g);
  TRY(write_mesh(path, f, m));
  TRY(cell_h5_group(path, f, "stages", 0, &g));
  CLOSE(g);
done:
  CLOSE(g);
  return rc == 0 ? cell_out_txn_commit(&t) : (cell_out_txn_abort(&t), rc);
}

int cell_output_create_from(const char *path, const cell_scene *s, const cell_mesh *m,
                            const char *version, const char *from_stage, const char *run_id)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = output_create(path, s, m, version, from_stage, run_id);
  cell_h5_quiet_end(&q);
  return rc;
}

int cell_output_create(const char *path, const cell_scene *s, const cell_mesh *m,
                       const char *version)
{
  return cell_output_create_from(path, s, m, version, NULL, NULL);
}

/* ---- stages ------------------------------------------------------------------------ */

static double mises4(const double s[4])
{
  double a = s[0] - s[1], b = s[1] - s[3], c = s[3] - s[0];
  return sqrt(0.5 * (a * a + b * b + c * c) + 3.0 * s[2] * s[2]);
}

/* One frame: frames/<k>. work: [3 nnode + nelem] doubles. */
static int write_frame(const char *file, hid_t frames, int k, const cell_mesh *m,
                       const cell_stage_record *r, const cell_frame *fr, double *work)
{
  int rc = 0;
  hid_t g = -1;
  char kn[32];
  size_t nn = (size_t)m->nnode, ne = (size_t)m->nelem, ng = 4 * ne;
  hsize_t d2[2], n;
  snprintf(kn, sizeof(kn), "%d", k);
  TRY(cell_h5_group(file, frames, kn, 0, &g));
  TRY(cell_h5_attr_int(file, g, "row", fr->row));
  const double *row = r->rows + (size_t)fr->row * CELL_H_NCOL;
  TRY(cell_h5_attr_int(file, g, "increment", (int)row[CELL_H_INCREMENT]));
  TRY(cell_h5_attr_double(file, g, "time", row[CELL_H_TIME]));
  double *u3 = work, *cm = work + 3 * nn;
  for (size_t i = 0; i < nn; i++) {
    u3[3 * i] = fr->u[2 * i];
    u3[3 * i + 1] = fr->u[2 * i + 1];
    u3[3 * i + 2] = 0.0;
  }
  d2[0] = nn;
  d2[1] = 3;
  TRY(cell_h5_doubles(file, g, "displacement", 2, d2, u3));
  d2[0] = ng;
  d2[1] = 4;
  TRY(cell_h5_doubles(file, g, "stress", 2, d2, fr->sig));
  n = ng;
  for (int f = 0; f < CELL_FRAME_NGP; f++)
    TRY(cell_h5_doubles(file, g, cell_frame_gp_field((cell_frame_gp)f)->name, 1, &n, fr->gp[f]));
  /* the element fields: means over the element's 4 points */
  n = ne;
  for (int c = 0; c < CELL_FRAME_NCELL; c++) {
    const cell_frame_cell_info *cf = cell_frame_cell_field(c);
    for (size_t e = 0; e < ne; e++) {
      double a = 0;
      for (size_t p = 4 * e; p < 4 * e + 4; p++) {
        const double *s = fr->sig + 4 * p;
        a += cf->kind == CELL_AVG_MISES     ? mises4(s)
             : cf->kind == CELL_AVG_SIGMA_M ? (s[0] + s[1] + s[3]) / 3.0
                                            : fr->gp[cf->field][p];
      }
      cm[e] = 0.25 * a;
    }
    TRY(cell_h5_doubles(file, g, cf->name, 1, &n, cm));
  }
done:
  CLOSE(g);
  return rc;
}

static int write_checkpoint(const char *file, hid_t stage, const cell_checkpoint *ck)
{
  int rc = 0;
  hid_t g = -1, ft = -1, mt = -1;
  hsize_t d2[2], n;
  TRY(cell_h5_group(file, stage, "checkpoint", 0, &g));
  TRY(cell_h5_attr_double(file, g, "time", ck->time));
  TRY(cell_h5_attr_doubles(file, g, "W", 2, ck->W));
  TRY(cell_h5_attr_doubles(file, g, "F_start", 2, ck->F_start));
  TRY(cell_h5_attr_int(file, g, "damage_on", ck->damage_on));
  d2[0] = (hsize_t)ck->nnode;
  d2[1] = 2;
  TRY(cell_h5_doubles(file, g, "u", 2, d2, ck->u));
  n = (hsize_t)ck->ngp;
  TRY(cell_out_check_gp(file, g, ck->gp, (size_t)ck->ngp));
  if ((ft = cell_out_gp_type(1)) < 0 || (mt = cell_out_gp_type(0)) < 0)
    FAIL(H5ERR(file, g, "gp", "make the compound type of"));
  TRY(cell_h5_dset(file, g, "gp", ft, mt, 1, &n, ck->gp));
  d2[0] = (hsize_t)ck->ngp;
  d2[1] = 4;
  TRY(cell_h5_doubles(file, g, "sig", 2, d2, ck->sig));
  TRY(cell_h5_u8(file, g, "efailed", (hsize_t)ck->nelem, ck->efailed));
  TRY(cell_h5_u8(file, g, "tied_top", (hsize_t)ck->n_arc, ck->tied[0]));
  TRY(cell_h5_u8(file, g, "tied_side", (hsize_t)ck->n_arc, ck->tied[1]));
done:
  CLOSE(mt);
  CLOSE(ft);
  CLOSE(g);
  return rc;
}

/* Everything of a stage into the (new, empty) group g. */
static int write_stage_group(const char *file, hid_t g, const cell_mesh *m,
                             const cell_stage_record *r, int order)
{
  int rc = 0;
  hid_t sub = -1, ft = -1, mt = -1;
  double *work = NULL;
  hsize_t n, d2[2];
  char b[640];
  TRY(cell_h5_attr_str(file, g, "status", r->status == 0 ? "converged" : "stopped"));
  char reason[sizeof(r->reason) + 1];
  memcpy(reason, r->reason, sizeof(r->reason));
  reason[sizeof(r->reason)] = '\0';
  TRY(cell_h5_attr_str(file, g, "reason", reason));
  TRY(cell_h5_attr_str(file, g, "end", cell_stage_reason_name((cell_stage_reason)r->end)));
  for (int c = 0; c < CELL_COUNT_N; c++)
    TRY(cell_h5_attr_int(file, g, cell_step_count_name((cell_step_count)c), r->counts[c]));
  /* a stage copied from a file that does not say keeps not saying (never a NaN) */
  if (isfinite(r->tip_shares)) TRY(cell_h5_attr_double(file, g, "crack_tip_shares", r->tip_shares));
  TRY(cell_h5_attr_int(file, g, "order", order));
  TRY(cell_h5_attr_int(file, g, "increments", r->increments));
  TRY(cell_h5_attr_int(file, g, "iterations", r->iterations));
  TRY(cell_h5_attr_int(file, g, "cuts", r->cuts));
  TRY(cell_h5_attr_int(file, g, "factorizations", r->factorizations));
  TRY(cell_h5_attr_int(file, g, "symbolic", r->symbolic));
  TRY(cell_h5_attr_double(file, g, "t_assembly", r->t_assembly));
  TRY(cell_h5_attr_double(file, g, "t_factor", r->t_factor));
  TRY(cell_h5_attr_double(file, g, "t_solve", r->t_solve));
  TRY(cell_h5_attr_double(file, g, "t_wall", r->t_wall));

  /* History: the rows array has exactly the compound's memory layout. */
  for (int i = 0; i < r->nrow; i++)
    for (int c = 0; c < CELL_H_NCOL; c++)
      if (!isfinite(r->rows[(size_t)i * CELL_H_NCOL + c]))
        FAIL(CW_ERROR(CW_ERR_INTERNAL,
                      "%s: %s[%d].%s = %g: NaN or Inf never reaches the output file", file,
                      cell_h5_lname(g, "history", b, sizeof(b)), i, cell_hcol_name((cell_hcol)c),
                      r->rows[(size_t)i * CELL_H_NCOL + c]));
  if ((ft = cell_out_history_type(1)) < 0 || (mt = cell_out_history_type(0)) < 0)
    FAIL(H5ERR(file, g, "history", "make the compound type of"));
  n = (hsize_t)r->nrow;
  TRY(cell_h5_dset(file, g, "history", ft, mt, 1, &n, r->rows));

  TRY(cell_h5_group(file, g, "profiles", 0, &sub));
  d2[0] = (hsize_t)r->nrow;
  d2[1] = (hsize_t)r->n_arc;
  TRY(cell_h5_doubles(file, sub, "top_x", 2, d2, r->top_x));
  TRY(cell_h5_doubles(file, sub, "top_p", 2, d2, r->top_p));
  TRY(cell_h5_doubles(file, sub, "side_y", 2, d2, r->side_y));
  TRY(cell_h5_doubles(file, sub, "side_p", 2, d2, r->side_p));
  CLOSE(sub);

  TRY(cell_h5_group(file, g, "frames", 0, &sub));
  if (r->nframe > 0) {
    size_t nw = 3 * (size_t)m->nnode + (size_t)m->nelem;
    if (!(work = malloc(nw * sizeof(double))))
      FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%zu doubles)", nw));
  }
  for (int k = 0; k < r->nframe; k++) TRY(write_frame(file, sub, k, m, r, &r->frames[k], work));
  CLOSE(sub);

  if (r->has_checkpoint) TRY(write_checkpoint(file, g, &r->ck));
done:
  free(work);
  CLOSE(mt);
  CLOSE(ft);
  CLOSE(sub);
  return rc;
}

/* The record must fit the mesh. */
static int check_record(const cell_mesh *m, const cell_stage_record *r)
{
  CW_CHECK(r->nrow >= 0 && (r->nrow == 0 || r->rows), CW_ERR_INTERNAL,
           "output: record with %d rows and no table", r->nrow);
  CW_CHECK(r->n_arc == 0 || r->n_arc == m->n_arc, CW_ERR_INTERNAL,
           "output: record profiles have %d arc nodes, the mesh %d", r->n_arc, m->n_arc);
  CW_CHECK(r->nrow == 0 || r->n_arc == 0 ||
               (r->top_x && r->top_p && r->side_y && r->side_p),
           CW_ERR_INTERNAL, "output: record without profile arrays");
  for (int k = 0; k < r->nframe; k++) {
    const cell_frame *f = &r->frames[k];
    CW_CHECK(f->row >= 0 && f->row < r->nrow, CW_ERR_INTERNAL,
             "output: frame %d at row %d outside the history (%d rows)", k, f->row, r->nrow);
    int all = f->u && f->sig;
    for (int c = 0; c < CELL_FRAME_NGP; c++) all &= f->gp[c] != NULL;
    CW_CHECK(all, CW_ERR_INTERNAL, "output: frame %d has missing fields", k);
  }
  if (r->has_checkpoint) {
    const cell_checkpoint *c = &r->ck;
    CW_CHECK(c->nnode == m->nnode && c->nelem == m->nelem && c->ngp == 4 * m->nelem &&
                 c->n_arc == m->n_arc,
             CW_ERR_INTERNAL,
             "output: checkpoint (%d nodes, %d elements, %d points, %d arc nodes) does not "
             "fit the mesh (%d, %d, %d, %d)",
             c->nnode, c->nelem, c->ngp, c->n_arc, m->nnode, m->nelem, 4 * m->nelem, m->n_arc);
    CW_CHECK(c->u && c->gp && c->sig && c->efailed && c->tied[0] && c->tied[1],
             CW_ERR_INTERNAL, "output: checkpoint with missing arrays");
  }
  return 0;
}

/* Ensure /stages exists and return it open. */
static int stages_group(const char *file, hid_t f, hid_t *st)
{
  if (cell_h5_has(f, "stages")) return cell_h5_open(file, f, "stages", 1, st);
  return cell_h5_group(file, f, "stages", 0, st);
}

static int output_write_stage(const char *path, const cell_mesh *m, const cell_stage_record *r,
                              int order)
{
  int rc = 0;
  hid_t f = -1, st = -1, g = -1;
  cell_out_txn t = {.f = -1};
  CW_CHECK(path && r, CW_ERR_INTERNAL, "cell_output_write_stage: NULL argument");
  CW_CALL(check_mesh(m));
  const char *name =
      (int)r->id >= 0 && r->id < CELL_STAGE_COUNT ? cell_stage_name(r->id) : NULL;
  CW_CHECK(name && cell_out_is_stage_name(name), CW_ERR_INTERNAL,
           "cell_output_write_stage: stage id %d has no name", (int)r->id);
  CW_CHECK(order >= 0, CW_ERR_INTERNAL, "cell_output_write_stage: order %d < 0", order);
  CW_CALL(check_record(m, r));
  char partial[CELL_OUT_NAME_MAX + 16];
  snprintf(partial, sizeof(partial), "%s.partial", name);

  TRY(cell_out_txn_begin(path, 0, &t));
  f = t.f;
  hsize_t nnode = 0, nelem = 0;
  TRY(cell_out_mesh_dims(path, f, &nnode, &nelem, NULL, NULL));
  if (nnode != (hsize_t)m->nnode || nelem != (hsize_t)m->nelem)
    FAIL(CW_ERROR(CW_ERR_INTERNAL, "%s: the file's mesh has %llu nodes, %llu elements, the "
                  "run's %d, %d", path, (unsigned long long)nnode, (unsigned long long)nelem,
                  m->nnode, m->nelem));
  TRY(stages_group(path, f, &st));
  if (cell_h5_has(st, partial) && H5Ldelete(st, partial, H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, st, partial, "delete the leftover group"));
  TRY(cell_h5_group(path, st, partial, 0, &g));
  rc = write_stage_group(path, g, m, r, order);
  CLOSE(g);
  if (rc < 0) { /* the working copy is thrown away (cell_out_txn_abort) */
    fprintf(stderr, "cellwork:   from %s:%d: write_stage_group(%s)\n", __FILE__, __LINE__,
            name);
    goto done;
  }
  TRY(cell_h5_replace(path, st, partial, name));
  CLOSE(st);
done:
  CLOSE(g);
  CLOSE(st);
  if (t.f < 0) return rc;
  return rc == 0 ? cell_out_txn_commit(&t) : (cell_out_txn_abort(&t), rc);
}

int cell_output_write_stage(const char *path, const cell_mesh *m, const cell_stage_record *r,
                            int order)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = output_write_stage(path, m, r, order);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- the checkpoint of a running stage -------------------------------------------- */

/* What the stepper needs beyond the record (record.h: cell_resume), into g/resume.  A NaN
 * (a stepper field without a value, e.g. an overshoot that lost its contact) is written
 * as 0 with an attribute "<name>:nan" = 1: no NaN ever reaches the file. */
static int write_resume(const char *file, hid_t g, const cell_resume *rs)
{
  int rc = 0;
  hid_t sub = -1, stp = -1;
  hsize_t n;
  TRY(cell_h5_group(file, g, "resume", 0, &sub));
  TRY(cell_h5_attr_double(file, sub, "wall", rs->wall));
  TRY(cell_h5_attr_doubles(file, sub, "dW", 2, rs->dW));
  TRY(cell_h5_attr_double(file, sub, "inc_deqps", rs->inc_deqps));
  TRY(cell_h5_attr_ints(file, sub, "control", 2, rs->control));
  TRY(cell_h5_attr_ints(file, sub, "unilateral", 2, rs->unilateral));
  TRY(cell_h5_attr_doubles(file, sub, "force", 2, rs->force));
  TRY(cell_h5_attr_int(file, sub, "have_factor", rs->have_factor));
  TRY(cell_h5_attr_int(file, sub, "use_lu", rs->use_lu));
  TRY(cell_h5_attr_int(file, sub, "chol_failures", rs->chol_failures));
  TRY(cell_h5_attr_int(file, sub, "nnz", rs->nnz));
  n = (hsize_t)rs->ndof;
  TRY(cell_h5_doubles(file, sub, "du", 1, &n, rs->du));
  n = (hsize_t)rs->nnz;
  if (rs->factor_values) TRY(cell_h5_doubles(file, sub, "factor_values", 1, &n, rs->factor_values));
  if (rs->symbolic_values)
    TRY(cell_h5_doubles(file, sub, "symbolic_values", 1, &n, rs->symbolic_values));
  TRY(cell_h5_group(file, sub, "stepper", 1, &stp));
  for (int i = 0; i < rs->nfield; i++) {
    const double v = rs->values[i];
    TRY(cell_h5_attr_double(file, stp, rs->names[i], isnan(v) ? 0 : v));
    if (isnan(v)) {
      char nm[CELL_OUT_NAME_MAX];
      snprintf(nm, sizeof(nm), "%s:nan", rs->names[i]);
      TRY(cell_h5_attr_int(file, stp, nm, 1));
    }
  }
done:
  CLOSE(stp);
  CLOSE(sub);
  return rc;
}

static int output_write_checkpoint(const char *path, const char *run_id, const cell_mesh *m,
                                   const cell_stage_record *r, const cell_resume *rs, int order)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  char file[4096 + 16];
  cell_out_txn t = {.f = -1, .plain = 1};
  CW_CHECK(path && run_id && r && rs, CW_ERR_INTERNAL, "cell_output_write_checkpoint: NULL argument");
  CW_CALL(check_mesh(m));
  const char *stage =
      (int)r->id >= 0 && r->id < CELL_STAGE_COUNT ? cell_stage_name(r->id) : NULL;
  CW_CHECK(stage && cell_out_is_stage_name(stage) && r->has_checkpoint, CW_ERR_INTERNAL,
           "cell_output_write_checkpoint: stage id %d, checkpoint %d", (int)r->id,
           r->has_checkpoint);
  CW_CALL(check_record(m, r));
  CW_CALL(cell_out_sibling(path, ".resume", file, sizeof file));
  TRY(cell_out_txn_begin(file, 1, &t));
  f = t.f;
  TRY(cell_h5_attr_str(file, f, "program", "cellwork"));
  TRY(cell_h5_attr_str(file, f, "content", "checkpoint of a running stage"));
  TRY(cell_h5_attr_str(file, f, "version", CELLWORK_VERSION));
  TRY(cell_h5_attr_str(file, f, "run_id", run_id));
  TRY(cell_h5_attr_str(file, f, "stage_name", stage));
  const int dims[3] = {m->nnode, m->nelem, m->n_arc};
  TRY(cell_h5_attr_ints(file, f, "mesh", 3, dims));
  TRY(cell_h5_group(file, f, "stage", 0, &g));
  TRY(write_stage_group(file, g, m, r, order));
  TRY(write_resume(file, g, rs));
  CLOSE(g);
done:
  CLOSE(g);
  if (t.f < 0) return rc;
  return rc == 0 ? cell_out_txn_commit(&t) : (cell_out_txn_abort(&t), rc);
}

int cell_output_write_checkpoint(const char *path, const char *run_id, const cell_mesh *m,
                                 const cell_stage_record *r, const cell_resume *rs, int order)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = output_write_checkpoint(path, run_id, m, r, rs, order);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- results ------------------------------------------------------------------------ */


static int output_write_results(const char *path, const cell_results *res)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  cell_out_txn t = {.f = -1};
  CW_CHECK(path && res, CW_ERR_INTERNAL, "cell_output_write_results: NULL argument");
  const char *base = (const char *)res;
  for (int i = 0; i < CELL_NRESULTS; i++) {
    const cell_result_info *d = cell_result_field(i);
    if (d->has < 0 || !*(const int *)(base + d->has)) continue;
    double v = *(const double *)(base + d->val);
    CW_CHECK(isfinite(v), CW_ERR_INTERNAL,
             "%s: /results.%s = %g: NaN or Inf never reaches the output file (clear its has_ "
             "flag when it is undefined)", path, d->name, v);
  }
  TRY(cell_out_txn_begin(path, 0, &t));
  f = t.f;
  if (cell_h5_has(f, "results.partial") && H5Ldelete(f, "results.partial", H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, f, "results.partial", "delete the leftover group"));
  TRY(cell_h5_group(path, f, "results.partial", 1, &g));
  for (int i = 0; i < CELL_NRESULTS && rc == 0; i++) {
    const cell_result_info *d = cell_result_field(i);
    if (d->has < 0) rc = cell_h5_attr_int(path, g, d->name, *(const int *)(base + d->val));
    else if (*(const int *)(base + d->has))
      rc = cell_h5_attr_double(path, g, d->name, *(const double *)(base + d->val));
  }
  CLOSE(g);
  if (rc < 0) goto done; /* the working copy is thrown away */
  TRY(cell_h5_replace(path, f, "results.partial", "results"));
done:
  CLOSE(g);
  if (t.f < 0) return rc;
  return rc == 0 ? cell_out_txn_commit(&t) : (cell_out_txn_abort(&t), rc);
}

int cell_output_write_results(const char *path, const cell_results *res)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = output_write_results(path, res);
  cell_h5_quiet_end(&q);
  return rc;
}

static int copy_stage(const char *src, const char *dst, const char *stage)
{
  int rc = 0;
  hid_t fs = -1, fd = -1, gs = -1, st = -1;
  cell_out_txn t = {.f = -1};
  hsize_t a[2], b[2];
  CW_CHECK(src && dst && stage, CW_ERR_INTERNAL, "cell_output_copy_stage: NULL argument");
  CW_CHECK(strcmp(src, dst) != 0, CW_ERR_INPUT, "%s: cannot copy a stage onto its own file", src);
  TRY(cell_out_open(src, 0, &fs));
  TRY(cell_out_open_stage(src, fs, stage, &gs));
  CLOSE(gs);
  TRY(cell_out_txn_begin(dst, 0, &t));
  fd = t.f;
  TRY(cell_out_mesh_dims(src, fs, &a[0], &a[1], NULL, NULL));
  TRY(cell_out_mesh_dims(dst, fd, &b[0], &b[1], NULL, NULL));
  if (a[0] != b[0] || a[1] != b[1])
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s has a mesh of %llu nodes, %llu elements; %s of %llu, %llu: "
                  "a stage is copied between files of the same mesh", src,
                  (unsigned long long)a[0], (unsigned long long)a[1], dst,
                  (unsigned long long)b[0], (unsigned long long)b[1]));
  TRY(stages_group(dst, fd, &st));
  char sp[CELL_OUT_NAME_MAX + 16], partial[CELL_OUT_NAME_MAX + 16];
  snprintf(sp, sizeof(sp), "/stages/%s", stage);
  snprintf(partial, sizeof(partial), "%s.partial", stage);
  if (cell_h5_has(st, partial) && H5Ldelete(st, partial, H5P_DEFAULT) < 0)
    FAIL(H5ERR(dst, st, partial, "delete the leftover group"));
  if (H5Ocopy(fs, sp, st, partial, H5P_DEFAULT, H5P_DEFAULT) < 0)
    FAIL(CW_ERROR(CW_ERR_LIB, "%s: HDF5 could not copy %s to %s", src, sp, dst));
  TRY(cell_h5_replace(dst, st, partial, stage));
  CLOSE(st);
done:
  CLOSE(st);
  CLOSE(gs);
  CLOSE(fs);
  if (t.f < 0) return rc;
  return rc == 0 ? cell_out_txn_commit(&t) : (cell_out_txn_abort(&t), rc);
}

int cell_output_copy_stage(const char *src, const char *dst, const char *stage)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = copy_stage(src, dst, stage);
  cell_h5_quiet_end(&q);
  return rc;
}
