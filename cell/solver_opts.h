/* solver_opts.h -- every policy constant of the nonlinear solve as a named field, with its
 * default in one place (solver_opts.c; PETSc's TSAdaptCreate pattern).  Part of the cell
 * module.
 *
 * cell_newton_opts governs Newton for one increment (newton.h), cell_step_opts the stepper
 * around it (stage.h: step growth and cut, landings, path following, the stall remedies).
 * The constants a user tunes are scene keys ([solver], [probe], studies/keys.md) and the
 * scene table holds their defaults; the others are fixed in solver_opts.c, each with the
 * measurement or the reason behind it.  A test may change any field.
 */
#ifndef CELL_SOLVER_OPTS_H
#define CELL_SOLVER_OPTS_H

#include "scene.h"

/* Newton's monitor (PETSc's SNESMonitorSet): called after every assembly of an iterate
 * with what it shows (newton.h). */
struct cell_newton_iterate;
typedef void (*cell_newton_monitor_fn)(void *ctx, const struct cell_newton_iterate *it);

typedef struct {
  double tol_force, tol_disp; /* scene: convergence on the residual; penetration ignored */
  int max_iterations;     /* scene: updates before the increment is given up, counted
                             from the last release of tied nodes ... */
  int release_budget;     /* ... and at most this many times max_iterations in all */
  int max_toggles;        /* scene: changes of one node's contact state per increment */
  double tol_release;     /* scene: relative residual below which tensile nodes release */
  double krylov_rtol;     /* scene: GMRES tolerance (and the tightest forcing term) */
  int krylov_maxit;       /* scene: GMRES iterations before refactorizing (0: always) */
  int krylov_refresh;     /* a GMRES solve longer than this: the next system factorizes */
  int max_backtracks;     /* scene: halvings of an update before the increment is given up */
  double armijo;          /* sufficient decrease of the merit per unit step */
  double blowup;          /* the residual grew this much over its first value: diverged */
  double forcing, forcing_max; /* inexact Newton: linear tolerance forcing * residual,
                                  at most forcing_max */
  double predictor_delta; /* tangent predictor: one-sided difference over this much plane
                             travel (in R) */
  double mechanism_D;     /* scene: damage above which a layer element holds a crack-tip
                             node no longer (the mechanism test and the crack-tip remedy) */
  int mechanism_hits;     /* consecutive far updates of one node that make a mechanism */
  int mechanism_reach;    /* ... far: beyond this many half elements */
  double update_limit;    /* position control: an update moving a node by more than this
                             many half elements is shortened to that ... */
  double update_limit_damage; /* ... this many in a stage with damage */
  double patch_tol;       /* position control without damage: a first iterate whose
                             residual exceeds this, or that has new ties still to go onto
                             their plane, is corrected locally first (0: never) */
  int patch_max_eq;       /* ... unless the correction has more equations than this */
  int patch_iterations;   /* ... then Newton on the patch alone, at most this many updates
                             (each within update_limit, halved up to max_backtracks) ... */
  double patch_local_tol; /* ... until its largest residual is below this (x force scale) */
  double process_ratio_min, process_ratio_max; /* fracture-process predictor: the last
                                  increment scaled by dl / its growth, clamped to these */
  double process_nudge;   /* ... without a usable last increment: the plane moves this
                             much (in R) along the tangent */
  cell_newton_monitor_fn monitor; /* not a policy: every iterate, if set (--monitor newton) */
  void *mctx;
  int (*interrupted)(void *);     /* not a policy: polled every iteration, non-zero stops */
  void *ictx;
} cell_newton_opts;

/* The options of scene sc (the scene's keys, the fixed defaults for the rest). */
cell_newton_opts cell_newton_opts_default(const cell_scene *sc);

typedef struct {
  /* displacement control: step size */
  int target_iterations;  /* scene: this many Newton iterations or fewer: the step grows */
  int probe_target_div;   /* probes grow on quicker convergence: target / this */
  int shrink_slack;       /* more than target + this: the step shrinks ... */
  double shrink;          /* ... by this factor (also the arc) */
  double growth;          /* scene: growth factor */
  double cut;             /* scene: cut factor on a failed increment (also the arc) */
  double min_step, max_step; /* scene: relative to the stage's step */
  double min_suggestion;  /* floor of a step's shrink factor from the material points'
                             suggestion and from the plastic sizing (step_plastic) */
  double step_plastic;    /* scene: the volume-mean plastic strain increment an increment
                             aims at (0 = off) */
  double step_plastic_zone; /* scene: the same, averaged over the flowing volume only
                             (0 = off) */
  double plastic_reject;  /* a trial with this many times step_plastic is redone shorter */
  double extrap_max;      /* the predictor extrapolates the last increment at most this far */
  int max_increments;     /* scene: per stage */
  /* displacement control: landing on targets */
  double landing_tol;     /* RD, a/R, load fractions (SPEC 6) */
  double aim_over;        /* aim past the target by this fraction of the step */
  double bracket_min, bracket_max; /* regula falsi inside the bracket, clamped to these */
  int bracket_shorts;     /* landings short of the target before bisecting */
  double bracket_tiny;    /* a bracket this short (in R) has collapsed on a jump */
  /* probes */
  double probe_drop;      /* scene: end below this fraction of the peak */
  double probe_max_travel;/* scene: end after this travel (in R) */
  int probe_arclength;    /* scene: follow the path past the peak by the arc */
  double travel_tol;      /* relative tolerance of the maximum travel */
  /* path following (control_arc.c) */
  double arc_first;       /* a first arc without a last increment, in R */
  double process_first;   /* a first fracture-process increment: this fraction of the
                             plastic displacement that fails an element */
  double arc_min, arc_max;/* bounds of the arc relative to its first value */
  double stuck_tol;       /* an arc increment moving less than this (relative) is stuck */
  int max_arc_fallbacks;  /* scene: returns to displacement control at arc stalls */
  int arc_domain_cuts;    /* an element inverted at the arc cut this many times in the
                             increment: the arc stalls (0: only at its minimum) */
  /* stall remedies (remedy.c) */
  double stall_step;      /* scene: a damaging stage stalls below this fraction of the
                             stage's step */
  double restart_step;    /* after a crack jump or a crack-tip failure, displacement
                             control goes on with this fraction of the stage's step */
  int max_crack_jumps;    /* scene: crack jumps resolved by relaxation per stage */
  double running_drop;    /* a probe is past its peak for the running-crack rule once its
                             force is this fraction below the peak (remedy.c) */
  double relax_viscosity; /* the jump's viscous damage: time mu */
  double relax_first;     /* first relaxation step, relative to mu */
  int relax_steps;        /* relaxation increments (successful or not) at most */
  double relax_cut;       /* a failed relaxation step divides the step by this */
  double relax_min;       /* ... down to this, relative to mu */
  double relax_growth;    /* a successful one multiplies it by this */
  double relax_lag;       /* arrested: the damage lags its rate-independent value by at
                             most this */
  int relax_max_iterations; /* Newton iterations of a relaxation step (at most the
                               scene's max_iterations) before its step is cut */
} cell_step_opts;

/* The options of scene sc (the scene's keys, the fixed defaults for the rest). */
cell_step_opts cell_step_opts_default(const cell_scene *sc);

#endif
