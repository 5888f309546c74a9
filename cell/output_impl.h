/* output_impl.h -- what the files of the output module share (private to output_file.c,
 * output_write.c, output_read.c, output_txn.c, xdmf.c and output_cmd.c; report.c and
 * validate.c open files with cell_out_open too, and validate.c writes through a
 * transaction): the file's conventions, the stage list, the history table, the
 * Gauss-point compound and the writer's transactions.  The layout itself is in
 * output_file.c. */
#ifndef CELL_OUTPUT_IMPL_H
#define CELL_OUTPUT_IMPL_H

#include <hdf5.h>
#include <stdio.h>

#include "h5io.h"
#include "output.h"

enum { CELL_OUT_FORMAT_VERSION = 1, CELL_OUT_NAME_MAX = 256 };

/* The shortest %g form of v that reads back as exactly v; integers below 1e15 without
 * an exponent (100, not 1e+02). */
const char *cell_out_fmt_g(double v, char buf[32]);

/* Open an existing cellwork file: read-only (rw = 0) or read-write.  A missing file, a
 * file that is not HDF5 or not written by cellwork is CW_ERR_INPUT. */
int cell_out_open(const char *path, int rw, hid_t *f);

/* A stage group name: one path component without '.', which marks partial groups. */
int cell_out_is_stage_name(const char *nm);

typedef struct {
  char name[CELL_OUT_NAME_MAX];
  int order;
} cell_out_stage;

/* The stages of file f, sorted by their `order` attribute; *v malloc'd. */
int cell_out_stages(const char *file, hid_t f, cell_out_stage **v, int *n);

/* Open /stages/<stage>; a missing stage is CW_ERR_INPUT naming the stages there are. */
int cell_out_open_stage(const char *file, hid_t f, const char *stage, hid_t *g);

/* A table read from a history compound: ncol named double columns, nrow rows. */
typedef struct {
  int ncol, nrow;
  char **names; /* [ncol] */
  double *v;    /* [nrow][ncol] */
} cell_out_table;

void cell_out_table_free(cell_out_table *t);
/* The history compound, in the file (1: little-endian IEEE) or in memory (0). */
hid_t cell_out_history_type(int file);
/* Read the history of stage group g, whatever its columns (a file may have fewer). */
int cell_out_read_history(const char *file, hid_t g, cell_out_table *t);
/* The index of column name, or -1. */
int cell_out_table_col(const cell_out_table *t, const char *name);

/* The Gauss-point compound (mat_state), in the file (1) or in memory (0), and the check
 * that a state array holds only finite values. */
hid_t cell_out_gp_type(int file);
int cell_out_check_gp(const char *file, hid_t loc, const mat_state *gp, size_t n);

/* Write the XDMF of the open file f (path `path`) to its companion path (xdmf.c). */
int cell_out_write_xdmf(const char *path, hid_t f);

/* ---- the writer (output_txn.c) ---- */

/* buf = path followed by suffix (CW_ERR_INPUT if it does not fit). */
int cell_out_sibling(const char *path, const char *suffix, char *buf, size_t n);

/* One change of an output, whole or not at all: begin copies `path` to path.part (create:
 * a new empty file there) and opens the copy for writing as t->f; commit closes it,
 * renames it over `path` and rewrites the XDMF companion; abort throws it away.  After a
 * failed begin or commit nothing is left to abort. */
typedef struct {
  const char *path;
  char part[4096 + 8];
  hid_t f;
  int plain;               /* a file without an XDMF companion (a stage's checkpoint) */
} cell_out_txn;
int cell_out_txn_begin(const char *path, int create, cell_out_txn *t);
int cell_out_txn_commit(cell_out_txn *t);
void cell_out_txn_abort(cell_out_txn *t);

/* Close file f and its open objects; CW_ERR_IO if HDF5 cannot (path names it). */
int cell_out_fclose(const char *path, hid_t f);

/* Result k (cell_result_field) of the group /results: *has = 0 when the file does not
 * define it, else *v, read as the schema's type (a double, or an int where has < 0). */
int cell_out_read_result(const char *file, hid_t res, int k, double *v, int *has);

/* The mesh size of an open file (n_arc, n_layer may be NULL). */
int cell_out_mesh_dims(const char *path, hid_t f, hsize_t *nnode, hsize_t *nelem,
                       hsize_t *n_arc, hsize_t *n_layer);

#endif
