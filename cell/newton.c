/* newton.c -- Newton for one increment under a constraint (see newton.h). */
#include "newton.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "constraint.h"
#include "cw_err.h"
#include "model_impl.h"

const char *const cell_newton_reason_names[CELL_NEWTON_NREASON] = {
    [CELL_NEWTON_CONVERGED] = "converged", [CELL_NEWTON_MAX_IT] = "max_it",
    [CELL_NEWTON_BLOWUP] = "blowup",       [CELL_NEWTON_NAN] = "nan",
    [CELL_NEWTON_DOMAIN] = "domain",       [CELL_NEWTON_SINGULAR] = "singular",
    [CELL_NEWTON_MECHANISM] = "mechanism", [CELL_NEWTON_NO_ROOT] = "no_root",
    [CELL_NEWTON_NO_DRIVE] = "no_drive",   [CELL_NEWTON_INTERRUPTED] = "interrupted",
};

const char *cell_newton_result_text(const cell_newton_result *r, char *buf, size_t n)
{
  switch (r->reason) {
  case CELL_NEWTON_CONVERGED: snprintf(buf, n, "converged"); break;
  case CELL_NEWTON_MAX_IT:
    snprintf(buf, n, "%s at its iteration limit (%d), the residual %.2g times the tolerance",
             r->on_arc ? "Newton on the arc" : "Newton", r->iterations, r->ratio);
    break;
  case CELL_NEWTON_BLOWUP:
    snprintf(buf, n, "Newton diverged (the residual grew %.2g-fold in %d iterations)", r->ratio,
             r->iterations);
    break;
  case CELL_NEWTON_NAN: snprintf(buf, n, "a non-finite residual"); break;
  case CELL_NEWTON_DOMAIN: snprintf(buf, n, "inadmissible deformation (J <= 0)"); break;
  case CELL_NEWTON_SINGULAR: snprintf(buf, n, "singular tangent"); break;
  case CELL_NEWTON_INTERRUPTED: snprintf(buf, n, "interrupted (signal)"); break;
  case CELL_NEWTON_NO_DRIVE:
    snprintf(buf, n, "nothing drives the path (no node on the driven plane, or no element in "
             "the fracture process)");
    break;
  case CELL_NEWTON_MECHANISM:
    snprintf(buf, n, "a crack-tip mechanism (node %d, held by damaged elements only, moved "
             "over %d half elements %d times in a row)", r->node, r->reach, r->hits);
    break;
  case CELL_NEWTON_NO_ROOT:
    snprintf(buf, n, "the arc misses the path (no real root of the arc equation)");
    break;
  default: snprintf(buf, n, "?"); break;
  }
  return buf;
}

/* ---- measures of an iterate ----------------------------------------------------------------- */

/* Scale of the nodal forces: the largest internal force, with a floor so that an
 * unloaded state still has a meaningful tolerance. */
static double force_scale(const cell_model *md)
{
  double f = 0;
  for (int d = 0; d < md->ndof; d++) f = fmax(f, fabs(md->fint[d]));
  for (int p = 0; p < 2; p++)
    if (md->pl[p].control == BC_FORCE) f = fmax(f, fabs(md->pl[p].force));
  double s = md->sc->sigma_y > 0 ? md->sc->sigma_y : 1e-3 * md->sc->E;
  double h = md->sc->radius / md->sc->hoop_elements;
  double area = md->kind == CW_AXISYMMETRIC ? 2 * M_PI * md->sc->radius * h : h;
  return fmax(f, 1e-3 * s * area);
}

/* Largest residual over the live equations; the plane equations (a sum over many nodes)
 * are measured against the plane's reaction.  *node: the node of the largest, -1 for a
 * plane equation. */
static double residual_norm(cell_model *md, double fscale, int *node)
{
  double r = 0;
  *node = -1;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d && fabs(md->rhs[d]) / fscale > r) {
      r = fabs(md->rhs[d]) / fscale;
      *node = d / 2;
    }
  for (int p = 0; p < 2; p++)
    if (cell_model_plane_live(md, p)) {
      double R = fabs(cell_model_reaction(md, p));
      if (fabs(md->rhs[md->ndof + p]) / fmax(fscale, R) > r) {
        r = fabs(md->rhs[md->ndof + p]) / fmax(fscale, R);
        *node = -1;
      }
    }
  return r;
}

/* Tell the monitor what this iterate shows. */
static void report(const cell_newton_opts *o, const cell_model *md, cell_newton_iterate *it,
                   double rn, int node, int iterations)
{
  if (!o->monitor) return;
  it->iteration = iterations;
  it->residual = rn;
  it->node = node;
  it->plastic = 0;
  for (int g = 0; g < md->ngp; g++) it->plastic += md->gpt[g].eqps > md->gp[g].eqps;
  it->tied = 0;
  for (int p = 0; p < 2; p++)
    for (int k = 0; k < md->m->n_arc; k++) it->tied += md->ct->tied[p][k];
  o->monitor(o->mctx, it);
}

/* 2-norm of the live residual over the force scale: the merit of the line search. */
static double merit_norm(cell_model *md, double fscale)
{
  double r = 0;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d) r += md->rhs[d] * md->rhs[d];
  for (int p = 0; p < 2; p++)
    if (cell_model_plane_live(md, p)) r += md->rhs[md->ndof + p] * md->rhs[md->ndof + p];
  return sqrt(r) / fscale;
}

/* ---- the iterate an update starts from, for backtracking --------------------------------- */

typedef struct {
  double W[2];
  int live[2];
} iterate;

static void remember_point(cell_model *md, iterate *it)
{
  memcpy(md->u_prev, md->ut, md->ndof * sizeof(double));
  memcpy(md->route_prev, md->route, md->ndof * sizeof(int));
  memcpy(md->pend_prev, md->pend, md->ndof * sizeof(double));
  for (int p = 0; p < 2; p++) {
    it->W[p] = md->pl[p].W;
    it->live[p] = cell_model_plane_live(md, p);
    memcpy(md->tied_prev[p], md->ct->tied[p], md->m->n_arc);
  }
}

/* The remembered iterate plus s times the update (md->dz), its contact set restored. */
static void step_back(cell_model *md, double s, const iterate *it)
{
  for (int d = 0; d < md->ndof; d++)
    if (md->route_prev[d] == d) md->ut[d] = md->u_prev[d] + s * md->dz[d];
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = it->W[p] + (it->live[p] ? s * md->dz[md->ndof + p] : 0);
    memcpy(md->ct->tied[p], md->tied_prev[p], md->m->n_arc);
  }
  cell_model_pend_scale(md, s);
  cell_model_impose(md);
}

/* The largest nodal component of the update over the free dofs; a node moved by more than
 * reach times dlim is counted in res->node/hits (consecutive updates moving the same node
 * that far: the signature of a mechanism). */
static double track_update(const cell_model *md, double dlim, int reach, cell_newton_result *res,
                           int *moved)
{
  double dmax = 0;
  int dm = -1;
  for (int d = 0; d < md->ndof; d++)
    if (md->route[d] == d && fabs(md->dz[d]) > dmax) dmax = fabs(md->dz[d]), dm = d;
  *moved = dm >= 0 ? dm / 2 : -1;
  if (dmax > reach * dlim) {
    const int node = dm / 2;
    res->hits = node == res->node ? res->hits + 1 : 1;
    res->node = node;
  } else {
    res->hits = 0;
  }
  return dmax;
}

static int finish(cell_newton_result *res, cell_newton_reason why, const cell_newton_opts *o)
{
  res->reason = why;
  res->mech_node = res->hits >= o->mechanism_hits ? res->node : -1;
  return 0;
}

/* ---- Newton ------------------------------------------------------------------------------- */

/* Newton on the displacements with an active set: after every update, free nodes that
 * penetrate are tied, and the next update takes each onto its plane with the body's
 * linear response (cell_model_pend_new_ties: projecting the node at once would move it
 * alone, by its penetration, and strain the elements around it by percents -- a residual
 * of the force scale's order in the next iterate, which the tangent of that distorted
 * state then chases); an increment converges only with every tied node on its plane, so
 * no converged state penetrates.  Once an
 * iterate is nearly in equilibrium (relative residual below tol_release), tied nodes of
 * unilateral planes whose contact force is tensile are released: the contact forces of an
 * iterate far from equilibrium say little, and acting on them makes the set chatter.  Each
 * change re-routes the dofs and the system is assembled again.  A node that changes state
 * max_toggles times within the increment is frozen tied (bc_release): an active set that
 * would cycle is resolved, not iterated forever.
 * Backtracking: an update that inverts an element (or, with the merit search, does not
 * decrease the 2-norm merit of the live residual enough) is halved, up to max_backtracks
 * times, before the increment is given up; contact activations of the rejected update are
 * undone with it.  A step that changes the contact set changes the problem: its merit is
 * not comparable, it is accepted unless it inverts an element.
 * A mechanism at a crack tip: opts.mechanism_hits consecutive updates have thrown the same
 * node beyond opts.mechanism_reach half elements, and that node is held only by damaged
 * layer elements.  Newton stops there: more iterations only crawl along the mechanism. */
int cell_newton_solve(cell_model *md, const cell_constraint *c, const cell_newton_opts *o,
                      cell_newton_result *res)
{
  const cell_con_props *pr = cell_con_props_of(c->kind);
  const double gap_tol = o->tol_disp * md->sc->radius;
  memset(res, 0, sizeof *res);
  res->node = res->mech_node = -1;
  res->on_arc = pr->load_plane;
  res->reach = o->mechanism_reach;
  md->dt = c->dt;
  md->track_upl = md->damage_on; /* the fracture-process increment, for path following */
  bc_contact_new_increment(md->ct);
  cell_model_pend_clear(md);
  int cycled = 0;
  cell_con_work w = {0};
  cell_newton_reason why;
  CW_CALL(cell_con_begin(c, md, o, &w, &cycled, &why));
  if (why != CELL_NEWTON_CONVERGED) return finish(res, why, o);

  double s = 1, merit_prev = 0, r0 = -1;
  int released_at = 0; /* the iteration of the last release (solver_opts.c: release_budget) */
  int have_dir = 0, tries = 0, first = 1;
  int patched = 0; /* the first iterate's local correction: 1 just made, 2 done with */
  iterate from = {{0, 0}, {0, 0}};
  cell_newton_iterate shown = {.kind = CELL_ITERATE_UPDATE, .step = 0, .moved = -1};
  for (;;) {
    /* a signal is answered within one iteration (issue 13: exit within a second; an
     * increment at N = 1080 can take several) */
    if (o->interrupted && o->interrupted(o->ictx)) return finish(res, CELL_NEWTON_INTERRUPTED, o);
    /* the tangent only once this iterate is the one the next update starts from
     * (cell_model_complete_tangent below): not at an iterate that converges, that the
     * line search rejects or whose release re-routes the system */
    int rc = cell_model_assemble_mode(md, CELL_ASM_DEFER);
    if (rc < 0) return rc;
    if (patched == 1) {
      patched = 2;
      /* the correction inverted an element: on from the predictor as it was */
      if (rc == CELL_ASSEMBLY_DOMAIN) {
        cell_model_patch_undo(md);
        continue;
      }
    }
    double fs = 0, rn = INFINITY, merit = INFINITY;
    int worst = -1;
    if (rc != CELL_ASSEMBLY_DOMAIN) {
      fs = force_scale(md);
      rn = residual_norm(md, fs, &worst);
      if (pr->merit_search) merit = merit_norm(md, fs);
    }
    report(o, md, &shown, rn, worst, res->iterations);
    if (have_dir && tries < o->max_backtracks &&
        (rc == CELL_ASSEMBLY_DOMAIN ||
         (pr->merit_search &&
          (!isfinite(merit) || merit > (1 - o->armijo * s) * merit_prev)))) {
      s *= 0.5;
      tries++;
      cell_con_back(c, md, &w, s);
      step_back(md, s, &from);
      shown = (cell_newton_iterate){.kind = CELL_ITERATE_BACKTRACK, .step = s, .moved = -1};
      continue;
    }
    if (rc == CELL_ASSEMBLY_DOMAIN) return finish(res, CELL_NEWTON_DOMAIN, o);
    if (!isfinite(rn)) return finish(res, CELL_NEWTON_NAN, o);
    have_dir = 0;
    tries = 0;
    /* The extrapolated predictor repeats the last increment everywhere, also the jump onto
     * the plane of the nodes that increment tied: the layer node beneath such a node is
     * pushed on by that jump, a residual of the force scale's order at one node
     * (compaction at N = 1080: 1.0, in nearly every increment).  The global update that
     * answers it moves the soft plastic zone and unloads a thousand Gauss points, which
     * the next iterates load again.  Solved for locally first, on the patch of elements
     * around the worst nodes and the new ties, most of it is gone before the first global
     * update (1.0 -> 0.17, solver_opts.c: patch_tol).  An iterate with new ties still
     * to go onto their plane is corrected whatever its residual: the residual does not
     * show their way (a stage's first increment: 0, with 44 nodes up to 2e-3 R through
     * the plane at N = 1080).  Not where the layer damages: there the large residuals
     * are the crack tip's, whose softening tangent throws a local solve far. */
    if (first && !patched && pr->patch && !md->damage_on && o->patch_tol > 0 &&
        (rn > o->patch_tol || md->npend > 0)) {
      int neq_patch;
      const cell_patch_newton pn = {.iterations = o->patch_iterations,
                                    .tol = o->patch_local_tol * fs,
                                    .limit = o->update_limit * cell_model_half_element(md),
                                    .backtracks = o->max_backtracks,
                                    .armijo = o->armijo};
      CW_CALL(cell_model_patch_relax(md, o->patch_tol * fs, o->patch_max_eq, &pn, &neq_patch));
      patched = neq_patch > 0 ? 1 : 2;
      if (neq_patch > 0) {
        shown = (cell_newton_iterate){.kind = CELL_ITERATE_PATCH, .patch_eq = neq_patch,
                                      .patch_updates = md->patch.updates, .moved = -1};
        continue;
      }
    }
    const int test = !(pr->predictor_iterate && first);
    int released = 0;
    for (int p = 0; p < 2 && rn <= o->tol_release && test && !md->npend; p++) {
      if (!md->pl[p].unilateral) continue;
      bc_contact_forces(md->ct, p, &md->pl[p], md->fint, md->lambda[p]);
      released += bc_release(md->ct, p, &md->pl[p], md->lambda[p], o->tol_force * fs,
                             o->max_toggles, &cycled);
    }
    if (released) {
      released_at = res->iterations;
      shown = (cell_newton_iterate){.kind = CELL_ITERATE_RELEASE, .released = released,
                                    .moved = -1};
      r0 = -1;
      cell_model_impose(md);
      if (pr->load_plane && !cell_model_plane_live(md, c->plane))
        return finish(res, CELL_NEWTON_NO_DRIVE, o);
      continue;
    }
    /* the blow-up guard's reference: the first iterate since the contact set last
     * changed with every tied node on its plane (before, the residual leaves out the way
     * still to go: at a first contact it is 0; after, the problem is another one) */
    if (r0 < 0 && !md->npend) r0 = rn;
    if (test && rn <= o->tol_force && !md->npend) return finish(res, CELL_NEWTON_CONVERGED, o);
    if (res->iterations - released_at >= o->max_iterations ||
        res->iterations >= o->release_budget * o->max_iterations) {
      res->ratio = rn / o->tol_force;
      return finish(res, CELL_NEWTON_MAX_IT, o);
    }
    if (pr->blowup_guard && r0 >= 0 && rn > o->blowup * fmax(r0, o->tol_force)) {
      res->ratio = rn / fmax(r0, o->tol_force);
      return finish(res, CELL_NEWTON_BLOWUP, o);
    }

    CW_CALL(cell_model_complete_tangent(md));
    CW_CALL(cell_con_direction(c, md, o, &w, rn, first, &why));
    if (why != CELL_NEWTON_CONVERGED) return finish(res, why, o);
    res->iterations++;
    md->n_iterations++;
    /* remember the point, the routing and the contact set the update starts from */
    remember_point(md, &from);
    merit_prev = merit;
    /* an update that moves a node by more than opts.update_limit half elements
     * (update_limit_damage in a damaging stage; a node held by nearly failed elements, a
     * contact front) is shortened to that: the tangent says nothing reliable that far
     * away.  The mechanism test counts in half elements */
    const double dlim = cell_model_half_element(md);
    int moved;
    const double dmax = track_update(md, dlim, o->mechanism_reach, res, &moved);
    if (md->damage_on && res->hits >= o->mechanism_hits &&
        cell_model_held_by_damage(md, res->node, o->mechanism_D))
      return finish(res, CELL_NEWTON_MECHANISM, o);
    const double lim = (md->damage_on ? o->update_limit_damage : o->update_limit) * dlim;
    s = pr->step_limit && dmax > lim ? lim / dmax : 1;
    have_dir = 1;
    cell_con_advance(c, md, &w);
    for (int d = 0; d < md->ndof; d++)
      if (md->route[d] == d) md->ut[d] += s * md->dz[d];
    for (int p = 0; p < 2; p++)
      if (from.live[p]) md->pl[p].W += s * md->dz[md->ndof + p];
    cell_model_pend_scale(md, s);
    cell_model_impose(md);
    int activated = 0;
    for (int p = 0; p < 2; p++) {
      memcpy(md->tied_was[p], md->ct->tied[p], md->m->n_arc);
      activated += bc_activate(md->ct, p, &md->pl[p], md->x, gap_tol, o->max_toggles, &cycled);
    }
    if (activated) cell_model_pend_new_ties(md);
    cell_model_impose(md);
    if (activated) merit_prev = INFINITY, r0 = -1;
    shown = (cell_newton_iterate){.kind = CELL_ITERATE_UPDATE, .step = s, .activated = activated,
                                  .reach = dmax / dlim, .moved = moved};
    first = 0;
  }
}
