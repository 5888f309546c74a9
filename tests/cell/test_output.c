/* test_output.c -- the HDF5 output file, its XDMF companion and the reader commands
 * (cell/output_*.c, cell/xdmf.c, cell/record.c).
 *
 * A hand-made 3 x 3-node mesh (4 quads, 3 arc nodes), two stage records filled with
 * high-entropy values (a fixed-seed generator), results with undefined entries.  The file
 * is read back with the C readers, with h5py (/usr/bin/python3; the python3 on PATH may
 * lack it), h5dump and xmllint.  Every expected error is provoked and its message
 * checked; stderr is captured so that the program is silent on success.
 */
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <setjmp.h>
#include <cmocka.h>

#include <hdf5.h>

#include "cw_err.h"
#include "output.h"

#define PY "/usr/bin/python3"

/* ---- fixture ------------------------------------------------------------------------ */

typedef struct {
  char dir[256];
  cell_scene scene;
  cell_mesh mesh;
  double X[18];
  int conn[16], eset[4], arc[3], axis_x[3], axis_y[3], layer[2];
  cell_stage_record rec[2]; /* compaction (5 rows, 2 frames, checkpoint), unloading */
  cell_results res;
} fixture;

/* A reproducible generator of "high-entropy" doubles in [0, 1). */
static double rnd(uint64_t *x)
{
  *x = *x * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*x >> 11) * 0x1.0p-53;
}

static void path_in(const fixture *fx, const char *name, char *buf, size_t n)
{
  snprintf(buf, n, "%s/%s", fx->dir, name);
}

/* Fill a record: nrow rows, profiles with zeros and x decreasing along the arc (so the
 * profile command must sort), frames at the first and last rows, an optional checkpoint. */
static void make_record(cell_stage_record *r, cell_stage_id id, int nrow, const cell_mesh *m,
                        uint64_t seed, int with_ck)
{
  uint64_t x = seed;
  int na = m->n_arc, nn = m->nnode, ng = 4 * m->nelem;
  assert_int_equal(cell_record_init(r, id, na), 0);
  for (int i = 0; i < nrow; i++) {
    double row[CELL_H_NCOL], tx[3], tp[3], sy[3], sp[3];
    for (int c = 0; c < CELL_H_NCOL; c++) row[c] = rnd(&x) * (c + 1);
    row[CELL_H_INCREMENT] = i;
    for (int k = 0; k < na; k++) {
      tx[k] = 0.9 - 0.3 * k + 0.01 * rnd(&x);
      tp[k] = (k == 1 && i % 2 == 0) ? 0.0 : 0.1 + rnd(&x);
      sy[k] = 0.2 + 0.3 * k + 0.01 * rnd(&x);
      sp[k] = k == 0 ? 0.0 : -0.5 + rnd(&x);
    }
    assert_int_equal(cell_record_add_row(r, row, tx, tp, sy, sp), 0);
  }
  double u[18], sig[64];
  mat_state gp[16];
  for (int fr = 0; fr < 2; fr++) {
    for (int i = 0; i < 2 * nn; i++) u[i] = rnd(&x) - 0.5;
    for (int i = 0; i < 4 * ng; i++) sig[i] = 3.0 * rnd(&x) - 1.5;
    memset(gp, 0, sizeof(gp));
    for (int i = 0; i < ng; i++) {
      gp[i].eqps = rnd(&x);
      gp[i].omega = rnd(&x);
      gp[i].D = 0.5 * rnd(&x);
    }
    assert_int_equal(cell_record_add_frame(r, fr ? nrow - 1 : 0, nn, ng, u, sig, gp), 0);
  }
  if (with_ck) {
    cell_checkpoint *ck = &r->ck;
    assert_int_equal(cell_checkpoint_alloc(ck, nn, m->nelem, na), 0);
    for (int i = 0; i < 2 * nn; i++) ck->u[i] = rnd(&x) - 0.5;
    for (int i = 0; i < 4 * ng; i++) ck->sig[i] = rnd(&x) * 7.0 - 3.0;
    for (int i = 0; i < ng; i++) {
      mat_state *s = &ck->gp[i];
      for (int k = 0; k < 4; k++) s->cpinv[k] = 1.0 + rnd(&x) * 1e-3;
      s->eqps = rnd(&x);
      s->omega = rnd(&x);
      s->upl = rnd(&x) * 1e-4;
      s->D = rnd(&x) * 0.9;
      s->Dv = s->D * 0.99;
      s->eta = rnd(&x) - 0.5;
      s->failed = i % 3 == 0;
    }
    for (int e = 0; e < m->nelem; e++) ck->efailed[e] = (unsigned char)(e % 2);
    for (int k = 0; k < na; k++) {
      ck->tied[0][k] = (unsigned char)(k != 1);
      ck->tied[1][k] = (unsigned char)(k == 2);
    }
    ck->W[0] = -0.123456789012345678;
    ck->W[1] = 1e-300;
    ck->time = 0.1 + rnd(&x);
    ck->damage_on = 1;
    ck->F_start[0] = rnd(&x);
    ck->F_start[1] = -rnd(&x);
    r->has_checkpoint = 1;
  }
  r->increments = nrow - 1;
  r->iterations = 3 * nrow + 1;
  r->cuts = 2;
  r->factorizations = 17;
  r->symbolic = 1;
  r->t_assembly = rnd(&x);
  r->t_factor = rnd(&x);
  r->t_solve = rnd(&x);
  r->t_wall = 1.0 + rnd(&x);
}

static int setup(void **state)
{
  fixture *fx = calloc(1, sizeof(*fx));
  if (!fx) return -1;
  snprintf(fx->dir, sizeof(fx->dir), "%s/cw_output_XXXXXX",
           getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
  if (!mkdtemp(fx->dir)) return -1;

  cell_scene_defaults(&fx->scene);
  fx->scene.hoop_elements = 2;
  snprintf(fx->scene.path, sizeof(fx->scene.path), "studies/sc\xc3\xa8ne \"q\"\\b.ini");

  /* 3 x 3 nodes, node (i, j) = 3 j + i at (0.5 i + 0.01 j, 0.5 j): 4 quads, CCW. */
  cell_mesh *m = &fx->mesh;
  for (int j = 0; j < 3; j++)
    for (int i = 0; i < 3; i++) {
      fx->X[2 * (3 * j + i)] = 0.5 * i + 0.01 * j;
      fx->X[2 * (3 * j + i) + 1] = 0.5 * j;
    }
  for (int j = 0; j < 2; j++)
    for (int i = 0; i < 2; i++) {
      int e = 2 * j + i, n0 = 3 * j + i;
      int c[4] = {n0, n0 + 1, n0 + 4, n0 + 3};
      memcpy(fx->conn + 4 * e, c, sizeof(c));
      fx->eset[e] = i; /* the right column is the "layer" */
    }
  int arc[3] = {2, 5, 8}, ax[3] = {0, 1, 2}, ay[3] = {0, 3, 6}, layer[2] = {1, 3};
  memcpy(fx->arc, arc, sizeof(arc));
  memcpy(fx->axis_x, ax, sizeof(ax));
  memcpy(fx->axis_y, ay, sizeof(ay));
  memcpy(fx->layer, layer, sizeof(layer));
  *m = (cell_mesh){.nnode = 9, .nelem = 4, .X = fx->X, .conn = fx->conn, .eset = fx->eset,
                   .n_arc = 3, .arc = fx->arc, .n_axis_x = 3, .axis_x = fx->axis_x,
                   .n_axis_y = 3, .axis_y = fx->axis_y, .n_layer = 2, .layer = fx->layer,
                   .radius = 1.0, .thickness = 0.5};

  make_record(&fx->rec[0], CELL_STAGE_COMPACTION, 5, m, 12345, 1);
  snprintf(fx->rec[0].reason, sizeof(fx->rec[0].reason), "target RD reached");
  make_record(&fx->rec[1], CELL_STAGE_UNLOADING, 3, m, 999, 0);
  fx->rec[1].status = 1;
  snprintf(fx->rec[1].reason, sizeof(fx->rec[1].reason),
           "no convergence at \"min step\"\tafter 12 iterations");

  fx->res = (cell_results){.SN = 0.0123456789, .has_SN = 1, .has_ST = 0, .ST = NAN,
                           .has_ratio = 0, .ST_over_SN = NAN, .springback = 0.0456,
                           .has_springback = 1, .side_load_after_unloading = 0.25,
                           .has_side_load = 1, .Rx = 0.3, .Ry = 0.7, .has_R = 1,
                           .has_R_unloaded = 0, .failed_layer_elements = 3,
                           .peak_compaction_stress = 2.875, .has_peak_stress = 1};
  *state = fx;
  return 0;
}

static int teardown(void **state)
{
  fixture *fx = *state;
  cell_record_free(&fx->rec[0]);
  cell_record_free(&fx->rec[1]);
  char cmd[512];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", fx->dir);
  if (system(cmd) != 0) fprintf(stderr, "test_output: could not remove %s\n", fx->dir);
  free(fx);
  return 0;
}

/* ---- helpers ------------------------------------------------------------------------ */

/* Every HDF5 object opened by the output module must be closed again. */
static void assert_no_open_objects(void)
{
  ssize_t n = H5Fget_obj_count((hid_t)H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (n != 0) fail_msg("%zd HDF5 objects left open (expected 0)", n);
}

/* stderr captured into a file of the fixture's directory. */
typedef struct {
  int saved;
  char path[300];
} capture;

static void capture_begin(capture *c, const fixture *fx)
{
  fflush(stderr);
  path_in(fx, "stderr.txt", c->path, sizeof(c->path));
  int fd = open(c->path, O_CREAT | O_TRUNC | O_WRONLY, 0600);
  assert_true(fd >= 0);
  c->saved = dup(2);
  assert_true(c->saved >= 0);
  dup2(fd, 2);
  close(fd);
}

static char *slurp(const char *path)
{
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = calloc((size_t)n + 1, 1);
  if (s && fread(s, 1, (size_t)n, f) != (size_t)n) s[0] = '\0';
  fclose(f);
  return s;
}

/* Restore stderr; the captured text, malloc'd. */
static char *capture_end(capture *c)
{
  fflush(stderr);
  dup2(c->saved, 2);
  close(c->saved);
  char *s = slurp(c->path);
  assert_non_null(s);
  return s;
}

static void assert_contains(const char *text, const char *what, const char *context)
{
  if (!strstr(text, what))
    fail_msg("%s: expected the text to contain [%s], got:\n%s", context, what, text);
}

static void assert_silent(char *err, const char *context)
{
  if (err[0]) fail_msg("%s: expected no message on stderr, got:\n%s", context, err);
  free(err);
}

/* Run a Python script (with h5py) with arguments; its exit status. */
static int run_py(const fixture *fx, const char *script, const char *args)
{
  char sp[300], cmd[2048];
  path_in(fx, "check.py", sp, sizeof(sp));
  FILE *f = fopen(sp, "w");
  assert_non_null(f);
  fputs(script, f);
  fclose(f);
  snprintf(cmd, sizeof(cmd), PY " '%s' %s", sp, args);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Write the whole file: create, both stages, results; silently. */
static void write_all(const fixture *fx, const char *path, int nstages, int results)
{
  capture c;
  capture_begin(&c, fx);
  int rc = cell_output_create(path, &fx->scene, &fx->mesh, "0.1.0-test");
  for (int i = 0; i < nstages && rc == 0; i++)
    rc = cell_output_write_stage(path, &fx->mesh, &fx->rec[i], i);
  if (rc == 0 && results) rc = cell_output_write_results(path, &fx->res);
  char *err = capture_end(&c);
  if (rc != 0) fail_msg("writing %s: rc = %d (expected 0), stderr:\n%s", path, rc, err);
  assert_silent(err, "writing the file");
  assert_no_open_objects();
}

/* A command's stdout into a malloc'd string; *status its exit status; stderr in *err. */
static char *run_cmd(const fixture *fx, int which, const char *path, const char *stage,
                     int json_or_inc, int side, int *status, char **err)
{
  char *buf = NULL;
  size_t len = 0;
  FILE *o = open_memstream(&buf, &len);
  assert_non_null(o);
  capture c;
  capture_begin(&c, fx);
  if (which == 0) *status = cell_cmd_info(path, json_or_inc, o);
  else if (which == 1) *status = cell_cmd_history(path, stage, o);
  else *status = cell_cmd_profile(path, stage, json_or_inc, side, o);
  *err = capture_end(&c);
  fclose(o);
  assert_no_open_objects();
  return buf;
}

static int bits_equal(double a, double b) { return memcmp(&a, &b, sizeof(a)) == 0; }

static void assert_bits(double got, double want, const char *what, int i)
{
  if (!bits_equal(got, want))
    fail_msg("%s[%d]: read %.17g, wrote %.17g (expected bit-for-bit equal)", what, i, got, want);
}

/* ---- record helpers ------------------------------------------------------------------- */

static void test_hcol_names(void **state)
{
  (void)state;
  static const char *const want[CELL_H_NCOL] = {
      "increment", "time",     "Lx",        "Ly",     "RD",         "Fx",   "Fy",  "a_top",
      "a_side",    "tied_top", "tied_side", "failed", "iterations", "cuts", "wall"};
  for (int c = 0; c < CELL_H_NCOL; c++) assert_string_equal(cell_hcol_name((cell_hcol)c), want[c]);
  assert_null(cell_hcol_name(CELL_H_NCOL));
  assert_null(cell_hcol_name((cell_hcol)-1));
}

static void test_record_growth(void **state)
{
  fixture *fx = *state;
  cell_stage_record r;
  assert_int_equal(cell_record_init(&r, CELL_STAGE_EJECTION, 3), 0);
  for (int i = 0; i < 100; i++) {
    double row[CELL_H_NCOL], p[3] = {i, i + 0.5, -i};
    for (int c = 0; c < CELL_H_NCOL; c++) row[c] = 100.0 * i + c;
    assert_int_equal(cell_record_add_row(&r, row, p, p, NULL, p), 0);
  }
  assert_int_equal(r.nrow, 100);
  assert_true(r.cap >= 100);
  for (int i = 0; i < 100; i++) {
    for (int c = 0; c < CELL_H_NCOL; c++)
      assert_true(r.rows[i * CELL_H_NCOL + c] == 100.0 * i + c);
    assert_true(r.top_p[3 * i + 1] == i + 0.5);
    assert_true(r.side_y[3 * i + 2] == 0.0); /* NULL profile: zeros */
    assert_true(r.side_p[3 * i + 2] == -i);
  }
  /* A frame outside the history is refused with a message. */
  double u[18] = {0}, sig[64] = {0};
  mat_state gp[16];
  memset(gp, 0, sizeof(gp));
  capture c;
  capture_begin(&c, fx);
  int rc = cell_record_add_frame(&r, 100, 9, 16, u, sig, gp);
  char *err = capture_end(&c);
  assert_int_equal(rc, CW_ERR_INTERNAL);
  assert_contains(err, "row 100 outside the history (100 rows)", "add_frame");
  free(err);
  for (int k = 0; k < 9; k++) assert_int_equal(cell_record_add_frame(&r, k, 9, 16, u, sig, gp), 0);
  assert_int_equal(r.nframe, 9);
  cell_record_free(&r);
  assert_null(r.rows);
  assert_int_equal(r.nframe, 0);

  /* Checkpoint copy is deep and exact. */
  cell_checkpoint cp;
  const cell_checkpoint *ck = &fx->rec[0].ck;
  assert_int_equal(cell_checkpoint_copy(&cp, ck), 0);
  assert_true(cp.u != ck->u);
  assert_memory_equal(cp.u, ck->u, 2 * 9 * sizeof(double));
  assert_memory_equal(cp.gp, ck->gp, 16 * sizeof(mat_state));
  assert_memory_equal(cp.sig, ck->sig, 64 * sizeof(double));
  assert_memory_equal(cp.tied[1], ck->tied[1], 3);
  assert_true(bits_equal(cp.W[1], ck->W[1]) && cp.damage_on == 1);
  cell_checkpoint_free(&cp);
  assert_null(cp.u);

  /* Scalars set before the arrays are allocated are kept. */
  cell_checkpoint k2;
  memset(&k2, 0, sizeof(k2));
  k2.F_start[1] = 0.75;
  k2.time = 2.5;
  assert_int_equal(cell_checkpoint_alloc(&k2, 9, 4, 3), 0);
  assert_true(k2.F_start[1] == 0.75 && k2.time == 2.5 && k2.ngp == 16 && k2.gp[15].eqps == 0);
  cell_checkpoint_free(&k2);
}

/* ---- writing and reading back ------------------------------------------------------- */

static void test_roundtrip(void **state)
{
  fixture *fx = *state;
  char path[300];
  path_in(fx, "run.h5", path, sizeof(path));
  write_all(fx, path, 2, 1);

  /* read_stage: history, profiles and counters exactly. */
  for (int s = 0; s < 2; s++) {
    const cell_stage_record *w = &fx->rec[s];
    cell_stage_record r;
    assert_int_equal(cell_output_read_stage(path, cell_stage_name(w->id), &r), 0);
    assert_no_open_objects();
    assert_int_equal(r.id, w->id);
    assert_int_equal(r.nrow, w->nrow);
    assert_int_equal(r.n_arc, 3);
    for (int i = 0; i < w->nrow * CELL_H_NCOL; i++) assert_bits(r.rows[i], w->rows[i], "rows", i);
    for (int i = 0; i < w->nrow * 3; i++) {
      assert_bits(r.top_x[i], w->top_x[i], "top_x", i);
      assert_bits(r.top_p[i], w->top_p[i], "top_p", i);
      assert_bits(r.side_y[i], w->side_y[i], "side_y", i);
      assert_bits(r.side_p[i], w->side_p[i], "side_p", i);
    }
    assert_int_equal(r.status, w->status);
    assert_string_equal(r.reason, w->reason);
    assert_int_equal(r.increments, w->increments);
    assert_int_equal(r.iterations, w->iterations);
    assert_int_equal(r.cuts, w->cuts);
    assert_int_equal(r.factorizations, w->factorizations);
    assert_int_equal(r.symbolic, w->symbolic);
    assert_bits(r.t_assembly, w->t_assembly, "t_assembly", 0);
    assert_bits(r.t_wall, w->t_wall, "t_wall", 0);
    assert_int_equal(r.nframe, 0);
    assert_int_equal(r.has_checkpoint, 0);
    cell_record_free(&r);
  }
  cell_stage_record r;
  assert_int_equal(cell_output_read_stage(path, "ejection", &r), 1); /* absent: not an error */
  assert_no_open_objects();

  /* The checkpoint, bit for bit. */
  cell_checkpoint ck;
  const cell_checkpoint *w = &fx->rec[0].ck;
  assert_int_equal(cell_output_read_checkpoint(path, "compaction", &fx->mesh, &ck), 0);
  assert_no_open_objects();
  assert_int_equal(ck.nnode, 9);
  assert_int_equal(ck.nelem, 4);
  assert_int_equal(ck.ngp, 16);
  assert_int_equal(ck.n_arc, 3);
  for (int i = 0; i < 18; i++) assert_bits(ck.u[i], w->u[i], "u", i);
  for (int i = 0; i < 64; i++) assert_bits(ck.sig[i], w->sig[i], "sig", i);
  for (int i = 0; i < 16; i++) {
    const mat_state *a = &ck.gp[i], *b = &w->gp[i];
    for (int k = 0; k < 4; k++) assert_bits(a->cpinv[k], b->cpinv[k], "gp.cpinv", 4 * i + k);
    assert_bits(a->eqps, b->eqps, "gp.eqps", i);
    assert_bits(a->omega, b->omega, "gp.omega", i);
    assert_bits(a->upl, b->upl, "gp.upl", i);
    assert_bits(a->D, b->D, "gp.D", i);
    assert_bits(a->Dv, b->Dv, "gp.Dv", i);
    assert_bits(a->eta, b->eta, "gp.eta", i);
    assert_int_equal(a->failed, b->failed);
  }
  assert_memory_equal(ck.efailed, w->efailed, 4);
  assert_memory_equal(ck.tied[0], w->tied[0], 3);
  assert_memory_equal(ck.tied[1], w->tied[1], 3);
  for (int k = 0; k < 2; k++) {
    assert_bits(ck.W[k], w->W[k], "W", k);
    assert_bits(ck.F_start[k], w->F_start[k], "F_start", k);
  }
  assert_bits(ck.time, w->time, "time", 0);
  assert_int_equal(ck.damage_on, w->damage_on);
  cell_checkpoint_free(&ck);

  /* A restart needs the same mesh; a stage without checkpoint says so. */
  cell_mesh other = fx->mesh;
  other.nnode = 8;
  capture c;
  capture_begin(&c, fx);
  int rc1 = cell_output_read_checkpoint(path, "compaction", &other, &ck);
  int rc2 = cell_output_read_checkpoint(path, "unloading", &fx->mesh, &ck);
  int rc3 = cell_output_read_checkpoint(path, "ejection", &fx->mesh, &ck);
  char *err = capture_end(&c);
  assert_no_open_objects();
  assert_int_equal(rc1, CW_ERR_INPUT);
  assert_int_equal(rc2, CW_ERR_INPUT);
  assert_int_equal(rc3, CW_ERR_INPUT);
  assert_contains(err, "is not the run's (8, 4, 3): a restart needs the same mesh", "mesh");
  assert_contains(err, "stage \"unloading\" has no checkpoint", "no checkpoint");
  assert_contains(err, "no stage \"ejection\" (stages in the file: compaction, unloading)",
                  "no stage");
  free(err);
  assert_null(ck.u);
}

/* The layout, as h5py and h5dump see it. */
static void test_layout_h5py(void **state)
{
  fixture *fx = *state;
  char path[300], args[1024];
  path_in(fx, "layout.h5", path, sizeof(path));
  write_all(fx, path, 2, 1);
  const cell_stage_record *r = &fx->rec[0];
  snprintf(args, sizeof(args), "'%s' %.17g %.17g %.17g", path,
           r->rows[4 * CELL_H_NCOL + CELL_H_RD], r->frames[1].u[3], fx->mesh.X[5]);
  static const char script[] =
      "import sys, h5py, numpy as np\n"
      "path, rd_last, u3, x5 = sys.argv[1], *map(float, sys.argv[2:])\n"
      "f = h5py.File(path, 'r')\n"
      "def attr(o, k):\n"
      "    v = o.attrs[k]\n"
      "    return v.decode() if isinstance(v, bytes) else v\n"
      "assert attr(f, 'program') == 'cellwork', f.attrs['program']\n"
      "assert attr(f, 'version') == '0.1.0-test'\n"
      "assert attr(f, 'kind') == 'plane_strain'\n"
      "sp = attr(f, 'scene_path')\n"
      "assert sp == 'studies/sc\\u00e8ne \"q\"\\\\b.ini', sp\n"
      "assert f.attrs['format_version'] == 1\n"
      "assert len(attr(f, 'created')) == 20 and attr(f, 'created').endswith('Z')\n"
      "assert attr(f['scene'], 'geometry.radius') == '1'\n"
      "assert attr(f['scene'], 'run.stages').startswith('compaction unloading')\n"
      "m = f['mesh']\n"
      "assert m['nodes'].shape == (9, 2) and m['nodes'].dtype == np.float64\n"
      "assert m['nodes'][2, 1] == x5\n"
      "assert m['elements'].shape == (4, 4) and m['elements'].dtype == np.int32\n"
      "assert list(m['elements'][3]) == [4, 5, 8, 7], m['elements'][3]\n"
      "assert list(m['element_set']) == [0, 1, 0, 1]\n"
      "assert list(m['layer']) == [1, 3]\n"
      "assert list(m['sets/arc']) == [2, 5, 8] and list(m['sets/axis_y']) == [0, 3, 6]\n"
      "assert list(m['sets/axis_x']) == [0, 1, 2]\n"
      "assert m.attrs['radius'] == 1.0 and m.attrs['thickness'] == 0.5\n"
      "assert sorted(f['stages'].keys()) == ['compaction', 'unloading'], list(f['stages'])\n"
      "s = f['stages/compaction']\n"
      "assert attr(s, 'status') == 'converged' and attr(s, 'reason') == 'target RD reached'\n"
      "assert attr(f['stages/unloading'], 'status') == 'stopped'\n"
      "assert s.attrs['order'] == 0 and f['stages/unloading'].attrs['order'] == 1\n"
      "for k in ('increments', 'iterations', 'cuts', 'factorizations', 'symbolic',\n"
      "          't_assembly', 't_factor', 't_solve', 't_wall'):\n"
      "    assert k in s.attrs, k\n"
      "h = s['history']\n"
      "assert h.shape == (5,)\n"
      "assert list(h.dtype.names) == ['increment', 'time', 'Lx', 'Ly', 'RD', 'Fx', 'Fy',\n"
      "    'a_top', 'a_side', 'tied_top', 'tied_side', 'failed', 'iterations', 'cuts', 'wall']\n"
      "assert h['RD'][-1] == rd_last, (h['RD'][-1], rd_last)\n"
      "assert list(h['increment']) == [0, 1, 2, 3, 4]\n"
      "for k in ('top_x', 'top_p', 'side_y', 'side_p'):\n"
      "    assert s['profiles'][k].shape == (5, 3), k\n"
      "assert sorted(s['frames'].keys()) == ['0', '1']\n"
      "fr = s['frames/1']\n"
      "assert fr.attrs['row'] == 4 and fr.attrs['increment'] == 4\n"
      "assert fr['displacement'].shape == (9, 3) and (fr['displacement'][:, 2] == 0).all()\n"
      "assert fr['displacement'][1, 1] == u3\n"
      "assert fr['stress'].shape == (16, 4)\n"
      "for k in ('eqps', 'omega', 'D'):\n"
      "    assert fr[k].shape == (16,), k\n"
      "for k in ('cell_mises', 'cell_sigma_m', 'cell_eqps', 'cell_omega', 'cell_D'):\n"
      "    assert fr[k].shape == (4,), k\n"
      "assert np.allclose(fr['cell_eqps'][:], fr['eqps'][:].reshape(4, 4).mean(axis=1))\n"
      "sg = fr['stress'][:4]\n"
      "a, b, c, d = sg[:, 0], sg[:, 1], sg[:, 2], sg[:, 3]\n"
      "q = np.sqrt(0.5 * ((a - b)**2 + (b - d)**2 + (d - a)**2) + 3 * c**2)\n"
      "assert np.isclose(fr['cell_mises'][0], q.mean())\n"
      "c = s['checkpoint']\n"
      "assert c['u'].shape == (9, 2) and c['sig'].shape == (16, 4)\n"
      "assert c['gp'].shape == (16,) and c['gp']['cpinv'].shape == (16, 4)\n"
      "assert list(c['gp'].dtype.names) == ['cpinv', 'eqps', 'omega', 'upl', 'D', 'Dv', 'eta',\n"
      "                                     'failed']\n"
      "assert list(c['tied_top']) == [1, 0, 1] and list(c['tied_side']) == [0, 0, 1]\n"
      "assert c.attrs['W'].shape == (2,) and c.attrs['damage_on'] == 1\n"
      "assert 'checkpoint' not in f['stages/unloading']\n"
      "r = f['results'].attrs\n"
      "assert 'ST' not in r and 'ST_over_SN' not in r and 'Rx_unloaded' not in r\n"
      "assert r['SN'] == 0.0123456789 and r['failed_layer_elements'] == 3 and r['Ry'] == 0.7\n"
      "def walk(name, o):\n"
      "    if isinstance(o, h5py.Dataset) and o.dtype.kind == 'f':\n"
      "        assert np.isfinite(o[()]).all(), name\n"
      "f.visititems(walk)\n"
      "assert not any('.partial' in k for k in f['stages'])\n";
  int st = run_py(fx, script, args);
  if (st != 0) fail_msg("h5py check of the layout failed (exit %d, expected 0)", st);

  char cmd[600];
  snprintf(cmd, sizeof(cmd), "h5dump -H '%s' > /dev/null 2>&1", path);
  int hs = system(cmd);
  if (hs != 0) fail_msg("h5dump -H %s: status %d, expected 0", path, hs);
}

static void test_info_json(void **state)
{
  fixture *fx = *state;
  char path[300], jpath[300], args[1024];
  path_in(fx, "info.h5", path, sizeof(path));
  write_all(fx, path, 2, 1);

  /* A scene value that needs escaping, added by hand. */
  hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT), g = H5Gopen2(f, "scene", H5P_DEFAULT);
  hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  static const char *const extra[][2] = {
      {"run.note", "q\" b\\ n\n t\t c\x01 \xc3\xa9 bad\xff"},
      {"run.n1", "+1.5"}, {"run.n2", "1e3"}, {"run.n3", "0x10"}, {"run.n4", "nan"},
      {"run.n5", "1.5 "}, {"run.n6", "-inf"}, {"run.n7", ".5"}, {"run.n8", "1e999"},
      {"run.n9", "-0.000125"}, {"run.n10", "12,3"}};
  for (size_t i = 0; i < sizeof(extra) / sizeof(extra[0]); i++) {
    hid_t a = H5Acreate2(g, extra[i][0], t, sp, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(a >= 0 && H5Awrite(a, t, &extra[i][1]) >= 0);
    H5Aclose(a);
  }
  H5Sclose(sp);
  H5Tclose(t);
  H5Gclose(g);
  H5Fclose(f);

  int status;
  char *err;
  char *out = run_cmd(fx, 0, path, NULL, 1, 0, &status, &err);
  assert_int_equal(status, 0);
  assert_silent(err, "info --json");
  path_in(fx, "info.json", jpath, sizeof(jpath));
  FILE *jf = fopen(jpath, "w");
  fputs(out, jf);
  fclose(jf);
  free(out);

  char cmd[700];
  snprintf(cmd, sizeof(cmd), PY " -c 'import json,sys; json.load(sys.stdin)' < '%s'", jpath);
  int js = system(cmd);
  if (js != 0) fail_msg("python json.load rejected the output of info --json (status %d)", js);

  const cell_stage_record *r0 = &fx->rec[0], *r1 = &fx->rec[1];
  snprintf(args, sizeof(args), "'%s' %.17g %.17g %.17g", jpath,
           r0->rows[4 * CELL_H_NCOL + CELL_H_FY], r1->rows[2 * CELL_H_NCOL + CELL_H_WALL],
           r0->t_wall);
  static const char script[] =
      "import sys, json\n"
      "j = json.load(open(sys.argv[1], encoding='utf-8'))\n"
      "fy, wall1, twall = map(float, sys.argv[2:])\n"
      "assert j['version'] == '0.1.0-test'\n"
      "assert j['kind'] == 'plane_strain'\n"
      "assert j['scene_path'] == 'studies/sc\\u00e8ne \"q\"\\\\b.ini', j['scene_path']\n"
      "sc = j['scene']\n"
      "assert sc['geometry']['radius'] == 1 and isinstance(sc['geometry']['radius'], int)\n"
      "assert sc['geometry']['hoop_elements'] == 2\n"
      "assert sc['geometry']['kind'] == 'plane_strain'\n"
      "assert sc['material']['nu'] == 0.3\n"
      "assert sc['solver']['tol_force'] == 1e-5\n"
      "assert sc['compaction']['profiles_at'] == ''\n"
      "assert sc['compaction']['contact_radius'] == 'none'\n"
      "assert sc['run']['stages'].startswith('compaction unloading')\n"
      "note = sc['run']['note']\n"
      "assert note == 'q\" b\\\\ n\\n t\\t c\\x01 \\u00e9 bad\\ufffd', repr(note)\n"
      "rn = sc['run']\n"
      "assert rn['n1'] == 1.5 and rn['n2'] == 1000 and rn['n3'] == '0x10' and rn['n4'] == 'nan'\n"
      "assert rn['n5'] == '1.5 ' and rn['n6'] == '-inf' and rn['n7'] == 0.5\n"
      "assert rn['n8'] == '1e999'\n"
      "assert rn['n9'] == -0.000125 and rn['n10'] == '12,3'\n"
      "assert sc['material']['E'] == 100 and sc['solver']['max_increments'] == 5000\n"
      "assert list(sc)[:3] == ['geometry', 'material', 'compaction'], list(sc)\n"
      "assert list(j['stages']) == ['compaction', 'unloading'], list(j['stages'])\n"
      "c, u = j['stages']['compaction'], j['stages']['unloading']\n"
      "assert c['status'] == 'converged' and c['reason'] == 'target RD reached'\n"
      "assert u['status'] == 'stopped'\n"
      "assert u['reason'] == 'no convergence at \"min step\"\\tafter 12 iterations', u['reason']\n"
      "names = ['increment', 'time', 'Lx', 'Ly', 'RD', 'Fx', 'Fy', 'a_top', 'a_side',\n"
      "         'tied_top', 'tied_side', 'failed', 'iterations', 'cuts', 'wall']\n"
      "assert list(c['last']) == names, list(c['last'])\n"
      "assert c['last']['Fy'] == fy, (c['last']['Fy'], fy)\n"
      "assert c['last']['increment'] == 4 and u['last']['increment'] == 2\n"
      "assert u['last']['wall'] == wall1\n"
      "assert c['t_wall'] == twall and c['increments'] == 4 and c['rows'] == 5\n"
      "assert c['frames'] == 2 and c['has_checkpoint'] is True and u['has_checkpoint'] is False\n"
      "res = j['results']\n"
      "assert list(res) == ['SN', 'ST', 'ST_over_SN', 'springback', 'side_load_after_unloading',\n"
      "    'Rx', 'Ry', 'Rx_unloaded', 'Ry_unloaded', 'Rx_compacted', 'Ry_compacted', 'failed_layer_elements',\n"
      "    'peak_compaction_stress'], list(res)\n"
      "assert res['ST'] is None and res['ST_over_SN'] is None and res['Ry_unloaded'] is None\n"
      "assert res['SN'] == 0.0123456789 and res['springback'] == 0.0456\n"
      "assert res['failed_layer_elements'] == 3 and res['peak_compaction_stress'] == 2.875\n"
      "assert j['mesh'] == {'nnode': 9, 'nelem': 4, 'N': 2, 'n_arc': 3}, j['mesh']\n";
  int st = run_py(fx, script, args);
  if (st != 0) fail_msg("the JSON of info --json does not hold the written values (exit %d)", st);
}

static void test_info_human(void **state)
{
  fixture *fx = *state;
  char path[300];
  path_in(fx, "human.h5", path, sizeof(path));
  write_all(fx, path, 2, 1);
  int status;
  char *err, *out = run_cmd(fx, 0, path, NULL, 0, 0, &status, &err);
  assert_int_equal(status, 0);
  assert_silent(err, "info");
  assert_contains(out, "cellwork 0.1.0-test output", "info");
  assert_contains(out, "kind      plane_strain", "info");
  assert_contains(out, "N = 2 layer elements, 9 nodes, 4 elements", "info");
  assert_contains(out, "0 compaction        converged  target RD reached", "info");
  assert_contains(out, "1 unloading         stopped", "info");
  assert_contains(out, "4 increments", "info");
  char want[128], b[64];
  snprintf(b, sizeof(b), "%.17g", fx->rec[0].rows[4 * CELL_H_NCOL + CELL_H_RD]);
  double rd = strtod(b, NULL);
  /* the summary prints the shortest round-trip form: find it by parsing */
  const char *p = strstr(out, "last:  RD ");
  assert_non_null(p);
  assert_true(strtod(p + 10, NULL) == rd);
  snprintf(want, sizeof(want), "%-26s undefined", "ST");
  assert_contains(out, want, "info");
  assert_contains(out, "failed_layer_elements      3", "info");
  free(out);
}

static void test_history_csv(void **state)
{
  fixture *fx = *state;
  char path[300];
  path_in(fx, "hist.h5", path, sizeof(path));
  write_all(fx, path, 2, 1);
  for (int s = 0; s < 2; s++) {
    const cell_stage_record *r = &fx->rec[s];
    int status;
    char *err, *out = run_cmd(fx, 1, path, cell_stage_name(r->id), 0, 0, &status, &err);
    assert_int_equal(status, 0);
    assert_silent(err, "history");
    const char *hdr = "increment,time,Lx,Ly,RD,Fx,Fy,a_top,a_side,tied_top,tied_side,failed,"
                      "iterations,cuts,wall\n";
    if (strncmp(out, hdr, strlen(hdr)) != 0)
      fail_msg("history header: got\n%s\nexpected\n%s", out, hdr);
    char *p = out + strlen(hdr);
    for (int i = 0; i < r->nrow; i++)
      for (int c = 0; c < CELL_H_NCOL; c++) {
        char *end;
        double v = strtod(p, &end);
        assert_true(end != p);
        assert_bits(v, r->rows[i * CELL_H_NCOL + c], "history csv", i * CELL_H_NCOL + c);
        int sep = c + 1 < CELL_H_NCOL ? ',' : '\n';
        if (*end != sep)
          fail_msg("history csv row %d column %d: expected '%c' after the value", i, c, sep);
        p = end + 1;
      }
    assert_true(*p == '\0');
    free(out);
  }
}

/* The expected profile: nonzero pressures, sorted by coordinate. */
static void check_profile(const fixture *fx, const char *path, int row, int side)
{
  const cell_stage_record *r = &fx->rec[0];
  int inc = (int)r->rows[row * CELL_H_NCOL + CELL_H_INCREMENT];
  int status;
  char *err, *out = run_cmd(fx, 2, path, "compaction", inc, side, &status, &err);
  assert_int_equal(status, 0);
  assert_silent(err, "profile");
  const double *cs = (side ? r->side_y : r->top_x) + 3 * row;
  const double *ps = (side ? r->side_p : r->top_p) + 3 * row;
  double wc[3], wp[3];
  int n = 0;
  for (int k = 0; k < 3; k++)
    if (ps[k] != 0.0) {
      int j = n++;
      while (j > 0 && wc[j - 1] > cs[k]) {
        wc[j] = wc[j - 1];
        wp[j] = wp[j - 1];
        j--;
      }
      wc[j] = cs[k];
      wp[j] = ps[k];
    }
  const char *hdr = side ? "y,p\n" : "x,p\n";
  if (strncmp(out, hdr, 4) != 0) fail_msg("profile header: got [%.4s], expected [%s]", out, hdr);
  char *p = out + 4;
  for (int i = 0; i < n; i++) {
    char *end;
    assert_bits(strtod(p, &end), wc[i], "profile coordinate", i);
    assert_true(*end == ',');
    p = end + 1;
    assert_bits(strtod(p, &end), wp[i], "profile pressure", i);
    assert_true(*end == '\n');
    p = end + 1;
  }
  if (*p) fail_msg("profile: unexpected trailing rows: %s", p);
  free(out);
}

static void test_profile_csv(void **state)
{
  fixture *fx = *state;
  char path[300];
  path_in(fx, "prof.h5", path, sizeof(path));
  write_all(fx, path, 2, 1);
  for (int row = 0; row < 5; row++) {
    check_profile(fx, path, row, 0);
    check_profile(fx, path, row, 1);
  }
}

/* Every way a reader command can be asked for something that is not there: exit 2. */
static void test_missing(void **state)
{
  fixture *fx = *state;
  char path[300], bad[300], plain[300], none[300];
  path_in(fx, "missing.h5", path, sizeof(path));
  write_all(fx, path, 2, 0);
  path_in(fx, "not_hdf5.h5", bad, sizeof(bad));
  FILE *f = fopen(bad, "w");
  fputs("not an HDF5 file\n", f);
  fclose(f);
  path_in(fx, "plain.h5", plain, sizeof(plain));
  hid_t h = H5Fcreate(plain, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(h);
  path_in(fx, "nonexistent.h5", none, sizeof(none));

  struct {
    int which;
    const char *path, *stage;
    int inc, side;
    const char *msg;
  } cases[] = {
      {1, path, "ejection", 0, 0,
       "no stage \"ejection\" (stages in the file: compaction, unloading)"},
      {1, path, "../mesh", 0, 0, "no stage \"../mesh\""},
      {1, path, "/", 0, 0, "no stage \"/\""},
      {1, path, "", 0, 0, "no stage \"\""},
      {2, path, "probe-normal", 0, 0, "no stage \"probe-normal\""},
      {2, path, "compaction", 99, 0,
       "stage compaction has no increment 99 (5 rows, increments 0 to 4)"},
      {2, path, "unloading", -1, 1, "stage unloading has no increment -1"},
      {2, path, "compaction", 1, 5, "side must be 0 (top) or 1 (side), not 5"},
      {0, none, NULL, 0, 0, "nonexistent.h5: no such file"},
      {1, bad, "compaction", 0, 0, "not_hdf5.h5: not an HDF5 file"},
      {0, plain, NULL, 1, 0, "plain.h5: not a cellwork output file"},
  };
  for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
    int status;
    char *err, *out = run_cmd(fx, cases[i].which, cases[i].path, cases[i].stage, cases[i].inc,
                              cases[i].side, &status, &err);
    if (status != 2) fail_msg("case %zu: exit status %d, expected 2; stderr:\n%s", i, status, err);
    assert_contains(err, cases[i].msg, "missing");
    free(err);
    free(out);
  }
  /* results are all null when none were written */
  int status;
  char *err, *out = run_cmd(fx, 0, path, NULL, 1, 0, &status, &err);
  assert_int_equal(status, 0);
  assert_silent(err, "info without results");
  assert_contains(out, "\"SN\": null", "info without results");
  assert_contains(out, "\"failed_layer_elements\": null", "info without results");
  free(out);
}

/* NaN and Inf never reach the file, and a refused write leaves it as it was. */
static void test_nan_refused(void **state)
{
  fixture *fx = *state;
  char path[300], xpath[320];
  path_in(fx, "nan.h5", path, sizeof(path));
  write_all(fx, path, 1, 0);
  cell_stage_record *r = &fx->rec[0];

  struct {
    double *where;
    double bad;
    const char *msg;
  } cases[] = {
      {&r->rows[2 * CELL_H_NCOL + CELL_H_RD], NAN, "/stages/compaction/history[2].RD = nan"},
      {&r->frames[1].sig[37], INFINITY, "/stages/compaction/frames/1/stress[37] = inf"},
      {&r->side_p[7], -INFINITY, "/stages/compaction/profiles/side_p[7] = -inf"},
      {&r->ck.gp[5].Dv, NAN, "/stages/compaction/checkpoint/gp[5] (field 8) = nan"},
      {&r->ck.W[1], NAN, "/stages/compaction/checkpoint.W[1] = nan"},
      {&r->t_solve, NAN, "/stages/compaction.t_solve[0] = nan"},
  };
  for (size_t i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
    double keep = *cases[i].where;
    *cases[i].where = cases[i].bad;
    capture c;
    capture_begin(&c, fx);
    int rc = cell_output_write_stage(path, &fx->mesh, r, 0);
    char *err = capture_end(&c);
    *cases[i].where = keep;
    assert_no_open_objects();
    if (rc != CW_ERR_INTERNAL) fail_msg("case %zu: rc %d, expected CW_ERR_INTERNAL", i, rc);
    assert_contains(err, cases[i].msg, "NaN");
    assert_contains(err, "NaN or Inf never reaches the output file", "NaN");
    free(err);
  }
  /* the file still holds the first write, whole, and no partial group */
  cell_stage_record back;
  assert_int_equal(cell_output_read_stage(path, "compaction", &back), 0);
  assert_memory_equal(back.rows, r->rows, (size_t)r->nrow * CELL_H_NCOL * sizeof(double));
  cell_record_free(&back);
  hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  assert_true(H5Lexists(f, "stages/compaction.partial", H5P_DEFAULT) == 0);
  H5Fclose(f);

  /* Inf in the mesh, NaN in a defined result. */
  cell_mesh m = fx->mesh;
  double X[18];
  memcpy(X, m.X, sizeof(X));
  X[7] = INFINITY;
  m.X = X;
  cell_results res = fx->res;
  res.has_ST = 1; /* ST is NaN */
  capture c;
  capture_begin(&c, fx);
  path_in(fx, "nan2.h5", xpath, sizeof(xpath));
  int rc1 = cell_output_create(xpath, &fx->scene, &m, "x");
  int rc2 = cell_output_write_results(path, &res);
  char *err = capture_end(&c);
  assert_no_open_objects();
  assert_int_equal(rc1, CW_ERR_INTERNAL);
  assert_int_equal(rc2, CW_ERR_INTERNAL);
  assert_contains(err, "/mesh/nodes[7] = inf", "mesh");
  assert_contains(err, "/results.ST = nan", "results");
  free(err);
  f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  assert_true(H5Lexists(f, "results", H5P_DEFAULT) == 0);
  H5Fclose(f);
}

/* Stage by stage: a file with only the first stage is complete and readable; a stage is
 * replaced by a later write of the same name. */
static void test_partial_run(void **state)
{
  fixture *fx = *state;
  char path[300], args[700];
  path_in(fx, "partial.h5", path, sizeof(path));
  write_all(fx, path, 1, 0);
  int status;
  char *err, *out = run_cmd(fx, 0, path, NULL, 1, 0, &status, &err);
  assert_int_equal(status, 0);
  assert_silent(err, "info of a partial file");
  assert_contains(out, "\"compaction\": {\"order\": 0, \"status\": \"converged\"", "partial");
  assert_null(strstr(out, "\"unloading\": {\"order\""));
  free(out);
  out = run_cmd(fx, 1, path, "compaction", 0, 0, &status, &err);
  assert_int_equal(status, 0);
  assert_silent(err, "history of a partial file");
  free(out);

  /* Rewrite compaction with other numbers: replaced, not duplicated. */
  cell_stage_record r2;
  make_record(&r2, CELL_STAGE_COMPACTION, 2, &fx->mesh, 4242, 0);
  capture c;
  capture_begin(&c, fx);
  int rc = cell_output_write_stage(path, &fx->mesh, &r2, 0);
  err = capture_end(&c);
  assert_int_equal(rc, 0);
  assert_silent(err, "rewriting a stage");
  cell_stage_record back;
  assert_int_equal(cell_output_read_stage(path, "compaction", &back), 0);
  assert_int_equal(back.nrow, 2);
  assert_memory_equal(back.rows, r2.rows, 2 * CELL_H_NCOL * sizeof(double));
  cell_record_free(&back);
  cell_record_free(&r2);
  assert_no_open_objects();

  static const char script[] =
      "import sys, h5py\n"
      "f = h5py.File(sys.argv[1], 'r')\n"
      "assert list(f['stages']) == ['compaction'], list(f['stages'])\n"
      "assert f['stages/compaction/history'].shape == (2,)\n"
      "assert 'checkpoint' not in f['stages/compaction']\n"
      "assert 'results' not in f\n";
  snprintf(args, sizeof(args), "'%s'", path);
  int st = run_py(fx, script, args);
  if (st != 0) fail_msg("h5py check of the rewritten stage failed (exit %d)", st);
}

/* The XDMF: well-formed XML, every data item refers to an existing dataset of its shape. */
static const char xdmf_script[] =
    "import sys, os, h5py, xml.dom.minidom\n"
    "xpath, nframes = sys.argv[1], int(sys.argv[2])\n"
    "doc = xml.dom.minidom.parse(xpath)\n"
    "root = doc.documentElement\n"
    "assert root.tagName == 'Xdmf' and root.getAttribute('Version') == '3.0'\n"
    "tags = doc.getElementsByTagName\n"
    "at = lambda e, k: e.getAttribute(k)\n"
    "items = tags('DataItem')\n"
    "assert items\n"
    "here = os.path.dirname(xpath)\n"
    "files = {}\n"
    "for it in items:\n"
    "    fn, path = it.firstChild.data.strip().split(':', 1)\n"
    "    assert '/' not in fn, 'path not relative: ' + fn\n"
    "    f = files.setdefault(fn, h5py.File(os.path.join(here, fn), 'r'))\n"
    "    assert path in f, path + ' missing'\n"
    "    dims = tuple(int(d) for d in at(it, 'Dimensions').split())\n"
    "    assert f[path].shape == dims, (path, f[path].shape, dims)\n"
    "    kind = 'i' if at(it, 'NumberType') == 'Int' else 'f'\n"
    "    assert f[path].dtype.kind == kind, path\n"
    "    assert f[path].dtype.itemsize == int(at(it, 'Precision')), path\n"
    "grids = [g for g in tags('Grid') if at(g, 'GridType') == 'Uniform']\n"
    "if nframes == 0:\n"
    "    assert len(grids) == 1 and at(grids[0], 'Name') == 'mesh'\n"
    "else:\n"
    "    coll = [g for g in tags('Grid') if at(g, 'GridType') == 'Collection']\n"
    "    assert len(coll) == 1 and at(coll[0], 'CollectionType') == 'Temporal'\n"
    "    assert len(grids) == nframes, (len(grids), nframes)\n"
    "    times = [float(at(g.getElementsByTagName('Time')[0], 'Value')) for g in grids]\n"
    "    assert times == list(range(nframes)), times\n"
    "    names = [at(g, 'Name') for g in grids]\n"
    "    want = ['compaction/0', 'compaction/1', 'unloading/0', 'unloading/1'][:nframes]\n"
    "    assert names == want, names\n"
    "    for g in grids:\n"
    "        attrs = {at(a, 'Name'): (at(a, 'AttributeType'), at(a, 'Center'))\n"
    "                 for a in g.getElementsByTagName('Attribute')}\n"
    "        assert attrs['displacement'] == ('Vector', 'Node'), attrs\n"
    "        for k in ('cell_mises', 'cell_eqps', 'cell_D', 'element_set'):\n"
    "            assert attrs[k] == ('Scalar', 'Cell'), (k, attrs)\n"
    "        t = g.getElementsByTagName('Topology')[0]\n"
    "        assert at(t, 'TopologyType') == 'Quadrilateral'\n"
    "        assert at(t, 'NumberOfElements') == '4'\n"
    "        assert at(g.getElementsByTagName('Geometry')[0], 'GeometryType') == 'XY'\n";

static void check_xdmf(const fixture *fx, const char *h5, int nframes)
{
  char xpath[320], args[700], cmd[800];
  assert_int_equal(cell_output_xdmf_path(h5, xpath, sizeof(xpath)), 0);
  struct stat sb;
  if (stat(xpath, &sb) != 0) fail_msg("%s: the XDMF file does not exist", xpath);
  snprintf(cmd, sizeof(cmd), "xmllint --noout '%s' 2>&1", xpath);
  int xs = system(cmd);
  if (xs != 0) fail_msg("xmllint --noout %s: status %d (expected 0)", xpath, xs);
  snprintf(args, sizeof(args), "'%s' %d", xpath, nframes);
  int st = run_py(fx, xdmf_script, args);
  if (st != 0)
    fail_msg("XDMF check of %s failed (exit %d, %d frames expected)", xpath, st, nframes);
}

static void test_xdmf(void **state)
{
  fixture *fx = *state;
  char path[300], xp[320];
  path_in(fx, "view.h5", path, sizeof(path));
  /* after create: the mesh alone; then each stage adds its frames */
  capture c;
  capture_begin(&c, fx);
  int rc = cell_output_create(path, &fx->scene, &fx->mesh, "v");
  char *err = capture_end(&c);
  assert_int_equal(rc, 0);
  assert_silent(err, "create");
  check_xdmf(fx, path, 0);
  assert_int_equal(cell_output_write_stage(path, &fx->mesh, &fx->rec[0], 0), 0);
  check_xdmf(fx, path, 2);
  assert_int_equal(cell_output_write_stage(path, &fx->mesh, &fx->rec[1], 1), 0);
  check_xdmf(fx, path, 4);
  assert_int_equal(cell_output_write_results(path, &fx->res), 0);
  check_xdmf(fx, path, 4);
  assert_int_equal(cell_output_write_xdmf(path), 0);
  check_xdmf(fx, path, 4);
  assert_no_open_objects();

  /* companion names */
  assert_int_equal(cell_output_xdmf_path("out/a.h5", xp, sizeof(xp)), 0);
  assert_string_equal(xp, "out/a.xdmf");
  assert_int_equal(cell_output_xdmf_path("b.hdf5", xp, sizeof(xp)), 0);
  assert_string_equal(xp, "b.xdmf");
  assert_int_equal(cell_output_xdmf_path("run.out", xp, sizeof(xp)), 0);
  assert_string_equal(xp, "run.out.xdmf");
  capture_begin(&c, fx);
  rc = cell_output_xdmf_path("abcdef.h5", xp, 6);
  err = capture_end(&c);
  assert_int_equal(rc, CW_ERR_INPUT);
  assert_contains(err, "too long", "xdmf path");
  free(err);
}

static void test_copy_stage(void **state)
{
  fixture *fx = *state;
  char src[300], dst[300], other[300];
  path_in(fx, "copy_src.h5", src, sizeof(src));
  path_in(fx, "copy_dst.h5", dst, sizeof(dst));
  path_in(fx, "copy_other.h5", other, sizeof(other));
  write_all(fx, src, 2, 1);
  write_all(fx, dst, 0, 0);
  capture c;
  capture_begin(&c, fx);
  int rc = cell_output_copy_stage(src, dst, "compaction");
  char *err = capture_end(&c);
  assert_int_equal(rc, 0);
  assert_silent(err, "copy_stage");
  assert_no_open_objects();
  cell_checkpoint ck;
  assert_int_equal(cell_output_read_checkpoint(dst, "compaction", &fx->mesh, &ck), 0);
  assert_memory_equal(ck.u, fx->rec[0].ck.u, 18 * sizeof(double));
  assert_memory_equal(ck.sig, fx->rec[0].ck.sig, 64 * sizeof(double));
  cell_checkpoint_free(&ck);
  check_xdmf(fx, dst, 2);
  /* copied again: replaced */
  assert_int_equal(cell_output_copy_stage(src, dst, "compaction"), 0);

  /* a file of another mesh, a missing stage, the same file */
  cell_mesh m = fx->mesh;
  m.nelem = 3;
  m.n_layer = 1;
  capture_begin(&c, fx);
  int rc0 = cell_output_create(other, &fx->scene, &m, "v");
  int rc1 = cell_output_copy_stage(src, other, "compaction");
  int rc2 = cell_output_copy_stage(src, dst, "ejection");
  int rc3 = cell_output_copy_stage(src, src, "compaction");
  err = capture_end(&c);
  assert_no_open_objects();
  assert_int_equal(rc0, 0);
  assert_int_equal(rc1, CW_ERR_INPUT);
  assert_int_equal(rc2, CW_ERR_INPUT);
  assert_int_equal(rc3, CW_ERR_INPUT);
  assert_contains(err, "a stage is copied between files of the same mesh", "copy mesh");
  assert_contains(err, "no stage \"ejection\"", "copy stage");
  assert_contains(err, "cannot copy a stage onto its own file", "copy self");
  free(err);
}

/* Write errors: a missing directory, a stage record that does not fit the mesh. */
static void test_write_errors(void **state)
{
  fixture *fx = *state;
  char path[300], nodir[320];
  path_in(fx, "err.h5", path, sizeof(path));
  write_all(fx, path, 0, 0);
  path_in(fx, "no/such/dir/x.h5", nodir, sizeof(nodir));
  cell_mesh m = fx->mesh;
  m.n_arc = 2;
  cell_stage_record bad = fx->rec[1];
  bad.id = CELL_STAGE_COUNT;
  capture c;
  capture_begin(&c, fx);
  int rc1 = cell_output_create(nodir, &fx->scene, &fx->mesh, "v");
  int rc2 = cell_output_write_stage(path, &m, &fx->rec[0], 0);
  int rc3 = cell_output_write_stage(path, &fx->mesh, &bad, 1);
  int rc4 = cell_output_write_stage(nodir, &fx->mesh, &fx->rec[0], 0);
  cell_mesh m5 = fx->mesh;
  m5.nelem = 3;
  m5.n_layer = 1;
  cell_stage_record r5 = fx->rec[1]; /* no checkpoint: only the mesh size differs */
  int rc5 = cell_output_write_stage(path, &m5, &r5, 1);
  char *err = capture_end(&c);
  assert_no_open_objects();
  assert_int_equal(rc1, CW_ERR_IO);
  assert_int_equal(rc2, CW_ERR_INTERNAL);
  assert_int_equal(rc3, CW_ERR_INTERNAL);
  assert_int_equal(rc4, CW_ERR_INPUT);
  assert_int_equal(rc5, CW_ERR_INTERNAL);
  assert_contains(err, "the file's mesh has 9 nodes, 4 elements, the run's 9, 3", "mesh size");
  assert_contains(err, "x.h5: HDF5 could not create the file", "create");
  assert_contains(err, "record profiles have 3 arc nodes, the mesh 2", "n_arc");
  assert_contains(err, "has no name", "stage id");
  assert_contains(err, "x.h5: no such file", "write_stage");
  assert_null(strstr(err, "HDF5-DIAG")); /* HDF5's own error stack is silenced */
  free(err);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hcol_names),    cmocka_unit_test(test_record_growth),
      cmocka_unit_test(test_roundtrip),     cmocka_unit_test(test_layout_h5py),
      cmocka_unit_test(test_info_json),     cmocka_unit_test(test_info_human),
      cmocka_unit_test(test_history_csv),   cmocka_unit_test(test_profile_csv),
      cmocka_unit_test(test_missing),       cmocka_unit_test(test_nan_refused),
      cmocka_unit_test(test_partial_run),   cmocka_unit_test(test_xdmf),
      cmocka_unit_test(test_copy_stage),    cmocka_unit_test(test_write_errors),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
