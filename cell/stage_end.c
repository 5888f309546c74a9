/* stage_end.c -- when a stage ends and why: the end tests of the stepper and the reasons
 * as an enum rendered to text (see stage.h and step_impl.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "step_impl.h"

/* One row per reason: its short name (the `end` attribute), whether the stage stopped
 * short of its end, and its text (printf, with the argument the row names). */
typedef enum { ARG_NONE, ARG_X, ARG_N, ARG_INC_DIAG, ARG_X_INC_DIAG } reason_arg;

static const struct {
  const char *name;
  int stopped;
  reason_arg arg;
  const char *fmt;
} REASONS[CELL_REASON_COUNT] = {
    [CELL_REASON_NONE] = {"none", 1, ARG_NONE, "?"},
    [CELL_REASON_TARGET_RD] = {"target_rd", 0, ARG_NONE, "target relative density reached"},
    [CELL_REASON_TARGET_CONTACT] = {"target_contact_radius", 0, ARG_NONE,
                                    "target contact radius reached"},
    [CELL_REASON_ZERO_FORCE] = {"zero_force", 0, ARG_NONE,
                                "reaction of the driven plane reached zero"},
    [CELL_REASON_ZERO_FORCE_ARC] = {"zero_force_arc", 0, ARG_NONE,
                                    "reaction of the driven plane reached zero (past a snap by "
                                    "arc length)"},
    [CELL_REASON_ZERO_FORCE_JUMP] = {"zero_force_jump", 0, ARG_X,
                                     "reaction of the driven plane reached zero in a crack "
                                     "jump (passed by %.3g)"},
    [CELL_REASON_NO_LOAD] = {"no_load", 0, ARG_NONE,
                             "the driven plane carried no load at the start"},
    [CELL_REASON_ALREADY_MET] = {"already_met", 0, ARG_NONE,
                                 "target already reached at the start"},
    [CELL_REASON_PROBE_DROP] = {"probe_drop", 0, ARG_X, "force dropped below %g of the peak"},
    [CELL_REASON_PROBE_DROP_JUMP] = {"probe_drop_jump", 0, ARG_X,
                                     "force dropped below %g of the peak (in a crack jump)"},
    [CELL_REASON_PROBE_TRAVEL] = {"probe_travel", 0, ARG_X,
                                  "maximum probe travel (%g R) reached"},
    [CELL_REASON_CONTACT_LOST] = {"contact_lost", 0, ARG_NONE,
                                  "contact with the driven plane lost"},
    [CELL_REASON_INTERRUPTED] = {"interrupted", 1, ARG_N,
                                 "interrupted (signal) after increment %d"},
    [CELL_REASON_MAX_INCREMENTS] = {"max_increments", 1, ARG_N,
                                    "maximum number of increments (%d) reached"},
    [CELL_REASON_MIN_STEP] = {"min_step", 1, ARG_X_INC_DIAG,
                              "no convergence at the minimum step (%.3g R) after increment %d: "
                              "%s"},
    [CELL_REASON_MIN_ARC] = {"min_arc", 1, ARG_INC_DIAG,
                             "arc length: no convergence at the minimum arc length after "
                             "increment %d: %s"},
    [CELL_REASON_ARC_LANDING] = {"arc_landing", 1, ARG_X_INC_DIAG,
                                 "arc length: cannot land on the force %.6g after increment "
                                 "%d: %s"},
    [CELL_REASON_ARC_STUCK] = {"arc_stuck", 1, ARG_N, "arc length stuck after increment %d"},
};

const char *cell_stage_reason_name(cell_stage_reason r)
{
  return (int)r >= 0 && r < CELL_REASON_COUNT ? REASONS[r].name : "?";
}

cell_stage_reason cell_stage_reason_by_name(const char *name)
{
  for (int r = 0; r < CELL_REASON_COUNT; r++)
    if (!strcmp(name, REASONS[r].name)) return (cell_stage_reason)r;
  return CELL_REASON_NONE;
}

int cell_stage_reason_stopped(cell_stage_reason r)
{
  return (int)r < 0 || r >= CELL_REASON_COUNT || REASONS[r].stopped;
}

const char *cell_stage_end_text(const cell_stage_end *e, char *buf, size_t n)
{
  const cell_stage_reason r = (int)e->reason >= 0 && e->reason < CELL_REASON_COUNT
                                  ? e->reason : CELL_REASON_NONE;
  const char *fmt = REASONS[r].fmt;
  char diag[160];
  switch (REASONS[r].arg) {
  case ARG_NONE: snprintf(buf, n, "%s", fmt); break;
  case ARG_X: snprintf(buf, n, fmt, e->x); break;
  case ARG_N: snprintf(buf, n, fmt, e->n); break;
  case ARG_INC_DIAG:
    snprintf(buf, n, fmt, e->n, cell_newton_result_text(&e->diag, diag, sizeof diag));
    break;
  case ARG_X_INC_DIAG:
    snprintf(buf, n, fmt, e->x, e->n, cell_newton_result_text(&e->diag, diag, sizeof diag));
    break;
  }
  size_t len = strlen(buf);
  if (e->missed > 0 && len < n)
    snprintf(buf + len, n - len,
             " (across a jump: the target is bracketed to 1e-10 R but missed by %.3g)",
             e->missed);
  len = strlen(buf);
  if (e->tips > 0 && len < n)
    snprintf(buf + len, n - len, "; %d crack-tip element%s failed at stalls (sum of 1 - D: %.3g)",
             e->tips, e->tips > 1 ? "s" : "", e->tips_lost);
  return buf;
}

/* ---- the end tests ----------------------------------------------------------------------------- */

void cell_end_stop(cell_stepper *S, cell_stage_reason reason, double x)
{
  S->end.reason = reason;
  S->end.n = S->inc;
  S->end.x = x;
}

int cell_end_begin(cell_stepper *S)
{
  const cell_stage_def *def = S->def;
  const double tol = S->so->landing_tol;
  if (def->end == CELL_END_ZERO_FORCE && !(fabs(S->F_start) > 0)) {
    cell_end_stop(S, CELL_REASON_NO_LOAD, 0);
    return 1;
  }
  if (def->end == CELL_END_PROBE) return 0;
  /* skip targets already passed (a restart, or a list that starts below the state) */
  while (S->target < def->n_targets && S->dc.phi_c >= def->targets[S->target] - tol) S->target++;
  if (S->target < def->n_targets) return 0;
  cell_end_stop(S, CELL_REASON_ALREADY_MET, 0);
  return 1;
}

int cell_end_loop(cell_stepper *S)
{
  if (S->hk && S->hk->interrupted && S->hk->interrupted(S->hk->ictx)) {
    cell_end_stop(S, CELL_REASON_INTERRUPTED, 0);
    return 1;
  }
  if (S->inc >= S->so->max_increments) {
    cell_end_stop(S, CELL_REASON_MAX_INCREMENTS, 0);
    S->end.n = S->so->max_increments;
    return 1;
  }
  if (S->ac.on) {
    int nt;
    cell_model_contact_length(S->md, S->p, &nt);
    if (nt == 0) {
      cell_end_stop(S, CELL_REASON_CONTACT_LOST, 0);
      return 1;
    }
  }
  return 0;
}

/* The probe's end tests differ after a displacement-controlled increment, an arc
 * increment and a crack jump (kept as they were written; see the README): whether a lost
 * contact ends it, whether the drop must also be a fall from the last increment, whether
 * the maximum travel is tested, and the reason a drop gives. */
static const struct {
  int contact, falling, travel;
  cell_stage_reason drop;
} PROBE_END[] = {
    [CELL_PROBE_AFTER_DISP] = {1, 1, 1, CELL_REASON_PROBE_DROP},
    [CELL_PROBE_AFTER_ARC] = {0, 0, 1, CELL_REASON_PROBE_DROP},
    [CELL_PROBE_AFTER_JUMP] = {0, 0, 0, CELL_REASON_PROBE_DROP_JUMP},
};

int cell_end_probe(cell_stepper *S, cell_probe_end when)
{
  const cell_step_opts *o = S->so;
  const double T = cell_stepper_tension(S); /* tension positive */
  if (T > S->peak) S->peak = T;
  if (PROBE_END[when].contact &&
      (int)S->row[S->p == BC_TOP ? CELL_H_TIED_TOP : CELL_H_TIED_SIDE] == 0) {
    cell_end_stop(S, CELL_REASON_CONTACT_LOST, 0);
    return 1;
  }
  if (S->peak > 0 && (!PROBE_END[when].falling || T < S->Tprev) && T < o->probe_drop * S->peak) {
    cell_end_stop(S, PROBE_END[when].drop, o->probe_drop);
    return 1;
  }
  if (PROBE_END[when].travel && S->travel >= o->probe_max_travel * S->R * (1 - o->travel_tol)) {
    cell_end_stop(S, CELL_REASON_PROBE_TRAVEL, o->probe_max_travel);
    return 1;
  }
  return 0;
}

int cell_end_targets(cell_stepper *S, double phi)
{
  const cell_stage_def *def = S->def;
  S->target++;
  if (S->target < def->n_targets) S->jumped = 0; /* reported for the final target only */
  /* a landing may pass the next targets too (they lie within its tolerance) */
  while (S->target < def->n_targets - 1 && phi >= def->targets[S->target] - S->so->landing_tol)
    S->target++;
  if (S->target < def->n_targets) return 0;
  cell_end_stop(S, def->end == CELL_END_RD               ? CELL_REASON_TARGET_RD
                   : def->end == CELL_END_CONTACT_RADIUS ? CELL_REASON_TARGET_CONTACT
                                                         : CELL_REASON_ZERO_FORCE, 0);
  S->end.missed = S->jumped;
  return 1;
}

void cell_end_jump(cell_stepper *S, double phi)
{
  const cell_stage_def *def = S->def;
  const double tol = S->so->landing_tol;
  if (!(phi > def->targets[S->target] + tol)) return;
  /* the jump carried the stage past its target: met there, not to tolerance */
  S->jumped = phi - def->targets[S->target];
  while (S->target < def->n_targets && phi > def->targets[S->target] + tol) S->target++;
  if (S->target >= def->n_targets) cell_end_stop(S, CELL_REASON_ZERO_FORCE_JUMP, S->jumped);
}
