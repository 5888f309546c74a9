/* stepper.c -- the load stepper of a stage (see stage.h): trial -> Newton -> verdict ->
 * accept and record, or a failed trial -> cut -> the remedy ladder -> the end tests.  It
 * decides; the controls (control_disp.c, control_arc.c) propose and judge increments, the
 * remedies (remedy.c) act on stalls, stage_end.c says when and why the stage ends. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "step_impl.h"

double cell_stepper_quantity(const cell_stepper *S)
{
  cell_model *md = S->md;
  int nt;
  switch (S->def->end) {
  case CELL_END_RD: {
    double Lx = cell_model_cell_size(md, BC_SIDE), Ly = cell_model_cell_size(md, BC_TOP);
    return cell_model_area(md) / (Lx * Ly);
  }
  case CELL_END_CONTACT_RADIUS: return cell_model_contact_length(md, BC_TOP, &nt) / S->R;
  case CELL_END_ZERO_FORCE: return 1 - cell_model_reaction(md, S->def->driven) / S->F_start;
  default: return 0;
  }
}

double cell_stepper_tension(const cell_stepper *S)
{
  return -S->row[S->p == BC_TOP ? CELL_H_FY : CELL_H_FX];
}

const char *cell_event_name(cell_event_kind k)
{
  static const char *const names[] = {[CELL_EVENT_ACCEPT] = "accept",
                                       [CELL_EVENT_LANDED] = "landed",
                                       [CELL_EVENT_OVERSHOOT] = "overshoot",
                                       [CELL_EVENT_REJECT] = "reject",
                                       [CELL_EVENT_CUT] = "cut",
                                       [CELL_EVENT_REMEDY] = "remedy",
                                       [CELL_EVENT_RELAX] = "relax",
                                       [CELL_EVENT_END] = "end"};
  return (int)k >= 0 && k <= CELL_EVENT_END ? names[k] : "?";
}

void cell_stepper_event(const cell_stepper *S, cell_event_kind kind, int arc, double size,
                        int iterations, const char *what)
{
  if (!S->hk || !S->hk->monitor) return;
  const cell_step_event ev = {.kind = kind, .stage = S->def->id, .inc = S->inc,
                              .arc = arc, .size = size / S->R,
                              .next = (S->ac.on ? S->ac.dl : S->dc.h) / S->R,
                              .iterations = iterations, .what = what};
  S->hk->monitor(S->hk->mctx, &ev);
}

/* The history row of the committed state, its profiles, a frame every frames_every
 * increments; the arc remembers the driven plane's force. */
static int record(cell_stepper *S, int iters, int cuts, int committed)
{
  cell_model *md = S->md;
  double *row = S->row;
  int nt_top, nt_side;
  row[CELL_H_INCREMENT] = S->inc;
  row[CELL_H_TIME] = md->time;
  row[CELL_H_LX] = cell_model_cell_size(md, BC_SIDE);
  row[CELL_H_LY] = cell_model_cell_size(md, BC_TOP);
  row[CELL_H_RD] = cell_model_area(md) / (row[CELL_H_LX] * row[CELL_H_LY]);
  row[CELL_H_FX] = cell_model_reaction(md, BC_SIDE);
  row[CELL_H_FY] = cell_model_reaction(md, BC_TOP);
  row[CELL_H_A_TOP] = cell_model_contact_length(md, BC_TOP, &nt_top);
  row[CELL_H_A_SIDE] = cell_model_contact_length(md, BC_SIDE, &nt_side);
  row[CELL_H_TIED_TOP] = nt_top;
  row[CELL_H_TIED_SIDE] = nt_side;
  row[CELL_H_FAILED] = cell_model_failed_layer(md);
  row[CELL_H_ITERATIONS] = iters;
  row[CELL_H_CUTS] = cuts;
  row[CELL_H_WALL] = cell_clock() - (S->hk ? S->hk->t_run0 : 0);
  const int n = md->m->n_arc;
  double *tx = S->work, *tp = S->work + n, *sy = S->work + 2 * n, *sp = S->work + 3 * n;
  cell_model_profile(md, BC_TOP, tx, tp);
  cell_model_profile(md, BC_SIDE, sy, sp);
  CW_CALL(cell_record_add_row(S->r, row, tx, tp, sy, sp));
  const int every = md->sc->frames_every;
  if (every > 0 && S->inc > 0 && S->inc % every == 0)
    CW_CALL(cell_record_add_frame(S->r, S->r->nrow - 1, md->nnode, md->ngp, md->u, md->sig,
                                  md->gp));
  cell_arc_recorded(&S->ac, md, row[S->p == BC_TOP ? CELL_H_FY : CELL_H_FX], committed);
  if (committed && S->hk && S->hk->progress) S->hk->progress(S->hk->pctx, S->r, row);
  return 0;
}

int cell_stepper_accept(cell_stepper *S, double travel, double dt, int iters, int cuts)
{
  if (dt == 0) cell_stepper_event(S, CELL_EVENT_RELAX, 0, travel, iters, NULL);
  CW_CALL(cell_model_commit(S->md, dt));
  S->travel += travel;
  S->inc++;
  S->r->increments++;
  CW_CALL(record(S, iters, cuts, 1));
  return 0;
}

/* Newton's iterates, to the caller's monitor with the stage and the increment tried. */
static void newton_seen(void *ctx, const cell_newton_iterate *it)
{
  const cell_stepper *S = ctx;
  S->hk->newton(S->hk->nctx, S->def->id, S->inc + 1, it);
}

/* The stepper of stage def on md, before its first increment or a resumed one. */
static int setup(cell_stepper *S, cell_model *md, const cell_stage_def *def,
                 const cell_stage_hooks *hk, cell_stage_record *r)
{
  memset(S, 0, sizeof *S);
  cell_linsolve_stats(md->ls, &S->ls0);
  S->t_asm0 = md->t_assembly;
  S->t0 = cell_clock();
  S->md = md;
  S->def = def;
  S->so = &def->step_opts;
  S->no = &def->newton_opts;
  S->hk = hk;
  if (hk && (hk->newton || hk->interrupted)) {
    S->no_seen = def->newton_opts;
    if (hk->newton) {
      S->no_seen.monitor = newton_seen;
      S->no_seen.mctx = S;
    }
    S->no_seen.interrupted = hk->interrupted;
    S->no_seen.ictx = hk->ictx;
    S->no = &S->no_seen;
  }
  S->r = r;
  S->p = def->driven;
  S->R = md->sc->radius;
  S->work = malloc((size_t)(4 * md->m->n_arc > 0 ? 4 * md->m->n_arc : 1) * sizeof(double));
  if (!S->work) return CW_ERROR(CW_ERR_MEM, "out of memory");
  return 0;
}

/* The stage's controls on the planes, the starting state recorded (row 0). */
static int begin(cell_stepper *S, cell_model *md, const cell_stage_def *def,
                 const cell_stage_hooks *hk, cell_stage_record *r)
{
  CW_CALL(setup(S, md, def, hk, r));
  /* an absent plane holds nothing */
  for (int q = 0; q < 2; q++) {
    md->pl[q].control = def->control[q];
    md->pl[q].force = 0;
    md->pl[q].unilateral = def->unilateral;
    if (def->control[q] == BC_ABSENT) memset(md->tied_c[q], 0, md->m->n_arc);
  }
  md->damage_on = def->damage;
  cell_model_revert(md);
  cell_linsolve_invalidate(md->ls); /* new controls: a new tangent */
  CW_CALL(cell_model_assemble(md, 0));
  S->F_start = cell_model_reaction(md, S->p);
  cell_arc_reset(&S->ac);
  CW_CALL(record(S, 0, 0, 0));
  r->ck.F_start[0] = cell_model_reaction(md, 0);
  r->ck.F_start[1] = cell_model_reaction(md, 1);
  cell_disp_start(&S->dc, S);
  return 0;
}

/* The stage's end: its reason, counters, checkpoint and final frame, the solver's
 * statistics. */
static int finish(cell_stepper *S)
{
  const cell_ls_stats *ls0 = &S->ls0;
  cell_model *md = S->md;
  cell_stage_record *r = S->r;
  S->end.tips = S->count[CELL_COUNT_CRACK_TIP];
  S->end.tips_lost = S->tips_lost;
  r->tip_shares = S->tips_lost;
  r->status = cell_stage_reason_stopped(S->end.reason);
  r->end = S->end.reason;
  cell_stage_end_text(&S->end, r->reason, sizeof r->reason);
  cell_stepper_event(S, CELL_EVENT_END, S->ac.on, 0, 0, r->reason);
  memcpy(r->counts, S->count, sizeof r->counts);
  r->iterations = S->total_iters;
  r->cuts = S->total_cuts;
  CW_CALL(cell_model_save(md, &r->ck));
  r->has_checkpoint = 1;
  /* a frame of the final state of every stage */
  CW_CALL(cell_record_add_frame(r, r->nrow - 1, md->nnode, md->ngp, md->u, md->sig, md->gp));
  cell_ls_stats ls1;
  cell_linsolve_stats(md->ls, &ls1);
  /* (a resumed stage's record holds the counters of its earlier runs) */
  r->factorizations += ls1.numeric - ls0->numeric;
  r->symbolic += ls1.symbolic - ls0->symbolic;
  r->t_factor += ls1.t_numeric - ls0->t_numeric + ls1.t_symbolic - ls0->t_symbolic;
  r->t_solve += ls1.t_solve - ls0->t_solve;
  r->t_assembly += md->t_assembly - S->t_asm0;
  r->t_wall += cell_clock() - S->t0;
  return 0;
}

static int run(cell_stepper *S, int resumed)
{
  if (!resumed && cell_end_begin(S)) return 0;
  for (;;) {
    /* a clean point: what a checkpoint saves, and one written if it is due */
    CW_CALL(cell_stepper_mark(S));
    CW_CALL(cell_stepper_save(S, 0));
    if (cell_end_loop(S)) return 0;
    if (cell_remedy_running_due(S)) {
      CW_CALL(cell_remedy_running(S));
      if (S->end.reason) return 0;
      continue;
    }
    cell_trial t;
    S->md->path_r = 0; /* the chord, unless the displacement control knows the path */
    CW_CALL(S->ac.on ? cell_arc_trial(&S->ac, S, &t) : cell_disp_trial(&S->dc, S, &t));
    S->inc_iters += t.nr.iterations;
    S->total_iters += t.nr.iterations;
    if (t.nr.reason == CELL_NEWTON_INTERRUPTED) {
      /* not the step's fault: no cut, no remedy; the committed state is the stage's end */
      cell_model_revert(S->md);
      cell_end_stop(S, CELL_REASON_INTERRUPTED, 0);
      return 0;
    }
    if (t.nr.reason != CELL_NEWTON_CONVERGED) {
      /* a failed trial: back to the committed state, a shorter step, and where the
       * control stalls the remedies (or the end) */
      CW_CALL(S->ac.on ? cell_remedy_arc(S, &t) : cell_remedy_disp(S, &t));
      if (S->end.reason) return 0;
      continue;
    }
    cell_verdict v;
    if (S->ac.on) CW_CALL(cell_arc_check(&S->ac, S, &t, &v));
    else v = cell_disp_check(&S->dc, S, &t);
    if (S->end.reason) return 0;
    if (v == CELL_VERDICT_RETRY || v == CELL_VERDICT_STUCK) continue;
    /* net travel on the arc: a snap-back takes some back */
    const int arc = S->ac.on;
    const double size = arc ? S->ac.dl : t.step;
    const double travel = arc ? S->def->dir * (S->md->pl[S->p].W - t.W0) : t.step;
    CW_CALL(cell_stepper_accept(S, travel, fabs(travel) / S->R, S->inc_iters, S->inc_cuts));
    S->inc_cuts_last = S->inc_cuts;
    S->inc_iters = S->inc_cuts = 0;
    if (arc && v == CELL_VERDICT_LANDED) {
      /* the force landing of a zero-force stage */
      if (++S->target >= S->def->n_targets) cell_end_stop(S, CELL_REASON_ZERO_FORCE_ARC, 0);
    } else if (arc) {
      if (S->def->end != CELL_END_PROBE || !cell_end_probe(S, CELL_PROBE_AFTER_ARC))
        cell_arc_adapt(&S->ac, S, t.nr.iterations);
    } else {
      CW_CALL(cell_disp_accepted(&S->dc, S, &t, v));
    }
    cell_stepper_event(S, v == CELL_VERDICT_LANDED ? CELL_EVENT_LANDED : CELL_EVENT_ACCEPT,
                       arc, size, t.nr.iterations, NULL);
    if (S->end.reason) return 0;
  }
}

/* The loop, and the stage's end; a stage stopped by a signal leaves its last clean point
 * as the checkpoint to resume from. */
static int run_to_end(cell_stepper *S, int resumed)
{
  CW_CALL(run(S, resumed));
  if (S->end.reason == CELL_REASON_INTERRUPTED) CW_CALL(cell_stepper_save(S, 1));
  return finish(S);
}

int cell_stage_run(cell_model *md, const cell_stage_def *def, const cell_stage_hooks *hk,
                   cell_stage_record *r)
{
  cell_stepper S;
  int rc = begin(&S, md, def, hk, r);
  if (!rc) rc = run_to_end(&S, 0);
  cell_stepper_free(&S);
  return rc;
}

int cell_stage_resume(cell_model *md, const cell_stage_def *def, const cell_stage_hooks *hk,
                      cell_stage_record *r, const cell_resume *rs)
{
  cell_stepper S;
  int rc = setup(&S, md, def, hk, r);
  if (!rc) rc = cell_stepper_restore(&S, rs);
  if (!rc) rc = run_to_end(&S, 1);
  cell_stepper_free(&S);
  return rc;
}
