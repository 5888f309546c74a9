/* output_read.c -- reading an output file back into records and checkpoints (restarts,
 * the results of a restarted run; see output.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

/* The file's mesh must be the run's. */
static int same_mesh(const char *path, hid_t f, const cell_mesh *m)
{
  hsize_t nnode = 0, nelem = 0, n_arc = 0;
  CW_CALL(cell_out_mesh_dims(path, f, &nnode, &nelem, &n_arc, NULL));
  if (nnode != (hsize_t)m->nnode || nelem != (hsize_t)m->nelem || n_arc != (hsize_t)m->n_arc)
    return CW_ERROR(CW_ERR_INPUT,
                    "%s: the file's mesh (%llu nodes, %llu elements, %llu arc nodes) is not the "
                    "run's (%d, %d, %d): a restart needs the same mesh", path,
                    (unsigned long long)nnode, (unsigned long long)nelem,
                    (unsigned long long)n_arc, m->nnode, m->nelem, m->n_arc);
  return 0;
}

/* The checkpoint of the open stage group g (named stage in messages). */
static int read_checkpoint_in(const char *path, hid_t g, const char *stage, const cell_mesh *m,
                              cell_checkpoint *ck)
{
  int rc = 0;
  hid_t c = -1, mt = -1;
  hsize_t nnode = (hsize_t)m->nnode, nelem = (hsize_t)m->nelem, n_arc = (hsize_t)m->n_arc;
  hsize_t d2[2], n;
  memset(ck, 0, sizeof(*ck));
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
  if (rc < 0) cell_checkpoint_free(ck);
  return rc;
}

static int read_checkpoint(const char *path, const char *stage, const cell_mesh *m,
                           cell_checkpoint *ck)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  CW_CHECK(path && stage && m && ck, CW_ERR_INTERNAL, "cell_output_read_checkpoint: NULL argument");
  memset(ck, 0, sizeof(*ck));
  TRY(cell_out_open(path, 0, &f));
  TRY(same_mesh(path, f, m));
  TRY(cell_out_open_stage(path, f, stage, &g));
  TRY(read_checkpoint_in(path, g, stage, m, ck));
done:
  CLOSE(g);
  CLOSE(f);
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

static int stage_id(const char *path, const char *stage, int *id)
{
  *id = -1;
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    const char *nm = cell_stage_name((cell_stage_id)i);
    if (nm && strcmp(nm, stage) == 0) *id = i;
  }
  if (*id < 0) return CW_ERROR(CW_ERR_INPUT, "%s: \"%s\" is not a stage name", path, stage);
  return 0;
}

/* The record of stage id from the open group g (its path sp, for messages). */
static int read_stage_in(const char *path, hid_t g, const char *sp, int id,
                         cell_stage_record *r)
{
  int rc = 0;
  hid_t p = -1;
  cell_out_table t = {0};
  char *s = NULL;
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
  if (rc < 0) cell_record_free(r);
  return rc;
}

static int read_stage(const char *path, const char *stage, cell_stage_record *r)
{
  int rc = 0, id;
  hid_t f = -1, g = -1;
  CW_CHECK(path && stage && r, CW_ERR_INTERNAL, "cell_output_read_stage: NULL argument");
  memset(r, 0, sizeof(*r));
  CW_CALL(stage_id(path, stage, &id));
  TRY(cell_out_open(path, 0, &f));
  char sp[CELL_OUT_NAME_MAX + 16];
  snprintf(sp, sizeof(sp), "stages/%s", stage);
  if (!cell_h5_has(f, "stages") || !cell_h5_has(f, sp)) {
    rc = 1;
    goto done;
  }
  TRY(cell_h5_open(path, f, sp, 1, &g));
  TRY(read_stage_in(path, g, sp, id, r));
done:
  CLOSE(g);
  CLOSE(f);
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

/* ---- the checkpoint of a running stage ------------------------------------------------- */

/* The frames of the open stage group g into r (its history already read). */
static int read_frames(const char *path, hid_t g, const cell_mesh *m, cell_stage_record *r)
{
  int rc = 0;
  hid_t fr = -1, k = -1;
  double *u3 = NULL, *u = NULL, *sig = NULL, *gpf[CELL_FRAME_NGP] = {NULL};
  const size_t nn = (size_t)m->nnode, ng = 4 * (size_t)m->nelem;
  if (!cell_h5_has(g, "frames")) return 0;
  TRY(cell_h5_open(path, g, "frames", 1, &fr));
  u3 = malloc(3 * nn * sizeof(double));
  u = malloc(2 * nn * sizeof(double));
  sig = malloc(4 * ng * sizeof(double));
  int ok = u3 && u && sig;
  for (int c = 0; c < CELL_FRAME_NGP; c++) ok &= (gpf[c] = malloc(ng * sizeof(double))) != NULL;
  if (!ok) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (a frame)"));
  for (int i = 0;; i++) {
    char kn[32];
    snprintf(kn, sizeof(kn), "%d", i);
    if (!cell_h5_has(fr, kn)) break;
    TRY(cell_h5_open(path, fr, kn, 1, &k));
    int row;
    TRY(cell_h5_read_int(path, k, "row", &row));
    if (row < 0 || row >= r->nrow)
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s: frame %d at row %d outside the history (%d rows)",
                    path, cell_h5_name(fr, kn, (char[640]){0}, 640), i, row, r->nrow));
    hsize_t d2[2] = {nn, 3}, n = ng;
    TRY(cell_h5_read(path, k, "displacement", H5T_NATIVE_DOUBLE, 2, d2, u3));
    TRY(finite_in(path, k, "displacement", u3, 3 * nn));
    d2[0] = ng;
    d2[1] = 4;
    TRY(cell_h5_read(path, k, "stress", H5T_NATIVE_DOUBLE, 2, d2, sig));
    TRY(finite_in(path, k, "stress", sig, 4 * ng));
    for (int c = 0; c < CELL_FRAME_NGP; c++) {
      const char *fn = cell_frame_gp_field((cell_frame_gp)c)->name;
      TRY(cell_h5_read(path, k, fn, H5T_NATIVE_DOUBLE, 1, &n, gpf[c]));
      TRY(finite_in(path, k, fn, gpf[c], ng));
    }
    for (size_t j = 0; j < nn; j++) {
      u[2 * j] = u3[3 * j];
      u[2 * j + 1] = u3[3 * j + 1];
    }
    TRY(cell_record_add_frame_fields(r, row, m->nnode, (int)ng, u, sig,
                                     (const double *const *)gpf));
    CLOSE(k);
  }
done:
  CLOSE(k);
  CLOSE(fr);
  free(u3);
  free(u);
  free(sig);
  for (int c = 0; c < CELL_FRAME_NGP; c++) free(gpf[c]);
  return rc;
}

/* The rest of the state, from g/resume. */
static int read_resume_in(const char *path, hid_t g, const cell_mesh *m, cell_resume *rs)
{
  int rc = 0;
  hid_t sub = -1, stp = -1;
  int nf = 0;
  const char *const *names = cell_stage_resume_fields(&nf);
  memset(rs, 0, sizeof(*rs));
  TRY(cell_h5_open(path, g, "resume", 1, &sub));
  TRY(cell_h5_read_double(path, sub, "wall", &rs->wall));
  TRY(cell_h5_read_attr(path, sub, "dW", H5T_NATIVE_DOUBLE, 2, rs->dW));
  TRY(cell_h5_read_double(path, sub, "inc_deqps", &rs->inc_deqps));
  TRY(cell_h5_read_attr(path, sub, "control", H5T_NATIVE_INT, 2, rs->control));
  TRY(cell_h5_read_attr(path, sub, "unilateral", H5T_NATIVE_INT, 2, rs->unilateral));
  TRY(cell_h5_read_attr(path, sub, "force", H5T_NATIVE_DOUBLE, 2, rs->force));
  TRY(cell_h5_read_int(path, sub, "have_factor", &rs->have_factor));
  TRY(cell_h5_read_int(path, sub, "use_lu", &rs->use_lu));
  TRY(cell_h5_read_int(path, sub, "chol_failures", &rs->chol_failures));
  TRY(cell_h5_read_int(path, sub, "nnz", &rs->nnz));
  TRY(finite_in(path, sub, "wall", &rs->wall, 1));
  TRY(finite_in(path, sub, "dW", rs->dW, 2));
  TRY(finite_in(path, sub, "inc_deqps", &rs->inc_deqps, 1));
  TRY(finite_in(path, sub, "force", rs->force, 2));
  /* the matrix of a mesh has at most (2 x 9 neighbours x 2) entries per dof, and more than
   * none: anything else is not this run's */
  const double ndof = 2.0 * m->nnode;
  if (!(rs->nnz > 0 && rs->nnz <= 36 * (ndof + 2)))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s: nnz = %d does not fit a mesh of %d nodes", path,
                  cell_h5_name(sub, "nnz", (char[640]){0}, 640), rs->nnz, m->nnode));
  rs->ndof = 2 * m->nnode;
  hsize_t n = (hsize_t)rs->ndof;
  if (!(rs->du = malloc((size_t)rs->ndof * sizeof(double))))
    FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  TRY(cell_h5_read(path, sub, "du", H5T_NATIVE_DOUBLE, 1, &n, rs->du));
  TRY(finite_in(path, sub, "du", rs->du, (size_t)rs->ndof));
  const char *vn[2] = {"factor_values", "symbolic_values"};
  double **vp[2] = {&rs->factor_values, &rs->symbolic_values};
  for (int i = 0; i < 2; i++) {
    if (!cell_h5_has(sub, vn[i])) continue;
    n = (hsize_t)rs->nnz;
    if (!(*vp[i] = malloc((size_t)rs->nnz * sizeof(double))))
      FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%d matrix values)", rs->nnz));
    TRY(cell_h5_read(path, sub, vn[i], H5T_NATIVE_DOUBLE, 1, &n, *vp[i]));
    TRY(finite_in(path, sub, vn[i], *vp[i], (size_t)rs->nnz));
  }
  TRY(cell_h5_open(path, sub, "stepper", 1, &stp));
  rs->nfield = nf;
  rs->names = names;
  if (!(rs->values = malloc((size_t)nf * sizeof(double)))) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  for (int i = 0; i < nf; i++) {
    char nm[CELL_OUT_NAME_MAX];
    TRY(cell_h5_read_double(path, stp, names[i], &rs->values[i]));
    TRY(finite_in(path, stp, names[i], &rs->values[i], 1));
    snprintf(nm, sizeof(nm), "%s:nan", names[i]);
    if (H5Aexists(stp, nm) > 0) rs->values[i] = NAN;
  }
done:
  CLOSE(stp);
  CLOSE(sub);
  if (rc < 0) cell_resume_free(rs);
  return rc;
}

static int read_resume(const char *path, const char *run_id, const char *stage,
                       const cell_mesh *m, cell_stage_record *r, cell_resume *rs)
{
  int rc = 0, id;
  hid_t f = -1, g = -1;
  char file[4096 + 16], *s = NULL;
  CW_CHECK(path && run_id && stage && m && r && rs, CW_ERR_INTERNAL,
           "cell_output_read_resume: NULL argument");
  memset(r, 0, sizeof(*r));
  memset(rs, 0, sizeof(*rs));
  CW_CALL(stage_id(path, stage, &id));
  CW_CALL(cell_out_sibling(path, ".resume", file, sizeof file));
  if (access(file, F_OK) != 0) return 1;
  if ((f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT)) < 0)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: not an HDF5 file HDF5 can open", file));
  TRY(cell_h5_read_str(file, f, "program", &s));
  const int ours = !strcmp(s, "cellwork");
  free(s);
  s = NULL;
  if (!ours) FAIL(CW_ERROR(CW_ERR_INPUT, "%s: not written by cellwork", file));
  /* a checkpoint of another run on this path, or of another stage: not this one's */
  TRY(cell_h5_read_str(file, f, "run_id", &s));
  const int same_run = !strcmp(s, run_id);
  free(s);
  s = NULL;
  TRY(cell_h5_read_str(file, f, "stage_name", &s));
  if (!same_run || strcmp(s, stage)) {
    rc = 1;
    goto done;
  }
  int dims[3];
  TRY(cell_h5_read_attr(file, f, "mesh", H5T_NATIVE_INT, 3, dims));
  if (dims[0] != m->nnode || dims[1] != m->nelem || dims[2] != m->n_arc)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: a mesh of %d nodes, %d elements, %d arc nodes; the run's "
                  "has %d, %d, %d", file, dims[0], dims[1], dims[2], m->nnode, m->nelem,
                  m->n_arc));
  TRY(cell_h5_open(file, f, "stage", 1, &g));
  TRY(read_stage_in(file, g, "stage", id, r));
  if (r->nrow < 1 || (r->n_arc != 0 && r->n_arc != m->n_arc))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %d history rows, profiles of %d arc nodes (the mesh "
                  "has %d)", file, r->nrow, r->n_arc, m->n_arc));
  TRY(read_frames(file, g, m, r));
  TRY(read_checkpoint_in(file, g, stage, m, &r->ck));
  r->has_checkpoint = 1;
  TRY(read_resume_in(file, g, m, rs));
done:
  free(s);
  CLOSE(g);
  CLOSE(f);
  if (rc != 0) {
    cell_record_free(r);
    cell_resume_free(rs);
  }
  return rc;
}

int cell_output_read_resume(const char *path, const char *run_id, const char *stage,
                            const cell_mesh *m, cell_stage_record *r, cell_resume *rs)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = read_resume(path, run_id, stage, m, r, rs);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- the scene of a run, for --resume ---------------------------------------------------- */

typedef struct {
  const char *file;
  char **sets;
  int n, cap, rc;
} set_list;

static herr_t collect_set(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
  (void)info;
  set_list *l = data;
  if (l->n == l->cap) {
    int cap = l->cap ? 2 * l->cap : 64;
    char **v = realloc(l->sets, (size_t)cap * sizeof(char *));
    if (!v) return l->rc = CW_ERROR(CW_ERR_MEM, "out of memory"), -1;
    l->sets = v;
    l->cap = cap;
  }
  char *val = NULL;
  int rc = cell_h5_read_str(l->file, loc, name, &val);
  if (rc < 0) return l->rc = rc, -1;
  size_t len = strlen(name) + strlen(val) + 2;
  char *kv = malloc(len);
  if (!kv) {
    free(val);
    return l->rc = CW_ERROR(CW_ERR_MEM, "out of memory"), -1;
  }
  snprintf(kv, len, "%s=%s", name, val);
  free(val);
  l->sets[l->n++] = kv;
  return 0;
}

/* Root attribute name, one string, into buf[n]; "" when absent and not required. */
static int root_str(const char *path, hid_t f, const char *name, int required, char *buf,
                    size_t n)
{
  char *s = NULL;
  buf[0] = '\0';
  if (!required && H5Aexists(f, name) <= 0) return 0;
  CW_CALL(cell_h5_read_str(path, f, name, &s));
  snprintf(buf, n, "%s", s);
  free(s);
  return 0;
}

static int read_scene(const char *path, cell_scene *sc, char *version, size_t nv, char *from,
                      size_t nf, char *run_id, size_t nr)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  char *s = NULL;
  set_list l = {.file = path};
  TRY(cell_out_open(path, 0, &f));
  TRY(root_str(path, f, "version", 1, version, nv));
  TRY(root_str(path, f, "run_id", 0, run_id, nr));
  TRY(root_str(path, f, "restart_from", 0, from, nf));
  TRY(cell_h5_open(path, f, "scene", 1, &g));
  hsize_t idx = 0;
  if (H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_set, &l) < 0)
    FAIL(l.rc < 0 ? l.rc : H5BAD(path, f, "scene", "list the attributes of"));
  /* the effective keys, each given once: the scene as the run had it */
  if (cell_scene_load(sc, NULL, l.n, l.sets))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: /scene is not a scene this cellwork can run (the line "
                  "above: \"--set\" is /scene's attribute of that position, by name)", path));
  TRY(cell_h5_read_str(path, f, "scene_path", &s));
  snprintf(sc->path, sizeof sc->path, "%s", s);
done:
  free(s);
  for (int i = 0; i < l.n; i++) free(l.sets[i]);
  free(l.sets);
  CLOSE(g);
  CLOSE(f);
  return rc;
}

int cell_output_read_scene(const char *path, cell_scene *sc, char *version, size_t nv,
                           char *from, size_t nf, char *run_id, size_t nr)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = read_scene(path, sc, version, nv, from, nf, run_id, nr);
  cell_h5_quiet_end(&q);
  return rc;
}
