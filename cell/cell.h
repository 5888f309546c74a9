/* cell.h -- the public header of the cell module: the unit-cell workbench as a library.
 *
 * bin/cellwork is a thin command line over these calls.  The pieces (scene, mesh,
 * element, model, stage, output) have their own headers inside cell/; this one is what a
 * program that runs cells needs.
 */
#ifndef CELL_H
#define CELL_H

#include "mesh.h"
#include "output.h"
#include "record.h"
#include "scene.h"
#include "stage.h"

#define CELLWORK_VERSION "0.1.0"

/* The source commit of the build (`git describe --always --dirty`; cell/commit.c). */
const char *cell_commit(void);

/* Exit statuses of bin/cellwork. */
enum {
  CELL_EXIT_OK = 0,
  CELL_EXIT_ERROR = 1,   /* an unexpected failure (I/O, library) */
  CELL_EXIT_INPUT = 2,   /* bad scene or arguments, or an input file that is missing,
                            damaged or not a cellwork output: nothing written */
  CELL_EXIT_STOPPED = 3, /* a stage stopped (no convergence): the file holds the last
                            converged state and the diagnosis */
  CELL_EXIT_SIGNAL = 130 /* interrupted: the file holds every completed stage */
};

typedef struct {
  const char *scene_path;
  int nsets;
  char **sets;            /* "section.key=value" overrides */
  const char *out;        /* output .h5 */
  const char *from_file;  /* restart: checkpoint file ... */
  const char *from_stage; /* ... and stage (NULL: no restart) */
  int quiet;              /* no progress line */
  int monitor;            /* one line per step decision on stdout (--monitor); 2: and per
                             Newton iterate (--monitor newton) */
  int resume;             /* --resume: continue the run that wrote `out` (scene_path, sets,
                             from_*: none; the scene is the file's) */
} cell_run_opts;

/* Run a scene; returns an exit status (CELL_EXIT_*). */
int cell_run(const cell_run_opts *o);

/* `cellwork uniformity OUT.h5 [STAGE]`: per history row, max/min and mean of the
 * contact pressures over the inner 80 % of each contact, as CSV (uniformity.c). */
int cell_cmd_uniformity(const char *path, const char *stage, FILE *out);

/* `cellwork report FILE.h5 ...`: the study table, one CSV line per run (report.c). */
int cell_cmd_report(int n, char **files, FILE *out);

/* `cellwork bench [--only GROUP]`: the speed-against-error cases (bench.c). */
int cell_bench_main(int argc, char **argv);

/* The results of a run from its stage records (in run order). */
void cell_results_compute(const cell_scene *sc, const cell_stage_record *recs, int n,
                          cell_results *res);

#endif
