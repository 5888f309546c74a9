/* test_mesh.c -- the quarter-disk mesh (cell/mesh.h): for several N, R and t, an
 * all-quad conforming mesh with positive Jacobians, the exact polygonal areas, the arc
 * and the inner layer radius to 1e-14 R, sorted node sets on their lines, the layer
 * order, the core quality, the .msh export read back by gmsh, a repeated mesh identical
 * to the first; and every error path of create, write and check, with its message.
 *
 * The scene is filled by hand (no dependence on scene.c).  Silent on success; a
 * failure prints what was computed, what was expected and the tolerance.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <gmshc.h>

#include "cw_err.h"
#include "mesh.h"

static const double PI = 3.14159265358979323846;

/* LeakSanitizer (make asan): gmsh 4.8.4 leaks the quads of its own recombination
 * (recombineIntoQuads, about 56 bytes a quad; not ours).  Only that frame is
 * suppressed: a gmsh array we forgot to gmshFree is still reported. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }
const char *__lsan_default_options(void);
const char *__lsan_default_options(void) { return "print_suppressions=0"; }

#define MSG_CAP 8192

/* |got - want| <= tol, or fail printing computed, expected and tolerance. */
#define CHECK_CLOSE(what, got, want, tol)                                                  \
  do {                                                                                     \
    double g_ = (got), w_ = (want), t_ = (tol);                                            \
    if (!(fabs(g_ - w_) <= t_))                                                            \
      fail_msg("%s: computed %.17g, expected %.17g, tolerance %.3g", (what), g_, w_, t_); \
  } while (0)

/* An integer equality with both values printed. */
#define CHECK_INT(what, got, want)                                                         \
  do {                                                                                     \
    long g_ = (long)(got), w_ = (long)(want);                                              \
    if (g_ != w_) fail_msg("%s: computed %ld, expected %ld", (what), g_, w_);             \
  } while (0)

typedef struct {
  const char *name;
  int N;
  double R, t;   /* radius, layer thickness */
  int msh;       /* also write the .msh and read it back */
} mesh_case;

static void scene_for(const mesh_case *c, cell_scene *s)
{
  memset(s, 0, sizeof *s);
  s->radius = c->R;
  s->layer_thickness = c->t;
  s->hoop_elements = c->N;
  s->kind = CW_PLANE_STRAIN;
  s->core_size = 0.1;
  s->core_growth = 0.15;
}

/* Run f(arg) with stderr captured into msg (NUL-terminated). */
static int capture(int (*f)(void *), void *arg, char *msg, size_t n)
{
  fflush(stderr);
  FILE *tmp = tmpfile();
  assert_non_null(tmp);
  int saved = dup(2);
  assert_true(saved >= 0);
  assert_true(dup2(fileno(tmp), 2) >= 0);
  int rc = f(arg);
  fflush(stderr);
  assert_true(dup2(saved, 2) >= 0);
  close(saved);
  rewind(tmp);
  size_t got = fread(msg, 1, n - 1, tmp);
  msg[got] = '\0';
  fclose(tmp);
  return rc;
}

static void expect_message(const char *msg, const char *want)
{
  if (!strstr(msg, want))
    fail_msg("expected a message containing \"%s\", got \"%s\"", want, msg);
}

/* ---- independent geometry of a quad -------------------------------------------------- */

static double quad_area(const double *X, const int *c)
{
  double a2 = 0;
  for (int a = 0; a < 4; a++) {
    const double *p = X + 2 * c[a], *q = X + 2 * c[(a + 1) % 4];
    a2 += p[0] * q[1] - p[1] * q[0];
  }
  return 0.5 * a2;
}

/* The smallest det J of the bilinear map at the 2x2 Gauss points. */
static double min_detj(const double *X, const int *c)
{
  const double g = 1.0 / sqrt(3.0);
  const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
  double m = INFINITY;
  for (int q = 0; q < 4; q++) {
    double xi = (q & 1) ? g : -g, eta = (q & 2) ? g : -g, J[4] = {0, 0, 0, 0};
    for (int a = 0; a < 4; a++) {
      double dxi = 0.25 * sx[a] * (1 + sy[a] * eta), deta = 0.25 * sy[a] * (1 + sx[a] * xi);
      J[0] += X[2 * c[a]] * dxi;
      J[1] += X[2 * c[a]] * deta;
      J[2] += X[2 * c[a] + 1] * dxi;
      J[3] += X[2 * c[a] + 1] * deta;
    }
    double d = J[0] * J[3] - J[1] * J[2];
    m = d < m ? d : m;
  }
  return m;
}

/* ---- conformity ------------------------------------------------------------------------ */

typedef struct {
  int a, b;
} edge;

static int edge_cmp(const void *p, const void *q)
{
  const edge *x = p, *y = q;
  if (x->a != y->a) return x->a < y->a ? -1 : 1;
  if (x->b != y->b) return x->b < y->b ? -1 : 1;
  return 0;
}

/* Every edge in one or two elements; those in one (the boundary) on y = 0, on x = 0 or
 * joining neighbours of the arc, and exactly N + (n_axis_x - 1) + (n_axis_y - 1) of
 * them: no hanging node, no hole, no overlap. */
static void check_conformity(const cell_mesh *m, int N)
{
  size_t ne = 4 * (size_t)m->nelem;
  edge *E = malloc(sizeof(edge) * ne);
  int *on_arc = calloc((size_t)m->nnode, sizeof(int));
  assert_non_null(E);
  assert_non_null(on_arc);
  for (int e = 0; e < m->nelem; e++)
    for (int a = 0; a < 4; a++) {
      int p = m->conn[4 * e + a], q = m->conn[4 * e + (a + 1) % 4];
      E[4 * e + a].a = p < q ? p : q;
      E[4 * e + a].b = p < q ? q : p;
    }
  qsort(E, ne, sizeof(edge), edge_cmp);
  for (int k = 0; k < m->n_arc; k++) on_arc[m->arc[k]] = k + 1;
  int nbnd = 0;
  for (size_t i = 0; i < ne;) {
    size_t k = i + 1;
    while (k < ne && E[k].a == E[i].a && E[k].b == E[i].b) k++;
    if (k - i > 2) fail_msg("edge (%d, %d) in %zu elements", E[i].a, E[i].b, k - i);
    if (k - i == 1) {
      const double *p = m->X + 2 * E[i].a, *q = m->X + 2 * E[i].b;
      int axis = (p[1] == 0.0 && q[1] == 0.0) || (p[0] == 0.0 && q[0] == 0.0);
      int arc = on_arc[E[i].a] && on_arc[E[i].b] && abs(on_arc[E[i].a] - on_arc[E[i].b]) == 1;
      if (!axis && !arc)
        fail_msg("boundary edge (%d, %d) from (%g, %g) to (%g, %g) is on no boundary line "
                 "(a hanging node or a hole)", E[i].a, E[i].b, p[0], p[1], q[0], q[1]);
      nbnd++;
    }
    i = k;
  }
  CHECK_INT("boundary edges", nbnd, N + (m->n_axis_x - 1) + (m->n_axis_y - 1));
  free(on_arc);
  free(E);
}

/* ---- the mesh of one case ---------------------------------------------------------------- */

static void check_mesh(const cell_mesh *m, const mesh_case *c)
{
  const int N = c->N;
  const double R = c->R, t = c->t, Ri = R - t, dth = 0.5 * PI / N;
  CHECK_CLOSE("radius", m->radius, R, 0);
  CHECK_CLOSE("thickness", m->thickness, t, 0);
  assert_true(m->nnode > 0 && m->nelem > 0);

  /* Elements: four distinct nodes (no triangle in disguise), in range, positive det J
   * at the Gauss points, counter-clockwise; every node used; sets. */
  int *used = calloc((size_t)m->nnode, sizeof(int));
  assert_non_null(used);
  double area = 0, area_layer = 0;
  int nlayer = 0;
  for (int e = 0; e < m->nelem; e++) {
    const int *q = m->conn + 4 * e;
    for (int a = 0; a < 4; a++) {
      if (q[a] < 0 || q[a] >= m->nnode) fail_msg("element %d: node %d out of range", e, q[a]);
      used[q[a]] = 1;
      for (int b = a + 1; b < 4; b++)
        if (q[a] == q[b]) fail_msg("element %d repeats node %d: not a quadrilateral", e, q[a]);
    }
    double dj = min_detj(m->X, q);
    if (!(dj > 0)) fail_msg("element %d: det J at a Gauss point: computed %.3g, expected > 0", e, dj);
    double A = quad_area(m->X, q);
    if (!(A > 0)) fail_msg("element %d: area computed %.3g, expected > 0 (counter-clockwise)", e, A);
    area += A;
    if (m->eset[e] == CELL_SET_LAYER) {
      area_layer += A;
      nlayer++;
    } else if (m->eset[e] != CELL_SET_CORE) {
      fail_msg("element %d: set %d, expected core (0) or layer (1)", e, m->eset[e]);
    }
  }
  for (int i = 0; i < m->nnode; i++)
    if (!used[i]) fail_msg("node %d is in no element", i);
  free(used);
  CHECK_INT("layer elements", nlayer, N);

  /* The areas of the polygonal domain: N triangles (0, a_k, a_k+1) of the arc polygon. */
  double A_exact = 0.5 * N * R * R * sin(dth);
  double A_layer = 0.5 * N * (R * R - Ri * Ri) * sin(dth);
  CHECK_CLOSE("total area", area, A_exact, 1e-12 * R * R);
  CHECK_CLOSE("layer area", area_layer, A_layer, 1e-12 * R * R);

  /* The arc: N + 1 nodes at radius R, at the uniform angles, from (R,0) to (0,R). */
  CHECK_INT("n_arc", m->n_arc, N + 1);
  for (int k = 0; k <= N; k++) {
    const double *x = m->X + 2 * m->arc[k];
    CHECK_CLOSE("arc node radius", hypot(x[0], x[1]), R, 1e-14 * R);
    CHECK_CLOSE("arc node angle", atan2(x[1], x[0]), k * dth, 1e-14);
  }
  CHECK_CLOSE("arc[0].y", m->X[2 * m->arc[0] + 1], 0, 0);
  CHECK_CLOSE("arc[N].x", m->X[2 * m->arc[N]], 0, 0);

  /* The layer: layer[k] holds arc[k], arc[k+1] and two nodes at radius R - t at the
   * same angles. */
  CHECK_INT("n_layer", m->n_layer, N);
  for (int k = 0; k < N; k++) {
    int e = m->layer[k];
    if (e < 0 || e >= m->nelem || m->eset[e] != CELL_SET_LAYER)
      fail_msg("layer[%d] = %d is not a layer element", k, e);
    int has0 = 0, has1 = 0, inner = 0;
    for (int a = 0; a < 4; a++) {
      int i = m->conn[4 * e + a];
      has0 |= i == m->arc[k];
      has1 |= i == m->arc[k + 1];
      if (i != m->arc[k] && i != m->arc[k + 1]) {
        const double *x = m->X + 2 * i;
        CHECK_CLOSE("inner layer node radius", hypot(x[0], x[1]), Ri, 1e-14 * R);
        double th = atan2(x[1], x[0]);
        if (!(fabs(th - k * dth) <= 1e-14 || fabs(th - (k + 1) * dth) <= 1e-14))
          fail_msg("layer[%d]: inner node angle computed %.17g, expected %.17g or %.17g, "
                   "tolerance 1e-14", k, th, k * dth, (k + 1) * dth);
        inner++;
      }
    }
    if (!has0 || !has1 || inner != 2)
      fail_msg("layer[%d] = element %d: holds arc[%d] %d, arc[%d] %d, %d inner nodes "
               "(expected 1, 1, 2)", k, e, k, has0, k + 1, has1, inner);
  }

  /* The axes: exactly on their line, increasing, centre to arc end, and complete. */
  for (int axis = 0; axis < 2; axis++) {
    const int *set = axis == 0 ? m->axis_x : m->axis_y;
    int n = axis == 0 ? m->n_axis_x : m->n_axis_y;
    const char *name = axis == 0 ? "axis_x" : "axis_y";
    assert_true(n >= 3);
    double prev = -INFINITY;
    for (int k = 0; k < n; k++) {
      const double *x = m->X + 2 * set[k];
      if (x[1 - axis] != 0.0)
        fail_msg("%s[%d]: off-axis coordinate computed %.17g, expected exactly 0", name, k,
                 x[1 - axis]);
      if (!(x[axis] > prev))
        fail_msg("%s[%d]: %.17g after %.17g: not increasing", name, k, x[axis], prev);
      prev = x[axis];
    }
    CHECK_CLOSE("axis start", m->X[2 * set[0] + axis], 0, 0);
    CHECK_CLOSE("axis end", m->X[2 * set[n - 1] + axis], R, 0);
    int count = 0;
    for (int i = 0; i < m->nnode; i++) count += m->X[2 * i + 1 - axis] == 0.0;
    CHECK_INT("nodes on the axis line vs the axis set", count, n);
    int lx = 0; /* (R - t) is on the axis too */
    for (int k = 0; k < n; k++) lx |= m->X[2 * set[k] + axis] == Ri;
    if (!lx) fail_msg("%s: no node at the layer's inner radius %.17g", name, Ri);
  }
  CHECK_INT("axis_x[0] == axis_y[0] (the centre)", m->axis_x[0], m->axis_y[0]);
  CHECK_INT("axis_x ends at arc[0]", m->axis_x[m->n_axis_x - 1], m->arc[0]);
  CHECK_INT("axis_y ends at arc[N]", m->axis_y[m->n_axis_y - 1], m->arc[N]);

  check_conformity(m, N);

  /* Quality of the core: the mesher's floor (min scaled Jacobian 0.3), a bounded aspect
   * ratio, a size from about the arc's element to about core_size R. */
  cell_mesh_quality_info q;
  assert_int_equal(cell_mesh_quality(m, CELL_SET_CORE, &q), 0);
  CHECK_INT("core elements (quality)", q.nelem, m->nelem - N);
  if (!(q.min_scaled_jacobian >= 0.3))
    fail_msg("core min scaled Jacobian: computed %.3g, expected >= 0.3", q.min_scaled_jacobian);
  if (!(q.max_aspect_ratio <= 4.0))
    fail_msg("core max aspect ratio: computed %.3g, expected <= 4", q.max_aspect_ratio);
  double h = dth * Ri, Hc = fmax(0.1 * R, h);
  if (!(q.min_size >= 0.4 * h && q.max_size <= 1.6 * Hc))
    fail_msg("core element sizes %.3g..%.3g, expected within [0.4 h, 1.6 max(h, 0.1 R)] "
             "= [%.3g, %.3g]", q.min_size, q.max_size, 0.4 * h, 1.6 * Hc);

  assert_int_equal(cell_mesh_check(m, 1e-12), 0);
}

/* Read a .msh back with gmsh: node count, quad count, the physical group names. */
static void check_msh(const char *path, const cell_mesh *m)
{
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  fseek(f, 0, SEEK_END);
  long size = ftell(f);
  fclose(f);
  if (size <= 0) fail_msg("%s: size %ld, expected > 0", path, size);

  int ierr = 0;
  gmshInitialize(0, NULL, 0, &ierr);
  assert_int_equal(ierr, 0);
  gmshOptionSetNumber("General.Terminal", 0, &ierr);
  gmshOptionSetNumber("General.Verbosity", 0, &ierr);
  gmshOpen(path, &ierr);
  assert_int_equal(ierr, 0);
  size_t *tags = NULL, ntags = 0, nxyz = 0, npar = 0;
  double *xyz = NULL, *par = NULL;
  gmshModelMeshGetNodes(&tags, &ntags, &xyz, &nxyz, &par, &npar, -1, -1, 0, 0, &ierr);
  assert_int_equal(ierr, 0);
  CHECK_INT(".msh nodes", ntags, m->nnode);
  /* node tag = index + 1, with our coordinates */
  for (size_t i = 0; i < ntags; i++) {
    size_t k = tags[i] - 1;
    if (k >= (size_t)m->nnode) fail_msg(".msh node tag %zu out of range", tags[i]);
    CHECK_CLOSE(".msh node x", xyz[3 * i], m->X[2 * k], 1e-15 * m->radius);
    CHECK_CLOSE(".msh node y", xyz[3 * i + 1], m->X[2 * k + 1], 1e-15 * m->radius);
  }
  gmshFree(tags);
  gmshFree(xyz);
  if (par) gmshFree(par);
  size_t *et = NULL, ne = 0, *en = NULL, nn = 0;
  gmshModelMeshGetElementsByType(3, &et, &ne, &en, &nn, -1, 0, 1, &ierr);
  assert_int_equal(ierr, 0);
  CHECK_INT(".msh quads", ne, m->nelem);
  gmshFree(et);
  gmshFree(en);
  int *groups = NULL;
  size_t ng = 0;
  gmshModelGetPhysicalGroups(&groups, &ng, -1, &ierr);
  assert_int_equal(ierr, 0);
  const char *want[5] = {"core", "layer", "arc", "axis_x", "axis_y"};
  int found = 0;
  for (size_t g = 0; 2 * g + 1 < ng; g++) { /* ng counts ints: (dim, tag) pairs */
    char *name = NULL;
    gmshModelGetPhysicalName(groups[2 * g], groups[2 * g + 1], &name, &ierr);
    for (int w = 0; w < 5; w++)
      if (name && strcmp(name, want[w]) == 0) found |= 1 << w;
    if (name) gmshFree(name);
  }
  gmshFree(groups);
  CHECK_INT(".msh physical groups core, layer, arc, axis_x, axis_y (bits)", found, 0x1f);
  gmshFinalize(&ierr);
  assert_int_equal(ierr, 0);
}

static void test_case(void **state)
{
  const mesh_case *c = *state;
  cell_scene s;
  scene_for(c, &s);
  cell_mesh *m = NULL;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_non_null(m);
  check_mesh(m, c);
  if (c->msh) {
    char path[] = "/tmp/cellwork_test_mesh_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    char msh[64];
    snprintf(msh, sizeof msh, "%s.msh", path);
    assert_int_equal(cell_mesh_write_msh(&s, msh), 0);
    check_msh(msh, m);
    remove(msh);
    remove(path);
  }
  cell_mesh_destroy(&m);
  assert_null(m);
}

/* The same scene twice: the same mesh, bit for bit (no hidden state). */
static void test_repeatable(void **state)
{
  (void)state;
  mesh_case c = {"", 28, 1.0, 1.0 / 30, 0};
  cell_scene s;
  scene_for(&c, &s);
  cell_mesh *a = NULL, *b = NULL;
  assert_int_equal(cell_mesh_create(&s, &a), 0);
  assert_int_equal(cell_mesh_create(&s, &b), 0);
  CHECK_INT("nodes", b->nnode, a->nnode);
  CHECK_INT("elements", b->nelem, a->nelem);
  assert_memory_equal(a->X, b->X, sizeof(double) * 2 * (size_t)a->nnode);
  assert_memory_equal(a->conn, b->conn, sizeof(int) * 4 * (size_t)a->nelem);
  assert_memory_equal(a->eset, b->eset, sizeof(int) * (size_t)a->nelem);
  assert_memory_equal(a->layer, b->layer, sizeof(int) * (size_t)a->n_layer);
  cell_mesh_destroy(&a);
  cell_mesh_destroy(&b);
  cell_mesh_destroy(&b); /* destroying NULL is harmless */
  cell_mesh_destroy(NULL);
}

/* The radius is the unit of length: the mesh of radius R is the unit-radius mesh scaled
 * by R, bit for bit at R = 1024 (a power of 2 scales exactly), to rounding at 1e-20 and
 * 1e20 (gmsh meshed R = 9.2e18 and 1e20 forever when it saw R itself). */
static void test_scaled(void **state)
{
  (void)state;
  const double radii[] = {1024.0, 1e-20, 1e20};
  mesh_case c1 = {"", 24, 1.0, 1.0 / 30, 0};
  cell_scene s1;
  scene_for(&c1, &s1);
  cell_mesh *one = NULL;
  assert_int_equal(cell_mesh_create(&s1, &one), 0);
  for (size_t r = 0; r < sizeof radii / sizeof radii[0]; r++) {
    const double R = radii[r];
    mesh_case c = {"", 24, R, R / 30, 0};
    cell_scene s;
    scene_for(&c, &s);
    cell_mesh *m = NULL;
    assert_int_equal(cell_mesh_create(&s, &m), 0);
    check_mesh(m, &c);
    CHECK_INT("nodes", m->nnode, one->nnode);
    CHECK_INT("elements", m->nelem, one->nelem);
    assert_memory_equal(m->conn, one->conn, sizeof(int) * 4 * (size_t)m->nelem);
    assert_memory_equal(m->arc, one->arc, sizeof(int) * (size_t)m->n_arc);
    assert_memory_equal(m->layer, one->layer, sizeof(int) * (size_t)m->n_layer);
    const double tol = R == 1024.0 ? 0 : 1e-15; /* a few roundings of coordinates <= 1 */
    for (int i = 0; i < 2 * m->nnode; i++)
      if (!(fabs(m->X[i] / R - one->X[i]) <= tol))
        fail_msg("R = %g: coordinate %d over R computed %.17g, expected %.17g (R = 1), "
                 "tolerance %g", R, i, m->X[i] / R, one->X[i], tol);
    cell_mesh_destroy(&m);
  }
  cell_mesh_destroy(&one);
}

/* ---- error paths ------------------------------------------------------------------------ */

typedef struct {
  cell_scene s;
  cell_mesh *m;
  const char *path;
  double tol;
} call_args;

static int call_create(void *p)
{
  call_args *a = p;
  return cell_mesh_create(&a->s, &a->m);
}

static int call_write(void *p)
{
  call_args *a = p;
  return cell_mesh_write_msh(&a->s, a->path);
}

static int call_check(void *p)
{
  call_args *a = p;
  return cell_mesh_check(a->m, a->tol);
}

static void test_bad_scenes(void **state)
{
  (void)state;
  mesh_case c = {"", 8, 1.0, 1.0 / 30, 0};
  const struct {
    const char *what, *message;
  } bad[] = {
    {"N = 3", "hoop_elements must be in [4"},
    {"t = R", "layer_thickness must be in (0, R)"},
    {"R = 0", "radius must be > 0"},
    {"core_size = 0", "core_size must be in (0, 1]"},
    {"core_growth < 0", "core_growth must be in [0, 0.3]"},
    {"a huge mesh", "would need about"},
    {"N = 4001", "hoop_elements must be in [4, 4000]"},
    {"core_growth = 0.4", "core_growth must be in [0, 0.3]"},
    {"core_size = 1.5", "core_size must be in (0, 1]"},
  };
  char msg[MSG_CAP];
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    call_args a;
    memset(&a, 0, sizeof a);
    scene_for(&c, &a.s);
    switch (i) {
    case 0: a.s.hoop_elements = 3; break;
    case 1: a.s.layer_thickness = a.s.radius; break;
    case 2: a.s.radius = 0; break;
    case 3: a.s.core_size = 0; break;
    case 4: a.s.core_growth = -0.1; break;
    case 5: a.s.hoop_elements = 2000; a.s.core_growth = 0.001; break;
    case 6: a.s.hoop_elements = 4001; break;
    case 7: a.s.core_growth = 0.4; break;
    case 8: a.s.core_size = 1.5; break;
    }
    cell_mesh dummy;
    a.m = &dummy; /* must come back NULL */
    int rc = capture(call_create, &a, msg, sizeof msg);
    if (rc != CW_ERR_INPUT) fail_msg("%s: rc computed %d, expected %d", bad[i].what, rc, CW_ERR_INPUT);
    assert_null(a.m);
    expect_message(msg, bad[i].message);
  }
}

static void test_write_errors(void **state)
{
  (void)state;
  mesh_case c = {"", 4, 1.0, 1.0 / 30, 0};
  call_args a;
  memset(&a, 0, sizeof a);
  scene_for(&c, &a.s);
  char msg[MSG_CAP];
  a.path = "/nonexistent-directory/cellwork/mesh.msh";
  int rc = capture(call_write, &a, msg, sizeof msg);
  CHECK_INT("write to a missing directory", rc, CW_ERR_IO);
  expect_message(msg, "cannot write /nonexistent-directory/cellwork/mesh.msh");
  a.path = "";
  rc = capture(call_write, &a, msg, sizeof msg);
  CHECK_INT("write to an empty path", rc, CW_ERR_INPUT);
  expect_message(msg, "no output path");
}

/* cell_mesh_check finds each kind of corruption. */
static void test_check_errors(void **state)
{
  (void)state;
  mesh_case c = {"", 7, 1.0, 0.1, 0};
  cell_scene s;
  scene_for(&c, &s);
  cell_mesh *m = NULL;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_int_equal(cell_mesh_check(m, 1e-12), 0);
  char msg[MSG_CAP];
  call_args a;
  memset(&a, 0, sizeof a);
  a.m = m;
  a.tol = 1e-12;
  int e0 = m->layer[0], tmp;

  /* a clockwise element: det J < 0 */
  tmp = m->conn[4 * e0 + 1];
  m->conn[4 * e0 + 1] = m->conn[4 * e0 + 3];
  m->conn[4 * e0 + 3] = tmp;
  CHECK_INT("clockwise element", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "det J");
  m->conn[4 * e0 + 3] = m->conn[4 * e0 + 1];
  m->conn[4 * e0 + 1] = tmp;
  assert_int_equal(cell_mesh_check(m, 1e-12), 0);

  /* an arc node off the circle */
  double y = m->X[2 * m->arc[1] + 1];
  m->X[2 * m->arc[1] + 1] = y * (1 - 1e-9);
  CHECK_INT("arc node off the arc", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "arc[1] at radius");
  m->X[2 * m->arc[1] + 1] = y;

  /* an unsorted arc */
  tmp = m->arc[1];
  m->arc[1] = m->arc[2];
  m->arc[2] = tmp;
  CHECK_INT("unsorted arc", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "arc not sorted");
  m->arc[2] = m->arc[1];
  m->arc[1] = tmp;

  /* an axis node off its line */
  double x = m->X[2 * m->axis_y[1]];
  m->X[2 * m->axis_y[1]] = 1e-6;
  CHECK_INT("axis node off the axis", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "axis_y[1]");
  m->X[2 * m->axis_y[1]] = x;

  /* layer elements out of order */
  tmp = m->layer[0];
  m->layer[0] = m->layer[1];
  m->layer[1] = tmp;
  CHECK_INT("layer order", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "layer[0]");
  m->layer[1] = m->layer[0];
  m->layer[0] = tmp;

  /* an unused node */
  m->nnode++;
  double *X = realloc(m->X, sizeof(double) * 2 * (size_t)m->nnode);
  assert_non_null(X);
  m->X = X;
  m->X[2 * m->nnode - 2] = 0.5;
  m->X[2 * m->nnode - 1] = 0.5;
  CHECK_INT("unused node", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "is in no element");
  m->nnode--;

  /* a bad set number, a bad tolerance, no mesh */
  m->eset[0] = 7;
  CHECK_INT("bad set", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "in set 7");
  m->eset[0] = CELL_SET_CORE;
  a.tol = 0;
  CHECK_INT("zero tolerance", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "tolerance");
  a.tol = 1e-12;
  a.m = NULL;
  CHECK_INT("no mesh", capture(call_check, &a, msg, sizeof msg), CW_ERR_INTERNAL);
  expect_message(msg, "no mesh");

  assert_int_equal(cell_mesh_check(m, 1e-12), 0);
  cell_mesh_destroy(&m);
}

int main(void)
{
  /* N = 28 and 51: gmsh's Blossom leaves triangles that are paired afterwards (28) or
   * that force a re-mesh (51), with gmsh 4.8.4. */
  mesh_case cases[] = {
    {"N=4 R=1 t=R/30", 4, 1.0, 1.0 / 30, 1},
    {"N=7 R=1 t=R/30", 7, 1.0, 1.0 / 30, 1},
    {"N=120 R=1 t=R/30", 120, 1.0, 1.0 / 30, 1},
    {"N=360 R=1 t=R/30", 360, 1.0, 1.0 / 30, 0},
    {"N=7 R=2.5 t=R/10", 7, 2.5, 0.25, 1},
    {"N=120 R=0.3 t=R/10", 120, 0.3, 0.03, 0},
    {"N=4 R=1 t=R/10", 4, 1.0, 0.1, 0},
    {"N=28 R=1 t=R/30 (triangles paired)", 28, 1.0, 1.0 / 30, 0},
    {"N=51 R=1 t=R/30 (re-meshed)", 51, 1.0, 1.0 / 30, 0},
  };
  enum { NC = sizeof cases / sizeof cases[0] };
  struct CMUnitTest tests[NC + 5];
  for (int i = 0; i < NC; i++) {
    tests[i].name = cases[i].name;
    tests[i].test_func = test_case;
    tests[i].setup_func = NULL;
    tests[i].teardown_func = NULL;
    tests[i].initial_state = &cases[i];
  }
  const struct CMUnitTest more[5] = {
    cmocka_unit_test(test_repeatable),
    cmocka_unit_test(test_scaled),
    cmocka_unit_test(test_bad_scenes),
    cmocka_unit_test(test_write_errors),
    cmocka_unit_test(test_check_errors),
  };
  memcpy(tests + NC, more, sizeof more);
  return cmocka_run_group_tests(tests, NULL, NULL);
}
