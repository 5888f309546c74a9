/* test_scene.c -- the scene module (cell/scene.h): defaults, loading, overrides, the echo
 * of a scene (foreach) and its round trip, the key list, and every error path (the bad
 * scenes of tests/scenes/bad, each naming the message it must produce).
 *
 * Run from the project root (paths are relative to it).  Silent on success; a failure
 * prints what was expected and what came.
 */
#include <dirent.h>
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

#include "cw_err.h"
#include "scene.h"

#define SCENES "tests/scenes"
#define BAD_DIR SCENES "/bad"
#define MSG_CAP 4096

/* ---- helpers -------------------------------------------------------------------------- */

/* cell_scene_load with stderr captured into msg (NUL-terminated). */
static int load_capture(cell_scene *s, const char *path, int nsets, char **sets, char *msg,
                        size_t n)
{
  fflush(stderr);
  FILE *tmp = tmpfile();
  assert_non_null(tmp);
  int saved = dup(2);
  assert_true(saved >= 0);
  assert_true(dup2(fileno(tmp), 2) >= 0);
  int rc = cell_scene_load(s, path, nsets, sets);
  fflush(stderr);
  assert_true(dup2(saved, 2) >= 0);
  close(saved);
  rewind(tmp);
  size_t got = fread(msg, 1, n - 1, tmp);
  msg[got] = '\0';
  fclose(tmp);
  return rc;
}

static int check_capture(const cell_scene *s, const char *path, char *msg, size_t n)
{
  fflush(stderr);
  FILE *tmp = tmpfile();
  assert_non_null(tmp);
  int saved = dup(2);
  assert_true(saved >= 0);
  assert_true(dup2(fileno(tmp), 2) >= 0);
  int rc = cell_scene_check(s, path);
  fflush(stderr);
  assert_true(dup2(saved, 2) >= 0);
  close(saved);
  rewind(tmp);
  size_t got = fread(msg, 1, n - 1, tmp);
  msg[got] = '\0';
  fclose(tmp);
  return rc;
}

/* A load that must succeed silently. */
static void load_ok(cell_scene *s, const char *path, int nsets, char **sets)
{
  char msg[MSG_CAP];
  int rc = load_capture(s, path, nsets, sets, msg, sizeof msg);
  if (rc != 0 || msg[0]) {
    print_error("loading %s: expected success and no message, got rc %d and \"%s\"\n",
                path ? path : "(no file)", rc, msg);
    fail();
  }
}

/* A load that must fail with CW_ERR_INPUT and exactly one line starting with `prefix`
 * and containing `expect`. */
static void load_fails(const char *path, int nsets, char **sets, const char *prefix,
                       const char *expect)
{
  cell_scene s;
  char msg[MSG_CAP];
  int rc = load_capture(&s, path, nsets, sets, msg, sizeof msg);
  size_t len = strlen(msg);
  const char *nl = strchr(msg, '\n');
  int one_line = len > 0 && nl == msg + len - 1;
  int ok = rc == CW_ERR_INPUT && one_line && strncmp(msg, prefix, strlen(prefix)) == 0 &&
           strstr(msg, expect) != NULL;
  if (!ok) {
    print_error("loading %s: expected CW_ERR_INPUT (%d) and one line starting with \"%s\" "
                "containing \"%s\"; got rc %d and \"%s\"\n",
                path ? path : "(no file)", CW_ERR_INPUT, prefix, expect, rc, msg);
    fail();
  }
}

static void write_file(const char *path, const char *text)
{
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

/* A temporary file name (the file exists, empty). */
static void temp_name(char *buf, size_t n)
{
  snprintf(buf, n, "/tmp/cellwork_test_scene_XXXXXX");
  int fd = mkstemp(buf);
  assert_true(fd >= 0);
  close(fd);
}

/* The scene as an INI text, through cell_scene_foreach. */
typedef struct {
  char *buf;
  size_t len, cap;
  char section[64];
} ini_text;

static void text_add(ini_text *t, const char *s)
{
  size_t n = strlen(s);
  if (t->len + n + 1 > t->cap) {
    size_t cap = 2 * (t->len + n + 1);
    char *b = realloc(t->buf, cap);
    assert_non_null(b);
    t->buf = b;
    t->cap = cap;
  }
  memcpy(t->buf + t->len, s, n + 1);
  t->len += n;
}

static int ini_cb(const char *section, const char *key, const char *value, void *ctx)
{
  ini_text *t = ctx;
  if (strcmp(t->section, section) != 0) {
    text_add(t, "[");
    text_add(t, section);
    text_add(t, "]\n");
    snprintf(t->section, sizeof t->section, "%s", section);
  }
  text_add(t, key);
  text_add(t, " = ");
  text_add(t, value);
  text_add(t, "\n");
  return 0;
}

static char *scene_ini(const cell_scene *s)
{
  ini_text t = {0};
  text_add(&t, "");
  assert_int_equal(cell_scene_foreach(s, ini_cb, &t), 0);
  return t.buf;
}

/* Compare two scenes key by key (their effective values), then byte for byte apart from
 * the path; print every key that differs. */
typedef struct {
  const char *section[128], *key[128];
  char value[128][2048];
  int n;
} key_values;

static int kv_cb(const char *section, const char *key, const char *value, void *ctx)
{
  key_values *kv = ctx;
  assert_true(kv->n < 128);
  kv->section[kv->n] = section;
  kv->key[kv->n] = key;
  snprintf(kv->value[kv->n], sizeof kv->value[0], "%s", value);
  kv->n++;
  return 0;
}

static key_values *scene_values(const cell_scene *s)
{
  key_values *kv = calloc(1, sizeof *kv);
  assert_non_null(kv);
  assert_int_equal(cell_scene_foreach(s, kv_cb, kv), 0);
  return kv;
}

static void assert_same_scene(const cell_scene *expected, const cell_scene *got,
                              const char *what)
{
  key_values *a = scene_values(expected), *b = scene_values(got);
  int bad = a->n != b->n;
  for (int i = 0; i < a->n && i < b->n; i++)
    if (strcmp(a->value[i], b->value[i]) != 0) {
      print_error("%s: [%s] %s: expected '%s', got '%s'\n", what, a->section[i], a->key[i],
                  a->value[i], b->value[i]);
      bad = 1;
    }
  cell_scene x = *expected, y = *got;
  memset(x.path, 0, sizeof x.path);
  memset(y.path, 0, sizeof y.path);
  if (!bad && memcmp(&x, &y, sizeof x) != 0) {
    print_error("%s: scenes print the same but differ in memory\n", what);
    bad = 1;
  }
  free(a);
  free(b);
  if (bad) fail();
}

static void assert_near(double got, double expected, const char *what)
{
  double tol = 4 * 2.220446049250313e-16 * fabs(expected);
  if (!(fabs(got - expected) <= tol)) {
    print_error("%s: expected %.17g, got %.17g (tolerance %.3g)\n", what, expected, got, tol);
    fail();
  }
}

#define EXPECT_D(field, value) assert_near(s.field, (value), #field)
#define EXPECT_I(field, value)                                                       \
  do {                                                                               \
    if ((int)s.field != (int)(value)) {                                              \
      print_error("%s: expected %d, got %d\n", #field, (int)(value), (int)s.field);  \
      fail();                                                                        \
    }                                                                                \
  } while (0)

/* ---- defaults ------------------------------------------------------------------------- */

/* The defaults are the documented ones (the brief and studies/keys.md), written here
 * independently of the key table. */
static void test_defaults(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  EXPECT_D(radius, 1);
  EXPECT_D(layer_thickness, 1.0 / 30);
  EXPECT_I(hoop_elements, 360);
  EXPECT_I(kind, CW_PLANE_STRAIN);
  EXPECT_D(core_size, 0.1);
  EXPECT_D(core_growth, 0.15);
  EXPECT_D(E, 100);
  EXPECT_D(nu, 0.3);
  EXPECT_D(sigma_y, 1);
  EXPECT_D(rd, 0.90);
  EXPECT_D(contact_radius, 0);
  EXPECT_I(side_wall, 1);
  EXPECT_I(n_profiles_at, 0);
  EXPECT_D(compaction_step, 0.002);
  EXPECT_I(n_unload_at, 0);
  EXPECT_D(unloading_step, 0.0005);
  EXPECT_D(ejection_step, 0.0005);
  EXPECT_D(probe_step, 0.0005);
  EXPECT_D(probe_drop, 0.2);
  EXPECT_D(probe_max_travel, 0.1);
  EXPECT_I(cohesion, CELL_PARTIAL);
  EXPECT_D(G_over, 0.0006);
  EXPECT_I(n_init, 3);
  EXPECT_D(init_eta[0], -1.0 / 3);
  EXPECT_D(init_eta[1], 0);
  EXPECT_D(init_eta[2], 1.0 / 3);
  EXPECT_D(init_eps0[0], 10);
  EXPECT_D(init_eps0[1], 0.1);
  EXPECT_D(init_eps0[2], 0.01);
  EXPECT_I(length_thickness, 1);
  EXPECT_D(dmax, 0.99);
  EXPECT_D(viscosity, 0);
  EXPECT_D(tol_force, 1e-5);
  EXPECT_D(tol_disp, 1e-10);
  EXPECT_I(max_iterations, 15);
  EXPECT_I(target_iterations, 12);
  EXPECT_D(step_growth, 1.5);
  EXPECT_D(step_cut, 0.5);
  EXPECT_D(min_step, 1e-4);
  EXPECT_D(max_step, 20);
  EXPECT_I(max_increments, 5000);
  EXPECT_I(linear_solver, 0);
  EXPECT_I(krylov_maxit, 30);
  EXPECT_D(step_plastic, 5e-4);
  EXPECT_I(path_integration, 2);
  EXPECT_I(path_chords, 4);
  EXPECT_D(step_deqps, 0);
  EXPECT_D(step_dD, 0.05);
  EXPECT_I(max_toggles, 3);
  EXPECT_D(tol_release, 1e-2);
  EXPECT_D(krylov_rtol, 1e-10);
  EXPECT_I(max_backtracks, 4);
  EXPECT_D(stall_step, 0.125);
  EXPECT_I(crack_jumps, 200);
  EXPECT_I(arc_fallbacks, 3);
  EXPECT_D(tip_damage, 0.5);
  EXPECT_I(n_stages, 5);
  for (int i = 0; i < CELL_STAGE_COUNT; i++) EXPECT_I(stages[i], i);
  EXPECT_I(frames_every, 0);
  assert_string_equal(s.path, "");
}

/* The defaults pass validation, silently. */
static void test_defaults_valid(void **state)
{
  (void)state;
  cell_scene s;
  char msg[MSG_CAP];
  cell_scene_defaults(&s);
  int rc = check_capture(&s, "defaults", msg, sizeof msg);
  if (rc != 0 || msg[0]) {
    print_error("defaults: expected valid, got rc %d and \"%s\"\n", rc, msg);
    fail();
  }
  /* No file at all: the defaults. */
  cell_scene t;
  load_ok(&t, NULL, 0, NULL);
  assert_same_scene(&s, &t, "load(NULL)");
}

static void test_stage_names(void **state)
{
  (void)state;
  static const char *const expected[CELL_STAGE_COUNT] = {
      "compaction", "unloading", "ejection", "probe-normal", "probe-transverse"};
  for (int i = 0; i < CELL_STAGE_COUNT; i++)
    assert_string_equal(cell_stage_name((cell_stage_id)i), expected[i]);
  assert_string_equal(cell_stage_name(CELL_STAGE_COUNT), "?");
}

/* ---- good scenes ---------------------------------------------------------------------- */

/* A scene that sets only the named keys: those change, everything else is the default. */
static void test_minimal(void **state)
{
  (void)state;
  cell_scene s, d;
  load_ok(&s, SCENES "/minimal.ini", 0, NULL);
  assert_string_equal(s.path, SCENES "/minimal.ini");
  EXPECT_D(radius, 1);
  EXPECT_D(layer_thickness, 0.0666);
  EXPECT_I(hoop_elements, 120);
  EXPECT_I(kind, CW_AXISYMMETRIC);
  EXPECT_D(E, 200);
  EXPECT_D(nu, 0.25);
  EXPECT_D(sigma_y, 1);
  EXPECT_D(rd, 0.95);
  EXPECT_D(contact_radius, 0);
  EXPECT_I(side_wall, 1);
  EXPECT_I(cohesion, CELL_FULL);
  EXPECT_D(G_over, 0.001);
  EXPECT_I(n_stages, 5);
  EXPECT_I(stages[3], CELL_STAGE_PROBE_TRANSVERSE);
  EXPECT_I(stages[4], CELL_STAGE_PROBE_NORMAL);
  /* The rest: defaults. */
  cell_scene_defaults(&d);
  d.layer_thickness = s.layer_thickness;
  d.hoop_elements = s.hoop_elements;
  d.kind = s.kind;
  d.E = s.E;
  d.nu = s.nu;
  d.rd = s.rd;
  d.cohesion = s.cohesion;
  d.G_over = s.G_over;
  memcpy(d.stages, s.stages, sizeof d.stages);
  assert_same_scene(&d, &s, "minimal.ini");
}

static void test_hertz(void **state)
{
  (void)state;
  static const char *const files[2] = {SCENES "/hertz-cylinder.ini", SCENES "/hertz-sphere.ini"};
  static const cw_kind kinds[2] = {CW_PLANE_STRAIN, CW_AXISYMMETRIC};
  for (int i = 0; i < 2; i++) {
    cell_scene s;
    load_ok(&s, files[i], 0, NULL);
    EXPECT_I(kind, kinds[i]);
    EXPECT_D(sigma_y, 0);
    EXPECT_I(side_wall, 0);
    EXPECT_D(contact_radius, 0.05);
    EXPECT_D(rd, 0); /* the target is the contact radius */
    EXPECT_I(n_stages, 1);
    EXPECT_I(stages[0], CELL_STAGE_COMPACTION);
  }
}

/* studies/default.ini spells out the defaults. */
static void test_default_study(void **state)
{
  (void)state;
  cell_scene s, d;
  load_ok(&s, "studies/default.ini", 0, NULL);
  cell_scene_defaults(&d);
  assert_same_scene(&d, &s, "studies/default.ini");
}

/* The crack-jump budget follows the mesh unless given: 200 up to N = 360, then 200 per
 * 360 layer elements (rounded up). */
static void test_crack_jumps_follow_mesh(void **state)
{
  (void)state;
  cell_scene s;
  char *n120[] = {"geometry.hoop_elements=120"}, *n1080[] = {"geometry.hoop_elements=1080"};
  char *n1000[] = {"geometry.hoop_elements=1000"};
  char *given[] = {"geometry.hoop_elements=1080", "solver.crack_jumps=50"};
  load_ok(&s, "studies/default.ini", 1, n120);
  EXPECT_I(crack_jumps, 200);
  load_ok(&s, "studies/default.ini", 0, NULL);
  EXPECT_I(crack_jumps, 200);
  load_ok(&s, "studies/default.ini", 1, n1080);
  EXPECT_I(crack_jumps, 600);
  load_ok(&s, "studies/default.ini", 1, n1000);
  EXPECT_I(crack_jumps, 556);
  load_ok(&s, "studies/default.ini", 2, given);
  EXPECT_I(crack_jumps, 50);
}

/* Indentation, CRLF, "key: value", inline comments, a repeated section, a line longer
 * than inih's buffer, commas in a stage list. */
static void test_layout(void **state)
{
  (void)state;
  cell_scene s;
  load_ok(&s, SCENES "/layout.ini", 0, NULL);
  EXPECT_D(radius, 2);
  EXPECT_D(layer_thickness, 2.0 / 30); /* default radius/30 follows the radius */
  EXPECT_I(hoop_elements, 180);
  EXPECT_I(kind, CW_AXISYMMETRIC);
  EXPECT_I(n_profiles_at, CELL_MAX_LIST);
  for (int i = 0; i < CELL_MAX_LIST; i++) {
    char want[32];
    snprintf(want, sizeof want, "%.4f", 0.7901 + 0.0031 * i);
    EXPECT_D(profiles_at[i], strtod(want, NULL));
  }
  EXPECT_I(n_unload_at, 3);
  EXPECT_D(unload_at[0], 0.75);
  EXPECT_D(unload_at[1], 0.5);
  EXPECT_D(unload_at[2], 0.25);
  EXPECT_I(n_stages, 2);
  EXPECT_I(stages[0], CELL_STAGE_EJECTION);
  EXPECT_I(stages[1], CELL_STAGE_PROBE_NORMAL);
}

/* Every scene in tests/scenes loads. */
static void test_good_scenes(void **state)
{
  (void)state;
  DIR *d = opendir(SCENES);
  if (!d) {
    print_error("cannot open %s: run the tests from the project root\n", SCENES);
    fail();
  }
  struct dirent *e;
  int n = 0;
  while ((e = readdir(d))) {
    size_t len = strlen(e->d_name);
    if (len < 5 || strcmp(e->d_name + len - 4, ".ini") != 0) continue;
    char path[512];
    snprintf(path, sizeof path, "%s/%s", SCENES, e->d_name);
    cell_scene s;
    load_ok(&s, path, 0, NULL);
    n++;
  }
  closedir(d);
  assert_true(n >= 5);
}

/* Every key can be set: everything.ini changes each one, and each reaches its field. */
static void test_every_key_settable(void **state)
{
  (void)state;
  cell_scene s, d;
  load_ok(&s, SCENES "/everything.ini", 0, NULL);
  cell_scene_defaults(&d);
  key_values *a = scene_values(&d), *b = scene_values(&s);
  assert_int_equal(a->n, b->n);
  for (int i = 0; i < a->n; i++)
    if (strcmp(a->value[i], b->value[i]) == 0) {
      print_error("everything.ini: [%s] %s still has its default '%s'\n", a->section[i],
                  a->key[i], a->value[i]);
      fail();
    }
  free(a);
  free(b);
  EXPECT_D(contact_radius, 0.31);
  EXPECT_D(rd, 0);
  EXPECT_I(n_init, 4);
  EXPECT_D(init_eta[3], 2);
  EXPECT_D(init_eps0[3], 0.001);
  EXPECT_I(linear_solver, 2);
  EXPECT_D(step_plastic, 0.001);
  EXPECT_D(step_plastic_zone, 0.003);
  EXPECT_I(path_integration, 1);
  EXPECT_I(path_chords, 7);
  EXPECT_D(step_deqps, 0.05);
  EXPECT_D(step_dD, 0.1);
}

/* ---- overrides ------------------------------------------------------------------------ */

static void test_overrides(void **state)
{
  (void)state;
  cell_scene s;
  char *sets[] = {"geometry.hoop_elements=1080", " material.E = 300 ", "run.stages=compaction unloading",
                  "compaction.rd=0.95", "damage.initiation=-1:1, 1:0.5"};
  load_ok(&s, SCENES "/hertz-sphere.ini", 5, sets);
  EXPECT_I(hoop_elements, 1080);
  EXPECT_D(E, 300);
  EXPECT_I(n_stages, 2);
  EXPECT_I(kind, CW_AXISYMMETRIC); /* from the file */
  EXPECT_D(sigma_y, 0);              /* from the file */
  /* rd overridden: it replaces the file's contact-radius target. */
  EXPECT_D(rd, 0.95);
  EXPECT_D(contact_radius, 0);
  EXPECT_I(n_init, 2);
  EXPECT_D(init_eta[0], -1);
  EXPECT_D(init_eps0[1], 0.5);
  EXPECT_D(init_eta[2], 0); /* no stale entry from the defaults */

  /* An override beats the file, value by value. */
  char *sets2[] = {"geometry.kind=plane_strain", "compaction.contact_radius=0.2"};
  load_ok(&s, SCENES "/hertz-sphere.ini", 2, sets2);
  EXPECT_I(kind, CW_PLANE_STRAIN);
  EXPECT_D(contact_radius, 0.2);
  EXPECT_D(rd, 0);

  /* A contact-radius override replaces the file's rd. */
  char *sets3[] = {"compaction.contact_radius=0.3"};
  load_ok(&s, "studies/default.ini", 1, sets3);
  EXPECT_D(contact_radius, 0.3);
  EXPECT_D(rd, 0);

  /* Overrides without a file; the derived default follows an overridden radius. */
  char *sets4[] = {"geometry.radius=3"};
  load_ok(&s, NULL, 1, sets4);
  EXPECT_D(radius, 3);
  EXPECT_D(layer_thickness, 0.1);

  /* A bad value in the file, fixed by an override. */
  char tmp[64];
  temp_name(tmp, sizeof tmp);
  write_file(tmp, "[material]\nnu = 0.5\n");
  char *sets5[] = {"material.nu=0.49"};
  load_ok(&s, tmp, 1, sets5);
  EXPECT_D(nu, 0.49);
  remove(tmp);
}

static void test_override_errors(void **state)
{
  (void)state;
  char *a[] = {"geometry.radius=1", "geometry.radious=2"};
  load_fails(NULL, 2, a, "--set:2: [geometry] radious: ", "unknown key; did you mean 'radius'?");
  char *b[] = {"geometry.radius"};
  load_fails(NULL, 1, b, "--set:1: [geometry] radius: ", "expected section.key=value");
  char *c[] = {"radius=1"};
  load_fails(NULL, 1, c, "--set:1: ", "'radius=1': expected section.key=value");
  char *d[] = {"geometri.radius=1"};
  load_fails(NULL, 1, d, "--set:1: [geometri] radius: ", "unknown section; did you mean geometry?");
  char *e[] = {"material.E=1", "material.nu=0.2", "material.E=2"};
  load_fails(NULL, 3, e, "--set:3: [material] E: ", "duplicate override (first: --set 1)");
  char *f[] = {"material.nu=0.5"};
  load_fails(SCENES "/minimal.ini", 1, f, "--set:1: [material] nu: ",
             "0.5 is out of range: must be in (-1, 0.5)");
  char *g[] = {"compaction.rd=0.9", "compaction.contact_radius=0.3"};
  load_fails(NULL, 2, g, "--set:2: [compaction] contact_radius: ",
             "not both (rd is given by override 1)");
  char *h[] = {"compaction.step=0.002x"};
  load_fails(NULL, 1, h, "--set:1: [compaction] step: ", "'0.002x' is not a number");
  /* A cross-key error names the key set last: here the override. */
  char *i[] = {"geometry.radius=0.06"};
  load_fails(SCENES "/minimal.ini", 1, i, "--set:1: [geometry] radius: ",
             "layer_thickness = 0.0666 must be less than radius = 0.06");
  char *j[] = {"step=1"};
  load_fails(NULL, 1, j, "--set:1: ", "expected section.key=value");
  char *k[] = {"probe.stepp=0.1"};
  load_fails(NULL, 1, k, "--set:1: [probe] stepp: ", "did you mean 'step'?");
  char *l[] = {"compaction.step=0.1\nsecond line"};
  load_fails(NULL, 1, l, "--set:1: [compaction] step: ", "is not a number");
}

static void test_missing_file(void **state)
{
  (void)state;
  load_fails(SCENES "/no-such-scene.ini", 0, NULL, SCENES "/no-such-scene.ini: ",
             "cannot open scene file");
  load_fails(SCENES, 0, NULL, SCENES ": ", "cannot read scene file");
}

/* A line or a file longer than a scene can be is refused at its line, without reading
 * on (`run /dev/zero` grew by 200 MB/s): a line of 4097 characters (4096 pass), a file of
 * more than 1 MiB (of comment lines), a NUL byte. */
static void test_limits(void **state)
{
  (void)state;
  char tmp[64];
  temp_name(tmp, sizeof tmp);
  char prefix[128];
  enum { n = 4096 };
  static char text[2 * n + 64];
  /* 4096 characters: a comment line that fits, then the key on line 3 */
  memset(text, '#', n);
  snprintf(text + n, 64, "\n[geometry]\nradius = 1\n");
  write_file(tmp, text);
  cell_scene s;
  load_ok(&s, tmp, 0, NULL);
  /* 4097 characters on line 2 */
  snprintf(text, 64, "[geometry]\nradius = ");
  size_t k = strlen(text);
  memset(text + k, '1', n + 1 - strlen("radius = "));
  text[k + n + 1 - strlen("radius = ")] = '\0';
  write_file(tmp, text);
  snprintf(prefix, sizeof prefix, "%s:2: [geometry]: ", tmp);
  load_fails(tmp, 0, NULL, prefix, "line too long: more than 4096 characters");
  /* 1 MiB and one byte, in lines of 100 */
  FILE *f = fopen(tmp, "w");
  assert_non_null(f);
  for (int i = 0; i < (1 << 20) / 100; i++) fprintf(f, "# %97d\n", i);
  fprintf(f, "# %175d\n", 0);
  fclose(f);
  snprintf(prefix, sizeof prefix, "%s:10486: ", tmp);
  load_fails(tmp, 0, NULL, prefix, "scene file too large: more than 1048576 bytes");
  /* a NUL byte */
  f = fopen(tmp, "w");
  assert_non_null(f);
  fputs("[geometry]\nradius = 1", f);
  fputc('\0', f);
  fputs("\n", f);
  fclose(f);
  snprintf(prefix, sizeof prefix, "%s:2: [geometry]: ", tmp);
  load_fails(tmp, 0, NULL, prefix, "line contains a NUL byte");
  remove(tmp);
}

/* ---- foreach and the round trip ------------------------------------------------------- */

static void roundtrip(const cell_scene *s, const char *what)
{
  char *text = scene_ini(s);
  char tmp[64];
  temp_name(tmp, sizeof tmp);
  write_file(tmp, text);
  cell_scene t;
  char msg[MSG_CAP];
  int rc = load_capture(&t, tmp, 0, NULL, msg, sizeof msg);
  if (rc != 0) {
    print_error("%s: reloading the echo failed: %s\n--- echo:\n%s", what, msg, text);
    fail();
  }
  assert_same_scene(s, &t, what);
  remove(tmp);
  free(text);
}

static void test_roundtrip(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  roundtrip(&s, "defaults");
  static const char *const files[] = {SCENES "/everything.ini", SCENES "/layout.ini",
                                      SCENES "/hertz-sphere.ini", SCENES "/minimal.ini"};
  for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
    load_ok(&s, files[i], 0, NULL);
    roundtrip(&s, files[i]);
  }
  /* Values that need all 17 digits, and tiny and huge ones. */
  cell_scene_defaults(&s);
  s.radius = 1.0 / 3;
  s.layer_thickness = s.radius / 30;
  s.E = 1.2345678901234567e+300;
  s.nu = 0.1 + 0.2;
  s.tol_disp = 3e-300;
  s.G_over = nextafter(0.0006, 1);
  s.init_eta[0] = -nextafter(1.0 / 3, 0);
  roundtrip(&s, "17 digits");
}

/* foreach visits every key once and stops at the first non-zero return. */
static int count_cb(const char *section, const char *key, const char *value, void *ctx)
{
  (void)section;
  (void)key;
  (void)value;
  int *n = ctx;
  return ++*n == 3 ? 42 : 0;
}

static void test_foreach_stops(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  int n = 0;
  assert_int_equal(cell_scene_foreach(&s, count_cb, &n), 42);
  assert_int_equal(n, 3);
  /* The keys the users script sweeps with exist under these names. */
  key_values *kv = scene_values(&s);
  static const char *const named[] = {
      "geometry.radius", "geometry.layer_thickness", "geometry.hoop_elements", "geometry.kind",
      "material.E", "material.nu", "material.sigma_y", "compaction.rd",
      "compaction.contact_radius", "compaction.side", "cohesion.model", "cohesion.G",
      "run.stages"};
  for (size_t i = 0; i < sizeof named / sizeof named[0]; i++) {
    int found = 0;
    for (int k = 0; k < kv->n; k++) {
      char full[128];
      snprintf(full, sizeof full, "%s.%s", kv->section[k], kv->key[k]);
      if (strcmp(full, named[i]) == 0) found++;
    }
    if (found != 1) {
      print_error("key %s: expected once in foreach, found %d times\n", named[i], found);
      fail();
    }
  }
  free(kv);
}

/* ---- the key list --------------------------------------------------------------------- */

static char *read_all(FILE *f)
{
  size_t cap = 1 << 16, len = 0;
  char *buf = malloc(cap);
  assert_non_null(buf);
  size_t r;
  while ((r = fread(buf + len, 1, cap - 1 - len, f)) > 0) {
    len += r;
    if (len + 1 == cap) {
      cap *= 2;
      char *b = realloc(buf, cap);
      assert_non_null(b);
      buf = b;
    }
  }
  buf[len] = '\0';
  return buf;
}

/* studies/keys.md holds the table cell_scene_print_keys prints, and the table has a row
 * for every key of foreach. */
static void test_keys_md(void **state)
{
  (void)state;
  FILE *tmp = tmpfile();
  assert_non_null(tmp);
  cell_scene_print_keys(tmp);
  rewind(tmp);
  char *table = read_all(tmp);
  fclose(tmp);
  FILE *f = fopen("studies/keys.md", "r");
  if (!f) {
    print_error("cannot open studies/keys.md\n");
    fail();
  }
  char *doc = read_all(f);
  fclose(f);
  if (!strstr(doc, table)) {
    print_error("studies/keys.md does not hold the current key table; regenerate it with "
                "cell_scene_print_keys. Expected:\n%s", table);
    fail();
  }
  cell_scene s;
  cell_scene_defaults(&s);
  key_values *kv = scene_values(&s);
  for (int k = 0; k < kv->n; k++) {
    char row[128];
    snprintf(row, sizeof row, "| `%s.%s` |", kv->section[k], kv->key[k]);
    if (!strstr(table, row)) {
      print_error("key table: no row for %s.%s\n", kv->section[k], kv->key[k]);
      fail();
    }
  }
  free(kv);
  free(table);
  free(doc);
}

/* ---- cell_scene_check on a scene built in code ---------------------------------------- */

static void check_fails(const cell_scene *s, const char *expect)
{
  char msg[MSG_CAP];
  int rc = check_capture(s, "code", msg, sizeof msg);
  if (rc != CW_ERR_INPUT || !strstr(msg, expect) || strncmp(msg, "code: [", 7) != 0) {
    print_error("check: expected CW_ERR_INPUT and \"%s\", got rc %d and \"%s\"\n", expect, rc,
                msg);
    fail();
  }
}

static void test_check_struct(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  s.radius = NAN;
  check_fails(&s, "[geometry] radius: nan is out of range: must be in [1e-6, 1000000]");
  cell_scene_defaults(&s);
  s.contact_radius = 0.3;
  check_fails(&s, "[compaction] contact_radius: give either rd or contact_radius");
  cell_scene_defaults(&s);
  s.kind = (cw_kind)7;
  check_fails(&s, "[geometry] kind: invalid value 7");
  cell_scene_defaults(&s);
  s.n_stages = 0;
  check_fails(&s, "[run] stages: empty stage list");
  cell_scene_defaults(&s);
  s.stages[1] = CELL_STAGE_PROBE_NORMAL;
  s.stages[3] = CELL_STAGE_UNLOADING;
  check_fails(&s, "[run] stages: stage 'ejection' cannot come after 'probe-normal'");
  cell_scene_defaults(&s);
  s.n_init = MAT_MAX_INIT + 1;
  check_fails(&s, "[damage] initiation: 17 entries");
  cell_scene_defaults(&s);
  s.n_profiles_at = -1;
  check_fails(&s, "[compaction] profiles_at: -1 entries");
}

/* ---- the bad scenes ------------------------------------------------------------------- */

/* tests/scenes/bad/NAME.ini: its first line is "# expect: <part of the message>"; the load
 * must fail with CW_ERR_INPUT and print one line "PATH:LINE: ..." containing it. */
static void test_bad_scene(void **state)
{
  const char *path = *state;
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  char first[1024];
  if (!fgets(first, sizeof first, f)) first[0] = '\0';
  fclose(f);
  static const char tag[] = "# expect: ";
  if (strncmp(first, tag, strlen(tag)) != 0) {
    print_error("%s: the first line must be \"%s<part of the message>\"\n", path, tag);
    fail();
  }
  char *expect = first + strlen(tag);
  expect[strcspn(expect, "\r\n")] = '\0';
  char prefix[600];
  snprintf(prefix, sizeof prefix, "%s:", path);
  load_fails(path, 0, NULL, prefix, expect);
}

static int by_name(const void *a, const void *b)
{
  return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The paths of the bad scenes, sorted; *n their number. */
static char **bad_scenes(int *n)
{
  *n = 0;
  DIR *d = opendir(BAD_DIR);
  if (!d) return NULL;
  char **list = NULL;
  int cap = 0;
  struct dirent *e;
  while ((e = readdir(d))) {
    size_t len = strlen(e->d_name);
    if (len < 5 || strcmp(e->d_name + len - 4, ".ini") != 0) continue;
    if (*n == cap) {
      cap = cap ? 2 * cap : 64;
      char **l = realloc(list, (size_t)cap * sizeof *l);
      if (!l) break;
      list = l;
    }
    size_t sz = sizeof BAD_DIR + len + 1;
    list[*n] = malloc(sz);
    if (!list[*n]) break;
    snprintf(list[*n], sz, "%s/%s", BAD_DIR, e->d_name);
    (*n)++;
  }
  closedir(d);
  if (*n) qsort(list, (size_t)*n, sizeof *list, by_name);
  return list;
}

static void test_bad_count(void **state)
{
  (void)state;
  int n;
  char **list = bad_scenes(&n);
  for (int i = 0; i < n; i++) free(list[i]);
  free(list);
  if (n < 20) {
    print_error("expected at least 20 bad scenes in %s, found %d\n", BAD_DIR, n);
    fail();
  }
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_defaults),
      cmocka_unit_test(test_defaults_valid),
      cmocka_unit_test(test_stage_names),
      cmocka_unit_test(test_minimal),
      cmocka_unit_test(test_hertz),
      cmocka_unit_test(test_default_study),
      cmocka_unit_test(test_layout),
      cmocka_unit_test(test_good_scenes),
      cmocka_unit_test(test_every_key_settable),
      cmocka_unit_test(test_overrides),
      cmocka_unit_test(test_override_errors),
      cmocka_unit_test(test_missing_file),
      cmocka_unit_test(test_limits),
      cmocka_unit_test(test_roundtrip),
      cmocka_unit_test(test_foreach_stops),
      cmocka_unit_test(test_keys_md),
      cmocka_unit_test(test_crack_jumps_follow_mesh),
      cmocka_unit_test(test_check_struct),
      cmocka_unit_test(test_bad_count),
  };
  int failed = cmocka_run_group_tests_name("scene", tests, NULL, NULL);

  /* One test per bad scene (the list is read from the directory). */
  int n;
  char **list = bad_scenes(&n);
  if (n > 0) {
    struct CMUnitTest *bad = calloc((size_t)n, sizeof *bad);
    if (!bad) return failed + 1;
    for (int i = 0; i < n; i++) {
      bad[i].name = list[i] + sizeof BAD_DIR; /* the file name */
      bad[i].test_func = test_bad_scene;
      bad[i].initial_state = list[i];
    }
    failed += _cmocka_run_group_tests("scene_bad", bad, (size_t)n, NULL, NULL);
    free(bad);
  }
  for (int i = 0; i < n; i++) free(list[i]);
  free(list);
  return failed;
}
