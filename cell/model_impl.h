/* model_impl.h -- what the pieces of the discrete cell share and nobody else needs
 * (private to cell/: model.c, assemble.c, mechanism.c, newton.c, constraint.c). */
#ifndef CELL_MODEL_IMPL_H
#define CELL_MODEL_IMPL_H

#include "model.h"

/* Build the fixed pattern (every routing contact can produce) and the value positions of
 * the element entries (assemble.c). */
int cell_model_build_pattern(cell_model *md);

/* The plane equation is live when the plane is force controlled and carries a node. */
int cell_model_plane_live(const cell_model *md, int p);

/* Newly tied nodes are not projected onto their plane: the projection would be a jump of
 * one node alone (newton.c).  Their normal dof is prescribed with the way to the plane
 * still to go (md->pend), and the next update takes it, with the body's response
 * K(:, pending) pend (md->rpend) on its right-hand side.  pend_new_ties gives every node
 * tied since md->tied_was its way (call before cell_model_impose); pend_scale sets the
 * ways left after an update of length s from md->pend_prev; pend_clear forgets them. */
void cell_model_pend_new_ties(cell_model *md);
void cell_model_pend_scale(cell_model *md, double s);
void cell_model_pend_clear(cell_model *md);

/* The local Newton of the predictor's correction (cell_model_patch_relax, below). */
typedef struct {
  int iterations;  /* local Newton updates after the linear correction (0: none) */
  double tol;      /* ... until the patch's largest residual is below this (a force) */
  double limit;    /* ... no dof moving further than this in one update (a length) */
  int backtracks;  /* halvings of an update that does not decrease the residual */
  double armijo;   /* sufficient decrease per unit step */
} cell_patch_newton;

/* The predictor's local correction (newton.c says when).  Seeds: the nodes with a free
 * dof whose residual exceeds rmax, and the nodes tied since the last update whose way onto
 * the plane is still to go (md->pend).  The free dofs of the seeds and of every node that
 * shares an element with a seed are solved for, on the element tangents of this iterate
 * (its assembly must have kept them: CELL_ASM_DEFER or TANGENT), with every other dof
 * held and the pending ties taken onto their planes:
 *   K_pp dz_p = -(r_p + K_pc pend_c).
 * Then, if pn asks for it, a local Newton on the patch alone: up to pn->iterations updates
 * on the patch's own residual and element tangents, each shortened so that no dof moves
 * further than pn->limit and halved up to pn->backtracks times until the 2-norm of the
 * patch's residual falls by the factor 1 - pn->armijo s; it ends once the patch's largest
 * residual is below pn->tol, and on any failure (an inadmissible element, a zero pivot or
 * a non-finite update, no decrease) at its last accepted iterate, exactly.
 * *nfree: the equations solved (0: no seed, more than max_eq of them, or a zero pivot; the
 * iterate is then unchanged).  cell_model_patch_undo restores the iterate before it. */
int cell_model_patch_relax(cell_model *md, double rmax, int max_eq, const cell_patch_newton *pn,
                           int *nfree);
void cell_model_patch_undo(cell_model *md);

/* Dot product over the live equations (free dofs and live planes). */
double cell_model_live_dot(const cell_model *md, const double *a, const double *b);

/* ... of a with the last committed increment (md->du, md->dW). */
double cell_model_live_dot_du(const cell_model *md, const double *a);

/* The increment of the unknowns from the committed state, z - z_n, into dz[neq]. */
void cell_model_live_increment(const cell_model *md, double *dz);

/* Nodes left without live elements are held (else the system is singular); their
 * candidates are untied and blocked (model.c). */
int cell_model_update_holds(cell_model *md);

/* Half an element's hoop width at the layer's inner edge: the update limit. */
double cell_model_half_element(const cell_model *md);

/* Is node n an arc node held by nothing but layer elements damaged to D >= Dmin (see
 * cell_model_fail_crack_tip; mechanism.c)? */
int cell_model_held_by_damage(const cell_model *md, int n, double Dmin);

#endif
