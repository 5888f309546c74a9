/* stage_resume.c -- a running stage saved between two increments and continued from there
 * (issue 13: a kill must not lose a probe that ran for 15 minutes; see step_impl.h).
 *
 * What a stage carries from one increment to the next, beyond the model's committed state
 * (the checkpoint of record.h): the stepper's scalars and its controls' (FIELDS below),
 * the last committed increment (the extrapolating predictor's, and the arc's direction),
 * the planes' controls, and the linear solver's state -- whether the next system reuses
 * the last factorization, and that factorization, rebuilt from the values it factorized.
 * With all of it a resumed stage repeats the uninterrupted one bit for bit: the step
 * control reacts to Newton's iteration counts, so a resumed stage that only came close
 * would take other steps and end elsewhere, by the step error (about 1e-4 here), not by
 * round-off.  tests/cell/test_resume.c holds that to exact equality. */
#include <math.h>
#include <stdio.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "step_impl.h"

typedef struct {
  const char *name;
  size_t off;
  char type; /* 'd' double, 'i' int */
} step_field;

/* The fields, once: FIELDS (where and what) and NAMES (the file's attribute names, the
 * fields as written in C) are made from this list. */
#define STEP_FIELDS(D, I)                                                                    \
  D(F_start) D(travel) I(inc) I(target) D(jumped) D(peak) D(Tprev) I(inc_iters) I(inc_cuts)   \
  I(inc_cuts_last) I(total_iters) I(total_cuts) I(count[0]) I(count[1]) I(count[2])          \
  I(count[3]) I(count[4]) D(tips_lost)                                                        \
  D(dc.h0) D(dc.hmin) D(dc.hmax) D(dc.h) I(dc.have_hi) I(dc.short_count) D(dc.W_hi)          \
  D(dc.phi_hi) D(dc.phi_prev) D(dc.phi_c) D(dc.dW_prev) D(dc.dW_last) I(dc.jumps)            \
  I(dc.restarted) I(ac.on) D(ac.dl) D(ac.dl_min) D(ac.dl_max) I(ac.fallbacks) I(ac.mem.ok)   \
  D(ac.mem.upl) D(ac.mem.dlam) D(ac.F[0]) D(ac.F[1]) I(ac.nF)
#define FD(f) {#f, offsetof(cell_stepper, f), 'd'},
#define FI(f) {#f, offsetof(cell_stepper, f), 'i'},
#define FN(f) #f,
static const step_field FIELDS[] = {STEP_FIELDS(FD, FI)};
static const char *const NAMES[] = {STEP_FIELDS(FN, FN)};
#undef FD
#undef FI
#undef FN
_Static_assert(sizeof FIELDS / sizeof FIELDS[0] == CELL_STEP_NFIELD, "CELL_STEP_NFIELD");
_Static_assert(CELL_COUNT_N == 5, "FIELDS lists every stepper count");

static const char *const *field_names(void) { return NAMES; }

const char *const *cell_stage_resume_fields(int *n)
{
  *n = CELL_STEP_NFIELD;
  return NAMES;
}

/* The mark's value of field `name` (one of FIELDS). */
static double mark_value(const cell_mark *k, const char *name)
{
  for (int i = 0; i < CELL_STEP_NFIELD; i++)
    if (!strcmp(FIELDS[i].name, name)) return k->values[i];
  return NAN;
}

static void get_fields(const cell_stepper *S, double *v)
{
  const char *base = (const char *)S;
  for (int i = 0; i < CELL_STEP_NFIELD; i++)
    v[i] = FIELDS[i].type == 'd' ? *(const double *)(base + FIELDS[i].off)
                                 : *(const int *)(base + FIELDS[i].off);
}

static int set_fields(cell_stepper *S, const double *v)
{
  char *base = (char *)S;
  for (int i = 0; i < CELL_STEP_NFIELD; i++) {
    if (FIELDS[i].type == 'd') {
      *(double *)(base + FIELDS[i].off) = v[i];
      continue;
    }
    CW_CHECK(v[i] == floor(v[i]) && fabs(v[i]) < 1e9, CW_ERR_INPUT,
             "checkpoint: the stepper's %s = %g is not an integer", FIELDS[i].name, v[i]);
    *(int *)(base + FIELDS[i].off) = (int)v[i];
  }
  return 0;
}

static int copy_values(double **dst, const double *src, int n)
{
  if (!*dst && !(*dst = malloc((size_t)(n > 0 ? n : 1) * sizeof(double))))
    return CW_ERROR(CW_ERR_MEM, "out of memory (%d matrix values)", n);
  memcpy(*dst, src, (size_t)n * sizeof(double));
  return 0;
}

int cell_stepper_mark(cell_stepper *S)
{
  cell_model *md = S->md;
  cell_mark *k = &S->mark;
  if (!S->hk || !S->hk->checkpoint) return 0;
  k->valid = 1;
  k->n_commit = md->n_commit;
  get_fields(S, k->values);
  for (int p = 0; p < 2; p++) {
    k->control[p] = md->pl[p].control;
    k->unilateral[p] = md->pl[p].unilateral;
    k->force[p] = md->pl[p].force;
  }
  cell_ls_state ls;
  cell_ls_stats st;
  CW_CALL(cell_linsolve_get_state(md->ls, &ls));
  cell_linsolve_stats(md->ls, &st);
  k->have_factor = ls.have_factor;
  k->use_lu = ls.use_lu;
  k->chol_failures = ls.chol_failures;
  k->nnz = ls.nnz;
  /* the values change only with a factorization (analysis): copied only then */
  if (st.numeric != k->numeric || !k->has_factor_values != !ls.factor_values) {
    k->has_factor_values = ls.factor_values != NULL;
    if (ls.factor_values) CW_CALL(copy_values(&k->factor_values, ls.factor_values, ls.nnz));
    k->numeric = st.numeric;
  }
  if (st.symbolic != k->symbolic || !k->has_symbolic_values != !ls.symbolic_values) {
    k->has_symbolic_values = ls.symbolic_values != NULL;
    if (ls.symbolic_values) CW_CALL(copy_values(&k->symbolic_values, ls.symbolic_values, ls.nnz));
    k->symbolic = st.symbolic;
  }
  k->factorizations = st.numeric - S->ls0.numeric;
  k->nsymbolic = st.symbolic - S->ls0.symbolic;
  k->t_factor = st.t_numeric - S->ls0.t_numeric + st.t_symbolic - S->ls0.t_symbolic;
  k->t_solve = st.t_solve - S->ls0.t_solve;
  k->t_assembly = md->t_assembly - S->t_asm0;
  k->clock = cell_clock();
  k->t_wall = k->clock - S->t0;
  return 0;
}

/* The checkpoint of the mark: the record with the mark's counters and the committed state,
 * and the rest in S->rs. */
static int hand_over(cell_stepper *S)
{
  cell_model *md = S->md;
  const cell_mark *k = &S->mark;
  cell_stage_record *r = S->r;
  cell_resume *rs = &S->rs;
  if (!rs->values) {
    rs->values = malloc(CELL_STEP_NFIELD * sizeof(double));
    rs->du = malloc((size_t)(md->ndof > 0 ? md->ndof : 1) * sizeof(double));
    if (!rs->values || !rs->du) return CW_ERROR(CW_ERR_MEM, "out of memory (a checkpoint)");
  }
  rs->nfield = CELL_STEP_NFIELD;
  rs->names = field_names();
  memcpy(rs->values, k->values, sizeof k->values);
  rs->ndof = md->ndof;
  memcpy(rs->du, md->du, (size_t)md->ndof * sizeof(double));
  for (int p = 0; p < 2; p++) {
    rs->dW[p] = md->dW[p];
    rs->control[p] = k->control[p];
    rs->unilateral[p] = k->unilateral[p];
    rs->force[p] = k->force[p];
  }
  rs->inc_deqps = md->inc_deqps;
  rs->have_factor = k->have_factor;
  rs->use_lu = k->use_lu;
  rs->chol_failures = k->chol_failures;
  rs->nnz = k->nnz;
  free(rs->factor_values);
  free(rs->symbolic_values);
  rs->factor_values = rs->symbolic_values = NULL;
  if (k->has_factor_values) CW_CALL(copy_values(&rs->factor_values, k->factor_values, k->nnz));
  if (k->has_symbolic_values)
    CW_CALL(copy_values(&rs->symbolic_values, k->symbolic_values, k->nnz));
  rs->wall = k->clock - S->hk->t_run0;
  CW_CALL(cell_model_save(md, &r->ck));
  /* the record as it was at the mark; its counters are the stage's so far (r holds those
   * of an earlier run of it, when resumed) */
  cell_stage_record saved = *r;
  r->has_checkpoint = 1;
  r->status = 1;
  r->end = CELL_REASON_NONE;
  snprintf(r->reason, sizeof r->reason, "running: checkpoint after increment %d",
           (int)mark_value(k, "inc"));
  for (int c = 0; c < CELL_COUNT_N; c++) {
    char nm[24];
    snprintf(nm, sizeof nm, "count[%d]", c);
    r->counts[c] = (int)mark_value(k, nm);
  }
  r->tip_shares = mark_value(k, "tips_lost");
  r->iterations = (int)mark_value(k, "total_iters");
  r->cuts = (int)mark_value(k, "total_cuts");
  r->factorizations += k->factorizations;
  r->symbolic += k->nsymbolic;
  r->t_factor += k->t_factor;
  r->t_solve += k->t_solve;
  r->t_assembly += k->t_assembly;
  r->t_wall += k->t_wall;
  int rc = S->hk->checkpoint(S->hk->cctx, r, rs);
  /* the stage goes on with its own counters */
  memcpy(r->reason, saved.reason, sizeof r->reason);
  r->has_checkpoint = saved.has_checkpoint;
  r->status = saved.status;
  r->end = saved.end;
  memcpy(r->counts, saved.counts, sizeof r->counts);
  r->tip_shares = saved.tip_shares;
  r->iterations = saved.iterations;
  r->cuts = saved.cuts;
  r->factorizations = saved.factorizations;
  r->symbolic = saved.symbolic;
  r->t_factor = saved.t_factor;
  r->t_solve = saved.t_solve;
  r->t_assembly = saved.t_assembly;
  r->t_wall = saved.t_wall;
  return rc;
}

int cell_stepper_save(cell_stepper *S, int force)
{
  const cell_stage_hooks *hk = S->hk;
  if (!hk || !hk->checkpoint || !S->mark.valid) return 0;
  /* a commit since the mark (a crack-tip failure, a relaxation): the state to go on from
   * is no longer the mark's; the checkpoint written before stays the one to resume from */
  if (S->mark.n_commit != S->md->n_commit) return 0;
  if (!force && !(hk->checkpoint_due && hk->checkpoint_due(hk->cctx))) return 0;
  return hand_over(S);
}

int cell_stepper_restore(cell_stepper *S, const cell_resume *rs)
{
  cell_model *md = S->md;
  cell_stage_record *r = S->r;
  CW_CHECK(rs->nfield == CELL_STEP_NFIELD && rs->ndof == md->ndof && rs->values && rs->du,
           CW_ERR_INPUT, "checkpoint: %d stepper fields and %d dofs; this run has %d and %d",
           rs->nfield, rs->ndof, CELL_STEP_NFIELD, md->ndof);
  CW_CHECK(r->nrow > 0 && r->has_checkpoint, CW_ERR_INPUT,
           "checkpoint: no history or no committed state to go on from");
  for (int p = 0; p < 2; p++) {
    CW_CHECK(rs->control[p] >= BC_ABSENT && rs->control[p] <= BC_FORCE &&
                 (rs->unilateral[p] == 0 || rs->unilateral[p] == 1),
             CW_ERR_INPUT, "checkpoint: plane %d has control %d, unilateral %d", p,
             rs->control[p], rs->unilateral[p]);
    md->pl[p].control = (bc_control)rs->control[p];
    md->pl[p].unilateral = rs->unilateral[p];
    md->pl[p].force = rs->force[p];
  }
  CW_CALL(cell_model_load(md, &r->ck));
  memcpy(md->du, rs->du, (size_t)md->ndof * sizeof(double));
  md->path_stamp = -1; /* the paths' start depends on du */
  md->dW[0] = rs->dW[0];
  md->dW[1] = rs->dW[1];
  md->inc_deqps = rs->inc_deqps;
  const cell_ls_state ls = {.have_factor = rs->have_factor, .use_lu = rs->use_lu,
                            .chol_failures = rs->chol_failures, .nnz = rs->nnz,
                            .factor_values = rs->factor_values,
                            .symbolic_values = rs->symbolic_values};
  CW_CALL(cell_linsolve_set_state(md->ls, &ls));
  CW_CALL(set_fields(S, rs->values));
  memcpy(S->row, r->rows + (size_t)(r->nrow - 1) * CELL_H_NCOL, sizeof S->row);
  CW_CHECK(S->inc == (int)S->row[CELL_H_INCREMENT], CW_ERR_INPUT,
           "checkpoint: the stepper is at increment %d, the history at %g", S->inc,
           S->row[CELL_H_INCREMENT]);
  CW_CHECK(S->target >= 0 && S->target <= S->def->n_targets, CW_ERR_INPUT,
           "checkpoint: target %d of %d", S->target, S->def->n_targets);
  /* the controls' bounds are the stage's (cell_disp_start): another value is a checkpoint
   * of another scene, or a damaged one; the steps lie within them (a step cut below its
   * minimum ends the stage before the next clean point) */
  cell_disp_ctl d0;
  cell_disp_start(&d0, S);
  const cell_disp_ctl *dc = &S->dc;
  CW_CHECK(dc->h0 == d0.h0 && dc->hmin == d0.hmin && dc->hmax == d0.hmax && dc->h > 0 &&
               dc->h <= dc->hmax,
           CW_ERR_INPUT, "checkpoint: the step %g R within [%g, %g] R; this stage's bounds are "
           "[%g, %g] R", dc->h / S->R, dc->hmin / S->R, dc->hmax / S->R, d0.hmin / S->R,
           d0.hmax / S->R);
  const cell_arc_ctl *ac = &S->ac;
  CW_CHECK(!ac->on || (ac->dl > 0 && ac->dl_min > 0 && ac->dl <= ac->dl_max), CW_ERR_INPUT,
           "checkpoint: the arc %g within [%g, %g]", ac->dl, ac->dl_min, ac->dl_max);
  return 0;
}

void cell_stepper_free(cell_stepper *S)
{
  free(S->work);
  free(S->mark.factor_values);
  free(S->mark.symbolic_values);
  cell_resume_free(&S->rs);
}
