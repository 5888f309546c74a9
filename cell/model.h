/* model.h -- the discrete unit cell: state, assembly and the Newton solve of one
 * increment (part of the cell module).
 *
 * Unknowns: the nodal displacements and the two plane displacements W (top, side).
 * Equation k of the linear system belongs to dof k (k < ndof) or to plane p
 * (k = ndof + p).  A dof is *routed*: a free dof to its own equation; a dof tied to a
 * force-controlled plane to that plane's equation (its normal displacement is the
 * plane's: substitution u_c = W + const, i.e. T^T K T assembled directly); a mirror dof,
 * a held dof or a dof tied to a position-controlled plane nowhere (prescribed).  The own
 * equation of a dof that is not free gets an identity row.  The pattern of the matrix
 * holds every routing that contact can produce, so it never changes: one symbolic
 * analysis per model.
 */
#ifndef CELL_MODEL_H
#define CELL_MODEL_H

#include "bc.h"
#include "element.h"
#include "linsolve.h"
#include "mat.h"
#include "mesh.h"
#include "record.h"
#include "scene.h"

/* Outcome of one increment. */
typedef enum {
  CELL_INC_CONVERGED = 0,
  CELL_INC_DIVERGED = 1,   /* Newton did not converge in max_iterations, or blew up */
  CELL_INC_CUT = 2,        /* a material point / element rejected the deformation */
  CELL_INC_SINGULAR = 3    /* the tangent was singular */
} cell_inc_status;

const char *cell_inc_status_name(cell_inc_status s);

typedef struct {
  double tol_force, tol_disp;
  int max_iterations;
  int max_toggles;      /* changes of one node's contact state per increment */
  double tol_release;   /* relative residual below which tensile nodes are released */
  double krylov_rtol;   /* linear solves by GMRES on an earlier factorization: tolerance */
  int krylov_maxit;     /* ... and iterations before refactorizing (0: always factorize) */
} cell_newton_opts;

typedef struct cell_model {
  const cell_scene *sc;
  const cell_mesh *m;
  cw_kind kind;
  mat_props mat, mat_layer; /* particle; layer (the same plus damage) */
  double *lchar;            /* [nelem] characteristic length for damage */
  int nnode, nelem, ngp, ndof, neq;
  unsigned char *mirror;    /* [ndof] mirror-plane (Dirichlet) dofs */

  /* committed state */
  double *u;
  mat_state *gp;
  double *sig;              /* [4*ngp] Cauchy stress at the Gauss points */
  unsigned char *efailed;   /* [nelem] */
  unsigned char *held;      /* [nnode] nodes without live elements, held in place */
  unsigned char *tied_c[2]; /* committed contact flags */
  double W_c[2];
  double dW[2];             /* plane displacement change of the last increment */
  double time;              /* pseudo-time */
  int damage_on;            /* decohesion switched on (layer damage active) */

  /* planes and contact (working = trial) */
  bc_plane pl[2];
  bc_contact *ct;

  /* trial state and work arrays */
  double *ut;               /* trial displacement */
  double *du;               /* displacement change of the last committed increment */
  double *u_prev;           /* line search: the iterate the Newton direction starts from */
  int *route_prev;          /* ... its routing */
  unsigned char *tied_prev[2]; /* ... its contact set */
  mat_state *gpt;
  double *sigt;
  double *fint;             /* [ndof] internal force of the trial */
  double *x;                /* [ndof] current coordinates of the trial */
  int *route;               /* [ndof] equation of each dof, -1 prescribed */
  double *lambda[2];        /* [n_arc] contact forces */
  double step_factor;       /* smallest material suggestion of the last assembly */
  double dt;                /* pseudo-time increment of the increment being solved */

  /* linear system */
  int *Ap, *Ai, nnz;
  double *Ax, *rhs, *dz;
  double *dz_arc;           /* [neq] live increment of the last committed increment */
  int dW_arc_ok;            /* dz_arc holds a direction */
  double *work_a, *work_b, *work_c, *work_d; /* [neq] arc-length work vectors */
  int track_upl;            /* assemble the fracture-process measure below */
  double upl_sum;           /* sum over the damaging layer of the plastic displacement
                               increment from the committed state */
  double *gupl;             /* [neq] its gradient on the live equations */
  double upl_last;          /* upl_sum of the last committed increment */
  double dlam_last;         /* change of the driven plane's force in the last increment
                               (set by the stage driver: the arc-length predictor) */
  int lim_node, lim_hits;   /* the node the Newton updates of the last increment moved
                               farthest, beyond CELL_MECHANISM_REACH half elements, and
                               in how many consecutive updates */
  char why[128];            /* how the last increment's Newton failed, when it ended
                               CELL_INC_DIVERGED (the stage's diagnosis) */
  int *epos;                /* [64*nelem] value positions of element entries, own routing */
  int *diag;                /* [neq] position of each diagonal entry */
  cell_linsolve *ls;
  cell_ls_kind ls_kind;

  /* counters (since creation) */
  int n_assembly, n_iterations;
  double t_assembly;
} cell_model;

/* The diagnosis of an increment's outcome st: for CELL_INC_DIVERGED what ended Newton
 * (md->why: the iteration limit and the residual left, a blow-up, a non-finite residual,
 * a crack-tip mechanism, an arc that misses the path), otherwise cell_inc_status_name. */
const char *cell_model_failure(const cell_model *md, cell_inc_status st);

/* Build the model of scene sc on mesh m: materials, pattern, virgin state, planes at
 * L = R, nothing tied.  The scene and mesh are borrowed. */
int cell_model_create(const cell_scene *sc, const cell_mesh *m, cell_model **out);
void cell_model_destroy(cell_model **md);

/* Solve one increment from the committed state: planes with control BC_POSITION move to
 * W_target[p], planes with BC_FORCE carry pl[p].force; dt is the pseudo-time increment.
 * The first guess is the committed displacement plus extrap times the last committed
 * increment (0: no extrapolation), which predicts the contact front well.
 * On CELL_INC_CONVERGED the trial holds the solution (not yet committed).  *iters
 * receives the Newton iterations used.  Negative return: a fatal error. */
int cell_model_solve(cell_model *md, const double W_target[2], double dt, double extrap,
                     const cell_newton_opts *o, int *iters, cell_inc_status *status);

/* One increment of path following past a limit point: the driven plane pd is force
 * controlled and its force (pl[pd].force, compressive positive) is the load parameter,
 * found together with the displacements from one more equation:
 *  - with the damaging layer active, the fracture process grows by dl: the plastic
 *    displacement after initiation, summed over the layer elements, which grows only
 *    while the interface is breaking (fracture-process control, a dissipation-type
 *    control: the elastic-unloading branch cannot satisfy it, so the dissipative branch
 *    through a snap-back is followed; it is monotone whatever elements fail);
 *  - otherwise Crisfield's cylindrical arc length: the increment of the live unknowns
 *    has norm dl, the predictor following the last committed increment (or, at the
 *    first, moving the plane in direction dir).
 * Outcomes as cell_model_solve; CELL_INC_SINGULAR also when the plane holds no node. */
int cell_model_solve_arclength(cell_model *md, int pd, double dl, double dir, double dt,
                               const cell_newton_opts *o, int *iters, cell_inc_status *status);

/* Accept the trial as the committed state (and fail elements whose points failed);
 * returns the number of elements that failed in this increment. */
int cell_model_commit(cell_model *md, double dt);

/* A stall at a crack tip (see cell_stage_run): an arc node whose live elements are all
 * damaged layer elements (D >= 0.5) is held by nothing but softening, perfectly plastic
 * elements -- a mechanism along the plane, where the linearization moves the node by a
 * good part of R and no step converges, not even a relaxation with the damage frozen.
 * The most damaged of those elements fails now, in the committed state: the crack
 * advances by one element, leaving 1 - D of that element's share of G undissipated
 * (*D_failed receives its D).  node >= 0 restricts the choice to that node (the one the
 * stalled updates kept moving, lim_node).  Returns 1, 0 when there is no such element,
 * negative on error. */
int cell_model_fail_crack_tip(cell_model *md, int node, double *D_failed);

/* Consecutive Newton updates that throw the same node beyond CELL_MECHANISM_REACH half
 * elements mark a mechanism there when that node is held only by damaged layer elements:
 * the increment is given up at once (CELL_INC_DIVERGED, lim_hits >= HITS, lim_node the
 * node).  The traced mechanism throws its node by 0.1-0.6 R (hundreds of half elements
 * at N = 1080); a reach of 1 also stopped slow but converging iterations at crack tips,
 * and failed twice as many elements (N = 1080, RD 0.90, G = 0.0006: 203 against 113). */
#define CELL_MECHANISM_HITS 3
#define CELL_MECHANISM_REACH 10

/* The node of the last increment's run of far updates (lim_node after at least
 * CELL_MECHANISM_HITS in a row: the mechanism Newton recognized, where the crack-tip
 * remedy acts first), or -1. */
int cell_model_mechanism_node(const cell_model *md);

/* Throw the trial away: contact flags and planes back to the committed state. */
void cell_model_revert(cell_model *md);

/* Quantities of the trial (or committed, after commit) state. */
double cell_model_area(const cell_model *md);         /* current particle area (quarter) */
double cell_model_reaction(cell_model *md, int pl);   /* compressive positive */
double cell_model_contact_length(cell_model *md, int pl, int *ntied);
double cell_model_cell_size(const cell_model *md, int pl); /* Ly (top) or Lx (side) */
int cell_model_failed_layer(const cell_model *md);

/* Pressure profile of plane pl at the trial state: coord[n_arc], p[n_arc]. */
void cell_model_profile(cell_model *md, int pl, double *coord, double *p);

/* Checkpoint <-> model. */
int cell_model_save(const cell_model *md, cell_checkpoint *ck);
int cell_model_load(cell_model *md, const cell_checkpoint *ck);

/* Assemble the internal force and (if K) the tangent of the whole trial state into the
 * model's arrays (used by the Newton solve and by the finite-difference tests).
 * Returns 0, CELL_INC_CUT as a positive outcome, or a negative error. */
int cell_model_assemble(cell_model *md, int tangent);

/* Set the trial displacement of tied and prescribed dofs from the planes (exact
 * constraints) and recompute the current coordinates and the routing. */
void cell_model_impose(cell_model *md);

#endif
