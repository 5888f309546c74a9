/* fuzz_output.c -- libFuzzer target: the readers of output files (issue 13; `make fuzz`).
 *
 * Byte mutations of an HDF5 file mostly test HDF5's own parser (and HDF5 1.10 has known
 * crashes on malformed files, not ours to fix).  Here the input is instead a program of
 * edits, applied through the HDF5 API to a real output made at start-up (the default
 * scene at N = 24, its whole life): every file a reader then sees is valid HDF5 whose
 * content is hostile -- an attribute or dataset deleted, or replaced by one of another
 * type (double, integer, string, several strings, variable-length string) or another
 * shape (0 to 2000 values, rank 1 to 3), values NaN, Inf or huge, a stage renamed, the
 * file cut short.  Then every reader runs on it: info (text and JSON), history and
 * profile of every stage, uniformity, report, compare, and the restart readers
 * (checkpoint, stage record).  The same edits go to a checkpoint of the running
 * compaction (OUT.resume, taken at its 5th clean point at start-up), which --resume reads
 * and continues from: read, and a resumed stage run for one increment from what was
 * read.  Each must succeed or refuse with an error: never a crash, a sanitizer report, or
 * a hang. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <hdf5.h>

#include "cell.h"
#include "mesh.h"
#include "output.h"
#include "stage.h"
#include "validate.h"

/* gmsh 4.8 leaks a little in its mesh generator (the seed run and the mesh, at start-up
 * only); every other leak is a finding */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:libgmsh.so\n"; }

/* the objects of the seed files: datasets and groups (attr = NULL) and attributes; file 0
 * the output, 1 its checkpoint */
typedef struct {
  char *obj, *attr;
  int file;
} target;

static target *tg;
static int ntg, cap, in_file;
static char seed[64], work[64], seed_ck[80], work_ck[80], run_id[64];
static cell_mesh *mesh;
static cell_scene scene_of_seed;
static unsigned char *seed_bytes[2];
static size_t seed_n[2];

static void add(const char *obj, const char *attr)
{
  if (ntg == cap) {
    cap = cap ? 2 * cap : 256;
    tg = realloc(tg, (size_t)cap * sizeof *tg);
    if (!tg) abort();
  }
  tg[ntg].obj = strdup(obj);
  tg[ntg].attr = attr ? strdup(attr) : NULL;
  tg[ntg].file = in_file;
  ntg++;
}

static herr_t on_attr(hid_t loc, const char *name, const H5A_info_t *ai, void *ctx)
{
  (void)loc;
  (void)ai;
  add(ctx, name);
  return 0;
}

static herr_t on_obj(hid_t root, const char *name, const H5O_info_t *oi, void *ctx)
{
  (void)ctx;
  char p[600];
  snprintf(p, sizeof p, "/%s", strcmp(name, ".") ? name : "");
  if (strcmp(name, ".")) add(p, NULL);
  hid_t o = H5Oopen(root, name, H5P_DEFAULT);
  if (o >= 0) {
    H5Aiterate2(o, H5_INDEX_NAME, H5_ITER_NATIVE, NULL, on_attr, p);
    H5Oclose(o);
  }
  (void)oi;
  return 0;
}

static void slurp(const char *path, int k)
{
  FILE *s = fopen(path, "rb");
  if (!s) abort();
  fseek(s, 0, SEEK_END);
  seed_n[k] = (size_t)ftell(s);
  rewind(s);
  seed_bytes[k] = malloc(seed_n[k]);
  if (!seed_bytes[k] || fread(seed_bytes[k], 1, seed_n[k], s) != seed_n[k]) abort();
  fclose(s);
}

static void list_objects(const char *path, int k)
{
  hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) abort();
  in_file = k;
  H5Ovisit(f, H5_INDEX_NAME, H5_ITER_NATIVE, on_obj, NULL);
  H5Fclose(f);
}

/* the checkpoint of the seed's compaction at its 5th clean point (of about 15) */
static int ck_seen;
static int ck_due(void *ctx) { return (void)ctx, ++ck_seen == 5; }
static int ck_write(void *ctx, const cell_stage_record *r, const cell_resume *rs)
{
  (void)ctx;
  return cell_output_write_checkpoint(seed, run_id, mesh, r, rs, 0);
}

static void cleanup(void)
{
  const char *files[] = {seed, work, seed_ck, work_ck};
  for (int i = 0; i < 4; i++) {
    char x[96];
    remove(files[i]);
    snprintf(x, sizeof x, "%.*s.xdmf", (int)strlen(files[i]) - 3, files[i]);
    if (i < 2) remove(x);
  }
}

static int init(void)
{
  snprintf(seed, sizeof seed, "/tmp/cw_fuzz_seed_%ld.h5", (long)getpid());
  snprintf(work, sizeof work, "/tmp/cw_fuzz_work_%ld.h5", (long)getpid());
  snprintf(seed_ck, sizeof seed_ck, "%s.resume", seed);
  snprintf(work_ck, sizeof work_ck, "%s.resume", work);
  atexit(cleanup);
  char *sets[] = {"geometry.hoop_elements=24", "compaction.rd=0.80"};
  const char *scene = getenv("CW_FUZZ_SCENE") ? getenv("CW_FUZZ_SCENE") : "studies/default.ini";
  cell_run_opts o = {.scene_path = scene, .nsets = 2, .sets = sets, .out = seed, .quiet = 1};
  if (cell_run(&o) != 0) {
    fprintf(stderr, "fuzz_output: the seed run of %s failed (run from the project root)\n", scene);
    abort();
  }
  cell_scene *sc = &scene_of_seed;
  char version[64], from[64];
  if (cell_scene_load(sc, scene, 2, sets) || cell_mesh_create(sc, &mesh) ||
      cell_output_read_scene(seed, sc, version, sizeof version, from, sizeof from, run_id,
                             sizeof run_id))
    abort();
  cell_model *md;
  cell_stage_def d;
  cell_stage_record r;
  if (cell_model_create(sc, mesh, &md) || cell_stage_define(sc, CELL_STAGE_COMPACTION, &d) ||
      cell_record_init(&r, CELL_STAGE_COMPACTION, mesh->n_arc))
    abort();
  const cell_stage_hooks hk = {.checkpoint_due = ck_due, .checkpoint = ck_write};
  if (cell_stage_run(md, &d, &hk, &r) || access(seed_ck, R_OK)) abort();
  cell_record_free(&r);
  cell_model_destroy(&md);
  list_objects(seed, 0);
  list_objects(seed_ck, 1);
  slurp(seed, 0);
  slurp(seed_ck, 1);
  return 0;
}

/* ---- the edit program ------------------------------------------------------------------ */

typedef struct {
  const uint8_t *d;
  size_t n, i;
} reader;

static unsigned u8(reader *r) { return r->i < r->n ? r->d[r->i++] : 0; }
static unsigned u16(reader *r) { return u8(r) | u8(r) << 8; }

static double value(reader *r)
{
  static const double special[] = {NAN, INFINITY, -INFINITY, 1e308, -1e308, 0, -0.0, 1,
                                   -1, 2147483648.0, 1e-320, 3};
  unsigned k = u8(r);
  if (k < 12) return special[k];
  return (double)(int16_t)u16(r) / (1 + (k & 7));
}

static void replace(hid_t f, const target *t, reader *r)
{
  unsigned kind = u8(r) % 6, n = u16(r) % 2001;
  int rank = 1 + (int)(u8(r) % 3);
  hsize_t dims[3] = {n, 1, 1};
  if (rank > 1) dims[1] = 1 + u8(r) % 8;
  if (rank > 2) dims[2] = 1 + u8(r) % 4;
  hid_t sp = kind == 5 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims, NULL);
  hid_t ty = -1;
  size_t count = kind == 5 ? 1 : (size_t)(dims[0] * dims[1] * dims[2]);
  void *buf = NULL;
  if (kind == 0 || kind == 1) { /* doubles, integers */
    double *v = calloc(count + 1, sizeof *v);
    int *iv = calloc(count + 1, sizeof *iv);
    for (size_t k = 0; k < count && k < 64; k++) v[k] = value(r), iv[k] = (int)u16(r) - 100;
    ty = H5Tcopy(kind == 0 ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT);
    buf = kind == 0 ? (void *)v : (void *)iv;
    free(kind == 0 ? (void *)iv : (void *)v);
  } else if (kind == 2 || kind == 3) { /* fixed-length strings, maybe unterminated */
    size_t len = 1 + u8(r) % 40;
    char *s = calloc(count * len + 1, 1);
    for (size_t k = 0; k < count * len && k < 256; k++) s[k] = (char)(u8(r) | 1);
    ty = H5Tcopy(H5T_C_S1);
    H5Tset_size(ty, len);
    H5Tset_strpad(ty, kind == 2 ? H5T_STR_NULLPAD : H5T_STR_NULLTERM);
    buf = s;
  } else { /* variable-length strings: several (kind 4) or one (5) */
    char **s = calloc(count + 1, sizeof *s);
    for (size_t k = 0; k < count; k++) s[k] = k % 2 ? "converged" : "";
    ty = H5Tcopy(H5T_C_S1);
    H5Tset_size(ty, H5T_VARIABLE);
    buf = s;
  }
  if (t->attr) {
    hid_t o = H5Oopen(f, t->obj, H5P_DEFAULT);
    if (o >= 0) {
      H5Adelete(o, t->attr);
      hid_t a = H5Acreate2(o, t->attr, ty, sp, H5P_DEFAULT, H5P_DEFAULT);
      if (a >= 0) H5Awrite(a, ty, buf), H5Aclose(a);
      H5Oclose(o);
    }
  } else if (H5Lexists(f, t->obj, H5P_DEFAULT) > 0) {
    H5Ldelete(f, t->obj, H5P_DEFAULT);
    hid_t d = H5Dcreate2(f, t->obj, ty, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0) H5Dwrite(d, ty, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf), H5Dclose(d);
  }
  free(buf);
  H5Tclose(ty);
  H5Sclose(sp);
}

static void edit(const uint8_t *data, size_t n)
{
  reader r = {data, n, 0};
  const char *path[2] = {work, work_ck};
  hid_t fs[2];
  for (int k = 0; k < 2; k++) {
    FILE *w = fopen(path[k], "wb");
    if (!w || fwrite(seed_bytes[k], 1, seed_n[k], w) != seed_n[k] || fclose(w)) abort();
    if ((fs[k] = H5Fopen(path[k], H5F_ACC_RDWR, H5P_DEFAULT)) < 0) abort();
  }
  size_t cut[2] = {0, 0};
  for (unsigned nop = 1 + u8(&r) % 6; nop-- && r.i < r.n;) {
    const target *t = &tg[u16(&r) % (unsigned)ntg];
    const hid_t f = fs[t->file];
    switch (u8(&r) % 5) {
    case 0: /* delete */
      if (t->attr) {
        hid_t o = H5Oopen(f, t->obj, H5P_DEFAULT);
        if (o >= 0) H5Adelete(o, t->attr), H5Oclose(o);
      } else {
        H5Ldelete(f, t->obj, H5P_DEFAULT);
      }
      break;
    case 1:
    case 2: replace(f, t, &r); break;
    case 3: /* rename a link (a stage) to another name */
      if (!t->attr && H5Lexists(f, t->obj, H5P_DEFAULT) > 0) {
        static const char *const names[] = {"/stages/compaction", "/stages/probe-normal",
                                            "/stages/x.partial", "/stages/unloading",
                                            "/results", "/stages/ejection/frames/0"};
        H5Lmove(f, t->obj, f, names[u8(&r) % 6], H5P_DEFAULT, H5P_DEFAULT);
      }
      break;
    default: cut[t->file] = 1 + (size_t)(u16(&r) | u16(&r) << 16) % seed_n[t->file]; break;
    }
  }
  for (int k = 0; k < 2; k++) {
    H5Fclose(fs[k]);
    if (cut[k] && truncate(path[k], (off_t)cut[k]) != 0) abort();
  }
}

/* the seed run takes seconds under the sanitizers: before the per-input timeout starts */
int LLVMFuzzerInitialize(int *argc, char ***argv);
int LLVMFuzzerInitialize(int *argc, char ***argv)
{
  (void)argc;
  (void)argv;
  return init();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t n)
{
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
  edit(data, n);
  FILE *out = fopen("/dev/null", "w");
  if (!out) abort();
  cell_cmd_info(work, 0, out);
  cell_cmd_info(work, 1, out);
  for (int s = 0; s < CELL_STAGE_COUNT; s++) {
    const char *st = cell_stage_name((cell_stage_id)s);
    cell_cmd_history(work, st, out);
    cell_cmd_profile(work, st, 3, s % 2, out);
    cell_stage_record rec;
    if (cell_output_read_stage(work, st, &rec) == 0) cell_record_free(&rec);
    cell_checkpoint ck;
    if (cell_output_read_checkpoint(work, st, mesh, &ck) == 0) cell_checkpoint_free(&ck);
  }
  cell_cmd_uniformity(work, "compaction", out);
  char *files[] = {work};
  cell_cmd_report(1, files, out);
  char *cargs[] = {work};
  cell_cmd_compare(1, cargs, out);
  fclose(out);
  /* --resume's reader, and the stage continued for one increment from what it read */
  cell_stage_record rec;
  cell_resume rs;
  if (cell_output_read_resume(work, run_id, "compaction", mesh, &rec, &rs) == 0) {
    cell_model *md;
    cell_stage_def d;
    if (cell_model_create(&scene_of_seed, mesh, &md) ||
        cell_stage_define(&scene_of_seed, CELL_STAGE_COMPACTION, &d))
      abort();
    const int inc = rec.nrow > 0 ? (int)rec.rows[(size_t)(rec.nrow - 1) * CELL_H_NCOL] : 0;
    if (inc >= 0 && inc < 1000) d.step_opts.max_increments = inc + 1;
    const cell_stage_hooks none = {0};
    cell_stage_resume(md, &d, &none, &rec, &rs);
    cell_model_destroy(&md);
    cell_record_free(&rec);
    cell_resume_free(&rs);
  }
  return 0;
}
