/* constraint.h -- the equation that closes the increment's system, as Newton sees it
 * (private to cell/: newton.c and constraint.c; the kinds are in newton.h).
 *
 * A constraint sets up the first iterate (begin: the predictor), turns the assembled
 * system into an update (direction: the corrector), and follows the update's length when
 * it is applied or backtracked (advance, back): the load parameter of the arc moves with
 * the displacements.  Newton itself is the same for every kind; what differs is said by
 * cell_con_props, one row per kind.
 */
#ifndef CELL_CONSTRAINT_H
#define CELL_CONSTRAINT_H

#include "newton.h"

/* The properties by which the kinds' Newton iterations differ.  They are the differences
 * of the two loops written before issue 11 (displacement control and the arc), kept as
 * they were so that every result stays the same; whether the arc should have the merit
 * line search, the blow-up guard and the step limit too is a question of its own. */
typedef struct {
  int merit_search;       /* an update that does not decrease the 2-norm merit enough
                             (Armijo), or makes it non-finite, is halved; without it only
                             an update that inverts an element is */
  int blowup_guard;       /* stop when the residual grows opts.blowup-fold */
  int step_limit;         /* an update moving a node by more than opts.update_limit half
                             elements (update_limit_damage where the layer damages) is
                             shortened to that (without: only tracked for the mechanism) */
  int predictor_iterate;  /* the first update is the predictor's: the iterate before it
                             is neither released nor tested for convergence */
  int load_plane;         /* the driven plane's force is an unknown: the plane must hold a
                             node (else CELL_NEWTON_NO_DRIVE) */
  int patch;              /* the first iterate, an extrapolation, may be corrected locally
                             where its residual is large (newton.c, opts.patch_tol) */
} cell_con_props;

const cell_con_props *cell_con_props_of(cell_con_kind kind);

/* The constraint's working state during one solve. */
typedef struct {
  double lambda_n;        /* ARC, PROCESS: the committed force (load parameter) */
  double dlam;            /* ... its change so far */
  double dmu, dmu_last;   /* ... the change the last direction asks for; the applied one */
  double lam_prev;        /* ... the force the last applied update started from */
} cell_con_work;

/* The first iterate: planes, trial displacements, the contact set.  *why receives
 * CELL_NEWTON_CONVERGED (go on) or the reason the increment cannot start.  0 or a
 * negative error. */
int cell_con_begin(const cell_constraint *c, cell_model *md, const cell_newton_opts *o,
                   cell_con_work *w, int *cycled, cell_newton_reason *why);

/* The update md->dz from the assembled system at the iterate (rn: its residual norm,
 * first: the first iterate).  *why as above. */
int cell_con_direction(const cell_constraint *c, cell_model *md, const cell_newton_opts *o,
                       cell_con_work *w, double rn, int first, cell_newton_reason *why);

/* The update is applied in full (advance) or backtracked to s times itself (back). */
void cell_con_advance(const cell_constraint *c, cell_model *md, cell_con_work *w);
void cell_con_back(const cell_constraint *c, cell_model *md, cell_con_work *w, double s);

#endif
