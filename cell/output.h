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
/* The same with the root attributes --resume needs: restart_from, for a run restarted
 * after stage from_stage of another file (the stages up to it are copied, never run), and
 * run_id, the name of this run that its checkpoints carry (either may be NULL). */
int cell_output_create_from(const char *path, const cell_scene *s, const cell_mesh *m,
                            const char *version, const char *from_stage, const char *run_id);

/* Append /stages/<name> from a record (history, profiles, frames, checkpoint, status,
 * counters).  Replaces a group of the same name.  `order` is the stage's position in
 * the run (0, 1, ...). Rewrites the XDMF file next to it (path with .xdmf) so that
 * ParaView sees every frame written so far. */
int cell_output_write_stage(const char *path, const cell_mesh *m,
                            const cell_stage_record *r, int order);

/* The checkpoint of a running stage (issue 13): the record so far with its checkpoint
 * (the committed state) and the rest of what the stage needs to go on (rs), written as
 * the file OUT.resume beside the output (replaced whole, through OUT.resume.part), from
 * which `run --resume OUT` continues the stage.  It names the run (run_id: the output's
 * root attribute of that name) and the stage; the run removes it once the stage is
 * written, unless a signal stopped the stage.  A file of its own, not a group of the
 * output: the output is copied whole at every change (output_txn.c) and HDF5 does not
 * give back the space of a deleted group, so a checkpoint a minute inside it grew the
 * file by its size every minute (71 MB instead of 1 MB for N = 24 with a checkpoint at
 * every increment). */
int cell_output_write_checkpoint(const char *path, const char *run_id, const cell_mesh *m,
                                 const cell_stage_record *r, const cell_resume *rs, int order);

/* Read OUT.resume back into r (history, profiles, frames, counters, checkpoint) and rs,
 * for run run_id and stage, on the run's mesh m.  1 (nothing allocated) when there is
 * none, or one of another run or stage; CW_ERR_INPUT for a damaged one.  Free with
 * cell_record_free and cell_resume_free. */
int cell_output_read_resume(const char *path, const char *run_id, const char *stage,
                            const cell_mesh *m, cell_stage_record *r, cell_resume *rs);

/* The scene of the run that wrote path (every effective key of /scene, its scene_path),
 * the version that wrote it (into version[nv]), the stage a restarted run started after
 * (root attribute restart_from; "" for a run from the start) and the run's id (run_id;
 * "" for a file without one), for --resume. */
int cell_output_read_scene(const char *path, cell_scene *sc, char *version, size_t nv,
                           char *from, size_t nf, char *run_id, size_t nr);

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
