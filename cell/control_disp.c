/* control_disp.c -- displacement control of a stage: the travel of the driven plane per
 * increment, grown on easy convergence and cut on failure, aimed at the next target of the
 * stage quantity and landed on it inside a bracket (see step_impl.h). */
#include <math.h>

#include "cw_err.h"
#include "step_impl.h"

void cell_disp_start(cell_disp_ctl *dc, const cell_stepper *S)
{
  const cell_step_opts *o = S->so;
  dc->h0 = S->def->step;
  dc->hmin = o->min_step * dc->h0;
  dc->hmax = o->max_step * dc->h0;
  dc->h = dc->h0;
  dc->have_hi = dc->short_count = 0;
  dc->W_hi = dc->phi_hi = 0;
  dc->phi_c = dc->phi_prev = cell_stepper_quantity(S);
  dc->dW_prev = dc->dW_last = 0;
  dc->jumps = dc->restarted = 0;
}

/* The travel of this increment: the step, up to the probe's maximum travel; in a landing
 * stage aimed at the target, or inside the bracket of a known overshoot. */
static double choose_step(const cell_disp_ctl *dc, const cell_stepper *S, double Wc)
{
  const cell_step_opts *o = S->so;
  double step = dc->h;
  if (S->def->end == CELL_END_PROBE) {
    double left = o->probe_max_travel * S->R - S->travel;
    if (step > left) step = left;
    return step;
  }
  const double tgt = S->def->targets[S->target];
  if (dc->have_hi) {
    /* regula falsi inside the bracket [committed, hi] (Illinois on a repeated side),
     * bisection when the overshoot carries no usable value */
    double span = fabs(dc->W_hi - Wc);
    double frac = 0.5;
    if (dc->phi_hi > dc->phi_c && isfinite(dc->phi_hi))
      frac = (tgt - dc->phi_c) / (dc->phi_hi - dc->phi_c);
    if (!(frac > o->bracket_min)) frac = o->bracket_min;
    if (frac > o->bracket_max) frac = o->bracket_max;
    /* regula falsi that keeps landing short of the target halves the bracket instead */
    if (dc->short_count >= o->bracket_shorts) frac = 0.5;
    step = frac * span;
  } else if (dc->dW_prev > 0 && dc->phi_c > dc->phi_prev) {
    /* aim: extrapolate the quantity linearly from the last step to the target */
    double aim = (tgt - dc->phi_c) / ((dc->phi_c - dc->phi_prev) / dc->dW_prev);
    if (aim > 0 && aim < step) step = aim * (1 + o->aim_over);
  }
  return step;
}

int cell_disp_trial(cell_disp_ctl *dc, cell_stepper *S, cell_trial *t)
{
  cell_model *md = S->md;
  t->Wc = md->W_c[S->p];
  t->step = choose_step(dc, S, t->Wc);
  dc->restarted = 0;
  /* extrapolate the last accepted increment to this step's size */
  double extrap = dc->dW_last > 0 ? t->step / dc->dW_last : 0;
  /* the parabola of solver.path: through the last increment of this stage, within a
   * factor 4 of this one's length (a landing's short steps start anew) */
  const double r = t->step > 0 ? dc->dW_last / t->step : 0;
  md->path_r = !md->damage_on && r >= 0.25 && r <= 4 ? r : 0;
  if (extrap > S->so->extrap_max) extrap = S->so->extrap_max;
  cell_constraint c = {.kind = CELL_CON_POSITION, .dt = t->step / S->R,
                       .W_target = {md->W_c[0], md->W_c[1]}, .extrap = extrap};
  c.W_target[S->p] = t->Wc + S->def->dir * t->step;
  return cell_newton_solve(md, &c, S->no, &t->nr);
}

/* The step that, taken instead of `step` with the mean plastic strain increment dep,
 * would have given the target (the flow grows linearly with the step); shrunk by at most
 * min_suggestion at a time. */
static double plastic_sized(const cell_step_opts *o, double target, double step, double dep)
{
  return step * fmax(target / dep, o->min_suggestion);
}

cell_verdict cell_disp_check(cell_disp_ctl *dc, cell_stepper *S, cell_trial *t)
{
  cell_model *md = S->md;
  const cell_stage_def *def = S->def;
  const cell_step_opts *o = S->so;
  /* more plastic flow than the control allows (a step grown over the onset of yield, or
   * over a sudden spread of the plastic zone): again, with the step sized for the target.
   * Not inside a landing's bracket, whose steps the bracket sets, and not at the minimum
   * step, which cannot be shortened (it is accepted: the run goes on, less accurate). */
  const double dep = cell_model_trial_deqps(md, NULL);
  if (o->step_plastic > 0 && dep > o->plastic_reject * o->step_plastic && !dc->have_hi &&
      t->step > dc->hmin) {
    dc->h = fmax(plastic_sized(o, o->step_plastic, t->step, dep), dc->hmin);
    cell_model_revert(md);
    S->count[CELL_COUNT_REJECT]++;
    cell_stepper_event(S, CELL_EVENT_REJECT, 0, t->step, t->nr.iterations, NULL);
    return CELL_VERDICT_RETRY;
  }
  const double phi = t->phi = cell_stepper_quantity(S);
  if (def->end == CELL_END_PROBE) return CELL_VERDICT_ACCEPT;
  const double tgt = def->targets[S->target], tol = o->landing_tol;
  int lost = 0;
  if (def->end == CELL_END_ZERO_FORCE) {
    int nt;
    cell_model_contact_length(md, S->p, &nt);
    lost = nt == 0; /* past the contact loss: the force is exactly 0 there */
  }
  const int bracket_tiny = dc->have_hi && fabs(dc->W_hi - t->Wc) <= o->bracket_tiny * S->R;
  if ((phi > tgt + tol || lost) && !bracket_tiny) {
    /* overshoot: keep it as the bracket's far end and retry from the committed state */
    dc->W_hi = t->Wc + def->dir * t->step;
    dc->phi_hi = lost ? NAN : phi;
    dc->have_hi = 1;
    dc->short_count = 0;
    cell_model_revert(md);
    cell_stepper_event(S, CELL_EVENT_OVERSHOOT, 0, t->step, t->nr.iterations, NULL);
    return CELL_VERDICT_RETRY;
  }
  if (dc->have_hi) dc->short_count++; /* accepted inside the bracket, short of the target */
  const int met = fabs(phi - tgt) <= tol || lost;
  /* the bracket collapsed on a jump of the quantity (an element failing, a contact lost):
   * the target is crossed there, but not met to its tolerance; say so */
  if (bracket_tiny && !met) S->jumped = fabs(phi - tgt);
  return met || bracket_tiny ? CELL_VERDICT_LANDED : CELL_VERDICT_ACCEPT;
}

int cell_disp_accepted(cell_disp_ctl *dc, cell_stepper *S, const cell_trial *t, cell_verdict v)
{
  dc->phi_prev = dc->phi_c;
  dc->phi_c = t->phi;
  dc->jumps = 0;
  dc->dW_prev = dc->dW_last = t->step;
  if (v == CELL_VERDICT_LANDED) {
    dc->have_hi = 0;
    if (cell_end_targets(S, t->phi)) return 0;
    dc->dW_prev = 0; /* do not aim across a landing */
  }
  if (S->def->end == CELL_END_PROBE) {
    if (cell_end_probe(S, CELL_PROBE_AFTER_DISP)) return 0;
    const double T = cell_stepper_tension(S);
    /* past the peak the force falls; what follows (a crack running along the contact)
     * may snap back, which only the arc can follow */
    if (S->peak > 0 && T < S->Tprev && S->so->probe_arclength && !S->ac.fallbacks) {
      S->Tprev = T;
      CW_CALL(cell_arc_start(&S->ac, S));
      cell_stepper_event(S, CELL_EVENT_REMEDY, 0, 0, 0, "arc-past-peak");
      return 0;
    }
    S->Tprev = T;
  }
  cell_disp_adapt(dc, S, t->nr.iterations);
  return 0;
}

void cell_disp_adapt(cell_disp_ctl *dc, const cell_stepper *S, int iters)
{
  const cell_step_opts *o = S->so;
  /* probes (damage, a peak ahead) grow on quicker convergence only */
  const int tgt_it = S->def->end == CELL_END_PROBE ? o->target_iterations / o->probe_target_div
                                                   : o->target_iterations;
  if (iters <= tgt_it && !S->inc_cuts_last) dc->h = fmin(dc->h * o->growth, dc->hmax);
  else if (iters > tgt_it + o->shrink_slack) dc->h *= o->shrink;
  /* the plastic flow of the increment just taken: the next step is sized for a volume
   * mean plastic strain increment of step_plastic.  Why: the path of a perfectly plastic
   * point is integrated over the increment, and every node that comes into contact
   * starts a transient the increment has to follow.  The compaction force at RD 0.90,
   * N = 360: 1.088413 with 5e-4 (218 increments), 1.088601 and 1.088694 with 2.5e-4 and
   * 1.25e-4 (first order: 1.088787 extrapolated); 1.086086 with the iteration rule alone
   * (48 increments, 0.25 % below; at N = 120 0.66 %); these with the radial return.  The
   * surface layer's plastic strain at the end of compaction, which the strengths inherit,
   * is what needs the steps: with the radial return 3.8 % short at 5e-4 and about 1.1 % at
   * 1.25e-4 (the default of session 26), with solver.path = parabola 0.4 % at 5e-4, the
   * default again since session 27 (README, "The path of an increment").  The mean over
   * the volume, unlike the largest point (at a contact edge, 2.6 times larger at N = 360
   * than at 120), does not grow with the mesh: 0.249 per R of travel at N = 120 and 360
   * alike (RD 0.79-0.82), and the increments do not either (863 / 863 / 865 at N = 120 /
   * 360 / 1080 at 1.25e-4; 216 / 218 / 221 at 5e-4 with the parabola). */
  const double dep = S->md->inc_deqps;
  if (o->step_plastic > 0 && dep > 0 && dc->dW_last > 0)
    dc->h = fmin(dc->h, plastic_sized(o, o->step_plastic, dc->dW_last, dep));
  /* The same sizing on the mean over the flowing volume only (off by default).  The
   * volume mean does not see a small plastic zone: at the start of compaction (N = 360)
   * it lets the step grow to 4e-3 R while the zone (2-11 % of the volume) flows by 7e-3
   * to 9e-3 per increment, 10-20 times its later rate, and the layer under those
   * increments (the top contact at 75-85 degrees) ends compaction 5.4 % short of its
   * step-converged plastic strain (its worst 6-degree band 5.8 %).  With 2e-3: 236
   * increments against 217, that worst band 3.4 % short, the whole layer 1.9 % against
   * 2.7 % (README, "Where the strengths' step error comes from").  Not where damage is
   * on: there the flowing zone can be a crack tip's few elements, whose steps step_dD
   * sizes (one default life with it in every stage: probe-normal 2221 iterations
   * against 1529, a single sample). */
  const double dz = S->md->inc_deqps_zone;
  if (o->step_plastic_zone > 0 && !S->md->damage_on && dz > 0 && dc->dW_last > 0)
    dc->h = fmin(dc->h, plastic_sized(o, o->step_plastic_zone, dc->dW_last, dz));
  /* the material points' suggestion (a plastic strain or damage increment too large) */
  const double sf = S->md->step_factor;
  if (sf < 1) dc->h *= fmax(sf, o->min_suggestion);
  if (dc->h < dc->hmin) dc->h = dc->hmin;
}

void cell_disp_cut(cell_disp_ctl *dc, const cell_stepper *S, double step)
{
  dc->h = fmin(dc->h, step) * S->so->cut;
  /* A running crack in a probe: two crack jumps with no accepted displacement-controlled
   * increment between (relaxation and arc increments do not count), then a failed
   * trial.  The failure is the crack's, not the step's: straight to the stalled step
   * that further cuts would reach (the next jump moves the plane by it).  Measured on the default
   * probe-normal (N = 360): past the peak, every restart after such a pair failed at the
   * full step and at each of the three cuts to the stall, 25 iterations each (450 of the
   * stage's 3173); before the peak no two jumps follow each other there.  In the fine
   * scene's probe-normal (N = 1080, RD 0.979) such cuts do pass (96 jumps against 48,
   * 9582 iterations against 10884): SN -0.93 %, ST +1.43 %, the size of its strengths'
   * scatter when the crack jumps fall otherwise (README, "Damaging paths are
   * chaotic": -0.48 % and -1.82 % with a tighter Krylov tolerance).  Not in the
   * zero-force stages, where cuts after two jumps often pass: in the fine scene's
   * unloading (N = 1080, RD 0.979) the rule made 97 jumps of 19 and 9747 iterations of
   * 4351, and at N = 120, G = 1e-4 it ended the unloading in a jump across zero force
   * (by 0.0023) instead of a landing. */
  if (dc->jumps >= 2 && S->def->end == CELL_END_PROBE)
    while (!cell_disp_stalled(dc, S)) dc->h *= S->so->cut;
  /* a failed trial says nothing about the target: forget the bracket and approach again
   * with the smaller step */
  dc->have_hi = 0;
}

void cell_disp_restart(cell_disp_ctl *dc, const cell_stepper *S)
{
  /* on from the new state (a crack jump or a failed element) with a fraction of the
   * stage's step (solver_opts.c: restart_step), never below the stall step (a restart
   * that began stalled would jump again at its first failure); no aiming across it */
  dc->h = dc->h0 * fmax(S->so->restart_step, S->so->stall_step);
  dc->phi_prev = dc->phi_c = cell_stepper_quantity(S);
  dc->dW_prev = dc->dW_last = 0;
  dc->restarted = 1;
}

double cell_disp_next_step(const cell_disp_ctl *dc, const cell_stepper *S)
{
  return choose_step(dc, S, S->md->W_c[S->p]);
}

int cell_disp_crack_running(const cell_disp_ctl *dc, const cell_stepper *S)
{
  return dc->restarted && dc->jumps >= 2 && S->def->end == CELL_END_PROBE && S->md->damage_on;
}

void cell_disp_jumped(cell_disp_ctl *dc) { dc->jumps++; }

int cell_disp_stalled(const cell_disp_ctl *dc, const cell_stepper *S)
{
  return dc->h < dc->h0 * S->so->stall_step;
}
