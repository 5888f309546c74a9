/* output.c -- the HDF5 output file of a run, its XDMF companion and the reader commands
 * (output.h; SPEC section 7).
 *
 * ==== The file layout (format_version 1) ================================================
 *
 * One HDF5 file per run, OUT.h5, and beside it OUT.xdmf (same basename; a path that does
 * not end in .h5/.hdf5/.hdf gets ".xdmf" appended).  Strings are variable-length UTF-8
 * (h5py reads them as str), doubles IEEE little-endian, integers 32-bit little-endian,
 * flags unsigned 8-bit.  Indices are 0-based.  No value is ever NaN or Inf: every double
 * is checked before it is written, and a write that meets one fails (CW_ERR_INTERNAL,
 * naming the dataset and the index) without touching the file's earlier content.
 *
 * /                       attributes: program = "cellwork", version, format_version (int,
 *                         1), scene_path, kind ("plane_strain" | "axisymmetric"), created
 *                         (UTC, "YYYY-MM-DDThh:mm:ssZ")
 * /scene                  one string attribute per scene key, named "section.key", value
 *                         as the scene file would have it (cell_scene_foreach); creation
 *                         order is tracked, so readers list them in the scene's order
 * /mesh                   attributes radius (R), thickness (t)
 *   nodes        [nnode][2]  double  reference coordinates x, y (axisymmetric: r, z)
 *   elements     [nelem][4]  int     node numbers, counter-clockwise
 *   element_set  [nelem]     int     0 core, 1 layer
 *   layer        [n_layer]   int     layer elements in arc order (n_layer = N)
 *   sets/arc     [n_arc]     int     arc nodes from (R,0) to (0,R)
 *   sets/axis_x, sets/axis_y int     nodes on y = 0 (by x), on x = 0 (by y)
 * /stages/<name>          name = cell_stage_name: "compaction", "unloading", "ejection",
 *                         "probe-normal", "probe-transverse"
 *     attributes: status ("converged" | "stopped"), reason, order (int: position in the
 *     run, 0, 1, ...), increments, iterations, cuts, factorizations, symbolic (int),
 *     t_assembly, t_factor, t_solve, t_wall (double, seconds)
 *   history      [nrow] compound, one double field per column, in this order: increment,
 *                time, Lx, Ly, RD, Fx, Fy, a_top, a_side, tied_top, tied_side, failed,
 *                iterations, cuts, wall (cell_hcol_name; h5py:
 *                f['stages/compaction/history']['RD'])
 *   profiles/top_x, top_p, side_y, side_p   [nrow][n_arc] double: per history row, per
 *                arc node (arc order), the coordinate along the plane (current x on the
 *                top plane, current y on the side plane) and the contact pressure there
 *                (0 off contact); n_arc is 0 when the run recorded no profiles
 *   frames/<k>   k = 0, 1, ... (decimal), a field frame; attributes row (index into
 *                history), increment (the history's increment column), time (pseudo-time)
 *     displacement [nnode][3] double  (u_x, u_y, 0): 3 components for ParaView
 *     stress       [ngp][4]   double  Cauchy {s11, s22, s12, s33}; ngp = 4 nelem, point
 *                                     g of element e is row 4 e + g
 *     eqps, omega, D [ngp]    double  equivalent plastic strain, damage initiation,
 *                                     damage (the rate-independent D)
 *     cell_mises, cell_sigma_m, cell_eqps, cell_omega, cell_D  [nelem] double: element
 *                averages over the 4 Gauss points (Mises stress, mean stress tr(s)/3
 *                positive in tension, eqps, omega, D), cell-centred fields for ParaView
 *   checkpoint   (only for a record with has_checkpoint): the full state at the stage's
 *                end, enough to restart from it bit for bit
 *     attributes: time, W [2] (top, side plane displacement), F_start [2], damage_on
 *     u            [nnode][2] double
 *     gp           [ngp] compound {cpinv double[4], eqps, omega, upl, D, Dv, eta double,
 *                  failed int} (mat_state, packed)
 *     sig          [ngp][4] double
 *     efailed      [nelem] uint8
 *     tied_top, tied_side  [n_arc] uint8
 * /results                attributes SN, ST, ST_over_SN, springback,
 *                         side_load_after_unloading, Rx, Ry, Rx_unloaded, Ry_unloaded,
 *                         Rx_compacted, Ry_compacted
 *                         (double), failed_layer_elements (int), peak_compaction_stress
 *                         (double); an undefined result (has_* = 0) is absent
 *
 * Writing.  cell_output_create truncates the file and writes /, /scene, /mesh and an
 * empty /stages.  Each later write opens the file (read-write), writes and closes it, so
 * a run stopped between two writes leaves a valid file with every completed stage.  A
 * stage is built under /stages/<name>.partial and renamed to /stages/<name> (replacing an
 * older group of that name) only once it is complete (/results likewise, through
 * /results.partial): a failed write (a NaN, a full disk) leaves no half stage behind.
 * A process killed in the middle of an HDF5 write can still corrupt the file (HDF5 1.10
 * has no journal).  Replaced groups leave unused space (h5repack reclaims it).  Readers
 * ignore link names under /stages that contain a '.'.
 *
 * XDMF (written after every write, through a temporary file and rename): XDMF 3, a
 * temporal collection of every frame of every stage (stages in `order`, frames by k), the
 * time of a frame being its running index 0, 1, ... over the whole run (the stage, the
 * increment and the pseudo-time are Information elements of each grid).  Each grid:
 * topology Quadrilateral from /mesh/elements, geometry XY from /mesh/nodes (reference
 * configuration: ParaView's "Warp By Vector" with displacement shows the deformed one),
 * node attribute displacement (Vector), cell attributes element_set and every cell_*
 * dataset of the frame.  Data paths are "BASENAME.h5:/path": the pair moves together.
 * A file with no frames yet gets a single grid "mesh" (the reference mesh).
 *
 * info --json: one object {program, version, scene_path, kind, created, mesh {nnode,
 * nelem, N, n_arc}, scene {section: {key: value}}, stages {name: {order, status, reason,
 * counters, rows, frames, has_checkpoint, last {column: value} | null}} in `order`,
 * results {name: value | null}}.  A scene value is a JSON number when the whole string
 * is a finite decimal number (copied verbatim when already in JSON syntax), else a string
 * (escaped; invalid UTF-8 becomes U+FFFD); other numbers are the shortest form that reads
 * back as the same double.
 *
 * Reader exit statuses (cell_cmd_*): 0 ok; 2 a bad argument or a file, stage or increment
 * that does not exist, or a file that is not a cellwork output (message names it); 1 a
 * failure reading an existing cellwork file or writing the output stream.
 * =========================================================================================
 *
 * HDF5's automatic error printing is switched off inside every public function (and the
 * caller's handler restored on return); failures are reported once through CW_ERROR with
 * the file path and the object name.
 */
#include <ctype.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <hdf5.h>

#include "cw_err.h"
#include "h5io.h"
#include "output.h"

/* The gp compound lists every field of mat_state: a field added there must be added to
 * gp_type() below (this is a tripwire, not a proof). */
_Static_assert(sizeof(mat_state) ==
                   ((10 * sizeof(double) + sizeof(int) + _Alignof(mat_state) - 1) /
                    _Alignof(mat_state)) * _Alignof(mat_state),
               "mat_state changed: update gp_type() in output.c");

enum { FORMAT_VERSION = 1, NAME_MAX_ = 256 };

/* ---- errors and handles ----------------------------------------------------------- */

/* 1 if loc has a link `name` (a single component), 0 if not. */
static int has_link(hid_t loc, const char *name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

static int exit_status(int rc) { return rc == 0 ? 0 : rc == CW_ERR_INPUT ? 2 : 1; }

/* ---- number and string formatting ------------------------------------------------ */

/* The shortest %g form of v that reads back as exactly v; integers below 1e15 without
 * an exponent (100, not 1e+02). */
static const char *fmt_g(double v, char buf[32])
{
  int p;
  for (p = 1; p <= 17; p++) {
    snprintf(buf, 32, "%.*g", p, v);
    if (strtod(buf, NULL) == v) break;
  }
  if (strchr(buf, 'e') && fabs(v) < 1e15 && v == floor(v)) snprintf(buf, 32, "%.0f", v);
  return buf;
}

/* 1 if s is a number in JSON's grammar: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)? */
static int json_number_syntax(const char *s)
{
  if (*s == '-') s++;
  if (*s == '0') s++;
  else if (*s >= '1' && *s <= '9') while (isdigit((unsigned char)*s)) s++;
  else return 0;
  if (*s == '.') {
    s++;
    if (!isdigit((unsigned char)*s)) return 0;
    while (isdigit((unsigned char)*s)) s++;
  }
  if (*s == 'e' || *s == 'E') {
    s++;
    if (*s == '+' || *s == '-') s++;
    if (!isdigit((unsigned char)*s)) return 0;
    while (isdigit((unsigned char)*s)) s++;
  }
  return *s == '\0';
}

/* Length of the valid UTF-8 sequence at p, 0 if p does not start one. */
static size_t utf8_len(const unsigned char *p)
{
  unsigned c = p[0];
  size_t n;
  uint32_t cp, min;
  if (c >= 0xC2 && c <= 0xDF) { n = 2; cp = c & 0x1F; min = 0x80; }
  else if (c >= 0xE0 && c <= 0xEF) { n = 3; cp = c & 0x0F; min = 0x800; }
  else if (c >= 0xF0 && c <= 0xF4) { n = 4; cp = c & 0x07; min = 0x10000; }
  else return 0;
  for (size_t i = 1; i < n; i++) {
    if ((p[i] & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (p[i] & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

/* A JSON string: quotes, backslashes and control characters escaped, invalid UTF-8
 * replaced by U+FFFD. */
static void json_str(FILE *o, const char *s)
{
  const unsigned char *p = (const unsigned char *)(s ? s : "");
  fputc('"', o);
  while (*p) {
    unsigned c = *p;
    if (c == '"' || c == '\\') { fputc('\\', o); fputc((int)c, o); p++; }
    else if (c < 0x20) {
      switch (c) {
      case '\b': fputs("\\b", o); break;
      case '\f': fputs("\\f", o); break;
      case '\n': fputs("\\n", o); break;
      case '\r': fputs("\\r", o); break;
      case '\t': fputs("\\t", o); break;
      default: fprintf(o, "\\u%04x", c); break;
      }
      p++;
    } else if (c < 0x80) { fputc((int)c, o); p++; }
    else {
      size_t n = utf8_len(p);
      if (n) { fwrite(p, 1, n, o); p += n; }
      else { fputs("\\ufffd", o); p++; }
    }
  }
  fputc('"', o);
}

/* A JSON number, or null when v is not finite (never for cellwork's own files). */
static void json_num(FILE *o, double v)
{
  char b[32];
  if (isfinite(v)) fputs(fmt_g(v, b), o);
  else fputs("null", o);
}

/* A scene value is a JSON number when the whole string is a finite decimal number. */
static int scene_number(const char *s, double *v)
{
  if (!*s) return 0;
  for (const char *p = s; *p; p++)
    if (!strchr("0123456789+-.eE", *p)) return 0;
  char *end = NULL;
  *v = strtod(s, &end);
  return end && *end == '\0' && isfinite(*v);
}

/* Text escaped for XML (element text or a double-quoted attribute value). */
static void xml_str(FILE *o, const char *s)
{
  for (; *s; s++) {
    switch (*s) {
    case '&': fputs("&amp;", o); break;
    case '<': fputs("&lt;", o); break;
    case '>': fputs("&gt;", o); break;
    case '"': fputs("&quot;", o); break;
    case '\'': fputs("&apos;", o); break;
    default: fputc(*s, o); break;
    }
  }
}

/* ---- low-level readers ------------------------------------------------------------ */

/* Open group or dataset loc/name; a missing one is CW_ERR_INPUT "<file>: no <what> X". */
static int open_obj(const char *file, hid_t loc, const char *name, int group, hid_t *out)
{
  char b[640];
  *out = -1;
  if (!has_link(loc, name))
    return CW_ERROR(CW_ERR_INPUT, "%s: no %s %s", file, group ? "group" : "dataset",
                    cell_h5_name(loc, name, b, sizeof(b)));
  *out = group ? H5Gopen2(loc, name, H5P_DEFAULT) : H5Dopen2(loc, name, H5P_DEFAULT);
  if (*out < 0) return H5ERR(file, loc, name, group ? "open group" : "open dataset");
  return 0;
}

/* The shape of dataset loc/name, which must have rank `rank`. */
static int dset_dims(const char *file, hid_t loc, const char *name, int rank, hsize_t *dims)
{
  int rc = 0;
  hid_t d = -1, sp = -1;
  char b[640];
  TRY(open_obj(file, loc, name, 0, &d));
  if ((sp = H5Dget_space(d)) < 0) FAIL(H5ERR(file, loc, name, "get the dataspace of"));
  int r = H5Sget_simple_extent_ndims(sp);
  if (r != rank)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has rank %d, expected %d", file,
                  cell_h5_name(loc, name, b, sizeof(b)), r, rank));
  if (H5Sget_simple_extent_dims(sp, dims, NULL) < 0)
    FAIL(H5ERR(file, loc, name, "get the shape of"));
done:
  CLOSE(sp);
  CLOSE(d);
  return rc;
}

/* Read dataset loc/name, whose shape must be dims (rank `rank`), into buf. */
static int rd_dset(const char *file, hid_t loc, const char *name, hid_t mtype, int rank,
                   const hsize_t *dims, void *buf)
{
  int rc = 0;
  hid_t d = -1;
  hsize_t got[4] = {0, 0, 0, 0};
  char b[640];
  TRY(dset_dims(file, loc, name, rank, got));
  for (int i = 0; i < rank; i++)
    if (got[i] != dims[i])
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has %llu entries along dimension %d, expected %llu",
                    file, cell_h5_name(loc, name, b, sizeof(b)), (unsigned long long)got[i], i,
                    (unsigned long long)dims[i]));
  TRY(open_obj(file, loc, name, 0, &d));
  if (cell_h5_count(rank, dims) > 0 && H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
    FAIL(H5ERR(file, loc, name, "read dataset"));
done:
  CLOSE(d);
  return rc;
}

/* Read numeric attribute loc.name (n values, converted to mtype). */
static int rd_attr(const char *file, hid_t loc, const char *name, hid_t mtype, size_t n,
                   void *buf)
{
  int rc = 0;
  hid_t a = -1, sp = -1;
  char b[640];
  if (H5Aexists(loc, name) <= 0)
    return CW_ERROR(CW_ERR_INPUT, "%s: %s has no attribute %s", file,
                    cell_h5_name(loc, NULL, b, sizeof(b)), name);
  if ((a = H5Aopen(loc, name, H5P_DEFAULT)) < 0) FAIL(H5ERR(file, loc, name, "open attribute"));
  if ((sp = H5Aget_space(a)) < 0) FAIL(H5ERR(file, loc, name, "get the dataspace of"));
  hssize_t np = H5Sget_simple_extent_npoints(sp);
  if (np != (hssize_t)n)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s has %lld values, expected %zu", file,
                  name, cell_h5_name(loc, NULL, b, sizeof(b)), (long long)np, n));
  if (H5Aread(a, mtype, buf) < 0) FAIL(H5ERR(file, loc, name, "read attribute"));
done:
  CLOSE(sp);
  CLOSE(a);
  return rc;
}

static int rd_attr_int(const char *file, hid_t loc, const char *name, int *v)
{
  return rd_attr(file, loc, name, H5T_NATIVE_INT, 1, v);
}

static int rd_attr_double(const char *file, hid_t loc, const char *name, double *v)
{
  return rd_attr(file, loc, name, H5T_NATIVE_DOUBLE, 1, v);
}

/* Read the string attribute loc.name (variable or fixed length) into *out (malloc'd). */
static int rd_attr_str(const char *file, hid_t loc, const char *name, char **out)
{
  int rc = 0;
  hid_t a = -1, t = -1, mt = -1;
  char b[640];
  *out = NULL;
  if (H5Aexists(loc, name) <= 0)
    return CW_ERROR(CW_ERR_INPUT, "%s: %s has no attribute %s", file,
                    cell_h5_name(loc, NULL, b, sizeof(b)), name);
  if ((a = H5Aopen(loc, name, H5P_DEFAULT)) < 0) FAIL(H5ERR(file, loc, name, "open attribute"));
  if ((t = H5Aget_type(a)) < 0) FAIL(H5ERR(file, loc, name, "get the type of attribute"));
  if (H5Tget_class(t) != H5T_STRING)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: attribute %s of %s is not a string", file, name,
                  cell_h5_name(loc, NULL, b, sizeof(b))));
  if ((mt = H5Tcopy(H5T_C_S1)) < 0 || H5Tset_cset(mt, H5Tget_cset(t)) < 0)
    FAIL(H5ERR(file, loc, name, "make a string type for attribute"));
  if (H5Tis_variable_str(t) > 0) {
    char *p = NULL;
    if (H5Tset_size(mt, H5T_VARIABLE) < 0 || H5Aread(a, mt, &p) < 0)
      FAIL(H5ERR(file, loc, name, "read string attribute"));
    *out = strdup(p ? p : "");
    H5free_memory(p);
  } else {
    size_t n = H5Tget_size(t);
    char *p = calloc(n + 2, 1);
    if (!p) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (%zu bytes)", n + 2));
    if (H5Tset_size(mt, n + 1) < 0 || H5Tset_strpad(mt, H5T_STR_NULLTERM) < 0 ||
        H5Aread(a, mt, p) < 0) {
      free(p);
      FAIL(H5ERR(file, loc, name, "read string attribute"));
    }
    *out = p;
  }
  if (!*out) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (attribute %s)", name));
done:
  CLOSE(mt);
  CLOSE(t);
  CLOSE(a);
  return rc;
}

/* The names of the links of group loc (by name), malloc'd; free with names_free. */
static int list_links(const char *file, hid_t loc, char ***out, int *n)
{
  H5G_info_t gi;
  *out = NULL;
  *n = 0;
  if (H5Gget_info(loc, &gi) < 0) return H5ERR(file, loc, NULL, "list the links of");
  char **v = calloc(gi.nlinks + 1, sizeof(*v));
  if (!v) return CW_ERROR(CW_ERR_MEM, "out of memory (%llu links)", (unsigned long long)gi.nlinks);
  for (hsize_t i = 0; i < gi.nlinks; i++) {
    char nm[NAME_MAX_];
    ssize_t len = H5Lget_name_by_idx(loc, ".", H5_INDEX_NAME, H5_ITER_INC, i, nm, sizeof(nm),
                                     H5P_DEFAULT);
    if (len < 0 || (size_t)len >= sizeof(nm) || !(v[*n] = strdup(nm))) {
      for (int k = 0; k < *n; k++) free(v[k]);
      free(v);
      *n = 0;
      return len < 0 ? H5ERR(file, loc, NULL, "list the links of")
                     : CW_ERROR(CW_ERR_INPUT, "%s: a link name is too long", file);
    }
    (*n)++;
  }
  *out = v;
  return 0;
}

static void names_free(char **v, int n)
{
  for (int i = 0; i < n; i++) free(v[i]);
  free(v);
}

/* ---- opening files ---------------------------------------------------------------- */

/* Open an existing cellwork file: read-only (rw = 0) or read-write. A missing file, a
 * file that is not HDF5 or not written by cellwork is CW_ERR_INPUT. */
static int open_output(const char *path, int rw, hid_t *f)
{
  *f = -1;
  FILE *probe = fopen(path, "rb");
  if (!probe) return CW_ERROR(CW_ERR_INPUT, "%s: no such file", path);
  fclose(probe);
  if (H5Fis_hdf5(path) <= 0) return CW_ERROR(CW_ERR_INPUT, "%s: not an HDF5 file", path);
  *f = H5Fopen(path, rw ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT);
  if (*f < 0)
    return CW_ERROR(CW_ERR_IO, "%s: HDF5 could not open the file %s", path,
                    rw ? "for writing" : "for reading");
  char *prog = NULL;
  int ok = H5Aexists(*f, "program") > 0 && rd_attr_str(path, *f, "program", &prog) == 0 &&
           strcmp(prog, "cellwork") == 0;
  free(prog);
  if (!ok) {
    CLOSE(*f);
    return CW_ERROR(CW_ERR_INPUT, "%s: not a cellwork output file (no program = \"cellwork\")",
                    path);
  }
  return 0;
}

/* A stage group name: one path component without '.', which marks partial groups. */
static int is_stage_name(const char *nm) { return nm[0] && !strpbrk(nm, "./"); }

typedef struct {
  char name[NAME_MAX_];
  int order;
} stage_ent;

static int stage_cmp(const void *a, const void *b)
{
  const stage_ent *x = a, *y = b;
  if (x->order != y->order) return x->order < y->order ? -1 : 1;
  return strcmp(x->name, y->name);
}

/* The stages of file f, sorted by their `order` attribute; *v malloc'd. */
static int list_stages(const char *file, hid_t f, stage_ent **v, int *n)
{
  int rc = 0, nl = 0;
  char **names = NULL;
  hid_t st = -1, g = -1;
  *v = NULL;
  *n = 0;
  if (!has_link(f, "stages")) {
    *v = calloc(1, sizeof(**v));
    return *v ? 0 : CW_ERROR(CW_ERR_MEM, "out of memory");
  }
  TRY(open_obj(file, f, "stages", 1, &st));
  TRY(list_links(file, st, &names, &nl));
  if (!(*v = calloc((size_t)nl + 1, sizeof(**v)))) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  for (int i = 0; i < nl; i++) {
    if (!is_stage_name(names[i])) continue;
    stage_ent *e = &(*v)[*n];
    snprintf(e->name, sizeof(e->name), "%s", names[i]);
    TRY(open_obj(file, st, names[i], 1, &g));
    TRY(rd_attr_int(file, g, "order", &e->order));
    CLOSE(g);
    (*n)++;
  }
  qsort(*v, (size_t)*n, sizeof(**v), stage_cmp);
done:
  CLOSE(g);
  CLOSE(st);
  names_free(names, nl);
  if (rc < 0) {
    free(*v);
    *v = NULL;
    *n = 0;
  }
  return rc;
}

/* Open /stages/<stage>; a missing stage is CW_ERR_INPUT naming the stages there are. */
static int open_stage(const char *file, hid_t f, const char *stage, hid_t *g)
{
  *g = -1;
  char path[NAME_MAX_ + 16];
  snprintf(path, sizeof(path), "stages/%s", stage ? stage : "");
  int exists = stage && is_stage_name(stage) && has_link(f, "stages") && has_link(f, path);
  if (!exists) {
    stage_ent *v = NULL;
    int n = 0;
    char list[1024] = "";
    if (list_stages(file, f, &v, &n) == 0) {
      for (int i = 0; i < n; i++) {
        size_t l = strlen(list);
        snprintf(list + l, sizeof(list) - l, "%s%s", i ? ", " : "", v[i].name);
      }
    }
    free(v);
    return CW_ERROR(CW_ERR_INPUT, "%s: no stage \"%s\" (stages in the file: %s)", file,
                    stage ? stage : "(null)", n ? list : "none");
  }
  *g = H5Gopen2(f, path, H5P_DEFAULT);
  if (*g < 0) return H5ERR(file, f, path, "open group");
  return 0;
}

/* ---- the history table ------------------------------------------------------------ */

/* A table read from a history compound: ncol named double columns, nrow rows. */
typedef struct {
  int ncol, nrow;
  char **names; /* [ncol] */
  double *v;    /* [nrow][ncol] */
} table;

static void table_free(table *t)
{
  names_free(t->names, t->ncol);
  free(t->v);
  memset(t, 0, sizeof(*t));
}

/* The compound type of the history, one double per column at offset 8 c: exactly the
 * layout of cell_stage_record.rows.  file: little-endian IEEE members. */
static hid_t history_type(int file)
{
  hid_t t = H5Tcreate(H5T_COMPOUND, CELL_H_NCOL * sizeof(double));
  if (t < 0) return t;
  for (int c = 0; c < CELL_H_NCOL; c++) {
    if (H5Tinsert(t, cell_hcol_name((cell_hcol)c), (size_t)c * sizeof(double),
                  file ? H5T_IEEE_F64LE : H5T_NATIVE_DOUBLE) < 0) {
      H5Tclose(t);
      return -1;
    }
  }
  return t;
}

/* Read the history of stage group g, with the columns the file has, in its order. */
static int read_history(const char *file, hid_t g, table *t)
{
  int rc = 0;
  hid_t d = -1, ft = -1, mt = -1;
  hsize_t n = 0;
  char b[640];
  memset(t, 0, sizeof(*t));
  TRY(dset_dims(file, g, "history", 1, &n));
  TRY(open_obj(file, g, "history", 0, &d));
  if ((ft = H5Dget_type(d)) < 0) FAIL(H5ERR(file, g, "history", "get the type of"));
  if (H5Tget_class(ft) != H5T_COMPOUND)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s is not a compound dataset", file,
                  cell_h5_name(g, "history", b, sizeof(b))));
  int nm = H5Tget_nmembers(ft);
  if (nm <= 0) FAIL(H5ERR(file, g, "history", "list the fields of"));
  if (!(t->names = calloc((size_t)nm, sizeof(char *))) ||
      !(t->v = calloc((size_t)n * (size_t)nm + 1, sizeof(double))))
    FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (history of %llu rows)", (unsigned long long)n));
  if ((mt = H5Tcreate(H5T_COMPOUND, (size_t)nm * sizeof(double))) < 0)
    FAIL(H5ERR(file, g, "history", "make a memory type for"));
  for (int i = 0; i < nm; i++) {
    char *p = H5Tget_member_name(ft, (unsigned)i);
    H5T_class_t cl = H5Tget_member_class(ft, (unsigned)i);
    if (!p) FAIL(H5ERR(file, g, "history", "get a field name of"));
    t->names[i] = strdup(p);
    H5free_memory(p);
    t->ncol++;
    if (!t->names[i]) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
    if (cl != H5T_FLOAT && cl != H5T_INTEGER)
      FAIL(CW_ERROR(CW_ERR_INPUT, "%s: field %s of %s is not a number", file, t->names[i],
                    cell_h5_name(g, "history", b, sizeof(b))));
    if (H5Tinsert(mt, t->names[i], (size_t)i * sizeof(double), H5T_NATIVE_DOUBLE) < 0)
      FAIL(H5ERR(file, g, "history", "make a memory type for"));
  }
  t->nrow = (int)n;
  if (n > 0 && H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, t->v) < 0)
    FAIL(H5ERR(file, g, "history", "read dataset"));
done:
  CLOSE(mt);
  CLOSE(ft);
  CLOSE(d);
  if (rc < 0) table_free(t);
  return rc;
}

static int table_col(const table *t, const char *name)
{
  for (int i = 0; i < t->ncol; i++)
    if (strcmp(t->names[i], name) == 0) return i;
  return -1;
}

/* ---- the gp compound ---------------------------------------------------------------- */

/* mat_state as a compound: memory layout (file = 0) or packed little-endian (file = 1). */
static hid_t gp_type(int file)
{
  hid_t dbl = file ? H5T_IEEE_F64LE : H5T_NATIVE_DOUBLE;
  hsize_t four = 4;
  hid_t t = H5Tcreate(H5T_COMPOUND, sizeof(mat_state));
  hid_t a = H5Tarray_create2(dbl, 1, &four);
  int ok = t >= 0 && a >= 0;
  ok = ok && H5Tinsert(t, "cpinv", offsetof(mat_state, cpinv), a) >= 0;
  ok = ok && H5Tinsert(t, "eqps", offsetof(mat_state, eqps), dbl) >= 0;
  ok = ok && H5Tinsert(t, "omega", offsetof(mat_state, omega), dbl) >= 0;
  ok = ok && H5Tinsert(t, "upl", offsetof(mat_state, upl), dbl) >= 0;
  ok = ok && H5Tinsert(t, "D", offsetof(mat_state, D), dbl) >= 0;
  ok = ok && H5Tinsert(t, "Dv", offsetof(mat_state, Dv), dbl) >= 0;
  ok = ok && H5Tinsert(t, "eta", offsetof(mat_state, eta), dbl) >= 0;
  ok = ok && H5Tinsert(t, "failed", offsetof(mat_state, failed),
                       file ? H5T_STD_I32LE : H5T_NATIVE_INT) >= 0;
  if (ok && file) ok = H5Tpack(t) >= 0;
  cell_h5_close(a);
  if (!ok) {
    cell_h5_close(t);
    return -1;
  }
  return t;
}

/* The doubles of each state must be finite too. */
static int check_gp(const char *file, hid_t loc, const mat_state *gp, size_t n)
{
  char b[640];
  for (size_t i = 0; i < n; i++) {
    const mat_state *s = &gp[i];
    const double v[10] = {s->cpinv[0], s->cpinv[1], s->cpinv[2], s->cpinv[3], s->eqps,
                          s->omega, s->upl, s->D, s->Dv, s->eta};
    for (int k = 0; k < 10; k++)
      if (!isfinite(v[k]))
        return CW_ERROR(CW_ERR_INTERNAL,
                        "%s: %s[%zu] (field %d) = %g: NaN or Inf never reaches the output "
                        "file", file, cell_h5_lname(loc, "gp", b, sizeof(b)), i, k, v[k]);
  }
  return 0;
}

/* ---- XDMF ----------------------------------------------------------------------------- */

int cell_output_xdmf_path(const char *path, char *buf, size_t n)
{
  static const char *const ext[] = {".h5", ".hdf5", ".hdf"};
  size_t len = strlen(path), keep = len;
  for (size_t i = 0; i < sizeof(ext) / sizeof(ext[0]); i++) {
    size_t el = strlen(ext[i]);
    if (len > el && strcmp(path + len - el, ext[i]) == 0) {
      keep = len - el;
      break;
    }
  }
  int w = snprintf(buf, n, "%.*s.xdmf", (int)keep, path);
  if (w < 0 || (size_t)w >= n)
    return CW_ERROR(CW_ERR_INPUT, "%s: path too long for its XDMF companion", path);
  return 0;
}

/* One HDF DataItem. */
static void xdmf_item(FILE *o, const char *ind, const char *base, const char *dims,
                      int is_int, const char *h5path)
{
  fprintf(o, "%s<DataItem Dimensions=\"%s\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">",
          ind, dims, is_int ? "Int" : "Float", is_int ? 4 : 8);
  xml_str(o, base);
  fputc(':', o);
  xml_str(o, h5path);
  fputs("</DataItem>\n", o);
}

/* Topology, geometry and the element sets of one grid. */
static void xdmf_mesh(FILE *o, const char *base, hsize_t nnode, hsize_t nelem)
{
  char d[64];
  fprintf(o, "        <Topology TopologyType=\"Quadrilateral\" NumberOfElements=\"%llu\">\n",
          (unsigned long long)nelem);
  snprintf(d, sizeof(d), "%llu 4", (unsigned long long)nelem);
  xdmf_item(o, "          ", base, d, 1, "/mesh/elements");
  fputs("        </Topology>\n        <Geometry GeometryType=\"XY\">\n", o);
  snprintf(d, sizeof(d), "%llu 2", (unsigned long long)nnode);
  xdmf_item(o, "          ", base, d, 0, "/mesh/nodes");
  fputs("        </Geometry>\n", o);
  fputs("        <Attribute Name=\"element_set\" AttributeType=\"Scalar\" Center=\"Cell\">\n", o);
  snprintf(d, sizeof(d), "%llu", (unsigned long long)nelem);
  xdmf_item(o, "          ", base, d, 1, "/mesh/element_set");
  fputs("        </Attribute>\n", o);
}

static int frame_cmp(const void *a, const void *b)
{
  long x = *(const long *)a, y = *(const long *)b;
  return (x > y) - (x < y);
}

/* The grids of the frames of stage group g; *count is the running frame index. */
static int xdmf_stage(FILE *o, const char *file, const char *base, hid_t g, const char *stage,
                      hsize_t nnode, hsize_t nelem, long *count)
{
  int rc = 0, nl = 0, nd = 0;
  char **names = NULL, **dnames = NULL;
  long *ks = NULL;
  hid_t fr = -1, fk = -1;
  if (!has_link(g, "frames")) return 0;
  TRY(open_obj(file, g, "frames", 1, &fr));
  TRY(list_links(file, fr, &names, &nl));
  if (!(ks = calloc((size_t)nl + 1, sizeof(*ks)))) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  int nk = 0;
  for (int i = 0; i < nl; i++) {
    char *end = NULL;
    long k = strtol(names[i], &end, 10);
    if (end != names[i] && *end == '\0' && k >= 0) ks[nk++] = k;
  }
  qsort(ks, (size_t)nk, sizeof(*ks), frame_cmp);
  for (int i = 0; i < nk; i++) {
    char kn[32], p[NAME_MAX_ + 64], d[64];
    snprintf(kn, sizeof(kn), "%ld", ks[i]);
    TRY(open_obj(file, fr, kn, 1, &fk));
    int inc = 0;
    double tm = 0;
    int has_inc = H5Aexists(fk, "increment") > 0, has_t = H5Aexists(fk, "time") > 0;
    if (has_inc) TRY(rd_attr_int(file, fk, "increment", &inc));
    if (has_t) TRY(rd_attr_double(file, fk, "time", &tm));
    fprintf(o, "      <Grid Name=\"");
    xml_str(o, stage);
    fprintf(o, "/%ld\" GridType=\"Uniform\">\n", ks[i]);
    fputs("        <Information Name=\"stage\" Value=\"", o);
    xml_str(o, stage);
    fputs("\"/>\n", o);
    if (has_inc) fprintf(o, "        <Information Name=\"increment\" Value=\"%d\"/>\n", inc);
    if (has_t) {
      char tb[32];
      fprintf(o, "        <Information Name=\"pseudo_time\" Value=\"%s\"/>\n", fmt_g(tm, tb));
    }
    fprintf(o, "        <Time Value=\"%ld\"/>\n", (*count)++);
    xdmf_mesh(o, base, nnode, nelem);
    if (has_link(fk, "displacement")) {
      fputs("        <Attribute Name=\"displacement\" AttributeType=\"Vector\" "
            "Center=\"Node\">\n", o);
      snprintf(d, sizeof(d), "%llu 3", (unsigned long long)nnode);
      snprintf(p, sizeof(p), "/stages/%s/frames/%s/displacement", stage, kn);
      xdmf_item(o, "          ", base, d, 0, p);
      fputs("        </Attribute>\n", o);
    }
    TRY(list_links(file, fk, &dnames, &nd));
    for (int j = 0; j < nd; j++) {
      hsize_t n = 0;
      if (strncmp(dnames[j], "cell_", 5) != 0) continue;
      if (dset_dims(file, fk, dnames[j], 1, &n) < 0 || n != nelem) continue;
      fputs("        <Attribute Name=\"", o);
      xml_str(o, dnames[j]);
      fputs("\" AttributeType=\"Scalar\" Center=\"Cell\">\n", o);
      snprintf(d, sizeof(d), "%llu", (unsigned long long)nelem);
      snprintf(p, sizeof(p), "/stages/%s/frames/%s/%s", stage, kn, dnames[j]);
      xdmf_item(o, "          ", base, d, 0, p);
      fputs("        </Attribute>\n", o);
    }
    names_free(dnames, nd);
    dnames = NULL;
    nd = 0;
    fputs("      </Grid>\n", o);
    CLOSE(fk);
  }
done:
  CLOSE(fk);
  CLOSE(fr);
  names_free(names, nl);
  names_free(dnames, nd);
  free(ks);
  return rc;
}

/* Write the XDMF of the open file f (path `path`) to its companion path. */
static int write_xdmf_open(const char *path, hid_t f)
{
  int rc = 0, ns = 0;
  stage_ent *st = NULL;
  hid_t g = -1;
  FILE *o = NULL;
  char xpath[4096], tmp[4200];
  hsize_t nd[2] = {0, 0}, ed[2] = {0, 0};
  long count = 0;
  TRY(cell_output_xdmf_path(path, xpath, sizeof(xpath)));
  snprintf(tmp, sizeof(tmp), "%s.tmp", xpath);
  const char *base = strrchr(path, '/');
  base = base ? base + 1 : path;
  hid_t mesh = -1;
  TRY(open_obj(path, f, "mesh", 1, &mesh));
  rc = dset_dims(path, mesh, "nodes", 2, nd);
  if (rc == 0) rc = dset_dims(path, mesh, "elements", 2, ed);
  CLOSE(mesh);
  if (rc < 0) goto done;
  TRY(list_stages(path, f, &st, &ns));
  if (!(o = fopen(tmp, "w"))) FAIL(CW_ERROR(CW_ERR_IO, "%s: cannot write", tmp));
  fputs("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
        "<!-- written by cellwork from ", o);
  xml_str(o, base);
  fputs(" (see the layout in README.md); open with ParaView (XDMF3 reader) -->\n"
        "<Xdmf Version=\"3.0\">\n  <Domain>\n", o);
  int nframes = 0;
  for (int i = 0; i < ns; i++) {
    char p[NAME_MAX_ + 16];
    snprintf(p, sizeof(p), "stages/%s/frames", st[i].name);
    if (has_link(f, "stages") && has_link(f, p) == 1) {
      hid_t fr = H5Gopen2(f, p, H5P_DEFAULT);
      H5G_info_t gi;
      if (fr >= 0 && H5Gget_info(fr, &gi) >= 0) nframes += (int)gi.nlinks;
      cell_h5_close(fr);
    }
  }
  if (nframes == 0) {
    fputs("    <Grid Name=\"mesh\" GridType=\"Uniform\">\n", o);
    xdmf_mesh(o, base, nd[0], ed[0]);
    fputs("    </Grid>\n", o);
  } else {
    fputs("    <Grid Name=\"cellwork\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
          o);
    for (int i = 0; i < ns; i++) {
      char p[NAME_MAX_ + 16];
      snprintf(p, sizeof(p), "stages/%s", st[i].name);
      if ((g = H5Gopen2(f, p, H5P_DEFAULT)) < 0) FAIL(H5ERR(path, f, p, "open group"));
      TRY(xdmf_stage(o, path, base, g, st[i].name, nd[0], ed[0], &count));
      CLOSE(g);
    }
    fputs("    </Grid>\n", o);
  }
  fputs("  </Domain>\n</Xdmf>\n", o);
  int bad = ferror(o);
  bad |= fclose(o) != 0;
  o = NULL;
  if (bad) FAIL(CW_ERROR(CW_ERR_IO, "%s: write failed", tmp));
  if (rename(tmp, xpath) != 0) FAIL(CW_ERROR(CW_ERR_IO, "cannot rename %s to %s", tmp, xpath));
done:
  if (o) {
    fclose(o);
    remove(tmp);
  } else if (rc < 0) {
    remove(tmp);
  }
  CLOSE(g);
  free(st);
  return rc;
}

int cell_output_write_xdmf(const char *path)
{
  cell_h5_quiet q;
  hid_t f = -1;
  cell_h5_quiet_begin(&q);
  int rc = open_output(path, 0, &f);
  if (rc == 0) rc = write_xdmf_open(path, f);
  CLOSE(f);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- create ------------------------------------------------------------------------ */

typedef struct {
  const char *file;
  hid_t g;
} scene_ctx;

static int scene_attr(const char *section, const char *key, const char *value, void *ctx)
{
  const scene_ctx *c = ctx;
  char name[NAME_MAX_];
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
                         const char *version)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  CW_CHECK(path && s, CW_ERR_INTERNAL, "cell_output_create: NULL argument");
  CW_CALL(check_mesh(m));
  if ((f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) < 0)
    return CW_ERROR(CW_ERR_IO, "%s: HDF5 could not create the file", path);
  char created[32] = "";
  time_t now = time(NULL);
  struct tm tmv;
  if (gmtime_r(&now, &tmv)) strftime(created, sizeof(created), "%Y-%m-%dT%H:%M:%SZ", &tmv);
  TRY(cell_h5_attr_str(path, f, "program", "cellwork"));
  TRY(cell_h5_attr_str(path, f, "version", version ? version : "unknown"));
  TRY(cell_h5_attr_int(path, f, "format_version", FORMAT_VERSION));
  TRY(cell_h5_attr_str(path, f, "scene_path", s->path));
  TRY(cell_h5_attr_str(path, f, "kind", s->kind == CW_AXISYMMETRIC ? "axisymmetric" : "plane_strain"));
  TRY(cell_h5_attr_str(path, f, "created", created));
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
  TRY(write_xdmf_open(path, f));
done:
  CLOSE(g);
  if (f >= 0 && H5Fclose(f) < 0 && rc == 0)
    rc = CW_ERROR(CW_ERR_IO, "%s: HDF5 could not close the file", path);
  return rc;
}

int cell_output_create(const char *path, const cell_scene *s, const cell_mesh *m,
                       const char *version)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = output_create(path, s, m, version);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- stages ------------------------------------------------------------------------ */

static double mises4(const double s[4])
{
  double a = s[0] - s[1], b = s[1] - s[3], c = s[3] - s[0];
  return sqrt(0.5 * (a * a + b * b + c * c) + 3.0 * s[2] * s[2]);
}

/* One frame: frames/<k>. work: [3 nnode + 5 nelem] doubles. */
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
  TRY(cell_h5_doubles(file, g, "eqps", 1, &n, fr->eqps));
  TRY(cell_h5_doubles(file, g, "omega", 1, &n, fr->omega));
  TRY(cell_h5_doubles(file, g, "D", 1, &n, fr->D));
  /* Element averages: mises, sigma_m, eqps, omega, D. */
  for (size_t e = 0; e < ne; e++) {
    double a[5] = {0, 0, 0, 0, 0};
    for (size_t p = 4 * e; p < 4 * e + 4; p++) {
      const double *s = fr->sig + 4 * p;
      a[0] += mises4(s);
      a[1] += (s[0] + s[1] + s[3]) / 3.0;
      a[2] += fr->eqps[p];
      a[3] += fr->omega[p];
      a[4] += fr->D[p];
    }
    for (int c = 0; c < 5; c++) cm[c * ne + e] = 0.25 * a[c];
  }
  static const char *const cn[5] = {"cell_mises", "cell_sigma_m", "cell_eqps", "cell_omega",
                                    "cell_D"};
  n = ne;
  for (int c = 0; c < 5; c++) TRY(cell_h5_doubles(file, g, cn[c], 1, &n, cm + c * ne));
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
  TRY(check_gp(file, g, ck->gp, (size_t)ck->ngp));
  if ((ft = gp_type(1)) < 0 || (mt = gp_type(0)) < 0)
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
  if ((ft = history_type(1)) < 0 || (mt = history_type(0)) < 0)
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
    size_t nw = 3 * (size_t)m->nnode + 5 * (size_t)m->nelem;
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
    CW_CHECK(f->u && f->sig && f->eqps && f->omega && f->D, CW_ERR_INTERNAL,
             "output: frame %d has missing fields", k);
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

static int file_mesh_dims(const char *path, hid_t f, hsize_t *nnode, hsize_t *nelem,
                          hsize_t *n_arc, hsize_t *n_layer);

/* Ensure /stages exists and return it open. */
static int stages_group(const char *file, hid_t f, hid_t *st)
{
  if (has_link(f, "stages")) return open_obj(file, f, "stages", 1, st);
  return cell_h5_group(file, f, "stages", 0, st);
}

static int output_write_stage(const char *path, const cell_mesh *m, const cell_stage_record *r,
                              int order)
{
  int rc = 0;
  hid_t f = -1, st = -1, g = -1;
  CW_CHECK(path && r, CW_ERR_INTERNAL, "cell_output_write_stage: NULL argument");
  CW_CALL(check_mesh(m));
  const char *name =
      (int)r->id >= 0 && r->id < CELL_STAGE_COUNT ? cell_stage_name(r->id) : NULL;
  CW_CHECK(name && is_stage_name(name), CW_ERR_INTERNAL,
           "cell_output_write_stage: stage id %d has no name", (int)r->id);
  CW_CHECK(order >= 0, CW_ERR_INTERNAL, "cell_output_write_stage: order %d < 0", order);
  CW_CALL(check_record(m, r));
  char partial[NAME_MAX_ + 16];
  snprintf(partial, sizeof(partial), "%s.partial", name);

  TRY(open_output(path, 1, &f));
  hsize_t nnode = 0, nelem = 0;
  TRY(file_mesh_dims(path, f, &nnode, &nelem, NULL, NULL));
  if (nnode != (hsize_t)m->nnode || nelem != (hsize_t)m->nelem)
    FAIL(CW_ERROR(CW_ERR_INTERNAL, "%s: the file's mesh has %llu nodes, %llu elements, the "
                  "run's %d, %d", path, (unsigned long long)nnode, (unsigned long long)nelem,
                  m->nnode, m->nelem));
  TRY(stages_group(path, f, &st));
  if (has_link(st, partial) && H5Ldelete(st, partial, H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, st, partial, "delete the leftover group"));
  TRY(cell_h5_group(path, st, partial, 0, &g));
  rc = write_stage_group(path, g, m, r, order);
  CLOSE(g);
  if (rc < 0) {
    H5Ldelete(st, partial, H5P_DEFAULT);
    fprintf(stderr, "cellwork:   from %s:%d: write_stage_group(%s)\n", __FILE__, __LINE__,
            name);
    goto done;
  }
  if (has_link(st, name) && H5Ldelete(st, name, H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, st, name, "replace group"));
  if (H5Lmove(st, partial, st, name, H5P_DEFAULT, H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, st, partial, "rename group"));
  CLOSE(st);
  TRY(write_xdmf_open(path, f));
done:
  CLOSE(g);
  CLOSE(st);
  if (f >= 0 && H5Fclose(f) < 0 && rc == 0)
    rc = CW_ERROR(CW_ERR_IO, "%s: HDF5 could not close the file", path);
  return rc;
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

/* ---- results ------------------------------------------------------------------------ */

/* The results in file order: name, value offset, flag offset (-1: always defined, int). */
typedef struct {
  const char *name;
  ptrdiff_t val, has;
} result_desc;

static const result_desc RESULTS[] = {
    {"SN", offsetof(cell_results, SN), offsetof(cell_results, has_SN)},
    {"ST", offsetof(cell_results, ST), offsetof(cell_results, has_ST)},
    {"ST_over_SN", offsetof(cell_results, ST_over_SN), offsetof(cell_results, has_ratio)},
    {"springback", offsetof(cell_results, springback), offsetof(cell_results, has_springback)},
    {"side_load_after_unloading", offsetof(cell_results, side_load_after_unloading),
     offsetof(cell_results, has_side_load)},
    {"Rx", offsetof(cell_results, Rx), offsetof(cell_results, has_R)},
    {"Ry", offsetof(cell_results, Ry), offsetof(cell_results, has_R)},
    {"Rx_unloaded", offsetof(cell_results, Rx_unloaded), offsetof(cell_results, has_R_unloaded)},
    {"Ry_unloaded", offsetof(cell_results, Ry_unloaded), offsetof(cell_results, has_R_unloaded)},
    {"Rx_compacted", offsetof(cell_results, Rx_compacted), offsetof(cell_results, has_R_compacted)},
    {"Ry_compacted", offsetof(cell_results, Ry_compacted), offsetof(cell_results, has_R_compacted)},
    {"failed_layer_elements", offsetof(cell_results, failed_layer_elements), -1},
    {"peak_compaction_stress", offsetof(cell_results, peak_compaction_stress),
     offsetof(cell_results, has_peak_stress)},
};
enum { NRESULTS = sizeof(RESULTS) / sizeof(RESULTS[0]) };

static int output_write_results(const char *path, const cell_results *res)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  CW_CHECK(path && res, CW_ERR_INTERNAL, "cell_output_write_results: NULL argument");
  const char *base = (const char *)res;
  for (int i = 0; i < NRESULTS; i++) {
    const result_desc *d = &RESULTS[i];
    if (d->has < 0 || !*(const int *)(base + d->has)) continue;
    double v = *(const double *)(base + d->val);
    CW_CHECK(isfinite(v), CW_ERR_INTERNAL,
             "%s: /results.%s = %g: NaN or Inf never reaches the output file (clear its has_ "
             "flag when it is undefined)", path, d->name, v);
  }
  TRY(open_output(path, 1, &f));
  if (has_link(f, "results.partial") && H5Ldelete(f, "results.partial", H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, f, "results.partial", "delete the leftover group"));
  TRY(cell_h5_group(path, f, "results.partial", 1, &g));
  for (int i = 0; i < NRESULTS && rc == 0; i++) {
    const result_desc *d = &RESULTS[i];
    if (d->has < 0) rc = cell_h5_attr_int(path, g, d->name, *(const int *)(base + d->val));
    else if (*(const int *)(base + d->has))
      rc = cell_h5_attr_double(path, g, d->name, *(const double *)(base + d->val));
  }
  CLOSE(g);
  if (rc < 0) {
    H5Ldelete(f, "results.partial", H5P_DEFAULT);
    goto done;
  }
  if (has_link(f, "results") && H5Ldelete(f, "results", H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, f, "results", "replace group"));
  if (H5Lmove(f, "results.partial", f, "results", H5P_DEFAULT, H5P_DEFAULT) < 0)
    FAIL(H5ERR(path, f, "results.partial", "rename group"));
done:
  CLOSE(g);
  if (f >= 0 && H5Fclose(f) < 0 && rc == 0)
    rc = CW_ERROR(CW_ERR_IO, "%s: HDF5 could not close the file", path);
  return rc;
}

int cell_output_write_results(const char *path, const cell_results *res)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = output_write_results(path, res);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- reading back ------------------------------------------------------------------- */

/* The mesh size of an open file. */
static int file_mesh_dims(const char *path, hid_t f, hsize_t *nnode, hsize_t *nelem,
                          hsize_t *n_arc, hsize_t *n_layer)
{
  int rc = 0;
  hid_t g = -1, sets = -1;
  hsize_t d2[2];
  TRY(open_obj(path, f, "mesh", 1, &g));
  TRY(dset_dims(path, g, "nodes", 2, d2));
  *nnode = d2[0];
  TRY(dset_dims(path, g, "elements", 2, d2));
  *nelem = d2[0];
  if (n_layer) TRY(dset_dims(path, g, "layer", 1, n_layer));
  if (n_arc) {
    TRY(open_obj(path, g, "sets", 1, &sets));
    TRY(dset_dims(path, sets, "arc", 1, n_arc));
  }
done:
  CLOSE(sets);
  CLOSE(g);
  return rc;
}

static int read_checkpoint(const char *path, const char *stage, const cell_mesh *m,
                           cell_checkpoint *ck)
{
  int rc = 0;
  hid_t f = -1, g = -1, c = -1, mt = -1;
  hsize_t nnode = 0, nelem = 0, n_arc = 0, d2[2], n;
  CW_CHECK(path && stage && m && ck, CW_ERR_INTERNAL, "cell_output_read_checkpoint: NULL argument");
  memset(ck, 0, sizeof(*ck));
  TRY(open_output(path, 0, &f));
  TRY(file_mesh_dims(path, f, &nnode, &nelem, &n_arc, NULL));
  if (nnode != (hsize_t)m->nnode || nelem != (hsize_t)m->nelem || n_arc != (hsize_t)m->n_arc)
    FAIL(CW_ERROR(CW_ERR_INPUT,
                  "%s: the file's mesh (%llu nodes, %llu elements, %llu arc nodes) is not the "
                  "run's (%d, %d, %d): a restart needs the same mesh", path,
                  (unsigned long long)nnode, (unsigned long long)nelem,
                  (unsigned long long)n_arc, m->nnode, m->nelem, m->n_arc));
  TRY(open_stage(path, f, stage, &g));
  if (!has_link(g, "checkpoint"))
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: stage \"%s\" has no checkpoint", path, stage));
  TRY(open_obj(path, g, "checkpoint", 1, &c));
  TRY(cell_checkpoint_alloc(ck, m->nnode, m->nelem, m->n_arc));
  TRY(rd_attr_double(path, c, "time", &ck->time));
  TRY(rd_attr(path, c, "W", H5T_NATIVE_DOUBLE, 2, ck->W));
  TRY(rd_attr(path, c, "F_start", H5T_NATIVE_DOUBLE, 2, ck->F_start));
  TRY(rd_attr_int(path, c, "damage_on", &ck->damage_on));
  d2[0] = nnode;
  d2[1] = 2;
  TRY(rd_dset(path, c, "u", H5T_NATIVE_DOUBLE, 2, d2, ck->u));
  if ((mt = gp_type(0)) < 0) FAIL(H5ERR(path, c, "gp", "make the compound type of"));
  n = (hsize_t)ck->ngp;
  TRY(rd_dset(path, c, "gp", mt, 1, &n, ck->gp));
  d2[0] = (hsize_t)ck->ngp;
  d2[1] = 4;
  TRY(rd_dset(path, c, "sig", H5T_NATIVE_DOUBLE, 2, d2, ck->sig));
  TRY(rd_dset(path, c, "efailed", H5T_NATIVE_UCHAR, 1, &nelem, ck->efailed));
  TRY(rd_dset(path, c, "tied_top", H5T_NATIVE_UCHAR, 1, &n_arc, ck->tied[0]));
  TRY(rd_dset(path, c, "tied_side", H5T_NATIVE_UCHAR, 1, &n_arc, ck->tied[1]));
done:
  CLOSE(mt);
  CLOSE(c);
  CLOSE(g);
  CLOSE(f);
  if (rc < 0) cell_checkpoint_free(ck);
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

static int read_stage(const char *path, const char *stage, cell_stage_record *r)
{
  int rc = 0;
  hid_t f = -1, g = -1, p = -1;
  table t = {0};
  char *s = NULL;
  CW_CHECK(path && stage && r, CW_ERR_INTERNAL, "cell_output_read_stage: NULL argument");
  memset(r, 0, sizeof(*r));
  int id = -1;
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    const char *nm = cell_stage_name((cell_stage_id)i);
    if (nm && strcmp(nm, stage) == 0) id = i;
  }
  if (id < 0) return CW_ERROR(CW_ERR_INPUT, "%s: \"%s\" is not a stage name", path, stage);
  TRY(open_output(path, 0, &f));
  char sp[NAME_MAX_ + 16];
  snprintf(sp, sizeof(sp), "stages/%s", stage);
  if (!has_link(f, "stages") || !has_link(f, sp)) {
    rc = 1;
    goto done;
  }
  TRY(open_obj(path, f, sp, 1, &g));
  TRY(read_history(path, g, &t));
  hsize_t d2[2] = {0, 0};
  int n_arc = 0;
  if (has_link(g, "profiles")) {
    TRY(open_obj(path, g, "profiles", 1, &p));
    TRY(dset_dims(path, p, "top_x", 2, d2));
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
    int j = table_col(&t, cell_hcol_name((cell_hcol)c));
    if (j < 0) continue; /* a column the file does not have reads as 0 */
    for (size_t i = 0; i < nr; i++) r->rows[i * CELL_H_NCOL + c] = t.v[i * (size_t)t.ncol + j];
  }
  if (p >= 0) {
    TRY(rd_dset(path, p, "top_x", H5T_NATIVE_DOUBLE, 2, d2, r->top_x));
    TRY(rd_dset(path, p, "top_p", H5T_NATIVE_DOUBLE, 2, d2, r->top_p));
    TRY(rd_dset(path, p, "side_y", H5T_NATIVE_DOUBLE, 2, d2, r->side_y));
    TRY(rd_dset(path, p, "side_p", H5T_NATIVE_DOUBLE, 2, d2, r->side_p));
  }
  TRY(rd_attr_str(path, g, "status", &s));
  r->status = strcmp(s, "converged") == 0 ? 0 : 1;
  free(s);
  s = NULL;
  TRY(rd_attr_str(path, g, "reason", &s));
  snprintf(r->reason, sizeof(r->reason), "%s", s);
  TRY(rd_attr_int(path, g, "increments", &r->increments));
  TRY(rd_attr_int(path, g, "iterations", &r->iterations));
  TRY(rd_attr_int(path, g, "cuts", &r->cuts));
  TRY(rd_attr_int(path, g, "factorizations", &r->factorizations));
  TRY(rd_attr_int(path, g, "symbolic", &r->symbolic));
  TRY(rd_attr_double(path, g, "t_assembly", &r->t_assembly));
  TRY(rd_attr_double(path, g, "t_factor", &r->t_factor));
  TRY(rd_attr_double(path, g, "t_solve", &r->t_solve));
  TRY(rd_attr_double(path, g, "t_wall", &r->t_wall));
done:
  free(s);
  table_free(&t);
  CLOSE(p);
  CLOSE(g);
  CLOSE(f);
  if (rc < 0) cell_record_free(r);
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

static int copy_stage(const char *src, const char *dst, const char *stage)
{
  int rc = 0;
  hid_t fs = -1, fd = -1, gs = -1, st = -1;
  hsize_t a[2], b[2];
  CW_CHECK(src && dst && stage, CW_ERR_INTERNAL, "cell_output_copy_stage: NULL argument");
  CW_CHECK(strcmp(src, dst) != 0, CW_ERR_INPUT, "%s: cannot copy a stage onto its own file", src);
  TRY(open_output(src, 0, &fs));
  TRY(open_stage(src, fs, stage, &gs));
  CLOSE(gs);
  TRY(open_output(dst, 1, &fd));
  TRY(file_mesh_dims(src, fs, &a[0], &a[1], NULL, NULL));
  TRY(file_mesh_dims(dst, fd, &b[0], &b[1], NULL, NULL));
  if (a[0] != b[0] || a[1] != b[1])
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s has a mesh of %llu nodes, %llu elements; %s of %llu, %llu: "
                  "a stage is copied between files of the same mesh", src,
                  (unsigned long long)a[0], (unsigned long long)a[1], dst,
                  (unsigned long long)b[0], (unsigned long long)b[1]));
  TRY(stages_group(dst, fd, &st));
  char sp[NAME_MAX_ + 16], partial[NAME_MAX_ + 16];
  snprintf(sp, sizeof(sp), "/stages/%s", stage);
  snprintf(partial, sizeof(partial), "%s.partial", stage);
  if (has_link(st, partial) && H5Ldelete(st, partial, H5P_DEFAULT) < 0)
    FAIL(H5ERR(dst, st, partial, "delete the leftover group"));
  if (H5Ocopy(fs, sp, st, partial, H5P_DEFAULT, H5P_DEFAULT) < 0) {
    H5Ldelete(st, partial, H5P_DEFAULT);
    FAIL(CW_ERROR(CW_ERR_LIB, "%s: HDF5 could not copy %s to %s", src, sp, dst));
  }
  if (has_link(st, stage) && H5Ldelete(st, stage, H5P_DEFAULT) < 0)
    FAIL(H5ERR(dst, st, stage, "replace group"));
  if (H5Lmove(st, partial, st, stage, H5P_DEFAULT, H5P_DEFAULT) < 0)
    FAIL(H5ERR(dst, st, partial, "rename group"));
  CLOSE(st);
  TRY(write_xdmf_open(dst, fd));
done:
  CLOSE(st);
  CLOSE(gs);
  CLOSE(fs);
  if (fd >= 0 && H5Fclose(fd) < 0 && rc == 0)
    rc = CW_ERROR(CW_ERR_IO, "%s: HDF5 could not close the file", dst);
  return rc;
}

int cell_output_copy_stage(const char *src, const char *dst, const char *stage)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = copy_stage(src, dst, stage);
  cell_h5_quiet_end(&q);
  return rc;
}

/* ---- the reader commands -------------------------------------------------------------- */

/* A scene entry of /scene: "section.key" = value. */
typedef struct {
  char *section, *key, *value;
} scene_kv;

typedef struct {
  const char *file;
  hid_t g;
  scene_kv *v;
  int n, cap, rc;
} scene_list;

static void scene_list_free(scene_list *l)
{
  for (int i = 0; i < l->n; i++) {
    free(l->v[i].section);
    free(l->v[i].value);
  }
  free(l->v);
  l->v = NULL;
  l->n = l->cap = 0;
}

static herr_t scene_collect(hid_t loc, const char *name, const H5A_info_t *info, void *data)
{
  (void)info;
  scene_list *l = data;
  if (l->n == l->cap) {
    int cap = l->cap ? 2 * l->cap : 64;
    scene_kv *v = realloc(l->v, (size_t)cap * sizeof(*v));
    if (!v) {
      l->rc = CW_ERROR(CW_ERR_MEM, "out of memory (%d scene keys)", cap);
      return -1;
    }
    l->v = v;
    l->cap = cap;
  }
  scene_kv *e = &l->v[l->n];
  char *val = NULL;
  int rc = rd_attr_str(l->file, loc, name, &val);
  if (rc < 0) {
    l->rc = rc;
    return -1;
  }
  e->section = strdup(name);
  if (!e->section) {
    free(val);
    l->rc = CW_ERROR(CW_ERR_MEM, "out of memory");
    return -1;
  }
  char *dot = strchr(e->section, '.');
  if (dot) {
    *dot = '\0';
    e->key = dot + 1;
  } else {
    e->key = e->section + strlen(e->section); /* no section: key "" */
  }
  e->value = val;
  l->n++;
  return 0;
}

/* The /scene attributes in creation order (or by name for files without the index). */
static int read_scene(const char *file, hid_t f, scene_list *l)
{
  int rc = 0;
  hid_t g = -1;
  memset(l, 0, sizeof(*l));
  l->file = file;
  if (!has_link(f, "scene")) return 0;
  TRY(open_obj(file, f, "scene", 1, &g));
  hsize_t idx = 0;
  if (H5Aiterate2(g, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, scene_collect, l) < 0) {
    if (l->rc < 0) FAIL(l->rc);
    scene_list_free(l);
    idx = 0;
    if (H5Aiterate2(g, H5_INDEX_NAME, H5_ITER_INC, &idx, scene_collect, l) < 0)
      FAIL(l->rc < 0 ? l->rc : H5ERR(file, f, "scene", "list the attributes of"));
  }
done:
  CLOSE(g);
  if (rc < 0) scene_list_free(l);
  return rc;
}

/* Root attribute as a string ("" when missing). */
static char *root_str(const char *file, hid_t f, const char *name)
{
  char *s = NULL;
  if (H5Aexists(f, name) > 0 && rd_attr_str(file, f, name, &s) == 0) return s;
  free(s);
  return strdup("");
}

static void json_scene(FILE *o, const scene_list *l)
{
  fputs("{", o);
  int first_sec = 1;
  for (int i = 0; i < l->n; i++) {
    int seen = 0;
    for (int j = 0; j < i && !seen; j++) seen = strcmp(l->v[j].section, l->v[i].section) == 0;
    if (seen) continue;
    fputs(first_sec ? "\n    " : ",\n    ", o);
    first_sec = 0;
    json_str(o, l->v[i].section);
    fputs(": {", o);
    int first = 1;
    for (int j = i; j < l->n; j++) {
      if (strcmp(l->v[j].section, l->v[i].section) != 0) continue;
      double v;
      if (!first) fputs(", ", o);
      first = 0;
      json_str(o, l->v[j].key);
      fputs(": ", o);
      if (!scene_number(l->v[j].value, &v)) json_str(o, l->v[j].value);
      else if (json_number_syntax(l->v[j].value)) fputs(l->v[j].value, o); /* as written */
      else json_num(o, v);
    }
    fputs("}", o);
  }
  fputs(first_sec ? "}" : "\n  }", o);
}

static const char *const STAGE_INTS[] = {"increments", "iterations", "cuts", "factorizations",
                                         "symbolic"};
static const char *const STAGE_TIMES[] = {"t_assembly", "t_factor", "t_solve", "t_wall"};

/* One stage of `info`: human (json = 0) or a JSON member value. */
static int info_stage(const char *file, hid_t f, const stage_ent *e, int json, FILE *o)
{
  int rc = 0, nframe = 0;
  hid_t g = -1;
  table t = {0};
  char *status = NULL, *reason = NULL, b[32];
  int iv[5] = {0};
  double tv[4] = {0};
  TRY(open_stage(file, f, e->name, &g));
  TRY(rd_attr_str(file, g, "status", &status));
  TRY(rd_attr_str(file, g, "reason", &reason));
  for (int i = 0; i < 5; i++) TRY(rd_attr_int(file, g, STAGE_INTS[i], &iv[i]));
  for (int i = 0; i < 4; i++) TRY(rd_attr_double(file, g, STAGE_TIMES[i], &tv[i]));
  TRY(read_history(file, g, &t));
  if (has_link(g, "frames")) {
    hid_t fr = H5Gopen2(g, "frames", H5P_DEFAULT);
    H5G_info_t gi;
    if (fr >= 0 && H5Gget_info(fr, &gi) >= 0) nframe = (int)gi.nlinks;
    cell_h5_close(fr);
  }
  const double *last = t.nrow > 0 ? t.v + (size_t)(t.nrow - 1) * (size_t)t.ncol : NULL;
  if (json) {
    fputs("{\"order\": ", o);
    fprintf(o, "%d, \"status\": ", e->order);
    json_str(o, status);
    fputs(", \"reason\": ", o);
    json_str(o, reason);
    for (int i = 0; i < 5; i++) fprintf(o, ", \"%s\": %d", STAGE_INTS[i], iv[i]);
    for (int i = 0; i < 4; i++) {
      fprintf(o, ", \"%s\": ", STAGE_TIMES[i]);
      json_num(o, tv[i]);
    }
    fprintf(o, ", \"rows\": %d, \"frames\": %d, \"has_checkpoint\": %s,\n      \"last\": ",
            t.nrow, nframe, has_link(g, "checkpoint") ? "true" : "false");
    if (!last) fputs("null", o);
    else {
      fputs("{", o);
      for (int c = 0; c < t.ncol; c++) {
        if (c) fputs(", ", o);
        json_str(o, t.names[c]);
        fputs(": ", o);
        json_num(o, last[c]);
      }
      fputs("}", o);
    }
    fputs("}", o);
  } else {
    fprintf(o, "  %d %-17s %-9s  %s\n", e->order, e->name, status, reason);
    fprintf(o, "      %d increments, %d iterations, %d cuts, %d frames%s, %.3g s\n", iv[0],
            iv[1], iv[2], nframe, has_link(g, "checkpoint") ? ", checkpoint" : "", tv[3]);
    if (last) {
      static const char *const shown[] = {"RD", "Fx", "Fy", "a_top", "a_side"};
      fputs("      last:", o);
      for (size_t i = 0; i < sizeof(shown) / sizeof(shown[0]); i++) {
        int c = table_col(&t, shown[i]);
        if (c >= 0) fprintf(o, "  %s %s", shown[i], fmt_g(last[c], b));
      }
      fputs("\n", o);
    } else {
      fputs("      (no converged increment)\n", o);
    }
  }
done:
  free(status);
  free(reason);
  table_free(&t);
  CLOSE(g);
  return rc;
}

static int info(const char *path, int json, FILE *o)
{
  int rc = 0, ns = 0;
  hid_t f = -1, res = -1;
  stage_ent *st = NULL;
  scene_list sl = {0};
  char *version = NULL, *scene = NULL, *kind = NULL, *created = NULL, b[32];
  hsize_t nnode = 0, nelem = 0, n_arc = 0, n_layer = 0;
  TRY(open_output(path, 0, &f));
  version = root_str(path, f, "version");
  scene = root_str(path, f, "scene_path");
  kind = root_str(path, f, "kind");
  created = root_str(path, f, "created");
  if (!version || !scene || !kind || !created) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  TRY(file_mesh_dims(path, f, &nnode, &nelem, &n_arc, &n_layer));
  TRY(list_stages(path, f, &st, &ns));
  TRY(read_scene(path, f, &sl));
  if (has_link(f, "results")) TRY(open_obj(path, f, "results", 1, &res));

  if (json) {
    fputs("{\n  \"program\": \"cellwork\",\n  \"version\": ", o);
    json_str(o, version);
    fputs(",\n  \"scene_path\": ", o);
    json_str(o, scene);
    fputs(",\n  \"kind\": ", o);
    json_str(o, kind);
    fputs(",\n  \"created\": ", o);
    json_str(o, created);
    fprintf(o, ",\n  \"mesh\": {\"nnode\": %llu, \"nelem\": %llu, \"N\": %llu, \"n_arc\": %llu},",
            (unsigned long long)nnode, (unsigned long long)nelem, (unsigned long long)n_layer,
            (unsigned long long)n_arc);
    fputs("\n  \"scene\": ", o);
    json_scene(o, &sl);
    fputs(",\n  \"stages\": {", o);
    for (int i = 0; i < ns; i++) {
      fputs(i ? ",\n    " : "\n    ", o);
      json_str(o, st[i].name);
      fputs(": ", o);
      TRY(info_stage(path, f, &st[i], 1, o));
    }
    fputs(ns ? "\n  },\n  \"results\": {" : "},\n  \"results\": {", o);
    for (int i = 0; i < NRESULTS; i++) {
      fputs(i ? ",\n    " : "\n    ", o);
      json_str(o, RESULTS[i].name);
      fputs(": ", o);
      double v;
      if (res >= 0 && H5Aexists(res, RESULTS[i].name) > 0) {
        TRY(rd_attr_double(path, res, RESULTS[i].name, &v));
        json_num(o, v);
      } else {
        fputs("null", o);
      }
    }
    fputs("\n  }\n}\n", o);
  } else {
    fprintf(o, "%s: cellwork %s output\n", path, version);
    fprintf(o, "  scene     %s\n  kind      %s\n  created   %s\n", scene, kind, created);
    fprintf(o, "  mesh      N = %llu layer elements, %llu nodes, %llu elements\n",
            (unsigned long long)n_layer, (unsigned long long)nnode, (unsigned long long)nelem);
    fprintf(o, "stages (%d):\n", ns);
    for (int i = 0; i < ns; i++) TRY(info_stage(path, f, &st[i], 0, o));
    fputs("results:\n", o);
    if (res < 0) fputs("  (none written)\n", o);
    for (int i = 0; res >= 0 && i < NRESULTS; i++) {
      double v;
      if (H5Aexists(res, RESULTS[i].name) > 0) {
        TRY(rd_attr_double(path, res, RESULTS[i].name, &v));
        fprintf(o, "  %-26s %s\n", RESULTS[i].name, fmt_g(v, b));
      } else {
        fprintf(o, "  %-26s undefined\n", RESULTS[i].name);
      }
    }
  }
done:
  scene_list_free(&sl);
  free(st);
  free(version);
  free(scene);
  free(kind);
  free(created);
  CLOSE(res);
  CLOSE(f);
  return rc;
}

/* Finish a command: flush the stream, map rc to an exit status. */
static int cmd_end(int rc, FILE *o)
{
  if (rc == 0 && (fflush(o) != 0 || ferror(o)))
    rc = CW_ERROR(CW_ERR_IO, "could not write the command's output");
  return exit_status(rc);
}

int cell_cmd_info(const char *path, int json, FILE *out)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = path && out ? info(path, json, out)
                       : CW_ERROR(CW_ERR_INPUT, "info: no file given");
  cell_h5_quiet_end(&q);
  return cmd_end(rc, out ? out : stdout);
}

static int history(const char *path, const char *stage, FILE *o)
{
  int rc = 0;
  hid_t f = -1, g = -1;
  table t = {0};
  char b[32];
  TRY(open_output(path, 0, &f));
  TRY(open_stage(path, f, stage, &g));
  TRY(read_history(path, g, &t));
  for (int c = 0; c < t.ncol; c++) fprintf(o, "%s%s", c ? "," : "", t.names[c]);
  fputc('\n', o);
  for (int i = 0; i < t.nrow; i++) {
    for (int c = 0; c < t.ncol; c++)
      fprintf(o, "%s%s", c ? "," : "", fmt_g(t.v[(size_t)i * (size_t)t.ncol + c], b));
    fputc('\n', o);
  }
done:
  table_free(&t);
  CLOSE(g);
  CLOSE(f);
  return rc;
}

int cell_cmd_history(const char *path, const char *stage, FILE *out)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = path && stage && out ? history(path, stage, out)
                                : CW_ERROR(CW_ERR_INPUT, "history: a file and a stage are needed");
  cell_h5_quiet_end(&q);
  return cmd_end(rc, out ? out : stdout);
}

typedef struct {
  double s, p;
  int k;
} profile_pt;

static int profile_cmp(const void *a, const void *b)
{
  const profile_pt *x = a, *y = b;
  if (x->s != y->s) return x->s < y->s ? -1 : 1;
  return (x->k > y->k) - (x->k < y->k);
}

static int profile(const char *path, const char *stage, int increment, int side, FILE *o)
{
  int rc = 0;
  hid_t f = -1, g = -1, pg = -1;
  table t = {0};
  double *cs = NULL, *ps = NULL;
  profile_pt *pts = NULL;
  char b1[32], b2[32];
  if (side != 0 && side != 1)
    return CW_ERROR(CW_ERR_INPUT, "profile: side must be 0 (top) or 1 (side), not %d", side);
  TRY(open_output(path, 0, &f));
  TRY(open_stage(path, f, stage, &g));
  TRY(read_history(path, g, &t));
  int ci = table_col(&t, cell_hcol_name(CELL_H_INCREMENT)), row = -1;
  if (ci < 0) FAIL(CW_ERROR(CW_ERR_INPUT, "%s: stage %s has no increment column", path, stage));
  for (int i = 0; i < t.nrow && row < 0; i++)
    if (t.v[(size_t)i * (size_t)t.ncol + ci] == (double)increment) row = i;
  if (row < 0)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: stage %s has no increment %d (%d rows, increments %s to %s)",
                  path, stage, increment, t.nrow,
                  t.nrow ? fmt_g(t.v[ci], b1) : "-",
                  t.nrow ? fmt_g(t.v[(size_t)(t.nrow - 1) * (size_t)t.ncol + ci], b2) : "-"));
  hsize_t d2[2];
  const char *cn = side ? "side_y" : "top_x", *pn = side ? "side_p" : "top_p";
  TRY(open_obj(path, g, "profiles", 1, &pg));
  TRY(dset_dims(path, pg, cn, 2, d2));
  if (d2[0] != (hsize_t)t.nrow)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s/profiles/%s has %llu rows, the history %d", path, stage,
                  cn, (unsigned long long)d2[0], t.nrow));
  size_t na = (size_t)d2[1], nr = (size_t)d2[0];
  cs = malloc((nr * na + 1) * sizeof(double));
  ps = malloc((nr * na + 1) * sizeof(double));
  pts = malloc((na + 1) * sizeof(*pts));
  if (!cs || !ps || !pts) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (profiles)"));
  TRY(rd_dset(path, pg, cn, H5T_NATIVE_DOUBLE, 2, d2, cs));
  TRY(rd_dset(path, pg, pn, H5T_NATIVE_DOUBLE, 2, d2, ps));
  int np = 0;
  for (size_t k = 0; k < na; k++) {
    double p = ps[(size_t)row * na + k];
    if (p != 0.0) pts[np++] = (profile_pt){cs[(size_t)row * na + k], p, (int)k};
  }
  qsort(pts, (size_t)np, sizeof(*pts), profile_cmp);
  fputs(side ? "y,p\n" : "x,p\n", o);
  for (int i = 0; i < np; i++) fprintf(o, "%s,%s\n", fmt_g(pts[i].s, b1), fmt_g(pts[i].p, b2));
done:
  free(cs);
  free(ps);
  free(pts);
  table_free(&t);
  CLOSE(pg);
  CLOSE(g);
  CLOSE(f);
  return rc;
}

int cell_cmd_profile(const char *path, const char *stage, int increment, int side, FILE *out)
{
  cell_h5_quiet q;
  cell_h5_quiet_begin(&q);
  int rc = path && stage && out ? profile(path, stage, increment, side, out)
                                : CW_ERROR(CW_ERR_INPUT, "profile: a file and a stage are needed");
  cell_h5_quiet_end(&q);
  return cmd_end(rc, out ? out : stdout);
}
