/* test_readers.c -- the readers of output files treat every file as untrusted (issue 13):
 * a file that is not a cellwork output, or one whose objects are not the layout's, is
 * refused by every command that reads it with exit status 2 (CELL_EXIT_INPUT), one
 * message on stderr naming the file and the object, and nothing on stdout -- never a
 * buffer overrun, a silently converted value, half a JSON object or an empty row.
 *
 * A real small output (tests/scenes/minimal.ini at N = 12, compaction and unloading, run
 * in-process once) is copied and damaged one object at a time with the HDF5 C API: too
 * many values in a numeric attribute, an array of strings where one string belongs
 * (reason, status, a /scene key, the root version and program; variable and fixed
 * length), a string too long, a string where a double belongs, a double or a 64-bit
 * integer where an int belongs, datasets of the wrong rank, extent or type (the history,
 * the profiles, the checkpoint's u, sig and gp), a group replaced by a dataset; and a
 * truncated file, a file that is not HDF5, an HDF5 file cellwork did not write.  Each
 * damaged copy goes to every command that reads the damaged object (info, info --json,
 * history, profile, uniformity, report, compare and run --from, called in-process: the
 * functions bin/cellwork returns the status of), and the commands are run as bin/cellwork
 * ($CELLWORK_BIN) in a child process on two of the files, end to end.  The undamaged copy
 * passes every command (the control: a refusal is the damage's doing).
 *
 * Silent on success; a failure names the case, the command, and what came.
 */
#include <errno.h>
#include <fcntl.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include <hdf5.h>

/* gmsh 4.8.4 leaks a few kB in its quad recombination once per mesh (not ours). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }

#include "cell.h"
#include "validate.h"

#define SCENE "tests/scenes/minimal.ini"
static char *const RUN_SETS[] = {"geometry.hoop_elements=12", "compaction.rd=0.80",
                                 "run.stages=compaction unloading"};
enum { N_RUN_SETS = 3 };

static char dir[64];
static char base[128]; /* the undamaged output */

/* ---- files ---------------------------------------------------------------------------- */

static void path_in(const char *name, char *buf, size_t n)
{
  int k = snprintf(buf, n, "%s/%s", dir, name);
  assert_true(k > 0 && (size_t)k < n);
}

static char *slurp(const char *path, size_t *n)
{
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *s = calloc((size_t)len + 1, 1);
  if (s && fread(s, 1, (size_t)len, f) != (size_t)len) s[0] = '\0';
  fclose(f);
  if (n) *n = s ? (size_t)len : 0;
  return s;
}

/* The first n bytes of from into to (n = 0: all of it). */
static void copy_bytes(const char *from, const char *to, size_t n)
{
  size_t len;
  char *d = slurp(from, &len);
  assert_non_null(d);
  FILE *f = fopen(to, "wb");
  assert_non_null(f);
  size_t k = n && n < len ? n : len;
  assert_int_equal(fwrite(d, 1, k, f), k);
  assert_int_equal(fclose(f), 0);
  free(d);
}

/* ---- stderr capture --------------------------------------------------------------------- */

typedef struct {
  int saved;
  char path[160];
} capture;

static void capture_begin(capture *c)
{
  fflush(stderr);
  path_in("stderr.txt", c->path, sizeof c->path);
  int fd = open(c->path, O_CREAT | O_TRUNC | O_WRONLY, 0600);
  assert_true(fd >= 0);
  c->saved = dup(2);
  assert_true(c->saved >= 0);
  dup2(fd, 2);
  close(fd);
}

static char *capture_end(capture *c)
{
  fflush(stderr);
  dup2(c->saved, 2);
  close(c->saved);
  char *s = slurp(c->path, NULL);
  assert_non_null(s);
  return s;
}

/* ---- the commands ------------------------------------------------------------------------ */

enum { C_INFO, C_JSON, C_HISTORY, C_PROFILE, C_UNIFORMITY, C_REPORT, C_COMPARE, C_FROM, C_N };
static const char *const CMD_NAME[C_N] = {"info",       "info --json", "history",
                                          "profile",    "uniformity",  "report",
                                          "compare",    "run --from"};
#define ALL ((1u << C_N) - 1)
#define BIT(c) (1u << (c))
/* the commands that read a stage's own attributes and history */
#define STAGE_READERS (BIT(C_INFO) | BIT(C_JSON) | BIT(C_UNIFORMITY))

/* Command c on file path (stage: of history, profile, uniformity); the exit status, what
 * it printed on stdout and on stderr (malloc'd). */
static int run_in(int c, const char *path, const char *stage, char **out, char **err)
{
  char *buf = NULL, from_out[160], spec[200];
  size_t len = 0;
  FILE *o = open_memstream(&buf, &len);
  assert_non_null(o);
  capture cap;
  capture_begin(&cap);
  int st = -1;
  char *argv[] = {(char *)path};
  switch (c) {
  case C_INFO: st = cell_cmd_info(path, 0, o); break;
  case C_JSON: st = cell_cmd_info(path, 1, o); break;
  case C_HISTORY: st = cell_cmd_history(path, stage, o); break;
  case C_PROFILE: st = cell_cmd_profile(path, stage, 1, 0, o); break;
  case C_UNIFORMITY: st = cell_cmd_uniformity(path, stage, o); break;
  case C_REPORT: st = cell_cmd_report(1, argv, o); break;
  case C_COMPARE: st = cell_cmd_compare(1, argv, o); break;
  case C_FROM: {
    /* a restart from the compaction of the file runs the unloading */
    path_in("from.h5", from_out, sizeof from_out);
    snprintf(spec, sizeof spec, "%s", path);
    cell_run_opts ro = {.scene_path = SCENE, .nsets = N_RUN_SETS, .sets = (char **)RUN_SETS,
                        .out = from_out, .from_file = spec, .from_stage = "compaction",
                        .quiet = 1};
    st = cell_run(&ro);
    remove(from_out);
    path_in("from.xdmf", from_out, sizeof from_out);
    remove(from_out);
    break;
  }
  }
  *err = capture_end(&cap);
  fclose(o);
  *out = buf;
  return st;
}

/* ---- damage, with the HDF5 C API --------------------------------------------------------- */

static hid_t vstr_type(void)
{
  hid_t t = H5Tcopy(H5T_C_S1);
  assert_true(t >= 0 && H5Tset_size(t, H5T_VARIABLE) >= 0 && H5Tset_cset(t, H5T_CSET_UTF8) >= 0);
  return t;
}

/* Replace attribute obj.name by one of type t, n values (n = 0: a scalar), from buf. */
static void put_attr(hid_t f, const char *obj, const char *name, hid_t t, hsize_t n,
                     const void *buf)
{
  hid_t o = H5Oopen(f, obj, H5P_DEFAULT);
  assert_true(o >= 0);
  if (H5Aexists(o, name) > 0) assert_true(H5Adelete(o, name) >= 0);
  hid_t sp = n ? H5Screate_simple(1, &n, NULL) : H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(o, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  assert_true(sp >= 0 && a >= 0);
  assert_true(H5Awrite(a, t, buf) >= 0);
  H5Aclose(a);
  H5Sclose(sp);
  H5Oclose(o);
}

/* Three variable-length strings where one belongs. */
static void vstr_array(hid_t f, const char *obj, const char *name)
{
  const char *v[3] = {"converged", "a second string", "a third"};
  hid_t t = vstr_type();
  put_attr(f, obj, name, t, 3, v);
  H5Tclose(t);
}

/* Three fixed-length strings of 16 bytes. */
static void fstr_array(hid_t f, const char *obj, const char *name)
{
  char v[3][16] = {"converged", "converged", "converged"};
  hid_t t = H5Tcopy(H5T_C_S1);
  assert_true(t >= 0 && H5Tset_size(t, 16) >= 0);
  put_attr(f, obj, name, t, 3, v);
  H5Tclose(t);
}

/* Replace dataset path by one of type t and shape dims, zero-filled (nothing written). */
static void put_dset(hid_t f, const char *path, hid_t t, int rank, const hsize_t *dims)
{
  if (H5Lexists(f, path, H5P_DEFAULT) > 0) assert_true(H5Ldelete(f, path, H5P_DEFAULT) >= 0);
  hid_t sp = H5Screate_simple(rank, dims, NULL);
  hid_t d = H5Dcreate2(f, path, t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  assert_true(sp >= 0 && d >= 0);
  H5Dclose(d);
  H5Sclose(sp);
}

/* The shape of dataset path. */
static void dims_of(hid_t f, const char *path, int rank, hsize_t *dims)
{
  hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  assert_true(d >= 0);
  hid_t sp = H5Dget_space(d);
  assert_int_equal(H5Sget_simple_extent_ndims(sp), rank);
  H5Sget_simple_extent_dims(sp, dims, NULL);
  H5Sclose(sp);
  H5Dclose(d);
}

static void m_sn_long(hid_t f)
{
  double v[1000];
  for (int i = 0; i < 1000; i++) v[i] = i;
  put_attr(f, "results", "SN", H5T_IEEE_F64LE, 1000, v);
}
static void m_reason_vstr(hid_t f) { vstr_array(f, "stages/compaction", "reason"); }
static void m_status_fstr(hid_t f) { fstr_array(f, "stages/unloading", "status"); }
static void m_scene_vstr(hid_t f) { vstr_array(f, "scene", "cohesion.model"); }
static void m_version_vstr(hid_t f) { vstr_array(f, "/", "version"); }
static void m_program_fstr(hid_t f) { fstr_array(f, "/", "program"); }
static void m_reason_huge(hid_t f)
{
  /* variable length: the string lives in the file's heap, not in the attribute's 64 kB */
  size_t n = 100000;
  char *s = malloc(n + 1);
  assert_non_null(s);
  memset(s, 'x', n);
  s[n] = '\0';
  hid_t t = vstr_type();
  put_attr(f, "stages/compaction", "reason", t, 0, &s);
  H5Tclose(t);
  free(s);
}
static void m_sn_string(hid_t f)
{
  const char *s = "0.5";
  hid_t t = vstr_type();
  put_attr(f, "results", "SN", t, 0, &s);
  H5Tclose(t);
}
static void m_increments_double(hid_t f)
{
  double v = 3.5;
  put_attr(f, "stages/compaction", "increments", H5T_IEEE_F64LE, 0, &v);
}
static void m_iterations_i64(hid_t f)
{
  long long v = 1LL << 40;
  put_attr(f, "stages/compaction", "iterations", H5T_STD_I64LE, 0, &v);
}
static void m_order_two(hid_t f)
{
  int v[2] = {0, 1};
  put_attr(f, "stages/compaction", "order", H5T_STD_I32LE, 2, v);
}
static void m_w_three(hid_t f)
{
  double v[3] = {0.1, 0.2, 0.3};
  put_attr(f, "stages/compaction/checkpoint", "W", H5T_IEEE_F64LE, 3, v);
}
static void m_history_rank2(hid_t f)
{
  hsize_t d[2] = {8, CELL_H_NCOL};
  put_dset(f, "stages/compaction/history", H5T_IEEE_F64LE, 2, d);
}
static void m_top_p_extent(hid_t f)
{
  hsize_t d[2];
  dims_of(f, "stages/compaction/profiles/top_p", 2, d);
  d[1] += 1;
  put_dset(f, "stages/compaction/profiles/top_p", H5T_IEEE_F64LE, 2, d);
}
static void m_u_extent(hid_t f)
{
  hsize_t d[2];
  dims_of(f, "stages/compaction/checkpoint/u", 2, d);
  d[0] -= 1;
  put_dset(f, "stages/compaction/checkpoint/u", H5T_IEEE_F64LE, 2, d);
}
static void m_sig_int(hid_t f)
{
  hsize_t d[2];
  dims_of(f, "stages/compaction/checkpoint/sig", 2, d);
  put_dset(f, "stages/compaction/checkpoint/sig", H5T_STD_I32LE, 2, d);
}
static void m_gp_field(hid_t f)
{
  /* the Gauss-point compound without eqps: HDF5 would leave it unread, not fail */
  hsize_t d;
  dims_of(f, "stages/compaction/checkpoint/gp", 1, &d);
  hsize_t four = 4;
  hid_t a = H5Tarray_create2(H5T_IEEE_F64LE, 1, &four), t = H5Tcreate(H5T_COMPOUND, 40);
  assert_true(a >= 0 && t >= 0 && H5Tinsert(t, "cpinv", 0, a) >= 0 &&
              H5Tinsert(t, "omega", 32, H5T_IEEE_F64LE) >= 0);
  put_dset(f, "stages/compaction/checkpoint/gp", t, 1, &d);
  H5Tclose(t);
  H5Tclose(a);
}
static void m_results_dset(hid_t f)
{
  assert_true(H5Ldelete(f, "results", H5P_DEFAULT) >= 0);
  hsize_t d = 3;
  put_dset(f, "results", H5T_IEEE_F64LE, 1, &d);
}

typedef struct {
  const char *name;
  void (*damage)(hid_t f); /* NULL: the file is made by make */
  void (*make)(const char *path);
  unsigned cmds;           /* the commands that read the damaged object */
  const char *stage;       /* of history, profile and uniformity */
  const char *msg, *msg2;  /* expected on stderr (with the file's path; msg2 may be NULL) */
} rcase;

static void mk_truncated(const char *path)
{
  size_t n;
  free(slurp(base, &n));
  copy_bytes(base, path, n / 2);
}
static void mk_text(const char *path)
{
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs("[geometry]\nhoop_elements = 12\n", f);
  fclose(f);
}
static void mk_foreign(const char *path)
{
  /* what h5py makes of f['r'] = numpy.random.rand(10) */
  hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  assert_true(f >= 0);
  hsize_t n = 10;
  double v[10] = {0.31, 0.72, 0.05, 0.99, 0.43, 0.18, 0.64, 0.27, 0.86, 0.51};
  hid_t sp = H5Screate_simple(1, &n, NULL);
  hid_t d = H5Dcreate2(f, "r", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  assert_true(d >= 0 && H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0);
  H5Dclose(d);
  H5Sclose(sp);
  H5Fclose(f);
}

#define SREAD (BIT(C_INFO) | BIT(C_JSON) | BIT(C_UNIFORMITY) | BIT(C_REPORT))
static const rcase CASES[] = {
    {"SN of 1000 values", m_sn_long, NULL, BIT(C_INFO) | BIT(C_JSON) | BIT(C_REPORT), NULL,
     "attribute SN of /results has 1000 values, expected 1", NULL},
    {"reason: 3 strings", m_reason_vstr, NULL, SREAD | BIT(C_FROM), NULL,
     "attribute reason of /stages/compaction has 3 strings, expected 1", NULL},
    {"status: 3 fixed strings", m_status_fstr, NULL, SREAD | BIT(C_COMPARE), "unloading",
     "attribute status of /stages/unloading has 3 strings, expected 1", NULL},
    {"scene key: 3 strings", m_scene_vstr, NULL,
     BIT(C_INFO) | BIT(C_JSON) | BIT(C_REPORT) | BIT(C_COMPARE), NULL,
     "attribute cohesion.model of /scene has 3 strings, expected 1", NULL},
    {"version: 3 strings", m_version_vstr, NULL, BIT(C_INFO) | BIT(C_JSON), NULL,
     "attribute version of / has 3 strings, expected 1", NULL},
    {"program: 3 strings", m_program_fstr, NULL, ALL, NULL,
     "attribute program of / has 3 strings, expected 1", NULL},
    {"reason of 100000 bytes", m_reason_huge, NULL, SREAD | BIT(C_FROM), NULL,
     "attribute reason of /stages/compaction is a string of 100000 bytes", NULL},
    {"SN a string", m_sn_string, NULL, BIT(C_INFO) | BIT(C_JSON) | BIT(C_REPORT), NULL,
     "attribute SN of /results is a string, expected a floating-point number", NULL},
    {"increments a double", m_increments_double, NULL, STAGE_READERS | BIT(C_FROM), NULL,
     "attribute increments of /stages/compaction is a floating-point number, expected an "
     "integer", NULL},
    {"iterations a 64-bit integer", m_iterations_i64, NULL, STAGE_READERS | BIT(C_FROM), NULL,
     "attribute iterations of /stages/compaction is a 64-bit signed integer", NULL},
    {"order of 2 values", m_order_two, NULL, BIT(C_INFO) | BIT(C_JSON), NULL,
     "attribute order of /stages/compaction has 2 values, expected 1", NULL},
    {"checkpoint W of 3 values", m_w_three, NULL, BIT(C_FROM), NULL,
     "attribute W of /stages/compaction/checkpoint has 3 values, expected 2", NULL},
    {"history of rank 2", m_history_rank2, NULL,
     STAGE_READERS | BIT(C_HISTORY) | BIT(C_PROFILE) | BIT(C_FROM), NULL,
     "/stages/compaction/history has rank 2, expected 1", NULL},
    {"profile top_p one column more", m_top_p_extent, NULL, BIT(C_PROFILE) | BIT(C_UNIFORMITY),
     NULL, "/stages/compaction/profiles/top_p has ", "entries along dimension 1, expected"},
    {"checkpoint u one row short", m_u_extent, NULL, BIT(C_FROM), NULL,
     "/stages/compaction/checkpoint/u has ", "entries along dimension 0, expected"},
    {"checkpoint sig of integers", m_sig_int, NULL, BIT(C_FROM), NULL,
     "dataset /stages/compaction/checkpoint/sig is an integer, expected a floating-point number", NULL},
    {"checkpoint gp without eqps", m_gp_field, NULL, BIT(C_FROM), NULL,
     "dataset /stages/compaction/checkpoint/gp has no field eqps", NULL},
    {"results a dataset", m_results_dset, NULL, BIT(C_INFO) | BIT(C_JSON) | BIT(C_REPORT), NULL,
     "/results is not a group", NULL},
    {"truncated", NULL, mk_truncated, ALL, NULL, "truncated or damaged", NULL},
    {"not HDF5", NULL, mk_text, ALL, NULL, "not an HDF5 file", NULL},
    {"foreign HDF5", NULL, mk_foreign, ALL, NULL, "not a cellwork output file", NULL},
};
enum { NCASES = sizeof CASES / sizeof CASES[0] };

static int case_index(const char *name)
{
  for (int k = 0; k < NCASES; k++)
    if (!strcmp(CASES[k].name, name)) return k;
  fail_msg("no case \"%s\"", name);
  return -1;
}

/* The damaged copy of case k, DIR/case<k>.h5. */
static void make_case(int k, char *path, size_t n)
{
  char name[32];
  snprintf(name, sizeof name, "case%d.h5", k);
  path_in(name, path, n);
  const rcase *c = &CASES[k];
  if (c->make) {
    c->make(path);
    return;
  }
  copy_bytes(base, path, 0);
  hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
  assert_true(f >= 0);
  c->damage(f);
  assert_true(H5Fclose(f) >= 0);
}

/* ---- set-up -------------------------------------------------------------------------------- */

static int setup(void **state)
{
  (void)state;
  snprintf(dir, sizeof dir, "/tmp/cellwork-readers-XXXXXX");
  if (!mkdtemp(dir)) return -1;
  snprintf(base, sizeof base, "%s/base.h5", dir);
  cell_run_opts o = {.scene_path = SCENE, .nsets = N_RUN_SETS, .sets = (char **)RUN_SETS,
                     .out = base, .quiet = 1};
  int st = cell_run(&o);
  if (st != 0) fprintf(stderr, "test_readers: the base run exited %d\n", st);
  return st == 0 ? 0 : -1;
}

static int teardown(void **state)
{
  (void)state;
  char cmd[128];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  return system(cmd) == 0 ? 0 : -1;
}

/* ---- the tests ------------------------------------------------------------------------------- */

/* The undamaged file passes every command (compare goes past the readers to the verdict
 * that this scene is no contact validation): the refusals below are the damage's. */
static void test_control(void **state)
{
  (void)state;
  int bad = 0;
  for (int c = 0; c < C_N; c++) {
    char *out, *err;
    const char *stage = "compaction";
    int st = run_in(c, base, stage, &out, &err);
    int want = c == C_COMPARE ? CELL_EXIT_INPUT : CELL_EXIT_OK;
    int ok = st == want && (c == C_COMPARE ? strstr(err, "not a contact-validation run") != NULL
                                           : err[0] == '\0');
    if (c != C_COMPARE && c != C_FROM) ok = ok && out[0] != '\0';
    if (!ok) {
      print_error("control, %s: exit %d (expected %d), stdout %zu bytes, stderr:\n%s\n",
                  CMD_NAME[c], st, want, strlen(out), err);
      bad = 1;
    }
    free(out);
    free(err);
  }
  if (bad) fail();
}

/* Every damaged file, every command that reads the damage: exit 2, the message with the
 * file's path, nothing on stdout. */
static void test_damaged(void **state)
{
  (void)state;
  int bad = 0;
  for (int k = 0; k < NCASES; k++) {
    const rcase *rc = &CASES[k];
    char path[160];
    make_case(k, path, sizeof path);
    for (int c = 0; c < C_N; c++) {
      if (!(rc->cmds & BIT(c))) continue;
      char *out, *err;
      int st = run_in(c, path, rc->stage ? rc->stage : "compaction", &out, &err);
      int ok = st == CELL_EXIT_INPUT && out[0] == '\0' && strstr(err, rc->msg) &&
               (!rc->msg2 || strstr(err, rc->msg2)) && strstr(err, path);
      if (!ok) {
        print_error("%s, %s: exit %d (expected %d), stdout %zu bytes (expected none), "
                    "stderr (expected to name %s and say [%s]%s%s):\n%s\n", rc->name,
                    CMD_NAME[c], st, CELL_EXIT_INPUT, strlen(out), path, rc->msg,
                    rc->msg2 ? " and " : "", rc->msg2 ? rc->msg2 : "", err);
        bad = 1;
      }
      free(out);
      free(err);
    }
  }
  if (bad) fail();
}

/* report over several files prints its table only when every file was read: one damaged
 * file among good ones gives exit 2, the damaged one named, and no table. */
static void test_report_all_or_nothing(void **state)
{
  (void)state;
  char bad1[160], bad2[160];
  make_case(case_index("reason: 3 strings"), bad1, sizeof bad1);
  make_case(case_index("foreign HDF5"), bad2, sizeof bad2);
  char *files[] = {base, bad1, base, bad2};
  char *buf = NULL;
  size_t len = 0;
  FILE *o = open_memstream(&buf, &len);
  assert_non_null(o);
  capture cap;
  capture_begin(&cap);
  int st = cell_cmd_report(4, files, o);
  char *err = capture_end(&cap);
  fclose(o);
  if (st != CELL_EXIT_INPUT || len != 0 || !strstr(err, bad1) || !strstr(err, bad2)) {
    print_error("report of two good and two bad files: exit %d (expected 2), %zu bytes on "
                "stdout (expected none), stderr (expected to name %s and %s):\n%s\n", st, len,
                bad1, bad2, err);
    fail();
  }
  free(buf);
  free(err);
}

/* ---- end to end: bin/cellwork in a child process ------------------------------------------- */

static const char *bin(void)
{
  const char *b = getenv("CELLWORK_BIN");
  return b && *b ? b : "bin/cellwork";
}

/* Run argv (argv[0] = the binary) with stdout and stderr into files; its exit status
 * (-1: killed by a signal or after the 60 s deadline). */
static int spawn(char *const argv[], char **out, char **err)
{
  char po[160], pe[160];
  path_in("child.out", po, sizeof po);
  path_in("child.err", pe, sizeof pe);
  pid_t pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    int fo = open(po, O_CREAT | O_TRUNC | O_WRONLY, 0600);
    int fe = open(pe, O_CREAT | O_TRUNC | O_WRONLY, 0600);
    if (fo < 0 || fe < 0 || dup2(fo, 1) < 0 || dup2(fe, 2) < 0) _exit(127);
    execv(argv[0], argv);
    _exit(127);
  }
  int status = 0;
  struct timespec tick = {0, 10 * 1000 * 1000};
  for (int i = 0;; i++) {
    pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    assert_true(r == 0 || errno == EINTR);
    if (i == 6000) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      status = -1;
      break;
    }
    nanosleep(&tick, NULL);
  }
  *out = slurp(po, NULL);
  *err = slurp(pe, NULL);
  assert_true(*out && *err);
  return status >= 0 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* Every reader command of bin/cellwork on a truncated file and on a file with an array of
 * strings for a stage's reason: exit 2, a message naming the file, nothing on stdout --
 * from the commands that read the damage (history, profile and compare do not read the
 * compaction's reason: exit 0 for the first two, and compare's verdict on this scene). */
static void test_cli(void **state)
{
  (void)state;
  char trunc[160], reason[160];
  make_case(case_index("truncated"), trunc, sizeof trunc);
  make_case(case_index("reason: 3 strings"), reason, sizeof reason);
  const char *files[] = {trunc, reason};
  const char *msgs[] = {"truncated or damaged", "attribute reason of /stages/compaction has 3 strings"};
  int bad = 0;
  for (int i = 0; i < 2; i++) {
    char *f = (char *)files[i], *b = (char *)bin();
    char *const cmds[][9] = {
        {b, "info", f, NULL},
        {b, "info", f, "--json", NULL},
        {b, "history", f, "compaction", "--csv", NULL},
        {b, "profile", f, "compaction", "1", "--plane", "top", "--csv", NULL},
        {b, "uniformity", f, "compaction", NULL},
        {b, "report", f, NULL},
        {b, "compare", f, NULL},
    };
    for (size_t k = 0; k < sizeof cmds / sizeof cmds[0]; k++) {
      int reads = i == 0 || (k != 2 && k != 3 && k != 6);
      int want = i == 1 && (k == 2 || k == 3) ? CELL_EXIT_OK : CELL_EXIT_INPUT;
      const char *msg = reads ? msgs[i] : "not a contact-validation run";
      char *out, *err;
      int st = spawn(cmds[k], &out, &err);
      int ok = st == want && (want ? out[0] == '\0' && strstr(err, f) && strstr(err, msg)
                                   : err[0] == '\0' && out[0] != '\0');
      if (!ok) {
        print_error("%s %s %s: exit %d (expected %d), stdout %zu bytes, stderr (expected "
                    "[%s]):\n%s\n", b, cmds[k][1], f, st, want, strlen(out),
                    want ? msg : "", err);
        bad = 1;
      }
      free(out);
      free(err);
    }
  }
  if (bad) fail();
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_control),
      cmocka_unit_test(test_damaged),
      cmocka_unit_test(test_report_all_or_nothing),
      cmocka_unit_test(test_cli),
  };
  return cmocka_run_group_tests_name("readers", tests, setup, teardown);
}
