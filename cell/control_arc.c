/* control_arc.c -- path following past a limit point (a probe's peak, a snap of a running
 * interface crack): the driven plane becomes force controlled and its force the load
 * parameter, found with the displacements from the arc length, or, with a damaging layer,
 * from the growth of the fracture process (newton.h).  The control owns the arc's length
 * and what its predictor remembers of the path (see step_impl.h). */
#include <math.h>
#include <string.h>

#include "cw_err.h"
#include "step_impl.h"

void cell_arc_reset(cell_arc_ctl *ac) { memset(ac, 0, sizeof *ac); }

/* Every recorded state: the driven plane's force F (its change over the last increment is
 * the predictor's load step); after a commit the increment continues the path, with its
 * fracture-process growth. */
void cell_arc_recorded(cell_arc_ctl *ac, const cell_model *md, double F, int committed)
{
  ac->F[0] = ac->F[1];
  ac->F[1] = F;
  ac->nF++;
  if (committed) {
    ac->mem.ok = 1;
    ac->mem.upl = md->track_upl ? md->upl_sum : 0;
  }
}

/* Relaxation increments (a crack jump) do not continue a loading path. */
void cell_arc_forget(cell_arc_ctl *ac)
{
  ac->mem.ok = 0;
  ac->mem.upl = 0;
}

/* Switch to the arc: the driven plane becomes force controlled at its current reaction,
 * which is the load parameter from now on; the arc length starts from the size of the
 * last accepted increment (fracture-process control: a share of the plastic displacement
 * that fails an element). */
int cell_arc_start(cell_arc_ctl *ac, cell_stepper *S)
{
  cell_model *md = S->md;
  const cell_scene *sc = md->sc;
  const cell_step_opts *o = S->so;
  const int p = S->p;
  cell_model_revert(md);
  CW_CALL(cell_model_assemble(md, 0));
  md->pl[p].force = cell_model_reaction(md, p);
  md->pl[p].control = BC_FORCE;
  cell_model_impose(md);
  cell_linsolve_invalidate(md->ls);
  double n2 = 0;
  for (int d = 0; d < md->ndof; d++) n2 += md->du[d] * md->du[d];
  for (int q = 0; q < 2; q++) n2 += md->dW[q] * md->dW[q];
  ac->dl = sqrt(n2);
  if (!(ac->dl > 0)) ac->dl = o->arc_first * S->R;
  if (md->damage_on) ac->dl = o->process_first * log(1 / (1 - sc->dmax)) * sc->G_over * sc->radius;
  ac->dl_min = o->arc_min * ac->dl;
  ac->dl_max = o->arc_max * ac->dl;
  ac->on = 1;
  S->count[CELL_COUNT_TO_ARC]++;
  return 0;
}

void cell_arc_leave(cell_arc_ctl *ac, cell_stepper *S)
{
  cell_model *md = S->md;
  md->pl[S->p].control = BC_POSITION;
  md->pl[S->p].force = 0;
  cell_model_revert(md);
  cell_linsolve_invalidate(md->ls);
  ac->on = 0;
  ac->fallbacks++;
  /* displacement control may pass where the arc cannot; it hands over to the arc again
   * only when it stalls itself */
  S->dc.h = S->dc.h0;
  S->dc.restarted = 0;
  S->count[CELL_COUNT_TO_DISPLACEMENT]++;
}

int cell_arc_trial(cell_arc_ctl *ac, cell_stepper *S, cell_trial *t)
{
  cell_model *md = S->md;
  t->lam_n = md->pl[S->p].force;
  t->W0 = md->W_c[S->p];
  ac->mem.dlam = ac->nF >= 2 ? ac->F[1] - ac->F[0] : 0;
  const cell_constraint c = {.kind = md->damage_on ? CELL_CON_PROCESS : CELL_CON_ARC,
                             .plane = S->p, .dl = ac->dl, .dir = S->def->dir, .mem = &ac->mem};
  return cell_newton_solve(md, &c, S->no, &t->nr);
}

int cell_arc_cut(cell_arc_ctl *ac, cell_stepper *S, const cell_trial *t)
{
  char why[160];
  const double tried = ac->dl;
  cell_model_revert(S->md);
  S->md->pl[S->p].force = t->lam_n;
  S->inc_cuts++;
  S->total_cuts++;
  ac->dl *= S->so->cut;
  cell_stepper_event(S, CELL_EVENT_CUT, 1, tried, t->nr.iterations,
                     cell_newton_result_text(&t->nr, why, sizeof why));
  /* nothing to drive the path (no node on the driven plane, no element in the fracture
   * process) is not the arc's length: with the process predictor's ratio at its floor a
   * shorter arc starts from the same iterate.  Every such cut in make regress was followed
   * by the same failure down to the minimum arc (17 in a row in the default's
   * probe-transverse, 14 in x-mech's probe-normal), then the ladder: it comes at once now */
  return ac->dl < ac->dl_min || t->nr.reason == CELL_NEWTON_NO_DRIVE;
}

/* A zero-force stage followed by the arc: the load parameter is the force of the driven
 * plane itself.  When it passes the next target force (a fraction of the starting load,
 * finally zero), that force is prescribed for one increment from the committed state: the
 * landing is exact. */
static int force_landing(cell_arc_ctl *ac, cell_stepper *S, cell_trial *t, cell_verdict *v)
{
  cell_model *md = S->md;
  const double F_t = (1 - S->def->targets[S->target]) * S->F_start;
  const double lam = md->pl[S->p].force;
  if (!((lam - F_t) * (t->lam_n - F_t) <= 0 && lam != t->lam_n)) return 0;
  cell_model_revert(md);
  md->pl[S->p].force = F_t;
  const cell_constraint c = {.kind = CELL_CON_POSITION, .W_target = {md->W_c[0], md->W_c[1]}};
  CW_CALL(cell_newton_solve(md, &c, S->no, &t->nr));
  S->inc_iters += t->nr.iterations;
  S->total_iters += t->nr.iterations;
  if (t->nr.reason == CELL_NEWTON_CONVERGED) {
    *v = CELL_VERDICT_LANDED;
    return 0;
  }
  if (t->nr.reason == CELL_NEWTON_INTERRUPTED) {
    /* a signal, not a snap: no cut; the committed state ends the stage */
    cell_model_revert(md);
    md->pl[S->p].force = t->lam_n;
    *v = CELL_VERDICT_RETRY;
    cell_end_stop(S, CELL_REASON_INTERRUPTED, 0);
    return 0;
  }
  /* the force step fails (a snap past the target): a shorter arc */
  *v = CELL_VERDICT_RETRY;
  if (cell_arc_cut(ac, S, t)) {
    S->end.diag = t->nr;
    cell_end_stop(S, CELL_REASON_ARC_LANDING, F_t);
  }
  return 0;
}

int cell_arc_check(cell_arc_ctl *ac, cell_stepper *S, cell_trial *t, cell_verdict *v)
{
  cell_model *md = S->md;
  *v = CELL_VERDICT_ACCEPT;
  if (S->def->end == CELL_END_ZERO_FORCE) {
    CW_CALL(force_landing(ac, S, t, v));
    if (*v != CELL_VERDICT_ACCEPT) return 0;
  }
  /* an arc that moves nothing is stuck: back to displacement control */
  const double dW = md->pl[S->p].W - t->W0, tol = S->so->stuck_tol;
  if (fabs(dW) <= tol * S->R &&
      fabs(md->pl[S->p].force - t->lam_n) <= tol * fabs(S->F_start + t->lam_n)) {
    cell_arc_leave(ac, S);
    cell_stepper_event(S, CELL_EVENT_REMEDY, 1, 0, t->nr.iterations, "arc-stuck");
    *v = CELL_VERDICT_STUCK;
    if (ac->fallbacks > S->so->max_arc_fallbacks) cell_end_stop(S, CELL_REASON_ARC_STUCK, 0);
  }
  return 0;
}

void cell_arc_adapt(cell_arc_ctl *ac, const cell_stepper *S, int iters)
{
  const cell_step_opts *o = S->so;
  /* the path past a peak is followed more cautiously than a monotone loading: the arc
   * grows only on quick convergence */
  if (iters <= o->target_iterations / o->probe_target_div && !S->inc_cuts_last)
    ac->dl = fmin(ac->dl * o->growth, ac->dl_max);
  else if (iters > o->target_iterations)
    ac->dl *= o->shrink;
  /* the material points' suggestion, as under displacement control (a damage increment
   * above step_dD): without it the arc grew 1.5x per increment across the peak of a
   * probe that had switched to it early (on a dip of the force before the peak), and SN
   * of the default scene came out 1.1 % low with step_dD = 0.0125 against 0.025 */
  const double sf = S->md->step_factor;
  if (sf < 1) ac->dl = fmax(ac->dl * fmax(sf, o->min_suggestion), ac->dl_min);
}
