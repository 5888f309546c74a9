/* constraint.c -- the three constraints of an increment: position control with its tangent
 * predictor, Crisfield's cylindrical arc length and fracture-process control (see
 * newton.h and constraint.h). */
#include "constraint.h"

#include <math.h>
#include <string.h>

#include "cw_err.h"
#include "model_impl.h"

static const cell_con_props PROPS[] = {
    [CELL_CON_POSITION] = {.merit_search = 1, .blowup_guard = 1, .step_limit = 1,
                           .predictor_iterate = 0, .load_plane = 0, .patch = 1},
    [CELL_CON_ARC] = {.merit_search = 0, .blowup_guard = 0, .step_limit = 0,
                      .predictor_iterate = 1, .load_plane = 1, .patch = 0},
    [CELL_CON_PROCESS] = {.merit_search = 0, .blowup_guard = 0, .step_limit = 0,
                          .predictor_iterate = 1, .load_plane = 1, .patch = 0},
};

const cell_con_props *cell_con_props_of(cell_con_kind kind) { return &PROPS[kind]; }

/* ---- position control ------------------------------------------------------------------ */

/* The tangent predictor of a displacement-controlled increment without a last increment
 * to extrapolate (a stage's first, one after a relaxation): the prescribed motion of the
 * tied nodes is spread into the body by a tangent solve,
 *   K dz = -(r_c + dr/dW . dW),
 * dr/dW . dW by a one-sided difference of the residual and K the tangent at its far
 * point: both on the branch the motion takes (elastic unloading of a plastic point,
 * say).  Without it the first iterate puts the whole plane travel into the layer
 * elements under the contact (one element, R/30, thick): strains of a percent, plastic
 * flow and damage that exist only in that iterate, and a softening tangent that sends
 * Newton far away (unloading at RD 0.979, N = 1080: 25 iterations and cuts per
 * increment without it, 4 with it).  ut and the live plane positions
 * receive the prediction; a singular or failed solve leaves the plain predictor. */
static int tangent_predictor(cell_model *md, const double W_target[2], const cell_newton_opts *o)
{
  const double R = md->sc->radius;
  double dWmax = 0;
  for (int p = 0; p < 2; p++)
    if (md->pl[p].control == BC_POSITION) dWmax = fmax(dWmax, fabs(W_target[p] - md->W_c[p]));
  if (!(dWmax > 0)) return 0;
  const double delta = fmin(1, o->predictor_delta * R / dWmax);
  double *rc = md->work[0], *b = md->work[1];
  memcpy(md->ut, md->u, md->ndof * sizeof(double));
  for (int p = 0; p < 2; p++) md->pl[p].W = md->W_c[p];
  cell_model_impose(md);
  int e = cell_model_assemble(md, 0);
  if (e < 0) return e;
  int ok = e != CELL_ASSEMBLY_DOMAIN;
  memcpy(rc, md->rhs, md->neq * sizeof(double));
  if (ok) {
    /* the tangent a little way along the motion: the branch each point takes (the
     * committed state's own tangent is the plastic one at every point on the yield
     * surface, also where the motion unloads it) */
    for (int p = 0; p < 2; p++)
      if (md->pl[p].control == BC_POSITION)
        md->pl[p].W = md->W_c[p] + delta * (W_target[p] - md->W_c[p]);
    cell_model_impose(md);
    e = cell_model_assemble(md, 1);
    if (e < 0) return e;
    ok = e != CELL_ASSEMBLY_DOMAIN;
  }
  if (ok) {
    for (int k = 0; k < md->neq; k++) b[k] = -(rc[k] + (md->rhs[k] - rc[k]) / delta);
    const cell_ls_policy pol = {o->krylov_rtol, o->krylov_maxit, o->krylov_refresh};
    e = cell_linsolve_system(md->ls, md->Ax, b, md->dz, &pol);
    if (e < 0) return e;
    ok = e == CELL_LS_OK;
  }
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = md->W_c[p];
    if (md->pl[p].control == BC_POSITION) md->pl[p].W = W_target[p];
  }
  if (ok) {
    for (int d = 0; d < md->ndof; d++)
      if (md->route[d] == d) md->ut[d] += md->dz[d];
    for (int p = 0; p < 2; p++)
      if (cell_model_plane_live(md, p)) md->pl[p].W += md->dz[md->ndof + p];
  }
  cell_model_impose(md);
  return 0;
}

/* The first iterate of position control: the position-controlled planes at their targets,
 * the rest extrapolated from the last committed increment (extrap times it; with nothing
 * to extrapolate, the tangent predictor); nodes pushed through a plane by the predictor
 * tied before the first assembly, their way onto it left to the first update (newton.c). */
static int position_begin(const cell_constraint *c, cell_model *md, const cell_newton_opts *o,
                          int *cycled)
{
  /* a penetration below the displacement tolerance is not acted on (SPEC: |gap| <= 1e-10 R) */
  const double gap_tol = o->tol_disp * md->sc->radius;
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = md->W_c[p];
    if (md->pl[p].control == BC_POSITION) md->pl[p].W = c->W_target[p];
  }
  for (int d = 0; d < md->ndof; d++) md->ut[d] = md->u[d] + c->extrap * md->du[d];
  for (int p = 0; p < 2; p++)
    if (md->pl[p].control == BC_FORCE) md->pl[p].W = md->W_c[p] + c->extrap * md->dW[p];
  if (c->extrap == 0) CW_CALL(tangent_predictor(md, c->W_target, o));
  cell_model_impose(md);
  for (int p = 0; p < 2; p++) {
    memcpy(md->tied_was[p], md->ct->tied[p], md->m->n_arc);
    bc_activate(md->ct, p, &md->pl[p], md->x, gap_tol, o->max_toggles, cycled);
  }
  cell_model_pend_new_ties(md);
  cell_model_impose(md);
  return 0;
}

/* ---- the arc and the fracture process --------------------------------------------------- */

/* The predictor of fracture-process control: the last increment, scaled to the
 * fracture-process increment wanted (at the committed state the process has no one-sided
 * derivative yet: its points sit on the yield surface); without a usable last increment,
 * a small move of the driven plane along the tangent zF. */
static double process_predictor(const cell_constraint *c, const cell_model *md,
                                const cell_newton_opts *o, const double *zF, double *zr)
{
  const int ndof = md->ndof, kp = ndof + c->plane;
  const cell_path_memory *m = c->mem;
  if (m->ok && m->upl > 0) {
    double ratio = c->dl / m->upl;
    if (ratio > o->process_ratio_max) ratio = o->process_ratio_max;
    if (ratio < o->process_ratio_min) ratio = o->process_ratio_min;
    for (int d = 0; d < ndof; d++) zr[d] = ratio * md->du[d];
    for (int p = 0; p < 2; p++) zr[ndof + p] = ratio * md->dW[p];
    return ratio * m->dlam;
  }
  memset(zr, 0, md->neq * sizeof(double));
  return zF[kp] != 0 ? c->dir * o->process_nudge * md->sc->radius / zF[kp] : 0;
}

/* The corrector of fracture-process control: the linearized process measure
 * c + g (zr + dmu zF) = dl gives dmu. */
static int process_corrector(const cell_constraint *c, cell_model *md, const double *zF,
                             const double *zr, double *dmu, cell_newton_reason *why)
{
  const double cm = md->upl_sum, *g = md->gupl;
  double gF = 0, gr = 0;
  for (int k = 0; k < md->neq; k++) {
    gF += g[k] * zF[k];
    gr += g[k] * zr[k];
  }
  if (!(fabs(gF) > 0)) {
    md->track_upl = 0;
    *why = CELL_NEWTON_NO_DRIVE; /* no element in the fracture process */
    return 0;
  }
  *dmu = (c->dl - cm - gr) / gF;
  return 0;
}

/* The predictor of the arc: along the tangent, in the direction of the path (the last
 * increment's, or the stage's direction of the driven plane). */
static double arc_predictor(const cell_constraint *c, const cell_model *md, const double *zF,
                            double *zr)
{
  memset(zr, 0, md->neq * sizeof(double));
  const double nF = sqrt(cell_model_live_dot(md, zF, zF));
  double dmu = c->dl / nF;
  const double along =
      c->mem->ok ? cell_model_live_dot_du(md, zF) : zF[md->ndof + c->plane] * c->dir;
  if (along < 0) dmu = -dmu;
  return dmu;
}

/* The corrector of the arc: |Dz + zr + dmu zF|^2 = dl^2 (cylindrical arc length, Crisfield
 * 1981), the root that keeps the increment closest in direction to the current one. */
static int arc_corrector(const cell_constraint *c, const cell_model *md, const double *zF,
                         double *zr, const double *Dz, double *dmu, cell_newton_reason *why)
{
  const int neq = md->neq;
  const double dl = c->dl;
  for (int k = 0; k < neq; k++) zr[k] += Dz[k];
  double a = cell_model_live_dot(md, zF, zF), b = 2 * cell_model_live_dot(md, zr, zF),
         cc = cell_model_live_dot(md, zr, zr) - dl * dl;
  double disc = b * b - 4 * a * cc;
  if (disc < 0) { /* the arc misses the path */
    *why = CELL_NEWTON_NO_ROOT;
    return 0;
  }
  double q = -0.5 * (b + copysign(sqrt(disc), b));
  double r1 = q / a, r2 = q != 0 ? cc / q : -b / a;
  double d1 = 0, d2 = 0;
  for (int k = 0; k < neq; k++) {
    d1 += (zr[k] + r1 * zF[k]) * Dz[k];
    d2 += (zr[k] + r2 * zF[k]) * Dz[k];
  }
  *dmu = d1 >= d2 ? r1 : r2;
  for (int k = 0; k < neq; k++) zr[k] -= Dz[k];
  return 0;
}

/* ---- the interface ------------------------------------------------------------------------ */

int cell_con_begin(const cell_constraint *c, cell_model *md, const cell_newton_opts *o,
                   cell_con_work *w, int *cycled, cell_newton_reason *why)
{
  *why = CELL_NEWTON_CONVERGED;
  if (c->kind == CELL_CON_POSITION) return position_begin(c, md, o, cycled);
  /* the arc and the process start from the committed state, the driven plane force
   * controlled at its committed force: the predictor is the first update */
  for (int p = 0; p < 2; p++) md->pl[p].W = md->W_c[p];
  memcpy(md->ut, md->u, md->ndof * sizeof(double));
  w->lambda_n = md->pl[c->plane].force;
  w->dlam = 0;
  cell_model_impose(md);
  if (!cell_model_plane_live(md, c->plane)) *why = CELL_NEWTON_NO_DRIVE; /* nothing to pull */
  return 0;
}

/* Solve K x = -r into x (the residual md->rhs is negated in place). */
static int solve_residual(cell_model *md, const cell_newton_opts *o, double rn, double *x,
                          cell_newton_reason *why)
{
  for (int k = 0; k < md->neq; k++) md->rhs[k] = -md->rhs[k];
  /* the newly tied nodes' way onto their planes: K_ff x_f = -(r_f + K_fc pend_c) */
  if (md->npend)
    for (int k = 0; k < md->neq; k++) md->rhs[k] -= md->rpend[k];
  /* inexact Newton: the linear solve need only be accurate relative to the current
   * residual (forcing term 0.1 rn, at most 1e-2): superlinear convergence, and GMRES
   * on an old factorization stays short */
  double eta = fmin(o->forcing_max, fmax(o->krylov_rtol, o->forcing * rn));
  const cell_ls_policy pol = {eta, o->krylov_maxit, o->krylov_refresh};
  int rc = cell_linsolve_system(md->ls, md->Ax, md->rhs, x, &pol);
  if (rc < 0) return rc;
  if (rc == CELL_LS_SINGULAR) *why = CELL_NEWTON_SINGULAR;
  return 0;
}

int cell_con_direction(const cell_constraint *c, cell_model *md, const cell_newton_opts *o,
                       cell_con_work *w, double rn, int first, cell_newton_reason *why)
{
  *why = CELL_NEWTON_CONVERGED;
  if (c->kind == CELL_CON_POSITION) return solve_residual(md, o, rn, md->dz, why);

  /* dr/d(lambda) = e_p: the load parameter is the prescribed force of the driven plane.
   * K zF = -e_p and K zr = -r, both on the tangent of this iterate; the constraint gives
   * the change dmu of the load parameter, the update is zr + dmu zF. */
  const int neq = md->neq;
  double *zF = md->work[0], *zr = md->work[1], *Dz = md->work[2], *eF = md->work[3];
  memset(eF, 0, neq * sizeof(double));
  eF[md->ndof + c->plane] = -1;
  const cell_ls_policy pol = {o->krylov_rtol, o->krylov_maxit, o->krylov_refresh};
  int rc = cell_linsolve_system(md->ls, md->Ax, eF, zF, &pol);
  if (rc < 0) return rc;
  if (rc == CELL_LS_SINGULAR) {
    *why = CELL_NEWTON_SINGULAR;
    return 0;
  }
  double dmu = 0;
  cell_model_live_increment(md, Dz);
  if (first) {
    dmu = c->kind == CELL_CON_PROCESS ? process_predictor(c, md, o, zF, zr)
                                      : arc_predictor(c, md, zF, zr);
  } else {
    CW_CALL(solve_residual(md, o, rn, zr, why));
    if (*why != CELL_NEWTON_CONVERGED) return 0;
    if (c->kind == CELL_CON_PROCESS) CW_CALL(process_corrector(c, md, zF, zr, &dmu, why));
    else CW_CALL(arc_corrector(c, md, zF, zr, Dz, &dmu, why));
    if (*why != CELL_NEWTON_CONVERGED) return 0;
  }
  w->dmu = dmu;
  for (int k = 0; k < neq; k++) md->dz[k] = zr[k] + dmu * zF[k];
  return 0;
}

void cell_con_advance(const cell_constraint *c, cell_model *md, cell_con_work *w)
{
  if (c->kind == CELL_CON_POSITION) return;
  w->lam_prev = md->pl[c->plane].force;
  w->dmu_last = w->dmu;
  w->dlam += w->dmu;
  md->pl[c->plane].force = w->lambda_n + w->dlam;
}

void cell_con_back(const cell_constraint *c, cell_model *md, cell_con_work *w, double s)
{
  if (c->kind == CELL_CON_POSITION) return;
  w->dlam = w->lam_prev - w->lambda_n + s * w->dmu_last;
  md->pl[c->plane].force = w->lambda_n + w->dlam;
}
