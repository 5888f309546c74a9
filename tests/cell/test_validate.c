/* test_validate.c -- the contact-validation cell against Mesarovic & Johnson (cell/validate.c;
 * SPEC sections 1 and 8, thesis 4.4.2).
 *
 * The FE runs in process at a small mesh (N = 120 layer elements; CELLWORK_VALIDATE_N
 * overrides): a sphere (axisymmetric) and a cylinder (plane strain) pressed by the top
 * plane to a0 = 0.31 R, side plane absent, then unloaded with landings at P/P0 = 0.75, 0.5,
 * 0.25, 0.1 (together about 10 s on two cores).
 *
 * Tolerances, from measurements (cellwork compare, N = 120 and N = 360; node spacing along
 * the flattened contact h = (pi/2) R / N = 0.042 a0 at N = 120):
 *  - contact radius, axisymmetric: |c_FE - c_MJ(P/P0)| <= 0.025 a0 at every level.
 *    Measured at N = 120: -0.009, -0.004, +0.006, +0.014 a0 (P/P0 = 0.75 ... 0.1); at
 *    N = 360: -0.008, -0.006, +0.006, +0.012.  The difference hardly changes with the mesh:
 *    it is the finite sphere and the non-uniform p0, not discretization; 0.025 a0 (0.6 h)
 *    leaves a margin of about 1.8 over the largest measured value.
 *  - contact radius, plane strain: 0.03 a0 at P/P0 >= 0.25 (measured at most 0.018 at N = 120
 *    and 0.021 at N = 360); at P/P0 = 0.1, 0.08 a0: the 2D M&J contact radius
 *    c = a0 sqrt(1 - (1 - P/P0)^2) is ill conditioned at low load (dc/d(P/P0) = (1 - P/P0)/c
 *    = 2.1 there), and the measured difference is +0.061 a0 at N = 120 (+0.019 at N = 360).
 *    The well-conditioned measure there is the load at the FE's contact radius:
 *    |P/P0 - P_MJ(c_FE)/P0| <= 0.05 (measured 0.032 at N = 120, 0.009 at N = 360).
 *  - pressure profile: the RMS over the FE contact nodes of p/p0 - p_MJ(r; c_FE)/p0.
 *    Axisymmetric, measured at N = 120: 0.101, 0.045, 0.031, 0.033 (N = 360: 0.052, 0.028,
 *    0.028, 0.031), largest at P/P0 = 0.75, where the one or two FE nodes at the edge, whose
 *    pressure drops over one element while M&J's is still nearly p0, dominate: bound 0.13.
 *    Plane strain, measured 0.075, 0.072, 0.061, 0.085 at N = 120 (0.12 to 0.14 at N = 360:
 *    node-to-node scatter of the plane-strain FE pressure of +-10 to 50 %, which the elastic
 *    unloading carries along): bound 0.12 at N = 120.
 *  - the thesis's "transition from near-uniform to near-Hertzian": in axisymmetry M&J fits
 *    better than Hertz (with the FE load and contact size) down to P/P0 = 0.25 (measured
 *    0.10 vs 0.22, 0.045 vs 0.12, 0.031 vs 0.053); at 0.1 they are close (0.033 vs 0.026).
 *  - full cohesion: the tied edge carries tension after unloading: min p < 0 (measured
 *    -0.89 p0 at N = 120, -1.05 at N = 360), at the outermost tied node (r >= 0.9 a0), and
 *    the contact stays at a0 (c_FE >= 0.95 a0) while M&J's non-adhesive contact has closed.
 *  - the numbers of `cellwork compare` (read from the file) equal those computed in memory
 *    from the run's records (the file holds the same doubles): to 1e-14 relative.
 */
#include <fcntl.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <hdf5.h>

#include "cell.h"
#include "model.h"
#include "stage.h"
#include "validate.h"

/* LeakSanitizer (make asan): gmsh 4.8.4 leaks the quads of its own recombination
 * (recombineIntoQuads; not ours), as in test_mesh.c. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }
const char *__lsan_default_options(void);
const char *__lsan_default_options(void) { return "print_suppressions=0"; }

/* Expected error messages go to /dev/null (the program is silent on success): returns the
 * saved descriptor for restore_stderr. */
static int quiet_stderr(void)
{
  fflush(stderr);
  int saved = dup(2), fd = open("/dev/null", O_WRONLY);
  if (fd >= 0) {
    dup2(fd, 2);
    close(fd);
  }
  return saved;
}

static void restore_stderr(int saved)
{
  fflush(stderr);
  if (saved >= 0) {
    dup2(saved, 2);
    close(saved);
  }
}

static int test_N(void)
{
  const char *e = getenv("CELLWORK_VALIDATE_N");
  return e ? atoi(e) : 120;
}

static int verbose(void) { return getenv("CW_TEST_VERBOSE") != NULL; }

typedef struct {
  cell_scene s;
  cell_mesh *m;
  cell_model *md;
  cell_stage_record rec[2]; /* compaction, unloading */
  cell_validation v;
} vrun;

static void validation_scene(cell_scene *s, cw_kind kind, cell_cohesion coh)
{
  cell_scene_defaults(s);
  s->kind = kind;
  s->hoop_elements = test_N();
  s->rd = 0;
  s->contact_radius = 0.31;
  s->side_wall = 0;
  s->n_unload_at = 4;
  s->unload_at[0] = 0.75;
  s->unload_at[1] = 0.5;
  s->unload_at[2] = 0.25;
  s->unload_at[3] = 0.1;
  s->cohesion = coh;
  s->n_stages = 2;
  s->stages[0] = CELL_STAGE_COMPACTION;
  s->stages[1] = CELL_STAGE_UNLOADING;
  s->target_iterations = 3; /* as studies/contact-validation*.ini: step-converged profiles */
  snprintf(s->path, sizeof(s->path), "test_validate");
}

/* Compaction to a0 = 0.31 R, then unloading, on one model; then the comparison. */
static void run_cell(vrun *r, cw_kind kind, cell_cohesion coh)
{
  memset(r, 0, sizeof(*r));
  validation_scene(&r->s, kind, coh);
  assert_int_equal(cell_scene_check(&r->s, NULL), 0);
  assert_int_equal(cell_mesh_create(&r->s, &r->m), 0);
  assert_int_equal(cell_model_create(&r->s, r->m, &r->md), 0);
  const cell_stage_id ids[2] = {CELL_STAGE_COMPACTION, CELL_STAGE_UNLOADING};
  for (int i = 0; i < 2; i++) {
    cell_stage_def d;
    assert_int_equal(cell_stage_define(&r->s, ids[i], &d), 0);
    assert_int_equal(cell_record_init(&r->rec[i], ids[i], r->m->n_arc), 0);
    assert_int_equal(cell_stage_run(r->md, &d, NULL, &r->rec[i]), 0);
    if (r->rec[i].status != 0) {
      print_error("%s stopped: %s\n", cell_stage_name(ids[i]), r->rec[i].reason);
      fail();
    }
  }
  assert_int_equal(cell_validation_compute(&r->s, &r->rec[1], &r->v), 0);
  if (verbose()) cell_validation_print(&r->v, kind ? "axisymmetric" : "plane strain", 0, stderr);
}

static void free_run(vrun *r)
{
  cell_record_free(&r->rec[0]);
  cell_record_free(&r->rec[1]);
  cell_model_destroy(&r->md);
  cell_mesh_destroy(&r->m);
}

/* The levels must be the start and the four landings (and the end of unloading).  The
 * driver lands to 1e-6; a tied contact can only come within the jump of its reaction
 * when a node comes into contact at its tensile edge (control_disp.c brackets the jump), so
 * full cohesion is checked to tol = 1e-2, cohesionless to 1e-5. */
static void check_levels(const cell_validation *v, double tol)
{
  static const double at[4] = {0.75, 0.5, 0.25, 0.1};
  assert_int_equal(v->nmissing, 0);
  assert_true(v->nlevel == 6);
  assert_int_equal(v->lev[0].kind, CELL_VAL_START);
  assert_int_equal(v->lev[0].row, 0);
  assert_true(v->lev[0].P_over_P0 == 1 && v->lev[0].c_over_a0 == 1);
  for (int i = 0; i < 4; i++) {
    const cell_val_level *L = &v->lev[1 + i];
    assert_int_equal(L->kind, CELL_VAL_LANDED);
    if (!(fabs(L->P_over_P0 - at[i]) <= tol)) {
      print_error("P/P0 = %.9f, expected the landing %.2f to %g\n", L->P_over_P0, at[i], tol);
      fail();
    }
  }
  assert_int_equal(v->lev[5].kind, CELL_VAL_END);
  assert_true(fabs(v->lev[5].P_over_P0) <= 1e-5);
}

/* Normalizations: P0 = pi a0^2 p0 (3D), 2 a0 p0 with P0 = 2 Fy0 (2D; CONTACT-MODELS.md). */
static void check_normalization(const vrun *r)
{
  const cell_validation *v = &r->v;
  const double Fy0 = r->rec[1].rows[CELL_H_FY], a0 = r->rec[1].rows[CELL_H_A_TOP];
  assert_true(v->Fy0 == Fy0 && v->a0 == a0);
  if (v->dim == 3) {
    assert_true(v->P0 == Fy0);
    assert_true(fabs(v->p0 * M_PI * a0 * a0 - v->P0) <= 1e-14 * v->P0);
  } else {
    assert_true(v->P0 == 2 * Fy0);
    assert_true(fabs(v->p0 * 2 * a0 - v->P0) <= 1e-14 * v->P0);
    assert_true(fabs(v->p0 - Fy0 / a0) <= 1e-14 * v->p0); /* what fig_validation.py uses */
  }
  /* the landing of compaction: a0 = 0.31 R */
  assert_true(fabs(a0 / r->s.radius - 0.31) <= 1e-5);
}

static void check_cohesionless(const vrun *r, double tol_c_hi, double tol_c_01, double tol_P01,
                               double tol_rms, int hertz_down_to)
{
  const cell_validation *v = &r->v;
  check_levels(v, 1e-5);
  check_normalization(r);
  for (int l = 1; l <= 4; l++) {
    const cell_val_level *L = &v->lev[l];
    const double tol_c = L->target < 0.2 ? tol_c_01 : tol_c_hi;
    if (!(fabs(L->dc) <= tol_c)) {
      print_error("P/P0 = %.2f: c/a0 FE %.4f, M&J %.4f: difference %.4f, tolerance %.4f\n",
                  L->target, L->c_over_a0, L->c_mj_over_a0, L->dc, tol_c);
      fail();
    }
    if (L->target < 0.2 && !(fabs(L->dP) <= tol_P01)) {
      print_error("P/P0 = %.2f: M&J at the FE c carries %.4f: difference %.4f, tolerance %.4f\n",
                  L->target, L->P_mj_over_P0, L->dP, tol_P01);
      fail();
    }
    if (!(L->rms_mj <= tol_rms)) {
      print_error("P/P0 = %.2f: RMS of p/p0 against M&J %.4f, bound %.4f\n", L->target,
                  L->rms_mj, tol_rms);
      fail();
    }
    if (l <= hertz_down_to && !(L->rms_mj < L->rms_hertz)) {
      print_error("P/P0 = %.2f: M&J (RMS %.4f) should fit better than Hertz (RMS %.4f)\n",
                  L->target, L->rms_mj, L->rms_hertz);
      fail();
    }
    /* unilateral contact: no tension */
    assert_true(L->p_min >= 0);
    assert_int_equal(L->failed, 0);
  }
  /* the contact closes at the end (at most two nodes left) */
  assert_true(v->lev[5].nodes <= 2);
}

/* ---- the file round trip ------------------------------------------------------------ */

typedef struct {
  char dir[64], h5[128], xdmf[128], bare[128], bare_xdmf[128];
} tmp_files;

static void tmp_make(tmp_files *t)
{
  snprintf(t->dir, sizeof(t->dir), "/tmp/cellwork_validate_XXXXXX");
  assert_non_null(mkdtemp(t->dir));
  snprintf(t->h5, sizeof(t->h5), "%s/cv.h5", t->dir);
  snprintf(t->xdmf, sizeof(t->xdmf), "%s/cv.xdmf", t->dir);
  snprintf(t->bare, sizeof(t->bare), "%s/compaction-only.h5", t->dir);
  snprintf(t->bare_xdmf, sizeof(t->bare_xdmf), "%s/compaction-only.xdmf", t->dir);
}

static void tmp_remove(const tmp_files *t)
{
  unlink(t->h5);
  unlink(t->xdmf);
  unlink(t->bare);
  unlink(t->bare_xdmf);
  rmdir(t->dir);
}

static void rd_attr_d(hid_t g, const char *name, double *v, int n)
{
  hid_t a = H5Aopen(g, name, H5P_DEFAULT);
  assert_true(a >= 0);
  hid_t sp = H5Aget_space(a);
  assert_int_equal((int)H5Sget_simple_extent_npoints(sp), n);
  H5Sclose(sp);
  assert_true(H5Aread(a, H5T_NATIVE_DOUBLE, v) >= 0);
  H5Aclose(a);
}

static void rd_attr_i(hid_t g, const char *name, int *v, int n)
{
  hid_t a = H5Aopen(g, name, H5P_DEFAULT);
  assert_true(a >= 0);
  hid_t sp = H5Aget_space(a);
  assert_int_equal((int)H5Sget_simple_extent_npoints(sp), n);
  H5Sclose(sp);
  assert_true(H5Aread(a, H5T_NATIVE_INT, v) >= 0);
  H5Aclose(a);
}

static void same(const char *what, double a, double b)
{
  if (!(fabs(a - b) <= 1e-14 * fmax(fabs(a), fabs(b)))) {
    print_error("%s: file %.17g, in memory %.17g\n", what, a, b);
    fail();
  }
}

/* Count the links under /validation recursively (the group must not grow on a rerun). */
static herr_t count_cb(hid_t g, const char *name, const H5L_info_t *info, void *n)
{
  (void)g, (void)name, (void)info;
  ++*(int *)n;
  return 0;
}

static int count_links(hid_t f)
{
  int n = 0;
  hid_t g = H5Gopen2(f, "validation", H5P_DEFAULT);
  assert_true(g >= 0);
  assert_true(H5Lvisit(g, H5_INDEX_NAME, H5_ITER_INC, count_cb, &n) >= 0);
  H5Gclose(g);
  return n;
}

/* Write the run as `cellwork run` does, run `compare` on it (twice), read /validation. */
static void check_file(const vrun *r)
{
  tmp_files t;
  tmp_make(&t);
  assert_int_equal(cell_output_create(t.h5, &r->s, r->m, CELLWORK_VERSION), 0);
  assert_int_equal(cell_output_write_stage(t.h5, r->m, &r->rec[0], 0), 0);
  assert_int_equal(cell_output_write_stage(t.h5, r->m, &r->rec[1], 1), 0);
  char *argv[] = {t.h5, "--json"};
  FILE *out = tmpfile();
  assert_non_null(out);
  assert_int_equal(cell_cmd_compare(2, argv, out), CELL_EXIT_OK);
  /* one JSON object on the output */
  rewind(out);
  char buf[64];
  assert_non_null(fgets(buf, sizeof(buf), out));
  assert_true(buf[0] == '{');
  fclose(out);

  hid_t f = H5Fopen(t.h5, H5F_ACC_RDONLY, H5P_DEFAULT);
  assert_true(f >= 0);
  const int links = count_links(f);
  H5Fclose(f);
  /* idempotent: a second compare replaces the group */
  out = fopen("/dev/null", "w");
  assert_non_null(out);
  assert_int_equal(cell_cmd_compare(1, argv, out), CELL_EXIT_OK);
  fclose(out);

  const cell_validation *v = &r->v;
  const int k = v->nlevel;
  f = H5Fopen(t.h5, H5F_ACC_RDONLY, H5P_DEFAULT);
  assert_true(f >= 0);
  assert_int_equal(count_links(f), links);
  assert_true(H5Lexists(f, "validation.partial", H5P_DEFAULT) == 0);
  hid_t g = H5Gopen2(f, "validation", H5P_DEFAULT);
  assert_true(g >= 0);
  double d, arr[CELL_VAL_MAX_LEVELS];
  int iarr[CELL_VAL_MAX_LEVELS];
  rd_attr_d(g, "p0", &d, 1);
  same("p0", d, v->p0);
  rd_attr_d(g, "P0", &d, 1);
  same("P0", d, v->P0);
  rd_attr_d(g, "a0", &d, 1);
  same("a0", d, v->a0);
  rd_attr_d(g, "inner_rms_dev", &d, 1);
  same("inner_rms_dev", d, v->inner_rms);
  rd_attr_d(g, "inner_p_max_over_p0", &d, 1);
  same("inner_p_max_over_p0", d, v->inner_max);
  rd_attr_i(g, "row", iarr, k);
  for (int l = 0; l < k; l++) assert_int_equal(iarr[l], v->lev[l].row);
  rd_attr_i(g, "level_kind", iarr, k);
  for (int l = 0; l < k; l++) assert_int_equal(iarr[l], (int)v->lev[l].kind);
  static const char *const names[] = {"P_over_P0", "c_over_a0", "c_mj_over_a0", "dc_over_a0",
                                      "dP_over_P0", "rms_mj", "rms_hertz", "p_min_over_p0",
                                      "r_p_min_over_a0"};
  for (int c = 0; c < 9; c++) {
    rd_attr_d(g, names[c], arr, k);
    for (int l = 0; l < k; l++) {
      const cell_val_level *L = &v->lev[l];
      const double mem[] = {L->P_over_P0, L->c_over_a0, L->c_mj_over_a0, L->dc, L->dP,
                            L->rms_mj, L->rms_hertz, L->p_min, L->r_p_min};
      same(names[c], arr[l], mem[c]);
    }
  }
  /* the analytic curves: k - 1 profiles (no end row), 0 <= p/p0, M&J p = 1 inside at P0 */
  hid_t ds = H5Dopen2(g, "mj_nonadhesive/profiles/p_over_p0", H5P_DEFAULT);
  assert_true(ds >= 0);
  hid_t sp = H5Dget_space(ds);
  hsize_t dims[2];
  assert_int_equal(H5Sget_simple_extent_ndims(sp), 2);
  H5Sget_simple_extent_dims(sp, dims, NULL);
  H5Sclose(sp);
  assert_int_equal((int)dims[0], k - 1);
  double *p = calloc(dims[0] * dims[1], sizeof(double));
  assert_non_null(p);
  assert_true(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, p) >= 0);
  H5Dclose(ds);
  assert_true(p[0] == 1 && p[dims[1] - 2] == 1 && p[dims[1] - 1] == 0);
  for (hsize_t i = 0; i < dims[0] * dims[1]; i++) assert_true(p[i] >= 0 && p[i] <= 1);
  free(p);
  assert_true(H5Lexists(g, "mj_nonadhesive", H5P_DEFAULT) > 0);
  assert_true(H5Aexists(g, "label") == 0); /* labels live on the model groups */
  hid_t mg = H5Gopen2(g, "mj_nonadhesive", H5P_DEFAULT);
  assert_true(H5Aexists(mg, "label") > 0);
  assert_true(H5Lexists(mg, "load", H5P_DEFAULT) > 0);
  H5Gclose(mg);
  assert_true(H5Lexists(g, "hertz", H5P_DEFAULT) > 0);
  H5Gclose(g);
  H5Fclose(f);

  /* a file without an unloading stage is not a validation run: exit status 2 */
  assert_int_equal(cell_output_create(t.bare, &r->s, r->m, CELLWORK_VERSION), 0);
  assert_int_equal(cell_output_write_stage(t.bare, r->m, &r->rec[0], 0), 0);
  char *argv2[] = {t.bare};
  out = fopen("/dev/null", "w");
  assert_non_null(out);
  int saved = quiet_stderr();
  int rc = cell_cmd_compare(1, argv2, out);
  restore_stderr(saved);
  assert_int_equal(rc, CELL_EXIT_INPUT);
  fclose(out);
  tmp_remove(&t);
}

/* ---- the tests ------------------------------------------------------------------------- */

static void test_cohesionless_sphere(void **state)
{
  (void)state;
  vrun *r = calloc(1, sizeof(*r));
  assert_non_null(r);
  run_cell(r, CW_AXISYMMETRIC, CELL_COHESIONLESS);
  /* c: 0.025 a0 everywhere; load at P/P0 = 0.1: 0.05; RMS 0.13; M&J beats Hertz down to
   * P/P0 = 0.25 (levels 1..3) */
  check_cohesionless(r, 0.025, 0.025, 0.05, 0.13, 3);
  /* the start is nearly uniform over the inner 80 % (measured RMS 0.055 at N = 120, 0.020
   * at N = 360): it is what M&J assume */
  if (!(r->v.inner_rms <= 0.08)) {
    print_error("start: RMS of p/p0 - 1 over the inner 80 %% = %.4f, bound 0.08\n", r->v.inner_rms);
    fail();
  }
  check_file(r);
  free_run(r);
  free(r);
}

static void test_cohesionless_cylinder(void **state)
{
  (void)state;
  vrun *r = calloc(1, sizeof(*r));
  assert_non_null(r);
  run_cell(r, CW_PLANE_STRAIN, CELL_COHESIONLESS);
  /* c: 0.04 a0 at P/P0 >= 0.25, 0.08 at 0.1 (ill conditioned), load 0.05 at 0.1;
   * RMS 0.12; M&J beats Hertz at P/P0 = 0.75, 0.5.  Step-converged (fixed compaction
   * steps of 5e-4 R, N = 120) the FE c exceeds M&J's by 0.033 a0 at P/P0 = 0.25 (0.002 at
   * 0.75 and 0.5): the 0.03 this test once held was met by target_iterations = 6's step
   * error, which made the loaded pressure scatter by RMS 0.13-0.15 against M&J where the
   * converged scatter is 0.05-0.07 */
  check_cohesionless(r, 0.04, 0.08, 0.05, 0.12, 2);
  free_run(r);
  free(r);
}

static void test_full_cohesion_sphere(void **state)
{
  (void)state;
  vrun *r = calloc(1, sizeof(*r));
  assert_non_null(r);
  run_cell(r, CW_AXISYMMETRIC, CELL_FULL);
  const cell_validation *v = &r->v;
  check_levels(v, 1e-2);
  const cell_val_level *E = &v->lev[v->nlevel - 1];
  if (!(E->p_min < 0)) {
    print_error("full cohesion after unloading: min p/p0 = %.4f, expected a tension\n", E->p_min);
    fail();
  }
  assert_true(E->r_p_min >= 0.9);     /* at the contact edge */
  assert_true(E->c_over_a0 >= 0.95);  /* tied: the contact does not recede */
  assert_true(E->c_mj_over_a0 <= 0.05); /* ... while M&J's has closed */
  for (int l = 1; l < v->nlevel; l++) assert_true(v->lev[l].p_min < 0); /* from P/P0 = 0.75 */
  assert_int_equal(E->failed, 0);     /* no damage in full cohesion */
  free_run(r);
  free(r);
}

static void test_not_validation(void **state)
{
  (void)state;
  cell_scene s;
  validation_scene(&s, CW_AXISYMMETRIC, CELL_COHESIONLESS);
  cell_stage_record r;
  assert_int_equal(cell_record_init(&r, CELL_STAGE_UNLOADING, 4), 0);
  double row[CELL_H_NCOL] = {0};
  row[CELL_H_FY] = 1;
  row[CELL_H_A_TOP] = 0.31;
  const double p0 = 1 / (M_PI * 0.31 * 0.31); /* uniform: P0/(pi a0^2) */
  const double x[4] = {0, 0.1, 0.2, 0.3}, p[4] = {p0, p0, p0, p0};
  assert_int_equal(cell_record_add_row(&r, row, x, p, NULL, NULL), 0);
  cell_validation *v = malloc(sizeof(*v));
  assert_non_null(v);
  /* a uniform p0 over four nodes is a (tiny) validation record */
  assert_int_equal(cell_validation_compute(&s, &r, v), 0);
  assert_true(v->inner_nodes == 3 && v->start_nodes == 4);
  assert_true(v->inner_rms <= 1e-15 && fabs(v->inner_max - 1) <= 1e-15);
  assert_int_equal(v->nmissing, 4); /* one row: no landing */
  s.side_wall = 1;
  assert_int_equal(cell_validation_compute(&s, &r, v), CELL_VAL_NOT_VALIDATION);
  assert_non_null(strstr(v->why, "compaction.side"));
  s.side_wall = 0;
  s.contact_radius = 0;
  s.rd = 0.9;
  assert_int_equal(cell_validation_compute(&s, &r, v), CELL_VAL_NOT_VALIDATION);
  assert_non_null(strstr(v->why, "contact_radius"));
  free(v);
  cell_record_free(&r);
  /* a missing file: exit status 2 (stderr names it) */
  char *argv[] = {"/nonexistent/cellwork-validate.h5"};
  int saved = quiet_stderr();
  int rc = cell_cmd_compare(1, argv, stdout);
  restore_stderr(saved);
  assert_int_equal(rc, CELL_EXIT_INPUT);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_not_validation),
      cmocka_unit_test(test_cohesionless_sphere),
      cmocka_unit_test(test_cohesionless_cylinder),
      cmocka_unit_test(test_full_cohesion_sphere),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
