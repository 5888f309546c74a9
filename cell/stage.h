/* stage.h -- the stages of a compact's life as data, and the load-stepping driver that
 * runs one of them (part of the cell module; SPEC section 6).
 *
 * A stage says which plane is driven in position and which way, how the other plane is
 * controlled, the contact mode, whether decohesion is on, and how the stage ends.  The
 * driver is the same for every stage: adaptive increments of the driven plane's travel
 * (grow on easy convergence, cut on failure, stop at the minimum step), landings on
 * target values of a monotone stage quantity (RD, contact radius, load fraction) by a
 * safeguarded secant on the step, and the probe's peak tracking.
 */
#ifndef CELL_STAGE_H
#define CELL_STAGE_H

#include "model.h"
#include "record.h"

typedef struct {
  cell_stage_id id;
  int driven;              /* BC_TOP or BC_SIDE, moved in position */
  double dir;              /* -1 into the particle, +1 away from it */
  bc_control control[2];   /* of each plane (the driven one is BC_POSITION) */
  int unilateral;          /* contact mode of the stage */
  int damage;              /* decohesion on */
  cell_end_kind end;
  double step;             /* initial travel per increment (absolute) */
  int n_targets;           /* landing values of the stage quantity, increasing */
  double targets[CELL_MAX_LIST + 1];
} cell_stage_def;

/* The definition of stage id for scene sc: its row of the stage table (stage_table.h)
 * with the scene's side plane, cohesion model, step and targets (stage_table.c). */
int cell_stage_define(const cell_scene *sc, cell_stage_id id, cell_stage_def *def);

/* Progress reporting: called after every converged increment (may be NULL). */
typedef void (*cell_progress_fn)(void *ctx, const cell_stage_record *r, const double *row);

/* Run stage def on model md from its committed state; fills record r (initialized by the
 * caller).  Returns 0 when the stage ran (r->status says converged or stopped, with a
 * reason), or a negative error.  `interrupted` is polled between increments: when it
 * returns non-zero the stage stops with reason "interrupted". */
int cell_stage_run(cell_model *md, const cell_stage_def *def, cell_stage_record *r,
                   double t_run0, cell_progress_fn progress, void *pctx,
                   int (*interrupted)(void *), void *ictx);

#endif
