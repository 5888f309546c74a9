/* bc.h -- boundary conditions of the unit cell: rigid planes and exact frictionless
 * node-to-plane contact (SPEC section 5).  Prefix bc_.
 *
 * Two rigid planes, each with one degree of freedom, its displacement W:
 *   top  (BC_TOP):  y = Ly = R + W_top,  normal component 1 (y) of the nodes;
 *   side (BC_SIDE): x = Lx = R + W_side, normal component 0 (x).
 * A plane is absent, position controlled (W prescribed) or force controlled (its
 * resultant prescribed, W an unknown).  Candidate nodes are the arc nodes.  A node tied
 * to a plane has its normal displacement eliminated: u_c = L - X_c exactly, so a tied
 * node never penetrates; its contact force is the constraint force, recovered from the
 * internal force, lambda = -f_int,c (compressive positive).  Unilateral contact releases
 * a node whose lambda turns tensile; no-separation keeps it tied.
 * The mirror planes (x = 0, y = 0) are plain Dirichlet conditions, handled by the dof
 * map of the cell module.
 */
#ifndef BC_H
#define BC_H

#include "cw_kind.h"

enum { BC_TOP = 0, BC_SIDE = 1 };
typedef enum { BC_ABSENT = 0, BC_POSITION = 1, BC_FORCE = 2 } bc_control;

typedef struct {
  int comp;          /* normal component of the node displacement: 1 top, 0 side */
  double pos0;       /* reference position (R) */
  double W;          /* displacement: current position pos0 + W */
  bc_control control;
  double force;      /* prescribed compressive resultant (force control) */
  int unilateral;    /* 1: may separate; 0: no-separation */
} bc_plane;

/* Contact state on the arc: which candidates are tied to which plane, plus what the
 * active-set logic needs to detect cycling within one increment. */
typedef struct {
  int n;                    /* candidate (arc) nodes */
  const int *node;          /* [n] their node numbers, in arc order (from (R,0) to (0,R)) */
  unsigned char *tied[2];   /* [n] tied to the top / side plane */
  unsigned char *blocked;   /* [n] node without live elements: never tied again */
  int *toggles;             /* [n] changes of state in the current increment */
} bc_contact;

int bc_contact_create(int n, const int *node, bc_contact **out);
void bc_contact_destroy(bc_contact **c);

/* Position of a plane. */
static inline double bc_plane_position(const bc_plane *p) { return p->pos0 + p->W; }

/* Activate every free candidate that penetrates plane p by more than tol (gap < -tol):
 * x[2*node+comp] are current coordinates.  Returns the number activated; *cycled is set
 * when a node has changed state max_toggles times in this increment: it is then frozen
 * tied (see bc_release). */
int bc_activate(bc_contact *c, int pl, const bc_plane *p, const double *x, double tol,
                int max_toggles, int *cycled);

/* Release (unilateral planes only) the tied candidates whose contact force lambda[k] is
 * tensile beyond tol (lambda < -tol), except those frozen by cycling.  Returns the
 * number released. */
int bc_release(bc_contact *c, int pl, const bc_plane *p, const double *lambda, double tol,
               int max_toggles, int *cycled);

/* Contact forces of plane pl at the candidates: lambda[k] = -fint[2*node+comp] for tied
 * ones, 0 for free ones.  Returns the resultant (compressive positive). */
double bc_contact_forces(const bc_contact *c, int pl, const bc_plane *p, const double *fint,
                         double *lambda);

/* Contact pressure at the candidates from the nodal forces lambda: lambda over the
 * tributary length of the node along the plane (plane strain), or over its tributary
 * area int N_k 2 pi r ds (axisymmetric, r = the x coordinate), computed from the current
 * coordinates x.  coord[k] receives the coordinate along the plane (x on the top plane,
 * y on the side plane), p[k] the pressure (0 at free nodes). */
void bc_pressure(const bc_contact *c, int pl, const double *x, const double *lambda,
                 cw_kind kind, double *coord, double *p);

/* Contact length along plane pl: the edge of the contact patch that starts at the
 * symmetry axis, between its last tied node and the first free one, placed by the
 * relative load of the last tied node and the relative gap of the first free one so
 * that it moves continuously as the front passes the nodes (see contact.c).  lambda are
 * the plane's contact forces (bc_contact_forces).  0 when nothing is tied.  *ntied
 * receives the number of tied nodes. */
double bc_contact_length(const bc_contact *c, int pl, const bc_plane *p, const double *x,
                         const double *lambda, int *ntied);

/* Start of an increment: clear the toggle counters. */
void bc_contact_new_increment(bc_contact *c);

#endif
