/* output_file.c -- the output file's layout, and what its writer, readers, XDMF and
 * reader commands share: opening, the stage list, the history table, the Gauss-point
 * compound (see output.h and output_impl.h; SPEC section 7).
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
 *                         (UTC, "YYYY-MM-DDThh:mm:ssZ"), run_id (the run's name, which its
 *                         checkpoints OUT.resume carry: output.h), restart_from (a run
 *                         started with --from: the stage after which it started)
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
 *     attributes: status ("converged" | "stopped"), reason, end (the reason's short name,
 *     cell_stage_reason_name: "target_rd", "min_step", ...), order (int: position in the
 *     run, 0, 1, ...), increments, iterations, cuts, factorizations, symbolic, and what the
 *     stepper did: crack_jumps, crack_tips, to_arc, to_displacement, rejects (int), t_assembly,
 *     t_factor, t_solve, t_wall (double, seconds); files written before issue 11 have no
 *     end and no stepper counts (readers: unknown, JSON null)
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
 * end, counts {crack_jumps, crack_tips, to_arc, to_displacement, rejects} | null, counters, rows,
 * frames, has_checkpoint, last {column: value} | null}} in `order`,
 * results {name: value | null}}.  A scene value is a JSON number when the whole string
 * is a finite decimal number (copied verbatim when already in JSON syntax), else a string
 * (escaped; invalid UTF-8 becomes U+FFFD); other numbers are the shortest form that reads
 * back as the same double.
 *
 * Reader exit statuses (cell_cmd_*, and report, uniformity, compare, run --from): 0 ok;
 * 2 a bad argument, a file, stage or increment that does not exist, or a file that is
 * not a cellwork output or is damaged -- not HDF5, truncated, foreign, or an object of
 * another type or shape than the layout's (one message names the file and the object);
 * 1 anything else (out of memory, writing the output stream).  Readers check every
 * object against the layout before reading it (h5io.h).
 * =========================================================================================
 *
 * HDF5's automatic error printing is switched off inside every public function (and the
 * caller's handler restored on return); failures are reported once through CW_ERROR with
 * the file path and the object name.
 */
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#include "cw_err.h"
#include "h5io.h"
#include "output_impl.h"

/* The gp compound lists every field of mat_state: a field added there must be added to
 * cell_out_gp_type() below (this is a tripwire, not a proof). */
_Static_assert(sizeof(mat_state) ==
                   ((10 * sizeof(double) + sizeof(int) + _Alignof(mat_state) - 1) /
                    _Alignof(mat_state)) * _Alignof(mat_state),
               "mat_state changed: update cell_out_gp_type() in output_file.c");

/* The shortest %g form of v that reads back as exactly v; integers below 1e15 without
 * an exponent (100, not 1e+02). */
const char *cell_out_fmt_g(double v, char buf[32])
{
  int p;
  for (p = 1; p <= 17; p++) {
    snprintf(buf, 32, "%.*g", p, v);
    if (strtod(buf, NULL) == v) break;
  }
  if (strchr(buf, 'e') && fabs(v) < 1e15 && v == floor(v)) snprintf(buf, 32, "%.0f", v);
  return buf;
}

/* ---- opening files ---------------------------------------------------------------- */

/* Open an existing cellwork file: read-only (rw = 0) or read-write. A missing file, a
 * file that is not HDF5 or not written by cellwork is CW_ERR_INPUT. */
int cell_out_open(const char *path, int rw, hid_t *f)
{
  *f = -1;
  FILE *probe = fopen(path, "rb");
  if (!probe) return CW_ERROR(CW_ERR_INPUT, "%s: no such file", path);
  fclose(probe);
  if (H5Fis_hdf5(path) <= 0) return CW_ERROR(CW_ERR_INPUT, "%s: not an HDF5 file", path);
  *f = H5Fopen(path, rw ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT);
  /* a file that has HDF5's signature but does not open for reading is truncated or
   * damaged: bad input, like a file that is not HDF5 at all */
  if (*f < 0 && !rw)
    return CW_ERROR(CW_ERR_INPUT, "%s: HDF5 could not open the file for reading: it is "
                    "truncated or damaged", path);
  if (*f < 0)
    return CW_ERROR(CW_ERR_IO, "%s: HDF5 could not open the file %s", path,
                    rw ? "for writing" : "for reading");
  char *prog = NULL;
  int has = H5Aexists(*f, "program") > 0;
  int rc = has ? cell_h5_read_str(path, *f, "program", &prog) : 0;
  int ok = rc == 0 && has && strcmp(prog, "cellwork") == 0;
  free(prog);
  if (rc < 0) {
    CLOSE(*f);
    return rc; /* a program attribute that is not one string: its own message */
  }
  if (!ok) {
    CLOSE(*f);
    return CW_ERROR(CW_ERR_INPUT, "%s: not a cellwork output file (no program = \"cellwork\")",
                    path);
  }
  return 0;
}

/* A stage group name: one path component without '.', which marks partial groups. */
int cell_out_is_stage_name(const char *nm) { return nm[0] && !strpbrk(nm, "./"); }

static int stage_cmp(const void *a, const void *b)
{
  const cell_out_stage *x = a, *y = b;
  if (x->order != y->order) return x->order < y->order ? -1 : 1;
  return strcmp(x->name, y->name);
}

/* The stages of file f, sorted by their `order` attribute; *v malloc'd. */
int cell_out_stages(const char *file, hid_t f, cell_out_stage **v, int *n)
{
  int rc = 0, nl = 0;
  char **names = NULL;
  hid_t st = -1, g = -1;
  *v = NULL;
  *n = 0;
  if (!cell_h5_has(f, "stages")) {
    *v = calloc(1, sizeof(**v));
    return *v ? 0 : CW_ERROR(CW_ERR_MEM, "out of memory");
  }
  TRY(cell_h5_open(file, f, "stages", 1, &st));
  TRY(cell_h5_links(file, st, &names, &nl));
  if (!(*v = calloc((size_t)nl + 1, sizeof(**v)))) FAIL(CW_ERROR(CW_ERR_MEM, "out of memory"));
  for (int i = 0; i < nl; i++) {
    if (!cell_out_is_stage_name(names[i])) continue;
    cell_out_stage *e = &(*v)[*n];
    snprintf(e->name, sizeof(e->name), "%s", names[i]);
    TRY(cell_h5_open(file, st, names[i], 1, &g));
    TRY(cell_h5_read_int(file, g, "order", &e->order));
    CLOSE(g);
    (*n)++;
  }
  qsort(*v, (size_t)*n, sizeof(**v), stage_cmp);
done:
  CLOSE(g);
  CLOSE(st);
  cell_h5_names_free(names, nl);
  if (rc < 0) {
    free(*v);
    *v = NULL;
    *n = 0;
  }
  return rc;
}

/* Open /stages/<stage>; a missing stage is CW_ERR_INPUT naming the stages there are. */
int cell_out_open_stage(const char *file, hid_t f, const char *stage, hid_t *g)
{
  *g = -1;
  char path[CELL_OUT_NAME_MAX + 16];
  snprintf(path, sizeof(path), "stages/%s", stage ? stage : "");
  int exists = stage && cell_out_is_stage_name(stage) && cell_h5_has(f, "stages") && cell_h5_has(f, path);
  if (!exists) {
    cell_out_stage *v = NULL;
    int n = 0;
    char list[1024] = "";
    if (cell_out_stages(file, f, &v, &n) == 0) {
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

void cell_out_table_free(cell_out_table *t)
{
  cell_h5_names_free(t->names, t->ncol);
  free(t->v);
  memset(t, 0, sizeof(*t));
}

/* The compound type of the history, one double per column at offset 8 c: exactly the
 * layout of cell_stage_record.rows.  file: little-endian IEEE members. */
hid_t cell_out_history_type(int file)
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
int cell_out_read_history(const char *file, hid_t g, cell_out_table *t)
{
  int rc = 0;
  hid_t d = -1, ft = -1, mt = -1;
  hsize_t n = 0;
  char b[640];
  memset(t, 0, sizeof(*t));
  TRY(cell_h5_dims(file, g, "history", 1, &n));
  TRY(cell_h5_open(file, g, "history", 0, &d));
  if ((ft = H5Dget_type(d)) < 0) FAIL(H5BAD(file, g, "history", "get the type of"));
  if (H5Tget_class(ft) != H5T_COMPOUND)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s is not a compound dataset", file,
                  cell_h5_name(g, "history", b, sizeof(b))));
  /* the memory type is built from the file's own fields (each checked to be a number
   * below), so the read converts field by field into exactly n rows of nm doubles */
  int nm = H5Tget_nmembers(ft);
  if (nm <= 0) FAIL(H5BAD(file, g, "history", "list the fields of"));
  if (!(t->names = calloc((size_t)nm, sizeof(char *))) ||
      !(t->v = calloc((size_t)n * (size_t)nm + 1, sizeof(double))))
    FAIL(CW_ERROR(CW_ERR_MEM, "out of memory (history of %llu rows)", (unsigned long long)n));
  if ((mt = H5Tcreate(H5T_COMPOUND, (size_t)nm * sizeof(double))) < 0)
    FAIL(H5ERR(file, g, "history", "make a memory type for"));
  for (int i = 0; i < nm; i++) {
    char *p = H5Tget_member_name(ft, (unsigned)i);
    H5T_class_t cl = H5Tget_member_class(ft, (unsigned)i);
    if (!p) FAIL(H5BAD(file, g, "history", "get a field name of"));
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
    FAIL(H5BAD(file, g, "history", "read dataset"));
done:
  CLOSE(mt);
  CLOSE(ft);
  CLOSE(d);
  if (rc < 0) cell_out_table_free(t);
  return rc;
}

int cell_out_table_col(const cell_out_table *t, const char *name)
{
  for (int i = 0; i < t->ncol; i++)
    if (strcmp(t->names[i], name) == 0) return i;
  return -1;
}

/* ---- the gp compound ---------------------------------------------------------------- */

/* mat_state as a compound: memory layout (file = 0) or packed little-endian (file = 1). */
hid_t cell_out_gp_type(int file)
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
int cell_out_check_gp(const char *file, hid_t loc, const mat_state *gp, size_t n)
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

/* Result k of /results, as the schema's type. */
int cell_out_read_result(const char *file, hid_t res, int k, double *v, int *has)
{
  const cell_result_info *ri = cell_result_field(k);
  *has = 0;
  *v = 0;
  if (res < 0 || H5Aexists(res, ri->name) <= 0) return 0;
  if (ri->has < 0) {
    int iv = 0;
    CW_CALL(cell_h5_read_int(file, res, ri->name, &iv));
    *v = iv;
  } else {
    CW_CALL(cell_h5_read_double(file, res, ri->name, v));
  }
  *has = 1;
  return 0;
}

/* The mesh size of an open file. */
int cell_out_mesh_dims(const char *path, hid_t f, hsize_t *nnode, hsize_t *nelem,
                          hsize_t *n_arc, hsize_t *n_layer)
{
  int rc = 0;
  hid_t g = -1, sets = -1;
  hsize_t d2[2];
  char b[640];
  TRY(cell_h5_open(path, f, "mesh", 1, &g));
  TRY(cell_h5_dims(path, g, "nodes", 2, d2));
  if (d2[1] != 2)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has %llu columns, expected 2", path,
                  cell_h5_name(g, "nodes", b, sizeof(b)), (unsigned long long)d2[1]));
  *nnode = d2[0];
  TRY(cell_h5_dims(path, g, "elements", 2, d2));
  if (d2[1] != 4)
    FAIL(CW_ERROR(CW_ERR_INPUT, "%s: %s has %llu columns, expected 4", path,
                  cell_h5_name(g, "elements", b, sizeof(b)), (unsigned long long)d2[1]));
  *nelem = d2[0];
  if (n_layer) TRY(cell_h5_dims(path, g, "layer", 1, n_layer));
  if (n_arc) {
    TRY(cell_h5_open(path, g, "sets", 1, &sets));
    TRY(cell_h5_dims(path, sets, "arc", 1, n_arc));
  }
done:
  CLOSE(sets);
  CLOSE(g);
  return rc;
}
