/* stage.c -- stage definitions and the load-stepping driver (see stage.h). */
#include "stage.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>

#include "cw_err.h"
#include "newton.h"

/* ---- the driver ------------------------------------------------------------------------ */

typedef struct {
  cell_model *md;
  const cell_stage_def *def;
  double F_start;    /* reaction of the driven plane at the start */
  double travel;     /* |travel| of the driven plane in this stage */
  cell_path_memory mem; /* the path so far, for the arc's predictor */
  double Dmin;       /* cell_newton_opts.mechanism_D */
} drv;

/* Position control of the planes to Wt. */
static int solve_position(cell_model *md, const double Wt[2], double dt, double extrap,
                          const cell_newton_opts *no, cell_newton_result *res)
{
  cell_constraint c = {.kind = CELL_CON_POSITION, .dt = dt, .W_target = {Wt[0], Wt[1]},
                       .extrap = extrap};
  return cell_newton_solve(md, &c, no, res);
}

/* After a commit: the path memory follows (ok, the fracture-process growth). */
static void remember_commit(drv *s)
{
  s->mem.ok = 1;
  s->mem.upl = s->md->track_upl ? s->md->upl_sum : 0;
}

static double relative_density(cell_model *md)
{
  double Lx = cell_model_cell_size(md, BC_SIDE), Ly = cell_model_cell_size(md, BC_TOP);
  return cell_model_area(md) / (Lx * Ly);
}

/* The monotone stage quantity that landings aim at. */
static double stage_quantity(drv *s)
{
  cell_model *md = s->md;
  int nt;
  switch (s->def->end) {
  case CELL_END_RD: return relative_density(md);
  case CELL_END_CONTACT_RADIUS: return cell_model_contact_length(md, BC_TOP, &nt) / md->sc->radius;
  case CELL_END_ZERO_FORCE: return 1 - cell_model_reaction(md, s->def->driven) / s->F_start;
  default: return 0;
  }
}

static double landing_tol(const drv *s)
{
  /* RD to 1e-6 (absolute), the contact radius to 1e-6 R, force fractions to 1e-6 of
   * the starting force (SPEC 6) */
  (void)s;
  return 1e-6;
}

static void fill_row(drv *s, cell_stage_record *r, int inc, int iters, int cuts, double t_run0,
                     double *row)
{
  cell_model *md = s->md;
  int nt_top, nt_side;
  row[CELL_H_INCREMENT] = inc;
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
  row[CELL_H_WALL] = cell_clock() - t_run0;
  (void)r;
}

static int record_state(drv *s, cell_stage_record *r, int inc, int iters, int cuts,
                        double t_run0, double *row, double *work)
{
  cell_model *md = s->md;
  int n = md->m->n_arc;
  fill_row(s, r, inc, iters, cuts, t_run0, row);
  double *tx = work, *tp = work + n, *sy = work + 2 * n, *sp = work + 3 * n;
  cell_model_profile(md, BC_TOP, tx, tp);
  cell_model_profile(md, BC_SIDE, sy, sp);
  CW_CALL(cell_record_add_row(r, row, tx, tp, sy, sp));
  int every = md->sc->frames_every;
  if (every > 0 && inc > 0 && inc % every == 0)
    CW_CALL(cell_record_add_frame(r, r->nrow - 1, md->nnode, md->ngp, md->u, md->sig, md->gp));
  return 0;
}

/* Switch a probe to arc-length control: the driven plane becomes force controlled at its
 * current reaction, which is the load parameter from now on; the arc length starts from
 * the size of the last accepted increment. */
static void start_arc(cell_model *md, int p, int *arc, double *dl, double *dl_min, double *dl_max)
{
  cell_model_revert(md);
  int nt;
  cell_model_assemble(md, 0);
  md->pl[p].force = cell_model_reaction(md, p);
  cell_model_contact_length(md, p, &nt);
  md->pl[p].control = BC_FORCE;
  cell_model_impose(md);
  cell_linsolve_invalidate(md->ls);
  double n2 = 0;
  for (int d = 0; d < md->ndof; d++) n2 += md->du[d] * md->du[d];
  for (int q = 0; q < 2; q++) n2 += md->dW[q] * md->dW[q];
  *dl = sqrt(n2);
  if (!(*dl > 0)) *dl = 1e-4 * md->sc->radius;
  /* fracture-process control (a damaging layer): an element fails after a plastic
   * displacement of ln(1/(1 - dmax)) G / sigma_y; begin with 5 % of that per increment */
  if (md->damage_on)
    *dl = 0.05 * log(1 / (1 - md->sc->dmax)) * md->sc->G_over * md->sc->radius;
  *dl_min = 1e-4 * *dl;
  *dl_max = 1000 * *dl; /* the Newton iterations limit it */
  *arc = 1;
}

/* A crack jump (see the caller): the planes move to W_jump with the layer's damage made
 * viscous (time mu = 1, first pseudo-time step mu/8: the damage lags, the softening that
 * stalled the rate-independent step is eight times gentler), then relaxation increments
 * at these fixed planes, pseudo-time steps doubling, each committed and recorded, until
 * the damage lags its rate-independent value D by at most 1e-6 at every point: the
 * equilibrium of the rate-independent problem with the crack arrested.  Returns 0 when
 * the crack arrested, 1 when the relaxation failed (the state is the last committed
 * one), negative on error. */
static int relax_jump(drv *s, cell_stage_record *r, int *inc, const double W_jump[2],
                      double t_run0, double *row, double *work, const cell_newton_opts *no,
                      cell_progress_fn progress, void *pctx, int *total_iters)
{
  cell_model *md = s->md;
  const int p = s->def->driven;
  const double mu0 = md->mat_layer.viscosity, mu = 1;
  md->mat_layer.viscosity = mu;
  double dt = mu / 8;
  int rc = 1, moved = 0;
  for (int k = 0; k < 60; k++) {
    double Wt[2] = {md->W_c[0], md->W_c[1]};
    if (!moved) Wt[p] = W_jump[p];
    const double W0 = md->W_c[p];
    cell_newton_result nr;
    int e = solve_position(md, Wt, dt, 0, no, &nr);
    const int it = nr.iterations;
    if (e < 0) {
      md->mat_layer.viscosity = mu0;
      return e;
    }
    *total_iters += it;
    if (nr.reason != CELL_NEWTON_CONVERGED) {
      cell_model_revert(md);
      dt /= 4;
      if (dt < 1e-6 * mu) break;
      continue;
    }
    double dD = 0;
    for (int g = 0; g < md->ngp; g++) dD = fmax(dD, md->gpt[g].Dv - md->gp[g].Dv);
    cell_model_commit(md, 0);
    remember_commit(s);
    s->travel += s->def->dir * (md->W_c[p] - W0);
    moved = 1;
    (*inc)++;
    r->increments++;
    CW_CALL(record_state(s, r, *inc, it, 0, t_run0, row, work));
    if (progress) progress(pctx, r, row);
    /* backward Euler: D - Dv = (mu / dt) (Dv - Dv_old) at the new state, the lag that
     * remains */
    if (mu / dt * dD <= 1e-6) {
      rc = 0;
      break;
    }
    dt *= 2;
  }
  md->mat_layer.viscosity = mu0;
  /* the relaxation increments do not continue a loading path */
  s->mem.ok = 0;
  s->mem.upl = 0;
  return rc;
}

/* A stall at a crack tip, failing one element (see cell_model_fail_crack_tip; at node, or
 * anywhere on the arc for node < 0): counts them and sums their 1 - D.  There are at most
 * as many as layer elements.  Returns 1 when an element failed, 0 when none could,
 * negative on error. */
static int crack_tip(drv *s, int node, int *tips, double *lost)
{
  cell_model *md = s->md;
  double Df = 0;
  int rc = cell_model_fail_crack_tip(md, node, s->Dmin, &Df);
  if (rc <= 0) return rc;
  (*tips)++;
  *lost += 1 - Df;
  return 1;
}

/* A stall at a crack tip where Newton may have recognized a mechanism: the element fails
 * at that node (mech >= 0), else at any node held only by damaged elements. */
static int crack_tip_at(drv *s, int mech, int *tips, double *lost)
{
  int rc = mech >= 0 ? crack_tip(s, mech, tips, lost) : 0;
  return rc ? rc : crack_tip(s, -1, tips, lost);
}

/* A failed arc-length increment: back to the committed state and its force, a shorter
 * arc.  Returns 1 when the arc has become shorter than its minimum. */
static int arc_cut(cell_model *md, int p, double lam_n, double cut, double *dl, double dl_min,
                   int *inc_cuts, int *total_cuts)
{
  cell_model_revert(md);
  md->pl[p].force = lam_n;
  (*inc_cuts)++;
  (*total_cuts)++;
  *dl *= cut;
  return *dl < dl_min;
}

/* Accept the trial as an increment: commit it (dt = |travel| / R), add the travel of the
 * driven plane (signed along the stage's direction), record the history row and report
 * progress. */
typedef struct {
  int *inc, *inc_iters, *inc_cuts, *inc_cuts_last;
  double t_run0, *row, *work;
  cell_progress_fn progress;
  void *pctx;
} acc_ctx;

static int accept_increment(drv *s, cell_stage_record *r, const acc_ctx *a, double travel)
{
  cell_model_commit(s->md, fabs(travel) / s->md->sc->radius);
  remember_commit(s);
  s->travel += travel;
  (*a->inc)++;
  r->increments++;
  CW_CALL(record_state(s, r, *a->inc, *a->inc_iters, *a->inc_cuts, a->t_run0, a->row, a->work));
  if (a->progress) a->progress(a->pctx, r, a->row);
  *a->inc_cuts_last = *a->inc_cuts;
  *a->inc_iters = *a->inc_cuts = 0;
  return 0;
}

int cell_stage_run(cell_model *md, const cell_stage_def *def, cell_stage_record *r,
                   double t_run0, cell_progress_fn progress, void *pctx,
                   int (*interrupted)(void *), void *ictx)
{
  const cell_scene *sc = md->sc;
  const double R = sc->radius;
  const int p = def->driven;
  const cell_newton_opts no = cell_newton_opts_default(sc);
  drv s = {.md = md, .def = def, .Dmin = no.mechanism_D};
  cell_ls_stats ls0;
  cell_linsolve_stats(md->ls, &ls0);
  double t_asm0 = md->t_assembly, t_stage0 = cell_clock();

  /* controls of the stage; an absent plane holds nothing */
  for (int q = 0; q < 2; q++) {
    md->pl[q].control = def->control[q];
    md->pl[q].force = 0;
    md->pl[q].unilateral = def->unilateral;
    if (def->control[q] == BC_ABSENT) {
      memset(md->tied_c[q], 0, md->m->n_arc);
    }
  }
  md->damage_on = def->damage;
  cell_model_revert(md);
  cell_linsolve_invalidate(md->ls); /* new controls: a new tangent */

  /* the starting state: reactions and row 0 */
  int rc = cell_model_assemble(md, 0);
  if (rc < 0) return rc;
  s.F_start = cell_model_reaction(md, p);
  double row[CELL_H_NCOL], work[4 * md->m->n_arc > 0 ? 4 * md->m->n_arc : 1];
  CW_CALL(record_state(&s, r, 0, 0, 0, t_run0, row, work));
  r->ck.F_start[0] = cell_model_reaction(md, 0);
  r->ck.F_start[1] = cell_model_reaction(md, 1);

  const double h0 = def->step, hmin = sc->min_step * h0, hmax = sc->max_step * h0;
  double h = h0;
  int inc = 0, target = 0, total_cuts = 0, total_iters = 0;
  int status = 0;
  char reason[256] = "";
  int tips = 0;         /* crack-tip elements failed at stalls ... */
  double tips_lost = 0; /* ... and the sum of their 1 - D */
  double phi_c = stage_quantity(&s);
  if (def->end == CELL_END_ZERO_FORCE && !(fabs(s.F_start) > 0)) {
    status = 0;
    snprintf(reason, sizeof reason, "the driven plane carried no load at the start");
    goto done;
  }
  /* skip targets already passed (a restart, or a list that starts below the state) */
  while (def->end != CELL_END_PROBE && target < def->n_targets &&
         phi_c >= def->targets[target] - landing_tol(&s))
    target++;
  if (def->end != CELL_END_PROBE && target >= def->n_targets) {
    snprintf(reason, sizeof reason, "target already reached at the start");
    goto done;
  }

  /* landing bracket: the smallest travel known to overshoot the target */
  int have_hi = 0, short_count = 0;
  double W_hi = 0, phi_hi = 0;
  double phi_prev = phi_c, dW_prev = 0; /* last accepted step, for aiming */
  double dW_last = 0;                   /* last accepted step, for the predictor */
  double peak = 0, Tprev = 0;
  int inc_cuts = 0, inc_iters = 0, inc_cuts_last = 0;
  int arc = 0;                 /* arc-length mode (probes past the peak) */
  double jumped = 0;           /* a landing across a jump of the stage quantity */
  int arc_fallbacks = 0;       /* returns from the arc to displacement control */
  int jumps = 0;               /* crack jumps resolved by relaxation */
  const acc_ctx acc = {&inc, &inc_iters, &inc_cuts, &inc_cuts_last, t_run0, row, work,
                       progress, pctx};
  double dl = 0, dl_min = 0, dl_max = 0;

  for (;;) {
    if (interrupted && interrupted(ictx)) {
      status = 1;
      snprintf(reason, sizeof reason, "interrupted (signal) after increment %d", inc);
      break;
    }
    if (inc >= sc->max_increments) {
      status = 1;
      snprintf(reason, sizeof reason, "maximum number of increments (%d) reached", sc->max_increments);
      break;
    }
    /* --- past the peak of a probe: arc-length increments --- */
    if (arc) {
      int nt;
      cell_model_contact_length(md, p, &nt);
      if (nt == 0) {
        snprintf(reason, sizeof reason, "contact with the driven plane lost");
        break;
      }
      const double lam_n = md->pl[p].force, W0 = md->W_c[p];
      /* the force change of the last increment, for the arc-length predictor */
      const int fcol = p == BC_TOP ? CELL_H_FY : CELL_H_FX;
      s.mem.dlam = r->nrow >= 2 ? r->rows[(size_t)(r->nrow - 1) * CELL_H_NCOL + fcol] -
                                      r->rows[(size_t)(r->nrow - 2) * CELL_H_NCOL + fcol]
                                : 0;
      cell_constraint con = {.kind = md->damage_on ? CELL_CON_PROCESS : CELL_CON_ARC,
                             .plane = p, .dl = dl, .dir = def->dir, .mem = &s.mem};
      cell_newton_result nr;
      char why[160];
      rc = cell_newton_solve(md, &con, &no, &nr);
      if (rc < 0) return rc;
      int iters = nr.iterations;
      inc_iters += iters;
      total_iters += iters;
      if (nr.reason != CELL_NEWTON_CONVERGED) {
        if (arc_cut(md, p, lam_n, sc->step_cut, &dl, dl_min, &inc_cuts, &total_cuts)) {
          /* the arc and displacement control both stall: a crack-tip node held only by
           * softening elements (see cell_model_fail_crack_tip; the mechanism's, where
           * Newton recognized one) */
          if (arc_fallbacks >= 3 && md->damage_on) {
            rc = crack_tip_at(&s, nr.mech_node, &tips, &tips_lost);
            if (rc < 0) return rc;
            if (rc) arc_fallbacks = 0;
          }
          if (arc_fallbacks < 3) {
            /* the arc cannot go on from here (an element near inversion, a plateau):
             * back to displacement control, which may pass where the arc cannot; it
             * hands over to the arc again only when it stalls itself */
            arc_fallbacks++;
            arc = 0;
            md->pl[p].control = BC_POSITION;
            md->pl[p].force = 0;
            cell_model_revert(md);
            cell_linsolve_invalidate(md->ls);
            h = h0;
            continue;
          }
          status = 1;
          snprintf(reason, sizeof reason,
                   "arc length: no convergence at the minimum arc length after increment %d: %s",
                   inc, cell_newton_result_text(&nr, why, sizeof why));
          break;
        }
        continue;
      }
      if (def->end == CELL_END_ZERO_FORCE) {
        /* a zero-force stage followed by arc length: the load parameter is the force of
         * the driven plane itself.  When it passes the next target force (a fraction of
         * the starting load, finally zero), that force is prescribed for one increment
         * from the committed state: the landing is exact. */
        const double F_t = (1 - def->targets[target]) * s.F_start;
        const double lam = md->pl[p].force;
        if ((lam - F_t) * (lam_n - F_t) <= 0 && lam != lam_n) {
          cell_model_revert(md);
          md->pl[p].force = F_t;
          double Wt[2] = {md->W_c[0], md->W_c[1]};
          rc = solve_position(md, Wt, 0, 0, &no, &nr);
          if (rc < 0) return rc;
          const int it2 = nr.iterations;
          inc_iters += it2;
          total_iters += it2;
          if (nr.reason != CELL_NEWTON_CONVERGED) {
            /* the force step fails (a snap past the target): a shorter arc */
            if (arc_cut(md, p, lam_n, sc->step_cut, &dl, dl_min, &inc_cuts, &total_cuts)) {
              status = 1;
              snprintf(reason, sizeof reason,
                       "arc length: cannot land on the force %.6g after increment %d: %s", F_t,
                       inc, cell_newton_result_text(&nr, why, sizeof why));
              break;
            }
            continue;
          }
          CW_CALL(accept_increment(&s, r, &acc, def->dir * (md->pl[p].W - W0)));
          if (++target >= def->n_targets) {
            snprintf(reason, sizeof reason,
                     "reaction of the driven plane reached zero (past a snap by arc length)");
            break;
          }
          continue;
        }
      }
      double dW = md->pl[p].W - W0;
      if (fabs(dW) <= 1e-14 * R && fabs(md->pl[p].force - lam_n) <= 1e-14 * fabs(s.F_start + lam_n)) {
        /* an arc that moves nothing is stuck: back to displacement control */
        cell_model_revert(md);
        md->pl[p].force = 0;
        md->pl[p].control = BC_POSITION;
        cell_model_revert(md);
        cell_linsolve_invalidate(md->ls);
        arc = 0;
        arc_fallbacks++;
        h = h0;
        if (arc_fallbacks > 3) {
          status = 1;
          snprintf(reason, sizeof reason, "arc length stuck after increment %d", inc);
          break;
        }
        continue;
      }
      /* net travel: a snap-back takes some back */
      CW_CALL(accept_increment(&s, r, &acc, def->dir * dW));
      double T = -row[p == BC_TOP ? CELL_H_FY : CELL_H_FX];
      if (T > peak) peak = T;
      if (def->end == CELL_END_PROBE && peak > 0 && T < sc->probe_drop * peak) {
        snprintf(reason, sizeof reason, "force dropped below %g of the peak", sc->probe_drop);
        break;
      }
      if (def->end == CELL_END_PROBE && s.travel >= sc->probe_max_travel * R * (1 - 1e-12)) {
        snprintf(reason, sizeof reason, "maximum probe travel (%g R) reached", sc->probe_max_travel);
        break;
      }
      /* the path past a peak is followed more cautiously than a monotone loading: the
       * arc grows only on quick convergence (half the target) */
      if (iters <= sc->target_iterations / 2 && !inc_cuts_last) dl = fmin(dl * sc->step_growth, dl_max);
      else if (iters > sc->target_iterations) dl *= 0.6;
      continue;
    }

    /* --- choose the travel of this increment --- */
    double step = h;
    const double Wc = md->W_c[p];
    if (def->end == CELL_END_PROBE) {
      double left = sc->probe_max_travel * R - s.travel;
      if (step > left) step = left;
    } else {
      double tgt = def->targets[target];
      if (have_hi) {
        /* regula falsi inside the bracket [committed, hi] (Illinois on a repeated side),
         * bisection when the overshoot carries no usable value */
        double span = fabs(W_hi - Wc);
        double frac = 0.5;
        if (phi_hi > phi_c && isfinite(phi_hi)) frac = (tgt - phi_c) / (phi_hi - phi_c);
        if (!(frac > 0.02)) frac = 0.02;
        if (frac > 0.98) frac = 0.98;
        /* regula falsi that keeps landing short of the target (a curved or jumping
         * quantity) halves the bracket instead: at most a few dozen trials per landing */
        if (short_count >= 2) frac = 0.5;
        step = frac * span;
      } else if (dW_prev > 0 && phi_c > phi_prev) {
        /* aim: extrapolate the quantity linearly from the last step to the target */
        double aim = (tgt - phi_c) / ((phi_c - phi_prev) / dW_prev);
        if (aim > 0 && aim < step) step = aim * (1 + 1e-3);
      }
    }
    double Wt[2] = {md->W_c[0], md->W_c[1]};
    Wt[p] = Wc + def->dir * step;

    /* extrapolate the last accepted increment to this step's size */
    double extrap = dW_last > 0 ? step / dW_last : 0;
    if (extrap > 2) extrap = 2;
    cell_newton_result nr;
    rc = solve_position(md, Wt, step / R, extrap, &no, &nr);
    if (rc < 0) return rc;
    const int iters = nr.iterations;
    inc_iters += iters;
    total_iters += iters;
    if (nr.reason != CELL_NEWTON_CONVERGED) {
      /* the diagnosis, should the stage stop here (the remedies below solve again) */
      char why[160];
      cell_newton_result_text(&nr, why, sizeof why);
      cell_model_revert(md);
      inc_cuts++;
      total_cuts++;
      h = fmin(h, step) * sc->step_cut;
      /* a failed trial says nothing about the target: forget the bracket and approach
       * again with the smaller step */
      have_hi = 0;
      const int stall = (def->end == CELL_END_ZERO_FORCE || def->end == CELL_END_PROBE) &&
                        md->damage_on && h < h0 / 8;
      int tip = 0;
      /* the node of a mechanism the stalled Newton recognized, if any */
      const int mech = nr.mech_node;
      if (stall && jumps >= 200 && mech >= 0)
        /* a stall on a mechanism at a crack-tip node held only by softening elements
         * (cell_model_fail_crack_tip) once the jumps are spent: the crack advances by one
         * element */
        tip = crack_tip(&s, mech, &tips, &tips_lost);
      if (stall && jumps < 200) {
        /* a contact edge that cracks open unstably (unloading, ejection, a probe): the
         * crack jumps (dynamically, in the real compact) at the plane position where
         * displacement control stalls.  The jump is resolved there (relax_jump): the
         * stalled move taken with viscous damage, then relaxed at the fixed planes until
         * the damage catches up -- the new equilibrium of the rate-independent problem
         * with the crack arrested. */
        jumps++;
        double Wj[2] = {md->W_c[0], md->W_c[1]};
        Wj[p] = Wc + def->dir * h;
        int rr = relax_jump(&s, r, &inc, Wj, t_run0, row, work, &no, progress, pctx, &total_iters);
        if (rr < 0) return rr;
        if (rr == 0) {
          /* on from the arrested state; no aiming across the jump */
          h = h0;
          phi_prev = phi_c = stage_quantity(&s);
          dW_prev = dW_last = 0;
          if (def->end == CELL_END_PROBE) {
            double T = -row[p == BC_TOP ? CELL_H_FY : CELL_H_FX];
            if (T > peak) peak = T;
            if (peak > 0 && T < sc->probe_drop * peak) {
              snprintf(reason, sizeof reason, "force dropped below %g of the peak (in a crack jump)",
                       sc->probe_drop);
              break;
            }
            Tprev = T;
          } else if (phi_c > def->targets[target] + landing_tol(&s)) {
            /* the jump carried the stage past its target: met there, not to tolerance */
            jumped = phi_c - def->targets[target];
            while (target < def->n_targets && phi_c > def->targets[target] + landing_tol(&s)) target++;
            if (target >= def->n_targets) {
              snprintf(reason, sizeof reason,
                       "reaction of the driven plane reached zero in a crack jump (passed by %.3g)",
                       jumped);
              break;
            }
          }
          continue;
        }
        /* the relaxation fails too, even with the damage frozen: a crack-tip node held
         * only by softening elements (the mechanism's, where Newton recognized one); the
         * crack advances by one element */
        tip = crack_tip_at(&s, mech, &tips, &tips_lost);
      }
      if (tip < 0) return tip;
      if (tip) {
        h = h0;
        phi_prev = phi_c = stage_quantity(&s);
        dW_prev = dW_last = 0;
        continue;
      }
      if (((def->end == CELL_END_PROBE && peak > 0) ||
           (def->end == CELL_END_ZERO_FORCE && md->damage_on)) && h < h0 / 8) {
        /* displacement control stalls past a limit point (softening, snap-back; in
         * unloading or ejection, a contact edge that cracks open): follow the path by arc
         * length from here on */
        start_arc(md, p, &arc, &dl, &dl_min, &dl_max);
        continue;
      }
      if (h < hmin) {
        status = 1;
        snprintf(reason, sizeof reason,
                 "no convergence at the minimum step (%.3g R) after increment %d: %s", hmin / R,
                 inc, why);
        break;
      }
      continue;
    }

    /* --- landing checks --- */
    double phi = stage_quantity(&s);
    int landed = 0;
    if (def->end != CELL_END_PROBE) {
      double tgt = def->targets[target], tol = landing_tol(&s);
      int lost = 0;
      if (def->end == CELL_END_ZERO_FORCE) {
        int nt;
        cell_model_contact_length(md, p, &nt);
        lost = nt == 0; /* past the contact loss: the force is exactly 0 there */
      }
      int bracket_tiny = have_hi && fabs(W_hi - Wc) <= 1e-10 * R;
      if ((phi > tgt + tol || lost) && !bracket_tiny) {
        /* overshoot: keep it as the bracket's far end and retry from the committed state */
        W_hi = Wc + def->dir * step;
        phi_hi = lost ? NAN : phi;
        have_hi = 1;
        short_count = 0;
        cell_model_revert(md);
        continue;
      }
      if (have_hi) short_count++; /* accepted inside the bracket, short of the target */
      landed = fabs(phi - tgt) <= tol || lost || bracket_tiny;
      /* the bracket collapsed on a jump of the quantity (an element failing, a contact
       * lost): the target is crossed there, but not met to its tolerance; say so */
      if (bracket_tiny && !(fabs(phi - tgt) <= tol || lost))
        jumped = fabs(phi - tgt);
    }

    /* --- accept the increment --- */
    CW_CALL(accept_increment(&s, r, &acc, step));
    phi_prev = phi_c;
    phi_c = phi;
    dW_prev = step;
    dW_last = step;

    if (landed) {
      have_hi = 0;
      target++;
      if (target < def->n_targets) jumped = 0; /* reported for the final target only */
      /* a landing may pass the next targets too (they lie within its tolerance) */
      while (target < def->n_targets - 1 && phi >= def->targets[target] - landing_tol(&s)) target++;
      if (target >= def->n_targets) {
        snprintf(reason, sizeof reason, "%s",
                 def->end == CELL_END_RD                ? "target relative density reached"
                 : def->end == CELL_END_CONTACT_RADIUS ? "target contact radius reached"
                                                        : "reaction of the driven plane reached zero");
        if (jumped > 0)
          snprintf(reason + strlen(reason), sizeof reason - strlen(reason),
                   " (across a jump: the target is bracketed to 1e-10 R but missed by %.3g)",
                   jumped);
        break;
      }
      dW_prev = 0; /* do not aim across a landing */
    }

    if (def->end == CELL_END_PROBE) {
      double T = -row[p == BC_TOP ? CELL_H_FY : CELL_H_FX]; /* tension positive */
      int nt = (int)row[p == BC_TOP ? CELL_H_TIED_TOP : CELL_H_TIED_SIDE];
      if (T > peak) peak = T;
      if (nt == 0) {
        snprintf(reason, sizeof reason, "contact with the driven plane lost");
        break;
      }
      if (peak > 0 && T < Tprev && T < sc->probe_drop * peak) {
        snprintf(reason, sizeof reason, "force dropped below %g of the peak", sc->probe_drop);
        break;
      }
      if (s.travel >= sc->probe_max_travel * R * (1 - 1e-12)) {
        snprintf(reason, sizeof reason, "maximum probe travel (%g R) reached", sc->probe_max_travel);
        break;
      }
      /* past the peak the force falls; what follows (a crack running along the
       * contact) may snap back, which only arc length can follow */
      if (peak > 0 && T < Tprev && sc->probe_arclength && !arc_fallbacks) {
        Tprev = T;
        start_arc(md, p, &arc, &dl, &dl_min, &dl_max);
        continue;
      }
      Tprev = T;
    }

    /* --- step size for the next increment --- */
    /* probes (damage, a peak ahead) grow on quick convergence only: half the target */
    const int tgt_it = def->end == CELL_END_PROBE ? sc->target_iterations / 2 : sc->target_iterations;
    if (iters <= tgt_it && !inc_cuts_last) h = fmin(h * sc->step_growth, hmax);
    else if (iters > tgt_it + 3) h *= 0.6;
    if (md->step_factor < 1) h *= fmax(md->step_factor, 0.25);
    if (h < hmin) h = hmin;
  }

done:
  r->status = status;
  if (tips > 0)
    snprintf(reason + strlen(reason), sizeof reason - strlen(reason),
             "; %d crack-tip element%s failed at stalls (sum of 1 - D: %.3g)", tips,
             tips > 1 ? "s" : "", tips_lost);
  snprintf(r->reason, sizeof r->reason, "%s", reason);
  r->iterations = total_iters;
  r->cuts = total_cuts;
  CW_CALL(cell_model_save(md, &r->ck));
  r->has_checkpoint = 1;
  /* a frame of the final state of every stage */
  CW_CALL(cell_record_add_frame(r, r->nrow - 1, md->nnode, md->ngp, md->u, md->sig, md->gp));
  cell_ls_stats ls1;
  cell_linsolve_stats(md->ls, &ls1);
  r->factorizations = ls1.numeric - ls0.numeric;
  r->symbolic = ls1.symbolic - ls0.symbolic;
  r->t_factor = ls1.t_numeric - ls0.t_numeric + ls1.t_symbolic - ls0.t_symbolic;
  r->t_solve = ls1.t_solve - ls0.t_solve;
  r->t_assembly = md->t_assembly - t_asm0;
  r->t_wall = cell_clock() - t_stage0;
  return 0;
}
