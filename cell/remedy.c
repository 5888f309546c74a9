/* remedy.c -- what the stepper does when a control stalls: ordered tables of remedies,
 * each a name, a predicate and an action (see step_impl.h).
 *
 * A stall in a damaging stage is an edge crack of a tied contact that runs unstably (weak
 * cohesion, or layer elements larger than E'G/sigma_y^2 that snap back on their own), or a
 * mechanism at a crack tip.  The remedies, in the order they are tried:
 *  - displacement control (consulted at every failed trial, after the cut):
 *     1. crack-tip: once the crack jumps are spent, fail the element at the mechanism's
 *        node Newton recognized;
 *     2. crack-jump: the stalled plane move taken with viscous damage, then relaxed at the
 *        fixed planes until the damage catches up -- the crack jumps (as it does
 *        dynamically in the real compact) and arrests; where the relaxation fails too, a
 *        crack-tip failure at the mechanism's node, else anywhere on the arc;
 *     3. to-arc: past a probe's peak, or in a damaging zero-force stage, follow the path
 *        by the arc;
 *    and below the minimum step the stage stops.  Past a probe's peak a running crack
 *    (two jumps with no accepted increment between) jumps again at its restart without
 *    the trial, which would fail (cell_remedy_running).
 *  - the arc (consulted once the arc is shorter than its minimum, when nothing drives
 *    the path, or when an element inverts again after arc_domain_cuts cuts in the
 *    increment):
 *     1. crack-tip: once the fallbacks are spent, a crack-tip failure (which passes on to
 *        the next entry: the fallbacks start again);
 *     2. to-displacement: back to displacement control, which may pass where the arc
 *        cannot;
 *    and else the stage stops.
 * The order was measured: failing the mechanism node's element before the jump stopped
 * both N = 1080, G = 0.002 probe-normal runs (107 and 130 crack-tip failures, then an
 * inverted element); in this order they complete (2 and 4 failures, SN unchanged).
 */
#include <math.h>

#include "cw_err.h"
#include "step_impl.h"

typedef struct {
  const char *name, *pass;  /* for --monitor: when it acted, when it passed on (or NULL) */
  int (*when)(const cell_stepper *S, const cell_trial *t);   /* a pure predicate */
  int (*apply)(cell_stepper *S, const cell_trial *t, int *acted); /* < 0: an error */
} cell_remedy;

/* Down the ladder until a remedy acts (or the stage ends). */
static int ladder(const cell_remedy *L, int n, cell_stepper *S, const cell_trial *t, int *acted)
{
  *acted = 0;
  for (int i = 0; i < n && !*acted && !S->end.reason; i++)
    if (L[i].when(S, t)) {
      CW_CALL(L[i].apply(S, t, acted));
      /* (a remedy stopped by a signal neither acted nor passed on: no line for it) */
      const char *what = *acted ? L[i].name : S->end.reason ? NULL : L[i].pass;
      if (what) cell_stepper_event(S, CELL_EVENT_REMEDY, S->ac.on, 0, 0, what);
    }
  return 0;
}

/* ---- the actions ------------------------------------------------------------------------ */

/* A stall at a crack tip, failing one element (cell_model_fail_crack_tip; at node, or
 * anywhere on the arc for node < 0): counts them and sums their 1 - D.  There are at most
 * as many as layer elements.  1 when an element failed, 0 when none could, or an error. */
static int crack_tip(cell_stepper *S, int node)
{
  double Df = 0;
  int rc = cell_model_fail_crack_tip(S->md, node, S->no->mechanism_D, &Df);
  if (rc <= 0) return rc;
  S->count[CELL_COUNT_CRACK_TIP]++;
  S->tips_lost += 1 - Df;
  return 1;
}

/* ... at the node of the mechanism Newton recognized (mech >= 0), else at any node held
 * only by damaged elements. */
static int crack_tip_at(cell_stepper *S, int mech)
{
  int rc = mech >= 0 ? crack_tip(S, mech) : 0;
  return rc ? rc : crack_tip(S, -1);
}

/* A crack jump: the driven plane moves to W with the layer's damage made viscous, then
 * relaxation increments at these fixed planes, pseudo-time steps growing, each committed
 * and recorded, until the damage lags its rate-independent value D by at most relax_lag
 * at every point: the equilibrium of the rate-independent problem with the crack
 * arrested.  0 when the crack arrested, 1 when the relaxation failed (the state is the
 * last committed one), or an error.  The layer's viscosity is restored on every exit. */
static int relax_jump(cell_stepper *S, double W)
{
  cell_model *md = S->md;
  const cell_step_opts *o = S->so;
  const int p = S->p;
  const double mu0 = md->mat_layer.viscosity, mu = o->relax_viscosity;
  md->mat_layer.viscosity = mu;
  double dt = mu * o->relax_first;
  int rc = 1, moved = 0;
  cell_newton_opts no = *S->no; /* a relaxation step's own iteration limit */
  if (o->relax_max_iterations < no.max_iterations) no.max_iterations = o->relax_max_iterations;
  for (int k = 0; k < o->relax_steps && rc == 1; k++) {
    cell_constraint c = {.kind = CELL_CON_POSITION, .dt = dt,
                         .W_target = {md->W_c[0], md->W_c[1]}};
    if (!moved) c.W_target[p] = W;
    const double W0 = md->W_c[p];
    cell_newton_result nr;
    int e = cell_newton_solve(md, &c, &no, &nr);
    if (e < 0) {
      rc = e;
      break;
    }
    S->total_iters += nr.iterations;
    if (nr.reason == CELL_NEWTON_INTERRUPTED) {
      cell_model_revert(md);
      cell_end_stop(S, CELL_REASON_INTERRUPTED, 0);
      rc = 2; /* neither arrested nor failed: no crack-tip failure follows */
      break;
    }
    if (nr.reason != CELL_NEWTON_CONVERGED) {
      cell_model_revert(md);
      dt /= o->relax_cut;
      if (dt < o->relax_min * mu) break;
      continue;
    }
    double dD = 0;
    for (int g = 0; g < md->ngp; g++) dD = fmax(dD, md->gpt[g].Dv - md->gp[g].Dv);
    e = cell_stepper_accept(S, S->def->dir * (md->pl[p].W - W0), 0, nr.iterations, 0);
    if (e < 0) {
      rc = e;
      break;
    }
    moved = 1;
    /* backward Euler: D - Dv = (mu / dt) (Dv - Dv_old) at the new state, the lag that
     * remains */
    if (mu / dt * dD <= o->relax_lag) rc = 0;
    dt *= o->relax_growth;
  }
  md->mat_layer.viscosity = mu0;
  cell_arc_forget(&S->ac);
  return rc;
}

/* ---- displacement control's ladder ------------------------------------------------------ */

/* A damaging stage whose step has been cut below the stall step. */
static int stalled(const cell_stepper *S)
{
  const cell_end_kind end = S->def->end;
  return (end == CELL_END_ZERO_FORCE || end == CELL_END_PROBE) && S->md->damage_on &&
         cell_disp_stalled(&S->dc, S);
}

static int when_tip_spent(const cell_stepper *S, const cell_trial *t)
{
  return stalled(S) && S->count[CELL_COUNT_CRACK_JUMP] >= S->so->max_crack_jumps &&
         t->nr.mech_node >= 0;
}

static int restart_if(cell_stepper *S, int rc, int *acted)
{
  if (rc < 0) return rc;
  if (rc) {
    cell_disp_restart(&S->dc, S);
    *acted = 1;
  }
  return 0;
}

static int apply_tip_spent(cell_stepper *S, const cell_trial *t, int *acted)
{
  return restart_if(S, crack_tip(S, t->nr.mech_node), acted);
}

static int when_jump(const cell_stepper *S, const cell_trial *t)
{
  (void)t;
  return stalled(S) && S->count[CELL_COUNT_CRACK_JUMP] < S->so->max_crack_jumps;
}

static int apply_jump(cell_stepper *S, const cell_trial *t, int *acted)
{
  S->count[CELL_COUNT_CRACK_JUMP]++;
  cell_disp_jumped(&S->dc);
  int rr = relax_jump(S, t->Wc + S->def->dir * S->dc.h);
  if (rr < 0) return rr;
  if (rr == 2) return 0; /* interrupted: the committed state ends the stage */
  if (rr == 1)
    /* the relaxation fails too, even with the damage frozen: a crack-tip node held only
     * by softening elements; the crack advances by one element */
    return restart_if(S, crack_tip_at(S, t->nr.mech_node), acted);
  /* on from the arrested state, which may have passed the stage's end */
  cell_disp_restart(&S->dc, S);
  *acted = 1;
  if (S->def->end != CELL_END_PROBE) {
    cell_end_jump(S, S->dc.phi_c);
  } else if (!cell_end_probe(S, CELL_PROBE_AFTER_JUMP)) {
    S->Tprev = cell_stepper_tension(S);
  }
  return 0;
}

static int when_to_arc(const cell_stepper *S, const cell_trial *t)
{
  (void)t;
  const cell_end_kind end = S->def->end;
  return ((end == CELL_END_PROBE && S->peak > 0) ||
          (end == CELL_END_ZERO_FORCE && S->md->damage_on)) &&
         cell_disp_stalled(&S->dc, S);
}

static int apply_to_arc(cell_stepper *S, const cell_trial *t, int *acted)
{
  (void)t;
  *acted = 1;
  return cell_arc_start(&S->ac, S);
}

static const cell_remedy DISP_LADDER[] = {
    {"crack-tip", "crack-tip: no element held by damage only", when_tip_spent, apply_tip_spent},
    {"crack-jump", "crack-jump: no arrest, no crack-tip element", when_jump, apply_jump},
    {"to-arc", "to-arc: cannot", when_to_arc, apply_to_arc},
};

/* Down displacement control's ladder after a cut; below the minimum step with no remedy
 * acting, the stage stops. */
static int disp_ladder(cell_stepper *S, const cell_trial *t)
{
  int acted;
  CW_CALL(ladder(DISP_LADDER, sizeof DISP_LADDER / sizeof DISP_LADDER[0], S, t, &acted));
  if (acted || S->end.reason || !(S->dc.h < S->dc.hmin)) return 0;
  S->end.diag = t->nr;
  cell_end_stop(S, CELL_REASON_MIN_STEP, S->dc.hmin / S->R);
  return 0;
}

/* A running crack past a probe's peak: after two crack jumps with no accepted increment
 * between, the restart's trial fails at the iteration limit (cell_disp_cut then goes
 * straight to the stalled step, and the next jump follows), so the next jump is taken at
 * once.  Past the peak only, as the stepper knows it: the arc was started (the force fell
 * after an accepted increment; with probe.arclength = 0 the rule is off) and the force is
 * now running_drop (1 %) below the peak so far.  The arc alone is no sign: it starts at
 * the first dip of the force, often long before the peak (the default probe-normal's at
 * 0.65 of it).  With probe.step 1.25e-4 (a quarter of the default) the rule without the
 * margin took every restart after a dip (0.31 of the peak) as a running crack's next
 * jump, each moving the plane by the stalled step (7.8e-6 R) while the force still rose:
 * the 200 crack jumps ran out before the peak, and the stage stopped at an inverted
 * element: in all seven default lives with every step quartered (2865-3000 increments)
 * and in probe-normal alone from the default's ejected state (2286; with the margin 511
 * increments to the end, SN 0.19839).  Before the peak
 * such a restart can pass: probe-normal of the default with probe.step 4.95e-4 passed
 * one after two jumps 13 increments before its peak, and skipping it ran the crack in 81
 * jumps instead of 16 (SN +0.7 %).  Measured on the default probe-normal from its
 * ejected state (N = 360), six copies with probe.step 4.9e-4 to 5.15e-4: 12669 Newton
 * iterations against 13287 and 173 s against 182 s; the same SN in every copy, to the
 * last digit. */
int cell_remedy_running_due(const cell_stepper *S)
{
  return !S->ac.on && S->count[CELL_COUNT_TO_ARC] > 0 &&
         cell_stepper_tension(S) < (1 - S->so->running_drop) * S->peak &&
         cell_disp_crack_running(&S->dc, S) &&
         S->count[CELL_COUNT_CRACK_JUMP] < S->so->max_crack_jumps;
}

int cell_remedy_running(cell_stepper *S)
{
  /* the trial not taken: from the committed state at the restart's step (up to the
   * probe's maximum travel, as the trial's), with no mechanism node (where the
   * relaxation fails, an element fails anywhere on the arc) */
  cell_trial t = {.step = cell_disp_next_step(&S->dc, S), .Wc = S->md->W_c[S->p]};
  t.nr.node = t.nr.mech_node = -1;
  cell_disp_cut(&S->dc, S, t.step); /* to the stalled step, as after the failed trial */
  cell_stepper_event(S, CELL_EVENT_REMEDY, 0, 0, 0, "running-crack: no restart trial");
  return disp_ladder(S, &t);
}

int cell_remedy_disp(cell_stepper *S, const cell_trial *t)
{
  char why[160];
  cell_model_revert(S->md);
  S->inc_cuts++;
  S->total_cuts++;
  cell_disp_cut(&S->dc, S, t->step);
  cell_stepper_event(S, CELL_EVENT_CUT, 0, t->step, t->nr.iterations,
                     cell_newton_result_text(&t->nr, why, sizeof why));
  return disp_ladder(S, t);
}

/* ---- the arc's ladder ------------------------------------------------------------------------ */

static int when_tip_fallbacks(const cell_stepper *S, const cell_trial *t)
{
  (void)t;
  return S->ac.fallbacks >= S->so->max_arc_fallbacks && S->md->damage_on;
}

static int apply_tip_fallbacks(cell_stepper *S, const cell_trial *t, int *acted)
{
  (void)acted; /* passes on: the fallbacks start again */
  int rc = crack_tip_at(S, t->nr.mech_node);
  if (rc < 0) return rc;
  if (rc) {
    S->ac.fallbacks = 0;
    cell_stepper_event(S, CELL_EVENT_REMEDY, 1, 0, 0, "crack-tip");
  }
  return 0;
}

static int when_back(const cell_stepper *S, const cell_trial *t)
{
  (void)t;
  return S->ac.fallbacks < S->so->max_arc_fallbacks;
}

static int apply_back(cell_stepper *S, const cell_trial *t, int *acted)
{
  (void)t;
  cell_arc_leave(&S->ac, S);
  *acted = 1;
  return 0;
}

static const cell_remedy ARC_LADDER[] = {
    /* passes on in any case (the fallbacks start again after a failed element) */
    {"crack-tip", NULL, when_tip_fallbacks, apply_tip_fallbacks},
    {"to-displacement", "to-displacement: cannot", when_back, apply_back},
};

/* An element inverted again on an arc already cut arc_domain_cuts times in this increment
 * (solver_opts.c): the update that inverts it does not shrink with the arc, and the cuts
 * down to the minimum arc would only repeat the failure.  Not in a landing's force step
 * (control_arc.c), where the next shorter arc may not reach the target force at all. */
static int arc_domain_stall(const cell_stepper *S, const cell_trial *t)
{
  return t->nr.reason == CELL_NEWTON_DOMAIN && S->so->arc_domain_cuts > 0 &&
         S->inc_cuts >= S->so->arc_domain_cuts;
}

int cell_remedy_arc(cell_stepper *S, const cell_trial *t)
{
  /* a plain retry with a shorter arc, unless the arc stalled */
  const int at_min = cell_arc_cut(&S->ac, S, t);
  if (!at_min && !arc_domain_stall(S, t)) return 0;
  int acted;
  CW_CALL(ladder(ARC_LADDER, sizeof ARC_LADDER / sizeof ARC_LADDER[0], S, t, &acted));
  if (acted || S->end.reason) return 0;
  /* an inverted element with no remedy left: shorter arcs after all, down to the minimum,
   * where the stage stops with that reason */
  if (!at_min) return 0;
  S->end.diag = t->nr;
  cell_end_stop(S, CELL_REASON_MIN_ARC, 0);
  return 0;
}
