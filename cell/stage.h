/* stage.h -- one stage of a compact's life and the load stepper that runs it (part of the
 * cell module; SPEC section 6).
 *
 * A stage (stage_table.h) says which plane is driven in position and which way, how the
 * other plane is held, the contact mode, whether decohesion is on, and how the stage ends.
 * The stepper is the same for every stage (PETSc's TSStep with TSAdapt around SNES): it
 * asks a control for a trial increment, Newton solves it (newton.h), and the control's
 * verdict accepts it, retries it or lands it on a target; a failed trial cuts the step,
 * and a stalled one goes down a ladder of remedies (remedy.c) before the stage stops.
 * Two controls: displacement control (adaptive travel of the driven plane, landings on
 * target values of a monotone stage quantity -- RD, contact radius, load fraction -- by a
 * safeguarded secant), and path following past a limit point by the arc (control_arc.c).
 * Every policy constant is a field of the stage's options (solver_opts.h).
 */
#ifndef CELL_STAGE_H
#define CELL_STAGE_H

#include <stddef.h>

#include "model.h"
#include "newton.h"
#include "record.h"
#include "solver_opts.h"
#include "stage_table.h"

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
  cell_step_opts step_opts;     /* the stepper's policy (solver_opts.h) */
  cell_newton_opts newton_opts; /* Newton's */
} cell_stage_def;

/* The definition of stage id for scene sc: its row of the stage table with the scene's
 * side plane, cohesion model, step and targets, and the scene's solver options
 * (stage_table.c).  A test may change any field before the run. */
int cell_stage_define(const cell_scene *sc, cell_stage_id id, cell_stage_def *def);

/* ---- how a stage ends ---------------------------------------------------------------------- */

typedef enum {
  CELL_REASON_NONE = 0,
  /* converged */
  CELL_REASON_TARGET_RD,        /* "target relative density reached" */
  CELL_REASON_TARGET_CONTACT,   /* "target contact radius reached" */
  CELL_REASON_ZERO_FORCE,       /* "reaction of the driven plane reached zero" */
  CELL_REASON_ZERO_FORCE_ARC,   /* ... "(past a snap by arc length)" */
  CELL_REASON_ZERO_FORCE_JUMP,  /* ... "in a crack jump (passed by x)" */
  CELL_REASON_NO_LOAD,          /* "the driven plane carried no load at the start" */
  CELL_REASON_ALREADY_MET,      /* "target already reached at the start" */
  CELL_REASON_PROBE_DROP,       /* "force dropped below x of the peak" */
  CELL_REASON_PROBE_DROP_JUMP,  /* ... "(in a crack jump)" */
  CELL_REASON_PROBE_TRAVEL,     /* "maximum probe travel (x R) reached" */
  CELL_REASON_CONTACT_LOST,     /* "contact with the driven plane lost" */
  /* stopped */
  CELL_REASON_INTERRUPTED,      /* "interrupted (signal) after increment n" */
  CELL_REASON_MAX_INCREMENTS,   /* "maximum number of increments (n) reached" */
  CELL_REASON_MIN_STEP,         /* "no convergence at the minimum step (x R) after ..." */
  CELL_REASON_MIN_ARC,          /* "arc length: no convergence at the minimum arc ..." */
  CELL_REASON_ARC_LANDING,      /* "arc length: cannot land on the force x after ..." */
  CELL_REASON_ARC_STUCK,        /* "arc length stuck after increment n" */
  CELL_REASON_COUNT
} cell_stage_reason;

/* Its short name ("target_rd", "min_step", ...): the output file's `end` attribute; and
 * back (CELL_REASON_NONE for a name that is none of them). */
const char *cell_stage_reason_name(cell_stage_reason r);
cell_stage_reason cell_stage_reason_by_name(const char *name);

/* Did a stage that ended for reason r stop short of its end (not converged)? */
int cell_stage_reason_stopped(cell_stage_reason r);

typedef struct {
  cell_stage_reason reason;
  int n;                   /* an increment, or the increment guard (MAX_INCREMENTS) */
  double x;                /* the value the text names: the drop fraction, the travel, the
                              minimum step over R, the force to land on, how far a crack
                              jump passed the target */
  double missed;           /* a target reason: the target missed across a jump (0: met) */
  cell_newton_result diag; /* MIN_STEP, MIN_ARC, ARC_LANDING: how Newton failed */
  int tips;                /* crack-tip elements failed at stalls ... */
  double tips_lost;        /* ... and the sum of their 1 - D */
} cell_stage_end;

/* The stage's reason as text (the output file's `reason`).  Returns buf. */
const char *cell_stage_end_text(const cell_stage_end *e, char *buf, size_t n);

/* ---- the stepper ------------------------------------------------------------------------------ */

/* One step decision, for --monitor (PETSc's -ts_adapt_monitor). */
typedef enum {
  CELL_EVENT_ACCEPT,    /* an increment accepted */
  CELL_EVENT_LANDED,    /* ... and a target met */
  CELL_EVENT_OVERSHOOT, /* a converged trial past the target: the bracket narrows */
  CELL_EVENT_REJECT,    /* a converged trial with more plastic flow than the step control
                           allows (solver.step_plastic): tried again, shorter */
  CELL_EVENT_CUT,       /* a failed trial: the step (arc) is cut */
  CELL_EVENT_REMEDY,    /* a stall remedy, or a switch of control (its name in what) */
  CELL_EVENT_RELAX,     /* a relaxation increment of a crack jump (accepted) */
  CELL_EVENT_END        /* the stage ends */
} cell_event_kind;

typedef struct {
  cell_event_kind kind;
  cell_stage_id stage;
  int inc;                 /* the last converged increment */
  int arc;                 /* on the arc (size is the arc length) or not (the travel) */
  double size;             /* the trial's travel or arc, over R */
  double next;             /* the next trial's, over R */
  int iterations;          /* Newton iterations of the trial */
  const char *what;        /* REMEDY: the remedy's name; CUT: Newton's diagnosis; END: the
                              reason */
} cell_step_event;

/* "accept", "landed", "overshoot", "cut", "remedy", "relax", "end". */
const char *cell_event_name(cell_event_kind k);

typedef void (*cell_progress_fn)(void *ctx, const cell_stage_record *r, const double *row);
typedef void (*cell_monitor_fn)(void *ctx, const cell_step_event *ev);

/* What the stepper reports to, and asks, its caller (all may be NULL / 0). */
typedef struct {
  double t_run0;                 /* start of the run (the history's wall column) */
  cell_progress_fn progress;     /* after every converged increment */
  void *pctx;
  int (*interrupted)(void *);    /* polled between increments: non-zero stops the stage */
  void *ictx;
  cell_monitor_fn monitor;       /* every step decision */
  void *mctx;
  /* every Newton iterate of increment inc (the one being tried) of stage */
  void (*newton)(void *ctx, cell_stage_id stage, int inc, const cell_newton_iterate *it);
  void *nctx;
  /* Checkpoints of the running stage (issue 13): checkpoint_due is asked at every clean
   * point -- between two increments, the only moments from which a stage can go on as if
   * it had never stopped -- and when it says yes, checkpoint receives the record so far
   * (its checkpoint: the committed state) and the rest of the state (record.h).  A stage
   * that a signal stops hands over its last clean point too, when nothing was committed
   * since.  A negative return of checkpoint is an error that ends the run. */
  int (*checkpoint_due)(void *ctx);
  int (*checkpoint)(void *ctx, const cell_stage_record *r, const cell_resume *rs);
  void *cctx;
} cell_stage_hooks;

/* Run stage def on model md from its committed state; fills record r (initialized by the
 * caller).  Returns 0 when the stage ran (r->status says converged or stopped, r->end
 * why, r->counts what the stepper did), or a negative error. */
int cell_stage_run(cell_model *md, const cell_stage_def *def, const cell_stage_hooks *hooks,
                   cell_stage_record *r);

/* Go on with stage def from a checkpoint: r is the record so far (history, profiles,
 * frames, counters, and its checkpoint: the committed state, loaded into md here), rs the
 * rest (cell_stage_hooks.checkpoint).  The stage then runs as cell_stage_run would have
 * from that point, bit for bit; the counters of r grow from the values they had. */
int cell_stage_resume(cell_model *md, const cell_stage_def *def, const cell_stage_hooks *hooks,
                      cell_stage_record *r, const cell_resume *rs);

/* The names of the stepper's scalars in a checkpoint (cell_resume.names), *n of them. */
const char *const *cell_stage_resume_fields(int *n);

#endif
