/* test_stage.c -- the stage table, the definition of a stage from a scene, the texts of
 * the stage reasons and of Newton's diagnoses (byte for byte the texts the stage driver
 * wrote before issue 11, which studies and scripts may read), and the stepper's account
 * of itself: the --monitor events against the stage's own counters. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

/* gmsh 4.8.4 leaks a few kB in its quad recombination once per mesh (not ours). */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void) { return "leak:recombineIntoQuads\n"; }

#include "cw_err.h"
#include "model.h"
#include "stage.h"

/* Every stage has a row; names round-trip; the ranks order a life; a stage that drives the
 * side plane needs it; the probes share the last rank; out of range is refused. */
static void test_table(void **state)
{
  (void)state;
  int last_rank = -1;
  for (int i = 0; i < CELL_STAGE_COUNT; i++) {
    const cell_stage_info *t = cell_stage_info_of((cell_stage_id)i);
    assert_non_null(t);
    cell_stage_id id;
    assert_int_equal(cell_stage_by_name(t->name, &id), 0);
    assert_int_equal(id, i);
    assert_string_equal(cell_stage_name(id), t->name);
    assert_true(t->rank >= last_rank);
    last_rank = t->rank;
    if (t->driven == BC_SIDE) assert_true(t->side_wall);
    assert_int_equal(cell_stage_is_probe(id), t->probe);
    if (t->probe) assert_int_equal(t->rank, cell_stage_rank(CELL_STAGE_PROBE_NORMAL));
  }
  assert_string_equal(cell_stage_name(CELL_STAGE_COMPACTION), "compaction");
  assert_string_equal(cell_stage_name(CELL_STAGE_PROBE_TRANSVERSE), "probe-transverse");
  assert_null(cell_stage_info_of(CELL_STAGE_COUNT));
  assert_string_equal(cell_stage_name(CELL_STAGE_COUNT), "?");
  cell_stage_id id;
  assert_int_equal(cell_stage_by_name("probe", &id), -1);
}

/* A stage of a scene: the controls of SPEC section 6, the targets, and the solver options
 * the scene sets. */
static void test_define(void **state)
{
  (void)state;
  cell_scene s;
  cell_scene_defaults(&s);
  s.n_unload_at = 2;
  s.unload_at[0] = 0.75;
  s.unload_at[1] = 0.5;
  s.crack_jumps = 7;
  s.arc_fallbacks = 2;
  s.stall_step = 0.3;
  s.tip_damage = 0.7;
  s.max_toggles = 5;
  s.krylov_rtol = 1e-9;
  cell_stage_def d;
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_COMPACTION, &d), 0);
  assert_int_equal(d.driven, BC_TOP);
  assert_true(d.dir == -1 && d.unilateral == 1 && d.damage == 0);
  assert_int_equal(d.control[BC_TOP], BC_POSITION);
  assert_int_equal(d.control[BC_SIDE], BC_POSITION);
  assert_int_equal(d.end, CELL_END_RD);
  assert_true(d.n_targets == 1 && d.targets[0] == s.rd);
  assert_true(d.step == s.compaction_step * s.radius);
  assert_int_equal(d.step_opts.max_crack_jumps, 7);
  assert_int_equal(d.step_opts.max_arc_fallbacks, 2);
  assert_true(d.step_opts.stall_step == 0.3);
  assert_true(d.newton_opts.mechanism_D == 0.7);
  assert_int_equal(d.newton_opts.max_toggles, 5);
  assert_true(d.newton_opts.krylov_rtol == 1e-9);
  assert_int_equal(d.step_opts.target_iterations, s.target_iterations);

  /* unloading lands on 1 - F/F_start = 0.25, 0.5, then 1; decohesion on (partial) */
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_UNLOADING, &d), 0);
  assert_true(d.dir == 1 && d.damage == 1 && d.unilateral == 0);
  assert_int_equal(d.end, CELL_END_ZERO_FORCE);
  assert_true(d.n_targets == 3 && d.targets[0] == 0.25 && d.targets[1] == 0.5 &&
              d.targets[2] == 1);

  /* ejection: the side plane out, the top force-free; the probe across likewise */
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_EJECTION, &d), 0);
  assert_int_equal(d.driven, BC_SIDE);
  assert_int_equal(d.control[BC_TOP], BC_FORCE);
  assert_true(d.n_targets == 1 && d.targets[0] == 1);
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_PROBE_TRANSVERSE, &d), 0);
  assert_int_equal(d.control[BC_TOP], BC_FORCE);
  assert_int_equal(d.end, CELL_END_PROBE);

  /* cohesionless: unilateral contact and no damage in every stage */
  s.cohesion = CELL_COHESIONLESS;
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_PROBE_NORMAL, &d), 0);
  assert_true(d.unilateral == 1 && d.damage == 0);
  assert_int_equal(d.control[BC_SIDE], BC_FORCE);

  /* no side wall: the probe along runs with the side absent, the side-driven stages
   * cannot run; the contact-radius target replaces the density */
  s.side_wall = 0;
  s.contact_radius = 0.3;
  s.rd = 0;
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_PROBE_NORMAL, &d), 0);
  assert_int_equal(d.control[BC_SIDE], BC_ABSENT);
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_COMPACTION, &d), 0);
  assert_int_equal(d.control[BC_SIDE], BC_ABSENT);
  assert_int_equal(d.end, CELL_END_CONTACT_RADIUS);
  assert_true(d.targets[d.n_targets - 1] == 0.3);
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_EJECTION, &d), CW_ERR_INPUT);
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_PROBE_TRANSVERSE, &d), CW_ERR_INPUT);
}

static void expect_text(const cell_stage_end *e, const char *want)
{
  char buf[256];
  cell_stage_end_text(e, buf, sizeof buf);
  if (strcmp(buf, want)) {
    print_error("reason %d (%s):\n  got  \"%s\"\n  want \"%s\"\n", (int)e->reason,
                cell_stage_reason_name(e->reason), buf, want);
    fail();
  }
}

/* The texts, written here as the stage driver at 76ef5f9 wrote them. */
static void test_reason_texts(void **state)
{
  (void)state;
  cell_newton_result mi = {.reason = CELL_NEWTON_MAX_IT, .iterations = 25, .ratio = 3.14159};
  cell_stage_end e = {.reason = CELL_REASON_TARGET_RD};
  expect_text(&e, "target relative density reached");
  e.missed = 1.234e-4;
  expect_text(&e, "target relative density reached (across a jump: the target is bracketed "
                  "to 1e-10 R but missed by 0.000123)");
  e = (cell_stage_end){.reason = CELL_REASON_TARGET_CONTACT};
  expect_text(&e, "target contact radius reached");
  e.reason = CELL_REASON_ZERO_FORCE;
  expect_text(&e, "reaction of the driven plane reached zero");
  e.reason = CELL_REASON_ZERO_FORCE_ARC;
  expect_text(&e, "reaction of the driven plane reached zero (past a snap by arc length)");
  e = (cell_stage_end){.reason = CELL_REASON_ZERO_FORCE_JUMP, .x = 0.040123};
  expect_text(&e, "reaction of the driven plane reached zero in a crack jump (passed by 0.0401)");
  e = (cell_stage_end){.reason = CELL_REASON_NO_LOAD};
  expect_text(&e, "the driven plane carried no load at the start");
  e.reason = CELL_REASON_ALREADY_MET;
  expect_text(&e, "target already reached at the start");
  e = (cell_stage_end){.reason = CELL_REASON_PROBE_DROP, .x = 0.2};
  expect_text(&e, "force dropped below 0.2 of the peak");
  e.reason = CELL_REASON_PROBE_DROP_JUMP;
  expect_text(&e, "force dropped below 0.2 of the peak (in a crack jump)");
  e = (cell_stage_end){.reason = CELL_REASON_PROBE_TRAVEL, .x = 0.1};
  expect_text(&e, "maximum probe travel (0.1 R) reached");
  e = (cell_stage_end){.reason = CELL_REASON_CONTACT_LOST};
  expect_text(&e, "contact with the driven plane lost");
  e = (cell_stage_end){.reason = CELL_REASON_INTERRUPTED, .n = 17};
  expect_text(&e, "interrupted (signal) after increment 17");
  e = (cell_stage_end){.reason = CELL_REASON_MAX_INCREMENTS, .n = 5000};
  expect_text(&e, "maximum number of increments (5000) reached");
  e = (cell_stage_end){.reason = CELL_REASON_MIN_STEP, .n = 12, .x = 1e-4, .diag = mi};
  expect_text(&e, "no convergence at the minimum step (0.0001 R) after increment 12: Newton at "
                  "its iteration limit (25), the residual 3.1 times the tolerance");
  mi.on_arc = 1;
  e = (cell_stage_end){.reason = CELL_REASON_MIN_ARC, .n = 0, .diag = mi};
  expect_text(&e, "arc length: no convergence at the minimum arc length after increment 0: "
                  "Newton on the arc at its iteration limit (25), the residual 3.1 times the "
                  "tolerance");
  e = (cell_stage_end){.reason = CELL_REASON_ARC_LANDING, .n = 3, .x = 0.123456789,
                       .diag = {.reason = CELL_NEWTON_DOMAIN}};
  expect_text(&e, "arc length: cannot land on the force 0.123457 after increment 3: "
                  "inadmissible deformation (J <= 0)");
  e = (cell_stage_end){.reason = CELL_REASON_ARC_STUCK, .n = 823};
  expect_text(&e, "arc length stuck after increment 823");
  /* the crack-tip account, one and several */
  e = (cell_stage_end){.reason = CELL_REASON_PROBE_DROP, .x = 0.001, .tips = 1,
                       .tips_lost = 0.01662};
  expect_text(&e, "force dropped below 0.001 of the peak; 1 crack-tip element failed at stalls "
                  "(sum of 1 - D: 0.0166)");
  e = (cell_stage_end){.reason = CELL_REASON_ZERO_FORCE, .missed = 0.000189, .tips = 2,
                       .tips_lost = 0.5};
  expect_text(&e, "reaction of the driven plane reached zero (across a jump: the target is "
                  "bracketed to 1e-10 R but missed by 0.000189); 2 crack-tip elements failed at "
                  "stalls (sum of 1 - D: 0.5)");
  /* stopped or not */
  for (int r = CELL_REASON_TARGET_RD; r <= CELL_REASON_CONTACT_LOST; r++)
    assert_false(cell_stage_reason_stopped((cell_stage_reason)r));
  for (int r = CELL_REASON_INTERRUPTED; r < CELL_REASON_COUNT; r++)
    assert_true(cell_stage_reason_stopped((cell_stage_reason)r));
  /* every reason has its own short name */
  for (int r = 0; r < CELL_REASON_COUNT; r++)
    for (int q = 0; q < r; q++)
      assert_true(strcmp(cell_stage_reason_name((cell_stage_reason)r),
                         cell_stage_reason_name((cell_stage_reason)q)) != 0);
}

static void expect_diag(const cell_newton_result *r, const char *want)
{
  char buf[160];
  cell_newton_result_text(r, buf, sizeof buf);
  if (strcmp(buf, want)) {
    print_error("Newton reason %s:\n  got  \"%s\"\n  want \"%s\"\n",
                cell_newton_reason_names[r->reason], buf, want);
    fail();
  }
}

static void test_newton_texts(void **state)
{
  (void)state;
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_CONVERGED}, "converged");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_MAX_IT, .iterations = 2, .ratio = 1.4e4},
              "Newton at its iteration limit (2), the residual 1.4e+04 times the tolerance");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_BLOWUP, .iterations = 9, .ratio = 2.5e8},
              "Newton diverged (the residual grew 2.5e+08-fold in 9 iterations)");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_NAN}, "a non-finite residual");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_DOMAIN},
              "inadmissible deformation (J <= 0)");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_SINGULAR}, "singular tangent");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_NO_DRIVE},
              "nothing drives the path (no node on the driven plane, or no element in the "
              "fracture process)");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_MECHANISM, .node = 61, .hits = 3,
                                    .reach = 10},
              "a crack-tip mechanism (node 61, held by damaged elements only, moved over 10 "
              "half elements 3 times in a row)");
  expect_diag(&(cell_newton_result){.reason = CELL_NEWTON_NO_ROOT},
              "the arc misses the path (no real root of the arc equation)");
}

/* ---- the stepper's account of itself ----------------------------------------------------- */

typedef struct {
  int accept, relax, cut, overshoot, reject, end, jump_events, tip_events, to_arc, to_disp, other;
  /* a running crack (control_disp.c): crack jumps since the last displacement-controlled
   * increment; the cuts of displacement control made after two or more; those not
   * followed at once by a remedy (its relaxation increments, a jump, a crack tip) or
   * the end; whether the last event was such a cut */
  int jumps_since, running_cuts, running_missed, running_pending;
  /* the restart after a crack jump or a crack-tip failure in displacement control
   * (control_disp.c, solver_opts.c: restart_step): the travel its first trial should
   * have, and the first trials that had it and that did not */
  double restart_size;
  int restart_pending, restarts_ok, restarts_bad;
  /* a running crack's restart taken as the next jump without its trial (remedy.c): how
   * often, and how often the next event was not that jump's (its relaxation increments, its
   * remedy line, a crack tip or the end) */
  int skipped, skip_pending, skip_missed;
  /* the increment after which the first of them was taken (-1: none) */
  int first_skip_inc;
  /* the arc's cuts at an inverted element (remedy.c: arc_domain_stall): the current run of
   * them in one increment and the longest */
  int domain_run, domain_max;
} tally;

static void count_event(void *ctx, const cell_step_event *ev)
{
  tally *t = ctx;
  if (ev->kind == CELL_EVENT_CUT && ev->arc && strstr(ev->what, "J <= 0"))
    t->domain_max = ++t->domain_run > t->domain_max ? t->domain_run : t->domain_max;
  else
    t->domain_run = 0;
  if (t->skip_pending) {
    t->skip_pending = 0;
    if (ev->kind != CELL_EVENT_RELAX && ev->kind != CELL_EVENT_REMEDY && ev->kind != CELL_EVENT_END)
      t->skip_missed++;
  }
  if (ev->kind == CELL_EVENT_REMEDY && !strncmp(ev->what, "running-crack", 13)) {
    t->skipped++;
    t->skip_pending = 1;
    if (t->to_arc == 0) t->skip_missed++; /* past the peak only */
    if (t->first_skip_inc < 0) t->first_skip_inc = ev->inc;
    return; /* no trial, no count of the stage's */
  }
  if (t->running_pending) {
    t->running_pending = 0;
    if (ev->kind != CELL_EVENT_RELAX && ev->kind != CELL_EVENT_REMEDY && ev->kind != CELL_EVENT_END)
      t->running_missed++;
  }
  if (t->restart_pending) {
    t->restart_pending = 0;
    const int trial = ev->kind == CELL_EVENT_ACCEPT || ev->kind == CELL_EVENT_LANDED ||
                      ev->kind == CELL_EVENT_OVERSHOOT || ev->kind == CELL_EVENT_REJECT ||
                      ev->kind == CELL_EVENT_CUT;
    if (trial && !ev->arc) {
      if (fabs(ev->size - t->restart_size) <= 1e-12 * t->restart_size) t->restarts_ok++;
      else t->restarts_bad++;
    }
  }
  if (ev->kind == CELL_EVENT_REMEDY && !ev->arc &&
      (!strncmp(ev->what, "crack-jump", 10) || !strcmp(ev->what, "crack-tip")))
    t->restart_pending = 1;
  if (ev->kind == CELL_EVENT_REMEDY && !strncmp(ev->what, "crack-jump", 10)) t->jumps_since++;
  if ((ev->kind == CELL_EVENT_ACCEPT || ev->kind == CELL_EVENT_LANDED) && !ev->arc)
    t->jumps_since = 0;
  if (ev->kind == CELL_EVENT_CUT && !ev->arc && t->jumps_since >= 2) {
    t->running_cuts++;
    t->running_pending = 1;
  }
  switch (ev->kind) {
  case CELL_EVENT_ACCEPT:
  case CELL_EVENT_LANDED: t->accept++; break;
  case CELL_EVENT_RELAX: t->relax++; break;
  case CELL_EVENT_CUT: t->cut++; break;
  case CELL_EVENT_OVERSHOOT: t->overshoot++; break;
  case CELL_EVENT_REJECT: t->reject++; break;
  case CELL_EVENT_END: t->end++; break;
  case CELL_EVENT_REMEDY:
    if (!strncmp(ev->what, "crack-jump", 10)) t->jump_events++;
    else if (!strcmp(ev->what, "crack-tip")) t->tip_events++;
    else if (!strcmp(ev->what, "to-arc") || !strcmp(ev->what, "arc-past-peak")) t->to_arc++;
    else if (!strcmp(ev->what, "to-displacement") || !strcmp(ev->what, "arc-stuck"))
      t->to_disp++;
    else t->other++;
    break;
  default: t->other++; break;
  }
}

/* The largest volume-mean plastic strain increment over the accepted increments. */
typedef struct {
  const cell_model *md;
  double max;
  int rejects;
} dep_tally;

static void dep_event(void *ctx, const cell_step_event *ev)
{
  dep_tally *t = ctx;
  if (ev->kind == CELL_EVENT_ACCEPT || ev->kind == CELL_EVENT_LANDED)
    t->max = fmax(t->max, t->md->inc_deqps);
  if (ev->kind == CELL_EVENT_REJECT) t->rejects++;
}

/* Lives at N = 24 that between them reach crack jumps, the arc past the probe's peak,
 * its return to displacement control and crack-tip failures (G = 0.006 with the crack
 * jumps, G = 0.002 without: a stall at a recognized mechanism then fails its crack tip)
 * and a running crack (G = 0.0021 with the jumps): every increment, cut and switch the
 * stage counts is one monitor event, and one END per stage.  The lives were found with
 * solver.tol_force 1e-8 (the default until session 17) and keep it: where Newton may stop
 * decides the path, and with 1e-5 the third life's crack no longer ran. */
static void account_life(double G, int crack_jumps, double restart_step, int total[CELL_COUNT_N],
                         int running[4], int restarts[2], int domain[2])
{
  cell_scene s;
  cell_scene_defaults(&s);
  s.tol_force = 1e-8;
  s.hoop_elements = 24;
  s.G_over = G;
  s.crack_jumps = crack_jumps;
  s.probe_drop = 0.001;
  cell_mesh *m;
  cell_model *md;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  const cell_stage_id ids[] = {CELL_STAGE_COMPACTION, CELL_STAGE_UNLOADING, CELL_STAGE_EJECTION,
                               CELL_STAGE_PROBE_NORMAL, CELL_STAGE_PROBE_TRANSVERSE};
  cell_checkpoint ejected;
  memset(&ejected, 0, sizeof ejected);
  for (size_t i = 0; i < sizeof ids / sizeof ids[0]; i++) {
    /* both probes start from the ejected state, as in a run */
    if (ids[i] == CELL_STAGE_PROBE_TRANSVERSE) assert_int_equal(cell_model_load(md, &ejected), 0);
    cell_stage_def d;
    assert_int_equal(cell_stage_define(&s, ids[i], &d), 0);
    if (restart_step > 0) d.step_opts.restart_step = restart_step;
    cell_stage_record r;
    assert_int_equal(cell_record_init(&r, ids[i], m->n_arc), 0);
    tally t = {.restart_size = d.step * fmax(d.step_opts.restart_step, d.step_opts.stall_step),
               .first_skip_inc = -1};
    const cell_stage_hooks hk = {.monitor = count_event, .mctx = &t};
    assert_int_equal(cell_stage_run(md, &d, &hk, &r), 0);
    if (!(t.accept + t.relax == r.increments && t.cut == r.cuts && t.end == 1 &&
          t.jump_events == r.counts[CELL_COUNT_CRACK_JUMP] &&
          t.to_arc == r.counts[CELL_COUNT_TO_ARC] &&
          t.to_disp == r.counts[CELL_COUNT_TO_DISPLACEMENT] &&
          t.reject == r.counts[CELL_COUNT_REJECT] && t.other == 0)) {
      print_error("%s: events accept %d relax %d cut %d end %d jumps %d to-arc %d to-disp %d "
                  "reject %d other %d; stage: increments %d cuts %d jumps %d to-arc %d "
                  "to-disp %d rejects %d\n",
                  cell_stage_name(ids[i]), t.accept, t.relax, t.cut, t.end, t.jump_events,
                  t.to_arc, t.to_disp, t.reject, t.other, r.increments, r.cuts,
                  r.counts[CELL_COUNT_CRACK_JUMP], r.counts[CELL_COUNT_TO_ARC],
                  r.counts[CELL_COUNT_TO_DISPLACEMENT], r.counts[CELL_COUNT_REJECT]);
      fail();
    }
    assert_int_equal(r.status, 0);
    assert_true(r.end > CELL_REASON_NONE);
    /* the fracture energy the crack-tip failures removed: 1 - D of each, and a crack tip
     * fails at D >= tip_damage */
    const int tips = r.counts[CELL_COUNT_CRACK_TIP];
    if (!(tips == 0 ? r.tip_shares == 0
                    : r.tip_shares > 0 && r.tip_shares <= (1 - s.tip_damage) * tips)) {
      print_error("%s: %d crack tips removing %g element shares\n", cell_stage_name(ids[i]),
                  tips, r.tip_shares);
      fail();
    }
    for (int c = 0; c < CELL_COUNT_N; c++) total[c] += r.counts[c];
    restarts[0] += t.restarts_ok;
    restarts[1] += t.restarts_bad;
    if (t.domain_max > domain[0]) domain[0] = t.domain_max;
    domain[1] = d.step_opts.arc_domain_cuts;
    if (d.end == CELL_END_PROBE) { /* the rule is the probes' (control_disp.c) */
      /* the running-crack rule skips restarts past the peak only (remedy.c): the first
       * skip comes after the increment of the stage's largest force.  An arc started at
       * a dip before the peak does not make it past.  These N = 24 lives keep to it with
       * and without the rule's running_drop (also at probe.step 1.25e-4 and 2.5e-4); the
       * case that broke it is N = 360's (the golden case pnq of make regress) */
      const int col = ids[i] == CELL_STAGE_PROBE_NORMAL ? CELL_H_FY : CELL_H_FX;
      int peak_row = 0;
      for (int k = 1; k < r.nrow; k++)
        if (-r.rows[k * CELL_H_NCOL + col] > -r.rows[peak_row * CELL_H_NCOL + col]) peak_row = k;
      if (t.first_skip_inc >= 0 && t.first_skip_inc < peak_row) {
        print_error("%s: a restart skipped after increment %d, the peak at %d\n",
                    cell_stage_name(ids[i]), t.first_skip_inc, peak_row);
        fail();
      }
      running[0] += t.running_cuts;
      running[1] += t.running_missed;
      running[2] += t.skipped;
      running[3] += t.skip_missed;
    }
    if (ids[i] == CELL_STAGE_EJECTION) assert_int_equal(cell_model_save(md, &ejected), 0);
    cell_record_free(&r);
  }
  cell_checkpoint_free(&ejected);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

static void test_monitor_account(void **state)
{
  (void)state;
  int total[CELL_COUNT_N] = {0}, running[4] = {0}, restarts[2] = {0}, domain[2] = {0};
  account_life(0.006, 200, 0, total, running, restarts, domain);
  account_life(0.002, 0, 0, total, running, restarts, domain);
  /* G = 0.0021 with crack jumps, restarting with the stage's whole step (restart_step 1,
   * the default before session 16): its probes' cracks run, jump after jump (11 cuts of
   * a running crack measured).  With the default half step the restarts pass and no
   * crack runs at N = 24.  G was 0.002 until the predictor's local correction changed
   * the compaction's path (fa8f197): that crack no longer ran; 0.0018-0.0021 ran.  G
   * was 0.0021 until solver.max_iterations went from 25 to 15 (session 24): with 15,
   * 0.0017-0.0022 take no restart as the next jump, 0.0016 and 0.0023-0.0025 do (10,
   * 30, 39, 47 restarts) */
  account_life(0.0024, 200, 1, total, running, restarts, domain);
  print_message("the arc's cuts at an inverted element: at most %d in a row (the limit %d)\n",
                domain[0], domain[1]);
  print_message("running crack: %d cuts, %d not followed by a remedy; %d restarts taken as "
                "the next jump, %d not at once or before the peak\n",
                running[0], running[1], running[2], running[3]);
  print_message("restarts after a jump or a crack tip: %d at restart_step, %d not\n",
                restarts[0], restarts[1]);
  /* every restart's first trial has restart_step of the stage's step */
  assert_true(restarts[0] > 0);
  assert_int_equal(restarts[1], 0);
  /* a probe's running crack past the peak jumps again at its restart without a trial
   * (remedy.c), and before the peak a failed trial of one is a stall at once
   * (control_disp.c): the next event is a remedy either way.  These lives' cracks run past
   * the peak only (before the rule, 11 running cuts of the third one were measured; now 39
   * restarts are taken as the next jump) */
  assert_true(running[2] > 0);
  assert_int_equal(running[1], 0);
  assert_int_equal(running[3], 0);
  /* an element inverted again on an arc cut arc_domain_cuts times is a stall at once
   * (remedy.c): these lives reach such a run (16 in a row before the rule) */
  assert_int_equal(domain[0], domain[1]);
  /* the scenes reach what the test is about */
  assert_true(total[CELL_COUNT_CRACK_JUMP] > 0);
  assert_true(total[CELL_COUNT_TO_ARC] > 0);
  assert_true(total[CELL_COUNT_TO_DISPLACEMENT] > 0);
  assert_true(total[CELL_COUNT_CRACK_TIP] > 0);
}

/* The step error of Fy at RD 0.85, N = 48, with the default control against a quarter of
 * its steps: measured +0.003 % (step_plastic 5e-4 and solver.path = parabola, the default
 * since session 27; 1.25e-4 with the radial return, session 26: -0.042 %; 5e-4 with it:
 * -0.176 %; the iteration rule alone, step_plastic = 0: -2.3 %). */
#define TOL_STEP 3e-3

/* The plastic step control (control_disp.c, solver.step_plastic).  One compaction to
 * RD 0.85 with factor f on the stage's step and on step_plastic: its last force Fy, its
 * increments and the largest volume-mean plastic strain increment of an increment. */
static void compact(int N, double f, double *Fy, int *incs, double *dep_max, int *rejects)
{
  cell_scene s;
  cell_scene_defaults(&s);
  s.hoop_elements = N;
  s.rd = 0.85;
  s.compaction_step *= f;
  s.step_plastic *= f;
  cell_mesh *m;
  cell_model *md;
  assert_int_equal(cell_mesh_create(&s, &m), 0);
  assert_int_equal(cell_model_create(&s, m, &md), 0);
  cell_stage_def d;
  assert_int_equal(cell_stage_define(&s, CELL_STAGE_COMPACTION, &d), 0);
  cell_stage_record r;
  assert_int_equal(cell_record_init(&r, CELL_STAGE_COMPACTION, m->n_arc), 0);
  dep_tally t = {.md = md};
  const cell_stage_hooks hk = {.monitor = dep_event, .mctx = &t};
  assert_int_equal(cell_stage_run(md, &d, &hk, &r), 0);
  assert_int_equal(r.status, 0);
  *Fy = r.rows[(r.nrow - 1) * CELL_H_NCOL + CELL_H_FY];
  *incs = r.increments;
  *dep_max = t.max;
  *rejects = t.rejects;
  cell_record_free(&r);
  cell_model_destroy(&md);
  cell_mesh_destroy(&m);
}

/* What the control is for: the compaction force step-converged, with increments that do
 * not grow with the mesh.  At N = 48 the default control against a quarter of its steps
 * (the reference), and the increments of N = 96 against those of N = 48.  Measured at
 * RD 0.85 (increments N = 48 / 96): this control 94 / 93 (370 / 369 at step_plastic 1.25e-4);
 * the iteration rule alone (step_plastic = 0) 21 / 15; the largest point's rule
 * (step_deqps = 0.01) 60 / 111. */
static void test_step_plastic(void **state)
{
  (void)state;
  double F1, Fq, F96, d1, dq, d96;
  int n1, nq, n96, r1, rq, r96;
  compact(48, 1, &F1, &n1, &d1, &r1);
  compact(48, 0.25, &Fq, &nq, &dq, &rq);
  compact(96, 1, &F96, &n96, &d96, &r96);
  cell_scene s;
  cell_scene_defaults(&s);
  const cell_step_opts so = cell_step_opts_default(&s);
  print_message("N = 48: Fy %.6f (%d increments, %d rejected, largest mean plastic increment "
                "%.2e); quarter steps %.6f (%d, %d, %.2e): %+.3f %%; N = 96: Fy %.6f (%d, %d, "
                "%.2e)\n", F1, n1, r1, d1, Fq, nq, rq, dq, 100 * (F1 / Fq - 1), F96, n96, r96, d96);
  /* the step is sized on the last increment's flow, and an increment with more than
   * plastic_reject times the target is redone: none is accepted above it (none ends at
   * the minimum step or in a landing bracket here) */
  assert_true(d1 <= so.plastic_reject * so.step_plastic);
  assert_true(d96 <= so.plastic_reject * so.step_plastic);
  /* the sizing does the work, not the redo: measured 1 redo per run (the onset of yield);
   * without the sizing every increment would grow into a redo */
  assert_true(r1 <= 3 && r96 <= 3);
  assert_true(fabs(F1 / Fq - 1) <= TOL_STEP);
  /* the increments do not grow with the mesh */
  assert_true(n96 <= 1.25 * n1 && n96 >= 0.8 * n1);
}

int main(void)
{
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_table),
      cmocka_unit_test(test_define),
      cmocka_unit_test(test_reason_texts),
      cmocka_unit_test(test_newton_texts),
      cmocka_unit_test(test_monitor_account),
      cmocka_unit_test(test_step_plastic),
  };
  return cmocka_run_group_tests_name("stage", tests, NULL, NULL);
}
