/* newton.h -- Newton for one increment of the unit cell, with the constraint that closes
 * the system (part of the cell module; the SNES analog).
 *
 * The unknowns are the nodal displacements and the live plane displacements (model.h).
 * Newton itself is generic: assemble, test, solve, update with an active contact set
 * (nodes that penetrate are tied and taken onto the plane by the next update, tensile ones
 * released on nearly equilibrated iterates),
 * backtracking, mechanism tracking.  What closes the system is the constraint, the OpenSees
 * StaticIntegrator idea (newStep: the predictor; update: the corrector):
 *  - POSITION: the planes under position control move to W_target (displacement control);
 *    the predictor extrapolates the last committed increment, or with nothing to
 *    extrapolate spreads the plane travel into the body by the tangent;
 *  - ARC: the driven plane is force controlled and its force is the load parameter, found
 *    with the displacements from Crisfield's cylindrical arc length |dz| = dl;
 *  - PROCESS: as ARC, but the equation is the growth of the fracture process (the plastic
 *    displacement after damage initiation, summed over the damaging layer) by dl: only the
 *    dissipative branch satisfies it, so a snap-back of a running crack is followed.
 * The stepper sees the result (a reason enum, the iterations, the diagnosis), never the
 * inside of the solve.
 */
#ifndef CELL_NEWTON_H
#define CELL_NEWTON_H

#include <stddef.h>

#include "model.h"
#include "solver_opts.h"

/* How one increment's Newton ended (PETSc's SNESConvergedReason). */
typedef enum {
  CELL_NEWTON_CONVERGED = 0,
  CELL_NEWTON_MAX_IT,      /* the iteration limit, the residual left over the tolerance */
  CELL_NEWTON_BLOWUP,      /* the residual grew beyond opts.blowup times its first value */
  CELL_NEWTON_NAN,         /* a non-finite residual */
  CELL_NEWTON_DOMAIN,      /* an element inverted (J <= 0) even after backtracking */
  CELL_NEWTON_SINGULAR,    /* a singular tangent */
  CELL_NEWTON_MECHANISM,   /* a crack-tip mechanism: node, held by damaged elements only */
  CELL_NEWTON_NO_ROOT,     /* the arc misses the path */
  CELL_NEWTON_NO_DRIVE,    /* nothing to drive: no element in the fracture process, or the
                              force-controlled plane holds no node */
  CELL_NEWTON_INTERRUPTED, /* opts.interrupted said stop (a signal): the increment is
                              abandoned, the committed state stands */
  CELL_NEWTON_NREASON
} cell_newton_reason;

/* Short names ("converged", "max_it", ...) for machine-read output. */
extern const char *const cell_newton_reason_names[CELL_NEWTON_NREASON];

typedef struct {
  cell_newton_reason reason;
  int iterations;          /* updates solved for */
  double ratio;            /* MAX_IT: the residual over the tolerance; BLOWUP: its growth */
  int node, hits;          /* the last run of far updates: the node thrown beyond
                              opts.mechanism_reach half elements and how many updates in a
                              row (MECHANISM: the mechanism's node) */
  int mech_node;           /* node when hits reached opts.mechanism_hits (the mechanism
                              Newton recognized, whatever ended it), else -1 */
  int on_arc;              /* the load parameter was an unknown (ARC, PROCESS) */
  int reach;               /* opts.mechanism_reach, for the text */
} cell_newton_result;

/* The diagnosis of r in words: "converged", "Newton at its iteration limit (25), the
 * residual 3.1 times the tolerance", "a crack-tip mechanism (node 17, ...)", ...
 * Returns buf. */
const char *cell_newton_result_text(const cell_newton_result *r, char *buf, size_t n);

/* What an assembly of an iterate shows, for the monitor (solver_opts.h).  A trace of these
 * is how the solve is understood: which iterates jump, and why (NEWTON-TRACE). */
typedef enum {
  CELL_ITERATE_UPDATE,    /* after an update (full, or shortened to the update limit) */
  CELL_ITERATE_BACKTRACK, /* after halving the last update */
  CELL_ITERATE_RELEASE,   /* after releasing tensile tied nodes (no new update) */
  CELL_ITERATE_PATCH      /* after the predictor's local correction (no new update) */
} cell_iterate_kind;

typedef struct cell_newton_iterate {
  cell_iterate_kind kind;
  int iteration;           /* updates solved for so far in this increment */
  double residual;         /* the relative max-norm of the convergence test (INFINITY: an
                              element inverted) */
  double step;             /* length of the update that led here, 1 = full (0: the first
                              iterate, the predictor's) */
  int activated, released; /* nodes tied by that update; nodes released before this
                              assembly */
  int tied;                /* tied nodes now, both planes */
  int plastic;             /* Gauss points flowing plastically from the committed state */
  int node;                /* node of the largest residual, -1: a plane equation */
  double reach;            /* an update's largest nodal component over half an element,
                              before the update limit shortened it (0: none) */
  int moved;               /* ... and its node (-1: none) */
  int patch_eq;            /* CELL_ITERATE_PATCH: the equations the correction solved ... */
  int patch_updates;       /* ... and its local Newton's accepted updates */
} cell_newton_iterate;

typedef enum { CELL_CON_POSITION, CELL_CON_ARC, CELL_CON_PROCESS } cell_con_kind;

/* What the path-following constraints remember of the path (owned by the arc control):
 * whether the last committed increment continues the path (not a relaxation), its
 * fracture-process growth and the driven plane's force change over it.  Its displacement
 * is the model's (md->du, md->dW). */
typedef struct {
  int ok;
  double upl, dlam;
} cell_path_memory;

typedef struct {
  cell_con_kind kind;
  double dt;                     /* pseudo-time increment (viscous damage) */
  double W_target[2], extrap;    /* POSITION */
  int plane;                     /* ARC, PROCESS: the driven plane, its force the unknown */
  double dl, dir;                /* ... the arc (process) increment; the stage's direction */
  const cell_path_memory *mem;   /* ... the predictor's memory */
} cell_constraint;

/* Solve one increment from the committed state of md under constraint c.  On
 * res->reason == CELL_NEWTON_CONVERGED the trial holds the solution (not committed);
 * any other reason leaves a trial to revert.  Returns 0, or a negative error. */
int cell_newton_solve(cell_model *md, const cell_constraint *c, const cell_newton_opts *o,
                      cell_newton_result *res);

#endif
