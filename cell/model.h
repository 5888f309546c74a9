/* model.h -- the discrete unit cell: state, assembly and the quantities of a state (part
 * of the cell module; the Newton solve of an increment is newton.h).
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

/* The outcome of an assembly that is not an error: a material point rejected the
 * deformation (J <= 0, an inverted element); the update must be shortened or the step cut
 * (PETSc's function-domain error). */
enum { CELL_ASSEMBLY_DOMAIN = 1 };

typedef struct cell_model {
  const cell_scene *sc;
  const cell_mesh *m;
  cw_kind kind;
  mat_props mat, mat_layer; /* particle; layer (the same plus damage) */
  double *lchar;            /* [nelem] characteristic length for damage */
  double *evol;             /* [nelem] reference volume (axisymmetric: 2 pi r_c A), for
                               the volume mean of the plastic strain increment */
  double vol0;              /* their sum */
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
  double inc_deqps;         /* volume mean of the equivalent plastic strain increment of
                               the last committed increment: the step control's measure of
                               the plastic flow (control_disp.c reads it right after the
                               commit of a displacement-controlled increment only) */
  double inc_deqps_zone;    /* ... its mean over the flowing volume (read as inc_deqps;
                               neither needs the checkpoint: the step they size is) */
  double time;              /* pseudo-time */
  int damage_on;            /* decohesion switched on (layer damage active) */

  /* planes and contact (working = trial) */
  bc_plane pl[2];
  bc_contact *ct;

  /* trial state and work arrays */
  double *ut;               /* trial displacement */
  double *du;               /* displacement change of the last committed increment (with
                               dW: the extrapolating predictor, the direction of a path) */
  double *u_prev;           /* line search: the iterate the Newton direction starts from */
  int *route_prev;          /* ... its routing */
  unsigned char *tied_prev[2]; /* ... its contact set */
  mat_state *gpt;
  double *sigt;
  double *fint;             /* [ndof] internal force of the trial */
  double *x;                /* [ndof] current coordinates of the trial */
  int *route;               /* [ndof] equation of each dof, -1 prescribed */
  double *pend;             /* [ndof] a newly tied node's normal dof: its way onto the plane,
                               still to go (0 for every other dof; see newton.c) */
  double *pend_prev;        /* [ndof] ... at the iterate an update starts from */
  int npend;                /* dofs with a way to go */
  double *rpend;            /* [neq] K(:, pending) pend, assembled with the tangent */
  unsigned char *tied_was[2]; /* [n_arc] scratch: the contact set before an activation */
  double *lambda[2];        /* [n_arc] contact forces */
  double step_factor;       /* smallest material suggestion of the last assembly */
  double dt;                /* pseudo-time increment of the increment being solved */
  mat_path_start *path_start; /* [ngp] the start of each point's path over the increment
                               (solver.path != radial; NULL otherwise), prepared once per
                               committed state: when path_stamp != n_commit */
  unsigned char *path_ok;   /* [nelem] ... admissible (else that element's points return
                               radially) */
  int path_stamp;           /* n_commit of the prepared starts; -1 none */
  double path_r;            /* the last committed increment's length over this one's, when
                               its start u - du lies on the path of this one (the same
                               displacement-controlled stage, no damage); 0 otherwise.  Set
                               by the control before each trial: the material path of
                               solver.path = parabola (element.c) */

  /* linear system */
  int *Ap, *Ai, nnz;
  double *Ax, *rhs, *dz;    /* values, residual (right-hand side), Newton update */
  double *work[4];          /* [neq] scratch vectors of the Newton solve */
  int track_upl;            /* assemble the fracture-process measure below */
  double upl_sum;           /* sum over the damaging layer of the plastic displacement
                               increment from the committed state */
  double *gupl;             /* [neq] its gradient on the live equations */
  int *epos;                /* [64*nelem] value positions of element entries, own routing */
  double *eK, *ef, *eupl;   /* [64, 8, 9 per element] the element results of an assembly */
  cell_elem_tan *etan;      /* [nelem] ... what their tangents need from the material */
  cell_elem_ref *eref;      /* [nelem] the elements' reference data (fixed) */
  int tangent_due;          /* the last assembly deferred its tangent (CELL_ASM_DEFER) */
  double *esf;              /* [nelem] ... their step factors */
  int *erc;                 /* [nelem] ... their outcomes */
  int *diag;                /* [neq] position of each diagonal entry */
  struct {                  /* the predictor's local correction (cell_model_patch_relax) */
    int *mark;              /* [nnode] 1 a seed, 2 a node sharing an element with one */
    int *eq;                /* [ndof] the patch's equation of a free dof, else -1 */
    double *ut, *pend;      /* [ndof] the iterate before the correction, for the undo */
    double *K, *b;          /* the dense patch system, up to cap equations */
    double *r, *dz, *z0;    /* ... its local Newton's residual, update and start */
    int updates;            /* the local Newton's accepted updates in the last correction */
    int cap;
    unsigned char *elem;    /* [nelem] the elements holding a node of the patch */
    int local;              /* the next assembly recomputes only those: the others' results
                               stand, their displacements unchanged (set by the correction
                               and its undo, cleared by cell_model_impose and assemblies) */
  } patch;
  cell_linsolve *ls;
  cell_ls_kind ls_kind;

  /* counters (since creation) */
  int n_assembly, n_iterations;
  int n_commit;             /* changes of the committed state: commits, crack-tip failures,
                               loads (a stale checkpoint mark: stage_resume.c) */
  double t_assembly;         /* seconds in assemblies and the predictor's local correction
                               (its dense solves included) */
} cell_model;

/* Build the model of scene sc on mesh m: materials, pattern, virgin state, planes at
 * L = R, nothing tied.  The scene and mesh are borrowed. */
int cell_model_create(const cell_scene *sc, const cell_mesh *m, cell_model **out);

/* The speed unit of `cellwork bench` (issue 12): the wall time of one numeric CHOLMOD
 * factorization of the elastic tangent of scene sc's mesh m (virgin state, nothing tied,
 * the pattern and ordering the runs use), the median of reps factorizations after the
 * symbolic analysis, into *seconds. */
int cell_model_factor_unit(const cell_scene *sc, const cell_mesh *m, int reps, double *seconds);
void cell_model_destroy(cell_model **md);

/* The volume mean of the equivalent plastic strain increment of the trial state over the
 * committed one (the points' mean, weighted by their element's reference volume / 4;
 * failed elements count with none); *zone (may be NULL) the same increment's mean over
 * the flowing volume only (the elements whose points' increments sum to more than 0). */
double cell_model_trial_deqps(const cell_model *md, double *zone);

/* Accept the trial as the committed state (and fail elements whose points failed);
 * returns the number of elements that failed in this increment. */
int cell_model_commit(cell_model *md, double dt);

/* A stall at a crack tip (see remedy.c): an arc node whose live elements are all damaged
 * layer elements (D >= Dmin, cell_newton_opts.mechanism_D) is held by nothing but
 * softening, perfectly plastic elements -- a mechanism along the plane, where the
 * linearization moves the node by a good part of R and no step converges, not even a
 * relaxation with the damage frozen.  The most damaged of those elements fails now, in
 * the committed state: the crack advances by one element, leaving 1 - D of that
 * element's share of G undissipated (*D_failed receives its D).  node >= 0 restricts the
 * choice to that node (the one the stalled updates kept moving:
 * cell_newton_result.mech_node).  Returns 1, 0 when there is no such element, negative
 * on error. */
int cell_model_fail_crack_tip(cell_model *md, int node, double Dmin, double *D_failed);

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
 * Returns 0, CELL_ASSEMBLY_DOMAIN as a positive outcome, or a negative error. */
int cell_model_assemble(cell_model *md, int tangent);

/* What an assembly forms: the residual, the residual and the tangent, or the residual
 * with the tangent deferred to cell_model_complete_tangent (the material's tangent is
 * kept per element, element.h: Newton forms K only at the iterates it moves from). */
typedef enum { CELL_ASM_RESIDUAL, CELL_ASM_TANGENT, CELL_ASM_DEFER } cell_asm_mode;

int cell_model_assemble_mode(cell_model *md, cell_asm_mode mode);

/* The tangent the last assembly deferred, at the same trial state and routing (nothing
 * may change in between; after any other assembly it does nothing).  CELL_ASM_TANGENT
 * is CELL_ASM_DEFER and this at once.  Returns 0. */
int cell_model_complete_tangent(cell_model *md);

/* Set the trial displacement of tied and prescribed dofs from the planes (exact
 * constraints) and recompute the current coordinates and the routing. */
void cell_model_impose(cell_model *md);

#endif
