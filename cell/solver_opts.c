/* solver_opts.c -- the defaults of every policy constant of the nonlinear solve, in one
 * place, each with the reason or the measurement behind it (see solver_opts.h).  The
 * scene's keys (studies/keys.md) are copied; their defaults are the scene table's. */
#include "solver_opts.h"

cell_newton_opts cell_newton_opts_default(const cell_scene *sc)
{
  return (cell_newton_opts){
      .tol_force = sc->tol_force,
      .tol_disp = sc->tol_disp,
      .max_iterations = sc->max_iterations,
      /* A release starts a new problem: the tensile nodes found at a converged iterate
       * are freed and Newton converges again.  Where the contact shrinks, nodes come
       * free one at a time from the edge inward (each release makes the next node
       * tensile), about 2 iterations each, and that backlog does not shrink with the
       * step: the plane-strain validation at N = 1080 stopped in unloading at the
       * minimum step with 13 nodes still to peel after 25 iterations.  Counted from the
       * last release, with 4 x max_iterations in all, it unloads in 67 increments
       * without a cut (with max_iterations 15 since session 24: the same path, 277
       * unloading iterations, its largest increment 19). */
      .release_budget = 4,
      .max_toggles = sc->max_toggles,
      .tol_release = sc->tol_release,
      .krylov_rtol = sc->krylov_rtol,
      .krylov_maxit = sc->krylov_maxit,
      /* LDLT: 12 iterations of GMRES (a triangular solve and a product each) cost about
       * what a new factorization of the symmetric part costs with its first solves;
       * compaction to RD 0.90, N = 360, refreshing after 4 / 8 / 12 iterations: 35.6 /
       * 34.0 / 30.3 ms per Newton iteration (on the failure of 30 only: 39 ms) */
      .krylov_refresh = 12,
      .max_backtracks = sc->max_backtracks,
      /* Armijo's sufficient decrease, the usual 1e-4 (Dennis & Schnabel A6.3.1) */
      .armijo = 1e-4,
      /* a residual 1e8 times its first value does not come back */
      .blowup = 1e8,
      /* the linear solve need only be accurate relative to the residual (Eisenstat &
       * Walker): superlinear convergence, and GMRES on an old factorization stays short */
      .forcing = 0.1,
      .forcing_max = 1e-2,
      /* far enough for the branch each point takes, near enough for a difference */
      .predictor_delta = 1e-7,
      .mechanism_D = sc->tip_damage,
      /* the traced mechanism throws its node by 0.1-0.6 R, hundreds of half elements at
       * N = 1080, again and again; a reach of 1 also stopped slow but converging
       * iterations at crack tips and failed twice as many elements (N = 1080, RD 0.90,
       * G = 0.0006: 203 against 113) */
      .mechanism_hits = 3,
      .mechanism_reach = 10,
      /* an eighth of an element (0.25 half elements), not half, where nothing damages
       * (session 15; compaction, ensembles whose copies move solver.step_plastic by 1 %):
       * N = 1080 to RD 0.86, three copies, 1288 Newton iterations on the mean with 0.25,
       * about 1360 with 0.125, 1448 with 0.5, 1538 with 1 (the half element before) and
       * 1768 with 3; to RD 0.90 2099 / 2137 / 2060 against 2381 / 2390 / 2411.  N = 360 /
       * 120 to RD 0.90, five copies: 1307 / 885 against 1302 / 882, inside their 4 %
       * ranges.  It shortens the first updates of an increment that ties a node, which
       * throw the nodes under the contact front, at the layer's inner boundary, several
       * half elements: the tangent of that iterate does not hold so far.  In a damaging
       * stage the long updates are the crack tip's, and a short limit holds the crack
       * back: 0.25 there too took the default life 7682 iterations on the mean of three
       * copies (probe-normal 4095-5559) against 6020 (3009-3179) */
      .update_limit = 0.25,
      .update_limit_damage = 1,
      /* The predictor's local correction (newton.c) where the first iterate's residual
       * exceeds a tenth of the force scale.  Compaction to RD 0.90, one thread, three
       * copies each (solver.step_plastic 4.95e-4 / 5e-4 / 5.05e-4), Newton iterations
       * without -> with it: N = 120 717 / 705 / 692 -> 697 / 688 / 669; N = 360 1095 /
       * 1083 / 1081 -> 971 / 973 / 945; N = 1080 1851 / 1876 / 1894 -> 1673 / 1646 /
       * 1681.  Fy the same to 8 digits at N = 120 and 360, within 5e-5 (the path's
       * scatter) at N = 1080.  A threshold of 0.05 did as well (1702 against 1694 at N =
       * 1080, in a version whose patch the new ties did not seed); a second ring of
       * elements did worse (1755), and so did repeating the correction up to three times
       * (1992, 38 cuts).  In the damaging stages it cost more than it saved (that version,
       * the default life, five copies: unloading 547 and probe-normal 2447 iterations on
       * the mean, against 444 and 2118), so it stays out of them.  A patch has 26-112
       * equations at N = 1080 (median 37); the cap only keeps a residual spread over the
       * body from becoming a dense solve (README, "The predictor's local correction").
       * An iterate with new ties still to go onto their plane is corrected whatever its
       * residual (a stage's first increment has none): three copies each, N = 360 917 /
       * 919 / 902 against 971 / 973 / 945, N = 1080 1609 / 1593 / 1614 against 1673 /
       * 1646 / 1681, and the first increment's cuts gone */
      .patch_tol = 0.1,
      .patch_max_eq = 400,
      /* Then Newton on the patch alone (session 22), each update within update_limit and
       * line-searched on the patch's residual, until its largest residual is below a
       * hundredth of the force scale.  The linear correction leaves 0.1-0.2 of the force
       * scale at the layer nodes under the front at N = 1080 (the points around them
       * switch branch); the global updates that answered it were shortened by the update
       * limit and backtracked, 4.1 of them per increment from residuals above 1e-2
       * against 1.9 at N = 360.  Compaction to RD 0.90, one thread, Newton iterations
       * with at most 4 / 8 / 16 local updates: N = 1080 1593 -> 1135 / 1090 / 1089
       * (median 6 -> 4; with 8, solver.step_plastic 4.95e-4 / 5.05e-4: 1609 / 1614 ->
       * 1128 / 1087), N = 360 919 -> 878 (its local solves end within 4).  A first
       * version without the update limit went into the plastic zone's soft modes: 1359
       * iterations and 4 cuts (with the limit 1155); twice the limit 1207; a local
       * tolerance of 0.003 gained nothing (1148) */
      .patch_iterations = 8,
      .patch_local_tol = 0.01,
      /* the last increment scaled by dl / its growth: never more than doubled, never
       * below a tenth (the growth of a nearly arrested crack is tiny) */
      .process_ratio_min = 0.1,
      .process_ratio_max = 2,
      .process_nudge = 1e-4,
  };
}

cell_step_opts cell_step_opts_default(const cell_scene *sc)
{
  return (cell_step_opts){
      .target_iterations = sc->target_iterations,
      /* probes (damage, a peak ahead) and the path past a peak grow on quicker
       * convergence only: half the target */
      .probe_target_div = 2,
      .shrink_slack = 3,
      .shrink = 0.6,
      .growth = sc->step_growth,
      .cut = sc->step_cut,
      .min_step = sc->min_step,
      .max_step = sc->max_step,
      /* a material point's suggestion, or the plastic sizing, shrinks the step by at
       * most 4 at a time */
      .min_suggestion = 0.25,
      .step_plastic = sc->step_plastic,
      .step_plastic_zone = sc->step_plastic_zone,
      /* the next step is sized on the last increment's flow; where the flow rate jumps
       * (the onset of yield: the mean plastic increment went from nothing to 2.4 times
       * the target in one increment at N = 48) the increment is redone: beyond 2 x */
      .plastic_reject = 2,
      /* the predictor extrapolates the last increment at most twice its size */
      .extrap_max = 2,
      .max_increments = sc->max_increments,
      /* RD to 1e-6 (absolute), the contact radius to 1e-6 R, force fractions to 1e-6 of the
       * starting force (SPEC 6) */
      .landing_tol = 1e-6,
      .aim_over = 1e-3,
      .bracket_min = 0.02,
      .bracket_max = 0.98,
      /* regula falsi that keeps landing short of the target (a curved or jumping
       * quantity) halves the bracket instead: at most a few dozen trials per landing */
      .bracket_shorts = 2,
      .bracket_tiny = 1e-10,
      .probe_drop = sc->probe_drop,
      .probe_max_travel = sc->probe_max_travel,
      .probe_arclength = sc->probe_arclength,
      .travel_tol = 1e-12,
      .arc_first = 1e-4,
      /* an element fails after a plastic displacement of ln(1/(1 - dmax)) G / sigma_y:
       * begin with 5 % of that per increment */
      .process_first = 0.05,
      /* the Newton iterations limit the arc from above */
      .arc_min = 1e-4,
      .arc_max = 1000,
      .stuck_tol = 1e-14,
      .max_arc_fallbacks = sc->arc_fallbacks,
      /* an element that inverts on the arc, half of it and a quarter of it inverts on
       * every shorter one (session 21, every traced probe of the default and RD 0.979,
       * G = 0.0006 lives): runs of such cuts of 3 to 17 in a row never passed, they went
       * down to the minimum arc (1e-8 R) and to displacement control, 4-7 iterations and
       * their backtracks per cut; the runs that passed were of 1 and 2 cuts */
      .arc_domain_cuts = 3,
      .stall_step = sc->stall_step,
      /* half the stage's step, not all of it (session 16).  After a jump the new crack
       * tip is loaded at once: in most restarts of the default probe-normal the stage's
       * step failed at the iteration limit, then half of it too (25 iterations each).
       * Probe-normal from the default's ejected state, ten copies whose probe.step moves
       * by up to 3 %: 2852 Newton iterations on the mean with 0.5 (median 2756, 2350 to
       * 4039) against 3587 with 1 (median 3168, 2386 to 5707); crack-tip failures 1.7
       * per copy against 3.0; SN 0.19782 +- 0.81 % against 0.19802 +- 0.70 %.  Five copies
       * each, 0.25 took 2888 and 0.125 2922 with more crack-tip failures (4.0 and 3.0).
       * Never coarser than before (with the default step_cut 0.5): where the whole step
       * passed, the restart now tries half of it; where it failed, the next trial is the
       * one it was cut to */
      .restart_step = 0.5,
      .max_crack_jumps = sc->crack_jumps,
      /* 1 %, not 0 (session 24).  A restart after two jumps is skipped as a running
       * crack's next jump only well past the peak: at a dip before it the relaxation leaves
       * the force 0.2 % below the running peak (probe-normal of the default with
       * probe.step 1.25e-4), past it the default's skipped restarts sit 1.5-12 % below
       * (0.985-0.876 of the peak) */
      .running_drop = 0.01,
      /* the jump's viscous damage: time mu = 1, first pseudo-time step mu/8 (the damage
       * lags, the softening that stalled the rate-independent step is eight times
       * gentler); a failed step quarters, a successful one doubles */
      .relax_viscosity = 1,
      .relax_first = 0.125,
      .relax_steps = 60,
      .relax_cut = 4,
      .relax_min = 1e-6,
      .relax_growth = 2,
      .relax_lag = 1e-6,
      /* 12, not the scene's 15 (25 when this was measured): a relaxation step converges
       * in 0-9 iterations (3 of 548 took 13-20, default probe-normal, two copies), and
       * one that does not crawls along a crack-tip mode to the limit, then its step is
       * quartered anyway.  Those failed steps took 2073 of the default probe-normal's
       * 7156 assemblies.  Twelve copies of it (probe.step 0.97-1.03 times 5e-4, one
       * thread): 2147 Newton iterations on the mean against 2364, every copy 4-16 %
       * fewer; SN the same in 11 copies and -0.29 % in one; crack-tip failures 1.92
       * against 1.83 per copy */
      .relax_max_iterations = 12,
  };
}
