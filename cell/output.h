/* output.h -- the HDF5 output file of a run, its XDMF companion, and the commands that
 * read it back (part of the cell module; SPEC section 7).
 *
 * The file is written stage by stage: each write changes a copy of the file, adds one
 * group and renames the copy over the file (output_txn.c), so a run that is interrupted
 * or killed at any moment leaves a valid file holding every completed stage, and readers
 * that hold the file open never disturb the writer.  The layout is documented in output_file.c and
 * studies/output-layout.md; the writer is output_write.c, the readers output_read.c, the
 * XDMF companion xdmf.c, the reader commands output_cmd.c.
 */
#ifndef CELL_OUTPUT_H
#define CELL_OUTPUT_H

#include <stdio.h>
#include "mesh.h"
#include "record.h"
#include "scene.h"

/* The writer's lock of an output (output_txn.c): an exclusive flock on OUT.lock, held by
 * a run for its whole life.  cell_out_lock refuses (CW_ERR_INPUT, naming the holder's
 * pid) when another process holds it; cell_out_unlock removes the lock file. */
typedef struct {
  char path[4096 + 8];
  int fd;
} cell_out_lock_t;
int cell_out_lock(const char *path, cell_out_lock_t *lk);
void cell_out_unlock(cell_out_lock_t *lk);

/* Create (truncate) the file: root attributes (program, version, scene path, kind),
 * /scene (every effective key as an attribute "section.key" = value string), /mesh. */
int cell_output_create(const char *path, const cell_scene *s, const cell_mesh *m,
                       const char *version);

/* Append /stages/<name> from a record (history, profiles, frames, checkpoint, status,
 * counters).  Replaces a group of the same name.  `order` is the stage's position in
 * the run (0, 1, ...). Rewrites the XDMF file next to it (path with .xdmf) so that
 * ParaView sees every frame written so far. */
int cell_output_write_stage(const char *path, const cell_mesh *m,
                            const cell_stage_record *r, int order);

/* Write /results (replacing it). Undefined results (has_* = 0) are not written. */
int cell_output_write_results(const char *path, const cell_results *res);

/* Read the checkpoint of stage `stage` from a file written by cellwork; the checkpoint
 * is allocated (free with cell_checkpoint_free).  Checks that the file's mesh has
 * nnode/nelem of m (a restart needs the same mesh): otherwise CW_ERR_INPUT. */
int cell_output_read_checkpoint(const char *path, const char *stage, const cell_mesh *m,
                                cell_checkpoint *ck);

/* Read a stage's history table, profiles, status, reason and counters back into a
 * record (no frames, no checkpoint), for results that need earlier stages of a
 * restarted run.  r is overwritten (free it first if it owns arrays); free it with
 * cell_record_free.  Returns 1 (not an error, nothing allocated) when the file has no
 * such stage; CW_ERR_INPUT when `stage` is not a stage name or the file is not a
 * cellwork output. */
int cell_output_read_stage(const char *path, const char *stage, cell_stage_record *r);

/* Copy the group /stages/<stage> of file src into file dst (for restarts), replacing a
 * group of that name, and rewrite dst's XDMF.  Both files must hold meshes of the same
 * size; a missing stage is CW_ERR_INPUT. */
int cell_output_copy_stage(const char *src, const char *dst, const char *stage);

/* The XDMF companion of an output path: OUT.h5 (or .hdf5, .hdf) -> OUT.xdmf, any other
 * path gets ".xdmf" appended.  CW_ERR_INPUT if it does not fit in buf[n]. */
int cell_output_xdmf_path(const char *path, char *buf, size_t n);

/* (Re)write the XDMF companion from the file's content (every write does it already). */
int cell_output_write_xdmf(const char *path);

/* The reader commands.  Each returns a process exit status: 0 ok, 2 bad arguments, a
 * file/stage/increment that does not exist, or a file that is not a cellwork output or
 * is damaged (truncated, or an object of another type or shape than the layout's; one
 * message names the file and the object), 1 anything else (out of memory, writing to
 * out).  Output is printed only once complete: a failure leaves out untouched.
 * info: a human summary (json = 0) or exactly one JSON object (json = 1).
 * history: CSV, a header of the column names, one row per converged increment.
 * profile: CSV "x,p" (side = 0, top plane) or "y,p" (side = 1, side plane) of the arc
 * nodes in contact (p != 0) at the history row whose increment column is `increment`,
 * sorted by the coordinate. */
int cell_cmd_info(const char *path, int json, FILE *out);
int cell_cmd_history(const char *path, const char *stage, FILE *out);
int cell_cmd_profile(const char *path, const char *stage, int increment, int side,
                     FILE *out);

#endif
