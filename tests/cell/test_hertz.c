/* test_hertz.c -- the elastic cell against Hertz (issue 2): a cylinder (plane strain)
 * and a sphere (axisymmetric) pressed by the top plane to a/R = 0.05, side plane absent.
 * At the test mesh the contact size is within 2 % of Hertz at the computed load and the
 * pressure profile within 3 % of the Hertz centre pressure in RMS over the contact. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

/* gmsh 4.8.4 leaks a few kB in its quad recombination once per mesh (not ours). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }

#include "model.h"
#include "stage.h"
#include "validate.h"

/* The test mesh: N layer elements along the arc with a layer as thick as its elements
 * are wide (the layer is only mesh here: the elastic cell has no degradation zone; a
 * single element through a layer as thick as the contact is wide would not resolve the
 * Hertz field beneath the contact). */
static int test_N(void)
{
  const char *e = getenv("CELLWORK_HERTZ_N");
  return e ? atoi(e) : 720;
}

static void hertz(cw_kind kind, double tol_a, double tol_p)
{
  cell_scene s;
  cell_scene_defaults(&s);
  s.kind = kind;
  s.sigma_y = 0;
  s.hoop_elements = test_N();
  s.layer_thickness = M_PI / 2 / s.hoop_elements;
  s.side_wall = 0;
  s.rd = 0;
  s.contact_radius = 0.05;
  s.compaction_step = 0.001;
  cell_mesh *m;
  cell_model *md;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  cell_stage_def d;
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_COMPACTION, &d), 0);
  cell_stage_record r;
  assert_int_equal(cell_record_init(&r, CELL_STAGE_COMPACTION, m->n_arc), 0);
  assert_int_equal(cell_stage_run(md, &d, NULL, &r), 0);
  assert_int_equal(r.status, 0);
  cell_hertz_cmp c;
  assert_int_equal(cell_hertz_compare(&s, &r, r.nrow - 1, &c), 0);
  if (getenv("CW_TEST_VERBOSE"))
    fprintf(stderr, "%s N %d: a_fe %.5f a_H %.5f err_a %.3f %% rms_p %.3f %% of pmax, %d nodes\n",
            kind ? "sphere" : "cylinder", s.hoop_elements, c.a_fe, c.a_hertz, 100 * c.err_a,
            100 * c.rms_p, c.nodes);
  if (!(fabs(c.a_fe / s.radius - 0.05) <= 1e-6)) {
    print_error("landing: a/R = %.9f, expected 0.05 to 1e-6\n", c.a_fe / s.radius);
    fail();
  }
  if (!(fabs(c.err_a) <= tol_a)) {
    print_error("%s: contact size %.6f, Hertz %.6f at P = %.6g: error %.3g, tolerance %.3g\n",
                kind ? "sphere" : "cylinder", c.a_fe, c.a_hertz, c.P, c.err_a, tol_a);
    fail();
  }
  if (!(c.rms_p <= tol_p)) {
    print_error("%s: pressure RMS error %.3g of pmax, tolerance %.3g\n",
                kind ? "sphere" : "cylinder", c.rms_p, tol_p);
    fail();
  }
  cell_record_free(&r);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

static void test_hertz_cylinder(void **state)
{
  (void)state;
  hertz(CW_PLANE_STRAIN, 0.02, 0.03);
}

static void test_hertz_sphere(void **state)
{
  (void)state;
  hertz(CW_AXISYMMETRIC, 0.02, 0.03);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hertz_cylinder),
      cmocka_unit_test(test_hertz_sphere),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
