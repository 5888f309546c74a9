/* stage_table.c -- the stages of a life, one row each (see stage_table.h), and the
 * definition of a stage for a scene (see stage.h). */
#include "stage_table.h"

#include <stddef.h>
#include <string.h>

#include "cw_err.h"
#include "scene.h"
#include "stage.h"

static const cell_stage_info STAGES[CELL_STAGE_COUNT] = {
    /* top plane down, side fixed, unilateral contact, no damage (SPEC 6.1) */
    [CELL_STAGE_COMPACTION] = {.name = "compaction", .driven = BC_TOP, .dir = -1,
                               .other_wall = BC_POSITION, .other_open = BC_ABSENT,
                               .cohesive = 0, .end = CELL_END_RD, .rank = 0,
                               .step = offsetof(cell_scene, compaction_step)},
    /* top plane up, side fixed; decohesion starts here (SPEC 6.2) */
    [CELL_STAGE_UNLOADING] = {.name = "unloading", .driven = BC_TOP, .dir = +1,
                              .other_wall = BC_POSITION, .other_open = BC_ABSENT,
                              .cohesive = 1, .end = CELL_END_ZERO_FORCE, .load_fractions = 1,
                              .rank = 1, .step = offsetof(cell_scene, unloading_step)},
    /* side plane out, top force-free (SPEC 6.3) */
    [CELL_STAGE_EJECTION] = {.name = "ejection", .driven = BC_SIDE, .dir = +1,
                             .other_wall = BC_FORCE, .other_open = BC_FORCE, .cohesive = 1,
                             .end = CELL_END_ZERO_FORCE, .side_wall = 1, .rank = 2,
                             .step = offsetof(cell_scene, ejection_step)},
    /* tension along (normal) or across (transverse) the compaction direction, the other
     * plane force-free (SPEC 6.4, 6.5) */
    [CELL_STAGE_PROBE_NORMAL] = {.name = "probe-normal", .driven = BC_TOP, .dir = +1,
                                 .other_wall = BC_FORCE, .other_open = BC_ABSENT,
                                 .cohesive = 1, .end = CELL_END_PROBE, .probe = 1, .rank = 3,
                                 .step = offsetof(cell_scene, probe_step)},
    [CELL_STAGE_PROBE_TRANSVERSE] = {.name = "probe-transverse", .driven = BC_SIDE, .dir = +1,
                                     .other_wall = BC_FORCE, .other_open = BC_FORCE,
                                     .cohesive = 1, .end = CELL_END_PROBE, .side_wall = 1,
                                     .probe = 1, .rank = 3,
                                     .step = offsetof(cell_scene, probe_step)},
};

const cell_stage_info *cell_stage_info_of(cell_stage_id id)
{
  return (int)id >= 0 && (int)id < CELL_STAGE_COUNT ? &STAGES[id] : NULL;
}

const char *cell_stage_name(cell_stage_id id)
{
  const cell_stage_info *t = cell_stage_info_of(id);
  return t ? t->name : "?";
}

int cell_stage_by_name(const char *name, cell_stage_id *id)
{
  for (int i = 0; i < CELL_STAGE_COUNT; i++)
    if (!strcmp(name, STAGES[i].name)) {
      *id = (cell_stage_id)i;
      return 0;
    }
  return -1;
}

int cell_stage_is_probe(cell_stage_id id)
{
  const cell_stage_info *t = cell_stage_info_of(id);
  return t && t->probe;
}

int cell_stage_rank(cell_stage_id id)
{
  const cell_stage_info *t = cell_stage_info_of(id);
  return t ? t->rank : -1;
}

int cell_stage_define(const cell_scene *sc, cell_stage_id id, cell_stage_def *d)
{
  const cell_stage_info *t = cell_stage_info_of(id);
  CW_CHECK(t, CW_ERR_INTERNAL, "unknown stage %d", (int)id);
  CW_CHECK(!t->side_wall || sc->side_wall, CW_ERR_INPUT,
           "stage %s needs the side plane (compaction.side = wall)", t->name);
  memset(d, 0, sizeof *d);
  d->id = id;
  d->driven = t->driven;
  d->dir = t->dir;
  d->control[t->driven] = BC_POSITION;
  d->control[1 - t->driven] = sc->side_wall ? t->other_wall : t->other_open;
  d->unilateral = t->cohesive ? sc->cohesion == CELL_COHESIONLESS : 1;
  d->damage = t->cohesive && sc->cohesion == CELL_PARTIAL;
  double step;
  memcpy(&step, (const char *)sc + t->step, sizeof step);
  d->step = step * sc->radius;
  d->end = t->end == CELL_END_RD && sc->contact_radius > 0 ? CELL_END_CONTACT_RADIUS : t->end;
  d->step_opts = cell_step_opts_default(sc);
  d->newton_opts = cell_newton_opts_default(sc);
  switch (d->end) {
  case CELL_END_RD:
  case CELL_END_CONTACT_RADIUS:
    /* the profile densities (or radii) first, then the target */
    for (int i = 0; i < sc->n_profiles_at; i++) d->targets[d->n_targets++] = sc->profiles_at[i];
    d->targets[d->n_targets++] = d->end == CELL_END_RD ? sc->rd : sc->contact_radius;
    break;
  case CELL_END_ZERO_FORCE:
    /* landing values of 1 - F/F_start for the requested load fractions: unload_at is
     * decreasing (the scene checks it), so 1 - at is increasing; zero force last */
    for (int i = 0; t->load_fractions && i < sc->n_unload_at; i++)
      d->targets[d->n_targets++] = 1 - sc->unload_at[i];
    d->targets[d->n_targets++] = 1;
    break;
  case CELL_END_PROBE: break;
  }
  return 0;
}
