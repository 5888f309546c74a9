/* stage_table.h -- the stages of a compact's life as one const table (part of the cell
 * module; SPEC section 6).
 *
 * Everything the code knows about a stage kind is one row of this table: its name (in
 * scenes, the output file and messages), the plane it drives and which way, how the other
 * plane is held, whether the scene's cohesion model acts in it, how it ends, whether it
 * needs the side wall, whether it is a tensile probe, and its rank in a life.  The scene
 * (names, order, the side-wall rule), the run (restarts, the probes' common start), the
 * stage definition (stage.h) and the readers take it from here; adding a stage kind is
 * one enum value and one row.
 */
#ifndef CELL_STAGE_TABLE_H
#define CELL_STAGE_TABLE_H

#include <stddef.h>

#include "bc.h"

typedef enum {
  CELL_STAGE_COMPACTION = 0,
  CELL_STAGE_UNLOADING,
  CELL_STAGE_EJECTION,
  CELL_STAGE_PROBE_NORMAL,
  CELL_STAGE_PROBE_TRANSVERSE,
  CELL_STAGE_COUNT
} cell_stage_id;

typedef enum {
  CELL_END_RD,             /* the relative density reaches a target */
  CELL_END_CONTACT_RADIUS, /* the top contact radius reaches a target (validation cell) */
  CELL_END_ZERO_FORCE,     /* the driven plane's reaction reaches zero */
  CELL_END_PROBE           /* past the peak: drop, contact gone, or maximum travel */
} cell_end_kind;

typedef struct {
  const char *name;        /* "compaction", ...: scenes, output groups, messages */
  int driven;              /* BC_TOP or BC_SIDE: the plane moved in position */
  double dir;              /* -1 into the particle, +1 away from it */
  bc_control other_wall;   /* control of the other plane with the side wall (side = wall) */
  bc_control other_open;   /* ... and without it (side = none) */
  int cohesive;            /* the scene's cohesion model acts: unilateral contact only when
                              cohesionless, no-separation otherwise, damage when partial;
                              0: unilateral contact, no damage (compaction, SPEC 6.1) */
  cell_end_kind end;       /* CELL_END_RD stands for "the compaction target": the contact
                              radius instead when the scene sets contact_radius */
  int load_fractions;      /* lands on the scene's unloading.at fractions of the start load */
  int side_wall;           /* needs the side plane (compaction.side = wall) */
  int probe;               /* a tensile probe: the probes all start from the state the
                              stages before them left, in either order */
  int rank;                /* order of a life: a stage never follows one of higher rank */
  size_t step;             /* offsetof(cell_scene, ...) of its initial step, over R */
} cell_stage_info;

/* The row of stage id; NULL for an id out of range. */
const cell_stage_info *cell_stage_info_of(cell_stage_id id);

/* Names of the stages, as used in scenes and in the output: "compaction", "unloading",
 * "ejection", "probe-normal", "probe-transverse"; "?" for an id out of range. */
const char *cell_stage_name(cell_stage_id id);

/* The stage called name: 0 and *id, or -1. */
int cell_stage_by_name(const char *name, cell_stage_id *id);

/* Is stage id a tensile probe? */
int cell_stage_is_probe(cell_stage_id id);

/* Its rank in a life (compaction 0, unloading 1, ejection 2, the probes 3). */
int cell_stage_rank(cell_stage_id id);

#endif
