/* step_impl.h -- the parts of the load stepper (private to cell/: stepper.c,
 * control_disp.c, control_arc.c, remedy.c, stage_end.c; the public side is stage.h).
 *
 * The stepper (stepper.c) owns the stage's progress: the increments, the targets met, the
 * probe's peak, the counters.  Each control owns its own memory: displacement control
 * (control_disp.c) its step and landing bracket, the arc (control_arc.c) its length and
 * what it remembers of the path.  The remedies (remedy.c) are ordered tables consulted
 * when a control stalls; stage_end.c holds the end tests and the reasons' texts.
 */
#ifndef CELL_STEP_IMPL_H
#define CELL_STEP_IMPL_H

#include "stage.h"

/* ---- the controls ------------------------------------------------------------------------ */

typedef struct {
  double h0, hmin, hmax;   /* the stage's step and its bounds */
  double h;                /* the next trial's travel */
  /* the landing bracket: the smallest travel known to overshoot the target */
  int have_hi, short_count; /* ... known; landings inside it short of the target */
  double W_hi, phi_hi;     /* ... its position and stage quantity (NaN: no usable value) */
  /* aiming at the target: the quantity before and after the last step, and that step */
  double phi_prev, phi_c, dW_prev;
  double dW_last;          /* the last accepted step, for the extrapolating predictor */
  int jumps;               /* crack jumps since the last accepted displacement-controlled
                            * increment (a running crack at 2 or more: cell_disp_cut) */
  int restarted;           /* the next trial is a restart's first (cell_disp_restart) */
} cell_disp_ctl;

typedef struct {
  int on;                  /* following the path by the arc */
  double dl, dl_min, dl_max; /* the arc (or process increment) and its bounds */
  int fallbacks;           /* returns to displacement control in this stage */
  cell_path_memory mem;    /* what the predictor remembers of the path */
  double F[2];             /* the driven plane's force at the last two committed states */
  int nF;
} cell_arc_ctl;

/* One trial increment. */
typedef struct {
  cell_newton_result nr;
  double step;             /* displacement control: the travel tried */
  double Wc;               /* ... from this committed position of the driven plane */
  double phi;              /* ... the stage quantity it reached */
  double lam_n, W0;        /* the arc: the committed force and position of the plane */
} cell_trial;

typedef enum {
  CELL_VERDICT_ACCEPT,     /* accept the trial */
  CELL_VERDICT_LANDED,     /* accept it: it met the next target */
  CELL_VERDICT_RETRY,      /* thrown away (an overshoot, a failed force landing) */
  CELL_VERDICT_STUCK       /* the arc moved nothing */
} cell_verdict;

/* ---- the last clean point (stage_resume.c) ---------------------------------------------------- */

/* The stepper's scalars that a resumed stage needs: every field of cell_stepper and of
 * its controls that carries over from one increment to the next (stage_resume.c lists
 * them by name). */
enum { CELL_STEP_NFIELD = 43 };

/* The state at the top of the stepper's loop, between two increments: the only moment at
 * which a stage can be continued as if it had never stopped.  Taken at every such moment
 * (a few hundred scalars, and a copy of the factorized values when a factorization
 * happened since); a checkpoint is written from it, at once when one is due, or when a
 * signal stops the stage mid-increment and nothing was committed since (the mark is
 * then still the state to go on from). */
typedef struct {
  int valid;
  int n_commit;            /* the model's commits at the mark: one since makes it stale */
  double values[CELL_STEP_NFIELD];
  int control[2], unilateral[2];
  double force[2];
  int have_factor, use_lu, chol_failures, nnz;
  int numeric, symbolic;   /* the solver's factorizations and analyses at the last copy */
  double *factor_values, *symbolic_values; /* [nnz], owned; NULL when the solver has none */
  int has_factor_values, has_symbolic_values;
  /* the record's counters at the mark, relative to the start of this run of the stage */
  int factorizations, nsymbolic;
  double t_factor, t_solve, t_assembly, t_wall;
  double clock;            /* when it was taken */
} cell_mark;

/* ---- the stepper ---------------------------------------------------------------------------- */

typedef struct cell_stepper {
  cell_model *md;
  const cell_stage_def *def;
  const cell_step_opts *so;
  const cell_newton_opts *no;
  cell_newton_opts no_seen; /* the stage's Newton options with the hooks, if any */
  const cell_stage_hooks *hk;
  cell_stage_record *r;
  int p;                   /* the driven plane */
  double R;
  double F_start;          /* reaction of the driven plane at the start */
  double travel;           /* travel of the driven plane along the stage's direction */
  int inc, target;         /* increments so far; the next target */
  double jumped;           /* a landing across a jump of the stage quantity: by how much */
  double peak, Tprev;      /* probes: the peak force, the last force */
  int inc_iters, inc_cuts, inc_cuts_last; /* the increment being tried; the last one's cuts */
  int total_iters, total_cuts;
  int count[CELL_COUNT_N];
  double tips_lost;        /* crack-tip elements: the sum of their 1 - D */
  cell_disp_ctl dc;
  cell_arc_ctl ac;
  cell_stage_end end;      /* the stage ends when end.reason is set */
  double row[CELL_H_NCOL]; /* the last history row */
  double *work;            /* [4 n_arc] the profiles of a row */
  /* checkpoints (stage_resume.c): the last clean point, the solver's and the model's
   * counters at the start of this run of the stage, and the checkpoint handed to the
   * caller */
  cell_mark mark;
  cell_ls_stats ls0;
  double t_asm0, t0;
  cell_resume rs;
} cell_stepper;

/* The monotone stage quantity that landings aim at (RD, a/R, 1 - F/F_start). */
double cell_stepper_quantity(const cell_stepper *S);
/* The driven plane's force in the last row, tension positive. */
double cell_stepper_tension(const cell_stepper *S);
/* Commit the trial as an increment of the driven plane's travel (along the stage's
 * direction) and pseudo-time dt, record it with its iterations and cuts, report it. */
int cell_stepper_accept(cell_stepper *S, double travel, double dt, int iters, int cuts);
/* Tell the monitor (if any). */
void cell_stepper_event(const cell_stepper *S, cell_event_kind kind, int arc, double size,
                        int iterations, const char *what);

/* Checkpoints (stage_resume.c).  mark: the top of the loop is a clean point; save: hand
 * a checkpoint of the mark to the caller's hook when one is due (force: the stage stops on
 * a signal, if the mark is still the committed state); restore: the stepper and the
 * model from a checkpoint (cell_stage_resume). */
int cell_stepper_mark(cell_stepper *S);
int cell_stepper_save(cell_stepper *S, int force);
int cell_stepper_restore(cell_stepper *S, const cell_resume *rs);
void cell_stepper_free(cell_stepper *S);

/* Displacement control (control_disp.c). */
void cell_disp_start(cell_disp_ctl *dc, const cell_stepper *S);
int cell_disp_trial(cell_disp_ctl *dc, cell_stepper *S, cell_trial *t);
cell_verdict cell_disp_check(cell_disp_ctl *dc, cell_stepper *S, cell_trial *t);
int cell_disp_accepted(cell_disp_ctl *dc, cell_stepper *S, const cell_trial *t, cell_verdict v);
void cell_disp_adapt(cell_disp_ctl *dc, const cell_stepper *S, int iters);
void cell_disp_cut(cell_disp_ctl *dc, const cell_stepper *S, double step);
void cell_disp_restart(cell_disp_ctl *dc, const cell_stepper *S);
void cell_disp_jumped(cell_disp_ctl *dc); /* a crack jump (arrested or not) happened */
int cell_disp_stalled(const cell_disp_ctl *dc, const cell_stepper *S);
/* The travel the next trial would take (the step, up to a probe's maximum travel). */
double cell_disp_next_step(const cell_disp_ctl *dc, const cell_stepper *S);
/* A running crack in a probe at its restart: the first trial after a restart, two crack
 * jumps or more since the last accepted increment (cell_remedy_running). */
int cell_disp_crack_running(const cell_disp_ctl *dc, const cell_stepper *S);

/* The arc (control_arc.c). */
void cell_arc_reset(cell_arc_ctl *ac);
void cell_arc_recorded(cell_arc_ctl *ac, const cell_model *md, double F, int committed);
void cell_arc_forget(cell_arc_ctl *ac);
int cell_arc_start(cell_arc_ctl *ac, cell_stepper *S);
void cell_arc_leave(cell_arc_ctl *ac, cell_stepper *S);
int cell_arc_trial(cell_arc_ctl *ac, cell_stepper *S, cell_trial *t);
int cell_arc_check(cell_arc_ctl *ac, cell_stepper *S, cell_trial *t, cell_verdict *v);
int cell_arc_cut(cell_arc_ctl *ac, cell_stepper *S, const cell_trial *t);
void cell_arc_adapt(cell_arc_ctl *ac, const cell_stepper *S, int iters);

/* Remedies (remedy.c): a failed trial of the control in use, cut already; returns 0 with
 * S->end set when the stage stops, or a negative error. */
int cell_remedy_disp(cell_stepper *S, const cell_trial *t);
int cell_remedy_arc(cell_stepper *S, const cell_trial *t);
/* A running crack's restart: cell_remedy_running_due is 1 when the next crack jump is
 * taken at once, without the trial, and 0 when a trial is due; cell_remedy_running takes
 * that jump (0, or a negative error; S->end set when the stage stops). */
int cell_remedy_running_due(const cell_stepper *S);
int cell_remedy_running(cell_stepper *S);

/* End tests (stage_end.c): 1 and S->end set when the stage ends. */
int cell_end_begin(cell_stepper *S);
int cell_end_loop(cell_stepper *S);
typedef enum { CELL_PROBE_AFTER_DISP, CELL_PROBE_AFTER_ARC, CELL_PROBE_AFTER_JUMP } cell_probe_end;
int cell_end_probe(cell_stepper *S, cell_probe_end when);
int cell_end_targets(cell_stepper *S, double phi);
void cell_end_jump(cell_stepper *S, double phi);
void cell_end_stop(cell_stepper *S, cell_stage_reason reason, double x);

#endif
