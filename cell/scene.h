/* scene.h -- the scene of a run: an INI file (libinih) with documented defaults.
 *
 * Part of the cell module (prefix cell_).  One table of keys (section, key, type,
 * default, admissible range, documentation) drives parsing, defaults, validation,
 * `--set section.key=value` overrides, the README's key list and the JSON echo of a scene.
 * A bad scene is an error naming file, line and key; the caller exits with status 2 and
 * writes nothing.
 */
#ifndef CELL_SCENE_H
#define CELL_SCENE_H

#include <stdio.h>

#include "cw_kind.h"
#include "mat.h"
#include "stage_table.h"

#define CELL_MAX_STAGES 8
#define CELL_MAX_LIST 32

typedef enum { CELL_COHESIONLESS = 0, CELL_FULL = 1, CELL_PARTIAL = 2 } cell_cohesion;

typedef struct {
  /* [geometry] */
  double radius;          /* R > 0 */
  double layer_thickness; /* t, 0 < t < R; default R/30 */
  int hoop_elements;      /* N >= 4 layer elements along the quarter arc */
  cw_kind kind;           /* plane_strain | axisymmetric */
  double core_size;       /* coarsest core element size at the centre, over R */
  double core_growth;     /* growth rate of the core element size away from the arc */

  /* [material] */
  double E, nu, sigma_y;  /* sigma_y = 0: elastic */

  /* [compaction] */
  double rd;              /* target relative density in (pi/4, 1), or 0 ("none") when ... */
  double contact_radius;  /* ... the target is the top contact radius a/R in (0, 1); else 0 */
  int side_wall;          /* side = wall (1) | none (0) */
  int n_profiles_at;      /* RDs (or a/R) at which the step control lands exactly */
  double profiles_at[CELL_MAX_LIST];
  double compaction_step; /* initial top-plane travel per increment, over R */

  /* [unloading] */
  int n_unload_at;        /* fractions of the starting top load where the step lands */
  double unload_at[CELL_MAX_LIST];
  double unloading_step;  /* initial top-plane travel per increment, over R */

  /* [ejection] */
  double ejection_step;   /* initial side-plane travel per increment, over R */

  /* [probe] */
  double probe_step;      /* initial probe travel per increment, over R */
  double probe_drop;      /* end once the force has dropped below drop * peak */
  double probe_max_travel;/* end after this travel, over R */
  int probe_arclength;    /* past the peak, follow the path by arc length (1) or not (0) */

  /* [cohesion] */
  cell_cohesion cohesion; /* cohesionless | full | partial */
  double G_over;          /* G / (sigma_y R), the cohesion level */

  /* [damage] */
  int n_init;             /* initiation table eta:eps0 */
  double init_eta[MAT_MAX_INIT], init_eps0[MAT_MAX_INIT];
  int length_thickness;   /* length = sqrt_area (0) | thickness (1) */
  int damage_point;       /* scope = element (0) | point (1) */
  double dmax;            /* failure at D >= dmax */
  double viscosity;       /* viscous regularization time, 0 = off */

  /* [solver] */
  double tol_force;       /* Newton: |residual| <= tol_force * (reaction scale) */
  double tol_disp;        /* a penetration below tol_disp * R is not acted on */
  int max_iterations;     /* Newton iterations before a step is cut */
  int target_iterations;  /* step grows when fewer were needed */
  double step_growth;     /* growth factor on easy convergence */
  double step_cut;        /* cut factor on failure */
  double min_step;        /* relative to the stage's initial step: below it, stop */
  double max_step;        /* relative to the stage's initial step */
  int max_increments;     /* per stage, a guard against runaway stages */
  int linear_solver;      /* 0 auto, 1 umfpack, 2 cholmod, 3 ldlt */
  int krylov_maxit;       /* GMRES iterations on the last factorization before refactoring */
  double step_plastic;    /* step control: volume-mean plastic strain increment, 0 = off */
  double step_plastic_zone; /* ... its mean over the flowing volume, 0 = off */
  int path_integration;   /* material path over an increment: 0 radial, 1 chord, 2 parabola */
  int path_chords;        /* chords of the parabola */
  double step_deqps;      /* step suggestion: plastic strain increment limit, 0 = off */
  double step_dD;         /* step suggestion: damage increment limit, 0 = off */
  int max_toggles;        /* contact state changes of a node per increment */
  double tol_release;     /* relative residual below which tensile nodes release */
  double krylov_rtol;     /* GMRES tolerance */
  int max_backtracks;     /* halvings of a Newton update */
  double stall_step;      /* a damaging stage stalls below this fraction of its step */
  int crack_jumps;        /* crack jumps per stage */
  int arc_fallbacks;      /* returns from the arc to displacement control per stage */
  double tip_damage;      /* a layer element at this damage no longer holds a crack tip */

  /* [run] */
  int n_stages;
  cell_stage_id stages[CELL_MAX_STAGES];
  int frames_every;       /* field frames every k increments; 0 = stage ends only */
  double checkpoint_every; /* wall seconds between checkpoints of a running stage */

  /* Where the scene came from, for messages and the output file. */
  char path[1024];
} cell_scene;

/* Fill s with every default.  Never fails. */
void cell_scene_defaults(cell_scene *s);

/* Read the INI file `path` into s (defaults first), then apply the overrides
 * `sets[i]` = "section.key=value" (an override error names "--set" as the file and the
 * position of the override as the line), then validate.  On error prints
 * "PATH:LINE: [section] key: message" to stderr and returns CW_ERR_INPUT.
 * Details: path may be NULL (defaults and overrides only; s->path = "").  A key may be
 * given once in the file and once among the overrides; the override wins.  The first
 * error ends the load (exactly one line is printed; s then holds partial values).  A
 * missing file prints "PATH: cannot open scene file: <reason>".  The compaction target
 * is rd or contact_radius, never both in the same source; the unused one is written
 * `none` (stored as 0); overriding one replaces the other given in the file.  Keys with
 * derived defaults (layer_thickness = radius/30) are derived after all sources.  A
 * cross-key error names the key given last (override after file, later line).  The keys,
 * defaults and ranges: studies/keys.md (cell_scene_print_keys). */
int cell_scene_load(cell_scene *s, const char *path, int nsets, char **sets);

/* Validate the physical ranges and the consistency of s (the same checks as
 * cell_scene_load); 0, or CW_ERR_INPUT after printing "PATH: [section] key: message"
 * (no line: s may have been built in code).  path NULL: "scene". */
int cell_scene_check(const cell_scene *s, const char *path);

/* Every key of the scene with its effective value: callback(section, key, value, ctx),
 * the value formatted as the scene file would have it (numbers in the shortest form that
 * reads back exactly, so that a scene written from these values reloads to the same
 * struct; lists comma separated, stages space separated, an unused target "none").  Used
 * for HDF5 attributes and JSON.  Stops at the first non-zero return of the callback and
 * returns it. */
int cell_scene_foreach(const cell_scene *s,
                       int (*cb)(const char *section, const char *key, const char *value,
                                 void *ctx),
                       void *ctx);

/* Print the key table (section, key, default, range, meaning) as a Markdown table. */
void cell_scene_print_keys(FILE *out);

#endif
