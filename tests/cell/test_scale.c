/* test_scale.c -- the radius is the unit of length (issue 13): runs at several R give the
 * same results in R units.
 *
 * The cell is meshed at unit radius and scaled (mesh.c), and every tolerance and constant
 * of the solver is relative to R or to the stiffness and force scales.  Two checks:
 *  - R = 1024 (2^10) against R = 1, bit for bit: scaling by a power of 2 is exact in
 *    floating point, so any absolute constant (a tolerance, a diagonal, a floor) shows
 *    as a difference.  Before the identity rows of the tangent were scaled like the
 *    stiffness, the axisymmetric iterates differed from the second Newton iteration on;
 *    plane strain runs the whole life (damage, probes past their peaks).
 *  - R = 1e-3 and 1e3 against R = 1, compaction and unloading: not exact (R/1e3 rounds),
 *    the same to DECIMAL_TOL (measured, below).
 * Compared: every history column but the wall time, lengths over R, forces over the
 * force unit (R sigma_y per unit thickness in plane strain, R^2 sigma_y in axisymmetry),
 * the contact pressure profiles (coordinates over R), each stage's reason and counts.
 * Silent on success; a failure prints both values and the tolerance.
 */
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

/* gmsh 4.8.4 leaks a few kB in its quad recombination once per mesh (not ours). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }

#include "cell.h"

/* R = 1e-3 and 1e3 against R = 1 in the force and length units, with solver.tol_force =
 * 1e-11: the rounding of R can move an increment's last Newton iterate across the test
 * |r| <= tol_force x the force scale, and the result by up to about that.  Measured over
 * both kinds at N = 12 and 24: 5.4e-13 (plane strain, N = 12, unloading at R = 1e-3, one
 * increment taking one iteration more), else at most 8e-14 (3e-14 in compaction).  With
 * tol_force = 1e-8 (the default before session 17) unloading differed by up to 6.8e-9. */
#define TOL_FORCE "solver.tol_force=1e-11"
#define DECIMAL_TOL 1e-11

static char dir[64];

static int setup(void **state)
{
  (void)state;
  snprintf(dir, sizeof dir, "/tmp/cellwork-scale-XXXXXX");
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
  (void)state;
  char cmd[128];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  return system(cmd) == 0 ? 0 : -1;
}

/* Run the N = 12, RD 0.85 scene of kind `kind` at radius R with `stages` into `out`, with
 * the override `extra` (NULL: none). */
static void run(const char *out, const char *kind, const char *R, const char *stages,
                const char *extra)
{
  char k[64], r[64], s[160], x[64];
  snprintf(k, sizeof k, "geometry.kind=%s", kind);
  snprintf(r, sizeof r, "geometry.radius=%s", R);
  snprintf(s, sizeof s, "run.stages=%s", stages);
  snprintf(x, sizeof x, "%s", extra ? extra : "");
  char *sets[] = {"geometry.hoop_elements=12", "compaction.rd=0.85", "cohesion.G=0.002", k, r,
                  s, x};
  cell_run_opts o = {.scene_path = "studies/default.ini", .nsets = extra ? 7 : 6, .sets = sets,
                     .out = out, .quiet = 1};
  int rc = cell_run(&o);
  if (rc != CELL_EXIT_OK) {
    print_error("%s at R = %s (%s): exit status %d\n", kind, R, stages, rc);
    fail();
  }
}

/* |x - y| over max(1, |x|) (x, y in R units): 0 for the same value. */
static double diff(double x, double y)
{
  return x == y ? 0 : fabs(x - y) / fmax(1, fabs(x));
}

/* Stage `stage` of file a (radius Ra) against file b (radius Rb), in R units, to tol;
 * exact (tol = 0): every column, the profiles and the stage's counts; else the columns of
 * values (the iteration counts may differ by one where a value moves within Newton's
 * tolerance).  Returns the largest difference. */
static double same_stage(const char *a, double Ra, const char *b, double Rb, int axi,
                         const char *stage, double tol)
{
  cell_stage_record ra, rb;
  memset(&ra, 0, sizeof ra);
  memset(&rb, 0, sizeof rb);
  assert_int_equal(cell_output_read_stage(a, stage, &ra), 0);
  assert_int_equal(cell_output_read_stage(b, stage, &rb), 0);
  if (ra.nrow != rb.nrow || strcmp(ra.reason, rb.reason) != 0) {
    print_error("%s: R = %g: %d rows, \"%s\"; R = %g: %d rows, \"%s\"\n", stage, Ra, ra.nrow,
                ra.reason, Rb, rb.nrow, rb.reason);
    fail();
  }
  double scale[CELL_H_NCOL];
  for (int c = 0; c < CELL_H_NCOL; c++) scale[c] = 1;
  const double unit = axi ? Rb / Ra * (Rb / Ra) : Rb / Ra; /* the force unit of b over a's */
  scale[CELL_H_LX] = scale[CELL_H_LY] = scale[CELL_H_A_TOP] = scale[CELL_H_A_SIDE] = Rb / Ra;
  scale[CELL_H_FX] = scale[CELL_H_FY] = unit;
  double worst = 0;
  for (int i = 0; i < ra.nrow; i++)
    for (int c = 0; c < CELL_H_NCOL; c++) {
      if (c == CELL_H_WALL) continue;
      if (tol > 0 && (c == CELL_H_ITERATIONS || c == CELL_H_CUTS)) continue;
      double x = ra.rows[(size_t)i * CELL_H_NCOL + c];
      double y = rb.rows[(size_t)i * CELL_H_NCOL + c] / scale[c];
      double d = diff(x, y);
      worst = fmax(worst, d);
      if (!(d <= tol)) {
        print_error("%s row %d column %s: %.17g at R = %g, %.17g at R = %g in R units "
                    "(tolerance %g)\n", stage, i, cell_hcol_name((cell_hcol)c), x, Ra, y, Rb,
                    tol);
        fail();
      }
    }
  if (tol == 0) {
    for (int k = 0; k < CELL_COUNT_N; k++)
      if (ra.counts[k] != rb.counts[k]) {
        print_error("%s: %s %d at R = %g, %d at R = %g\n", stage,
                    cell_step_count_name((cell_step_count)k), ra.counts[k], Ra, rb.counts[k],
                    Rb);
        fail();
      }
    size_t n = (size_t)ra.nrow * (size_t)ra.n_arc;
    for (size_t j = 0; j < n; j++) {
      const double pa[4] = {ra.top_x[j], ra.top_p[j], ra.side_y[j], ra.side_p[j]};
      const double pb[4] = {rb.top_x[j] / (Rb / Ra), rb.top_p[j], rb.side_y[j] / (Rb / Ra),
                            rb.side_p[j]};
      for (int q = 0; q < 4; q++)
        if (pa[q] != pb[q]) {
          print_error("%s profile entry %zu (%s): %.17g at R = %g, %.17g at R = %g in R "
                      "units\n", stage, j, (const char *[]){"top x", "top p", "side y",
                                                             "side p"}[q], pa[q], Ra, pb[q],
                      Rb);
          fail();
        }
    }
  }
  if (getenv("CW_TEST_VERBOSE"))
    fprintf(stderr, "%s: R = %g against %g: worst difference %.3g\n", stage, Rb, Ra, worst);
  cell_record_free(&ra);
  cell_record_free(&rb);
  return worst;
}

/* The dimensionless results (/results) of files a and b must agree to tol: every result
 * there is in R and sigma_y units (SN, ST, the side load: forces over R sigma_y in plane
 * strain, R^2 sigma_y in axisymmetry). */
static void same_results(const char *a, const char *b, double tol)
{
  static const char *const names[] = {"SN", "ST", "ST_over_SN", "springback",
                                      "side_load_after_unloading", "Rx", "Ry",
                                      "Rx_unloaded", "Ry_unloaded", "peak_compaction_stress"};
  hid_t fa = H5Fopen(a, H5F_ACC_RDONLY, H5P_DEFAULT), fb = H5Fopen(b, H5F_ACC_RDONLY, H5P_DEFAULT);
  assert_true(fa >= 0 && fb >= 0);
  int compared = 0;
  for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
    if (H5Aexists_by_name(fa, "results", names[k], H5P_DEFAULT) <= 0) continue;
    double x = NAN, y = NAN;
    hid_t ta = H5Aopen_by_name(fa, "results", names[k], H5P_DEFAULT, H5P_DEFAULT);
    hid_t tb = H5Aopen_by_name(fb, "results", names[k], H5P_DEFAULT, H5P_DEFAULT);
    assert_true(ta >= 0 && tb >= 0);
    assert_true(H5Aread(ta, H5T_NATIVE_DOUBLE, &x) >= 0 && H5Aread(tb, H5T_NATIVE_DOUBLE, &y) >= 0);
    H5Aclose(ta);
    H5Aclose(tb);
    compared++;
    if (!(diff(x, y) <= tol)) {
      print_error("/results %s: %.17g in %s, %.17g in %s (tolerance %g)\n", names[k], x, a, y,
                  b, tol);
      fail();
    }
  }
  H5Fclose(fa);
  H5Fclose(fb);
  assert_true(compared > 0);
}

static void path(char *buf, size_t n, const char *name)
{
  snprintf(buf, n, "%s/%s.h5", dir, name);
}

static const char *const LIFE[] = {"compaction", "unloading", "ejection", "probe-normal",
                                   "probe-transverse"};

/* Plane strain: the whole life at R = 1024, bit for bit; compaction and unloading at
 * R = 1e-3, 1e3 to DECIMAL_TOL. */
static void test_plane_strain(void **state)
{
  (void)state;
  char one[128], pow2[128], one_t[128], small[128], big[128];
  path(one, sizeof one, "ps-1");
  path(pow2, sizeof pow2, "ps-1024");
  path(one_t, sizeof one_t, "ps-1-tol");
  path(small, sizeof small, "ps-1e-3");
  path(big, sizeof big, "ps-1e3");
  const char *life = "compaction unloading ejection probe-normal probe-transverse";
  run(one, "plane_strain", "1", life, NULL);
  run(pow2, "plane_strain", "1024", life, NULL);
  for (int s = 0; s < 5; s++) same_stage(one, 1, pow2, 1024, 0, LIFE[s], 0);
  same_results(one, pow2, 0);
  run(one_t, "plane_strain", "1", "compaction unloading", TOL_FORCE);
  run(small, "plane_strain", "1e-3", "compaction unloading", TOL_FORCE);
  run(big, "plane_strain", "1e3", "compaction unloading", TOL_FORCE);
  for (int s = 0; s < 2; s++) {
    same_stage(one_t, 1, small, 1e-3, 0, LIFE[s], DECIMAL_TOL);
    same_stage(one_t, 1, big, 1e3, 0, LIFE[s], DECIMAL_TOL);
  }
}

/* Axisymmetric, compaction and unloading: R = 1024 bit for bit, R = 1e-3 and 1e3 to
 * DECIMAL_TOL (all with tol_force 1e-11). */
static void test_axisymmetric(void **state)
{
  (void)state;
  char one[128], pow2[128], small[128], big[128];
  path(one, sizeof one, "ax-1");
  path(pow2, sizeof pow2, "ax-1024");
  path(small, sizeof small, "ax-1e-3");
  path(big, sizeof big, "ax-1e3");
  const char *stages = "compaction unloading";
  run(one, "axisymmetric", "1", stages, TOL_FORCE);
  run(pow2, "axisymmetric", "1024", stages, TOL_FORCE);
  run(small, "axisymmetric", "1e-3", stages, TOL_FORCE);
  run(big, "axisymmetric", "1e3", stages, TOL_FORCE);
  for (int s = 0; s < 2; s++) {
    same_stage(one, 1, pow2, 1024, 1, LIFE[s], 0);
    same_stage(one, 1, small, 1e-3, 1, LIFE[s], DECIMAL_TOL);
    same_stage(one, 1, big, 1e3, 1, LIFE[s], DECIMAL_TOL);
  }
  same_results(one, pow2, 0);
  same_results(one, big, DECIMAL_TOL);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_plane_strain),
      cmocka_unit_test(test_axisymmetric),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
