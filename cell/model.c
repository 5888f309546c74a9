/* model.c -- the discrete cell's state: creation, commit and revert, the quantities of a
 * state and checkpoints (see model.h; the assembly is in assemble.c, the crack-tip
 * mechanism in mechanism.c, the Newton solve in newton.c). */
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "model_impl.h"

/* ---- the speed unit ------------------------------------------------------------------ */

static int cmp_dbl(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int cell_model_factor_unit(const cell_scene *sc, const cell_mesh *m, int reps, double *seconds)
{
  if (reps < 1) reps = 1;
  cell_model *md = NULL;
  cell_linsolve *ls = NULL;
  double *t = NULL;
  int rc = cell_model_create(sc, m, &md);
  if (!rc) {
    cell_model_impose(md);
    rc = cell_model_assemble(md, 1);
    if (rc > 0) rc = CW_ERROR(CW_ERR_INTERNAL, "the virgin mesh does not assemble");
  }
  /* the elastic tangent is symmetric positive definite: CHOLMOD, as the unit */
  if (!rc) rc = cell_linsolve_create(md->neq, md->Ap, md->Ai, CELL_LS_CHOLMOD, &ls);
  if (!rc && !(t = malloc(reps * sizeof *t))) rc = CW_ERROR(CW_ERR_MEM, "out of memory");
  if (!rc) rc = cell_linsolve_factor(ls, md->Ax); /* the symbolic analysis, not timed */
  for (int k = 0; !rc && k < reps; k++) {
    double t0 = cell_clock();
    rc = cell_linsolve_factor(ls, md->Ax);
    t[k] = cell_clock() - t0;
  }
  cell_ls_stats st = {0};
  if (ls) cell_linsolve_stats(ls, &st);
  if (rc > 0 || (!rc && st.kind != CELL_LS_CHOLMOD))
    rc = CW_ERROR(CW_ERR_INTERNAL, "the elastic tangent is not positive definite");
  if (!rc) {
    qsort(t, reps, sizeof *t, cmp_dbl);
    *seconds = reps % 2 ? t[reps / 2] : 0.5 * (t[reps / 2 - 1] + t[reps / 2]);
  }
  free(t);
  cell_linsolve_destroy(&ls);
  cell_model_destroy(&md);
  return rc;
}

/* ---- creation ------------------------------------------------------------------------ */

int cell_model_create(const cell_scene *sc, const cell_mesh *m, cell_model **out)
{
  cell_model *md;
  CW_CALLOC(md, 1);
  *out = md;
  md->sc = sc;
  md->m = m;
  md->kind = sc->kind;
  md->nnode = m->nnode;
  md->nelem = m->nelem;
  md->ngp = 4 * m->nelem;
  md->ndof = 2 * m->nnode;
  md->neq = md->ndof + 2;

  mat_props *p = &md->mat;
  memset(p, 0, sizeof *p);
  p->E = sc->E;
  p->nu = sc->nu;
  p->sigma_y = sc->sigma_y;
  p->dmax = sc->dmax;
  p->viscosity = 0;
  CW_CALL(mat_props_check(p));
  md->mat_layer = *p;
  mat_props *q = &md->mat_layer;
  q->n_init = sc->n_init;
  memcpy(q->init_eta, sc->init_eta, sizeof q->init_eta);
  memcpy(q->init_eps0, sc->init_eps0, sizeof q->init_eps0);
  /* the cohesion level is G / (sigma_y R); an elastic particle (sigma_y = 0) never
   * yields, so never initiates damage: keep G finite */
  q->G = sc->G_over * (sc->sigma_y > 0 ? sc->sigma_y : 1) * sc->radius;
  q->viscosity = sc->viscosity;
  CW_CALL(mat_props_check(q));

  int nn = m->nnode, ne = m->nelem, ndof = md->ndof;
  CW_CALLOC(md->lchar, ne);
  CW_CALLOC(md->evol, ne);
  for (int e = 0; e < ne; e++) {
    double X[8];
    for (int I = 0; I < 4; I++) {
      X[2 * I] = m->X[2 * m->conn[4 * e + I]];
      X[2 * I + 1] = m->X[2 * m->conn[4 * e + I] + 1];
    }
    /* ABAQUS's characteristic length of a 2D continuum element is sqrt(area); the
     * option `thickness` uses the layer thickness, the width of the band */
    md->lchar[e] = sc->length_thickness ? m->thickness : sqrt(cell_element_area(X, NULL));
    /* Pappus: an axisymmetric element sweeps 2 pi times its area times its centroid's r */
    const double A = fabs(cell_element_area(X, NULL));
    md->evol[e] = md->kind == CW_AXISYMMETRIC ? 2 * M_PI * A * cell_element_centroid_x(X) : A;
    md->vol0 += md->evol[e];
  }
  CW_CALLOC(md->mirror, ndof);
  for (int k = 0; k < m->n_axis_x; k++) md->mirror[2 * m->axis_x[k] + 1] = 1;
  for (int k = 0; k < m->n_axis_y; k++) md->mirror[2 * m->axis_y[k]] = 1;

  CW_CALLOC(md->u, ndof);
  CW_CALLOC(md->ut, ndof);
  CW_CALLOC(md->du, ndof);
  CW_CALLOC(md->u_prev, ndof);
  CW_CALLOC(md->route_prev, ndof);
  CW_CALLOC(md->pend, ndof);
  CW_CALLOC(md->pend_prev, ndof);
  CW_CALLOC(md->fint, ndof);
  CW_CALLOC(md->x, ndof);
  CW_CALLOC(md->route, ndof);
  CW_CALLOC(md->gp, md->ngp);
  CW_CALLOC(md->gpt, md->ngp);
  md->path_stamp = -1;
  if (sc->path_integration > 0) {
    CW_CALLOC(md->path_start, md->ngp);
    CW_CALLOC(md->path_ok, m->nelem);
  }
  CW_CALLOC(md->sig, 4 * md->ngp);
  CW_CALLOC(md->sigt, 4 * md->ngp);
  CW_CALLOC(md->efailed, ne);
  CW_CALLOC(md->held, nn);
  for (int g = 0; g < md->ngp; g++) mat_state_init(&md->gp[g]);
  memcpy(md->gpt, md->gp, md->ngp * sizeof(mat_state));
  CW_CALL(bc_contact_create(m->n_arc, m->arc, &md->ct));
  for (int p2 = 0; p2 < 2; p2++) {
    CW_CALLOC(md->tied_c[p2], m->n_arc);
    CW_CALLOC(md->lambda[p2], m->n_arc);
    CW_CALLOC(md->tied_prev[p2], m->n_arc);
    CW_CALLOC(md->tied_was[p2], m->n_arc);
  }
  md->pl[BC_TOP] = (bc_plane){.comp = 1, .pos0 = sc->radius, .control = BC_ABSENT, .unilateral = 1};
  md->pl[BC_SIDE] = (bc_plane){.comp = 0, .pos0 = sc->radius, .control = BC_ABSENT, .unilateral = 1};

  CW_CALL(cell_model_build_pattern(md));
  CW_CALLOC(md->rhs, md->neq);
  CW_CALLOC(md->dz, md->neq);
  for (int k = 0; k < 4; k++) CW_CALLOC(md->work[k], md->neq);
  CW_CALLOC(md->gupl, md->neq);
  CW_CALLOC(md->rpend, md->neq);
  CW_CALLOC(md->patch.mark, nn);
  CW_CALLOC(md->patch.eq, ndof);
  CW_CALLOC(md->patch.ut, ndof);
  CW_CALLOC(md->patch.pend, ndof);
  CW_CALLOC(md->patch.elem, ne);

  /* CHOLMOD where the tangent is symmetric: Hencky elasticity without plasticity or
   * damage has a potential, and the F-bar form used is variational; otherwise GMRES on
   * the symmetric part's LDL' (linsolve.c says why), or LU where GMRES is switched off. */
  int symmetric = sc->sigma_y == 0;
  md->ls_kind = sc->linear_solver == 1   ? CELL_LS_UMFPACK
                : sc->linear_solver == 2 ? CELL_LS_CHOLMOD
                : sc->linear_solver == 3 ? CELL_LS_LDLT
                : symmetric              ? CELL_LS_CHOLMOD
                : sc->krylov_maxit > 0   ? CELL_LS_LDLT
                                         : CELL_LS_UMFPACK;
  CW_CALL(cell_linsolve_create(md->neq, md->Ap, md->Ai, md->ls_kind, &md->ls));
  cell_model_impose(md);
  return 0;
}

void cell_model_destroy(cell_model **pmd)
{
  cell_model *md = *pmd;
  if (!md) return;
  cell_linsolve_destroy(&md->ls);
  bc_contact_destroy(&md->ct);
  free(md->lchar);
  free(md->evol);
  free(md->mirror);
  free(md->u);
  free(md->ut);
  free(md->du);
  free(md->u_prev);
  free(md->route_prev);
  free(md->pend);
  free(md->pend_prev);
  free(md->rpend);
  free(md->fint);
  free(md->x);
  free(md->route);
  free(md->gp);
  free(md->gpt);
  free(md->path_start);
  free(md->path_ok);
  free(md->sig);
  free(md->sigt);
  free(md->efailed);
  free(md->held);
  for (int p = 0; p < 2; p++) {
    free(md->tied_c[p]);
    free(md->lambda[p]);
    free(md->tied_prev[p]);
    free(md->tied_was[p]);
  }
  free(md->Ap);
  free(md->Ai);
  free(md->Ax);
  free(md->diag);
  free(md->epos);
  free(md->eK);
  free(md->etan);
  free(md->eref);
  free(md->ef);
  free(md->eupl);
  free(md->esf);
  free(md->erc);
  free(md->rhs);
  free(md->dz);
  for (int k = 0; k < 4; k++) free(md->work[k]);
  free(md->gupl);
  free(md->patch.mark);
  free(md->patch.eq);
  free(md->patch.ut);
  free(md->patch.pend);
  free(md->patch.K);
  free(md->patch.b);
  free(md->patch.r);
  free(md->patch.dz);
  free(md->patch.z0);
  free(md->patch.elem);
  free(md);
  *pmd = NULL;
}

double cell_model_half_element(const cell_model *md)
{
  return 0.5 * M_PI / 2 * (md->sc->radius - md->sc->layer_thickness) / md->sc->hoop_elements;
}

/* ---- commit / revert ------------------------------------------------------------------------ */

int cell_model_update_holds(cell_model *md)
{
  const cell_mesh *m = md->m;
  unsigned char *live = calloc(m->nnode, 1);
  if (!live) return CW_ERROR(CW_ERR_MEM, "out of memory");
  for (int e = 0; e < m->nelem; e++)
    if (!md->efailed[e])
      for (int I = 0; I < 4; I++) live[m->conn[4 * e + I]] = 1;
  for (int n = 0; n < m->nnode; n++) md->held[n] = !live[n];
  for (int k = 0; k < m->n_arc; k++) {
    md->ct->blocked[k] = md->held[m->arc[k]];
    if (md->held[m->arc[k]])
      for (int p = 0; p < 2; p++) md->ct->tied[p][k] = md->tied_c[p][k] = 0;
  }
  free(live);
  return 0;
}

double cell_model_trial_deqps(const cell_model *md, double *zone)
{
  double dep = 0, vflow = 0;
  for (int e = 0; e < md->m->nelem; e++) {
    /* a failed element is out of the assembly: its trial state is whatever it was when
     * it failed (a crack-tip failure leaves a failed trial there), not this increment's */
    if (md->efailed[e]) continue;
    double s = 0;
    for (int g = 0; g < 4; g++) s += md->gpt[4 * e + g].eqps - md->gp[4 * e + g].eqps;
    dep += 0.25 * md->evol[e] * s;
    if (s > 0) vflow += md->evol[e];
  }
  if (zone) *zone = vflow > 0 ? dep / vflow : 0;
  return md->vol0 > 0 ? dep / md->vol0 : 0;
}

int cell_model_commit(cell_model *md, double dt)
{
  const cell_mesh *m = md->m;
  for (int d = 0; d < md->ndof; d++) md->du[d] = md->ut[d] - md->u[d];
  for (int p = 0; p < 2; p++) md->dW[p] = md->pl[p].W - md->W_c[p];
  md->inc_deqps = cell_model_trial_deqps(md, &md->inc_deqps_zone);
  md->n_commit++;
  memcpy(md->u, md->ut, md->ndof * sizeof(double));
  memcpy(md->gp, md->gpt, md->ngp * sizeof(mat_state));
  memcpy(md->sig, md->sigt, 4 * md->ngp * sizeof(double));
  for (int p = 0; p < 2; p++) {
    md->W_c[p] = md->pl[p].W;
    memcpy(md->tied_c[p], md->ct->tied[p], m->n_arc);
  }
  md->time += dt;
  /* An element fails once one of its points has (ABAQUS: "at any one integration
   * location"): it leaves the assembly; nodes left without live elements are held. */
  int newly = 0;
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    for (int g = 0; g < 4; g++)
      if (md->gp[4 * e + g].failed) {
        md->efailed[e] = 1;
        newly++;
        break;
      }
  }
  if (newly) CW_CALL(cell_model_update_holds(md));
  return newly;
}

void cell_model_revert(cell_model *md)
{
  cell_model_pend_clear(md);
  for (int p = 0; p < 2; p++) {
    md->pl[p].W = md->W_c[p];
    memcpy(md->ct->tied[p], md->tied_c[p], md->m->n_arc);
  }
  memcpy(md->ut, md->u, md->ndof * sizeof(double));
  cell_model_impose(md);
}

/* ---- quantities ----------------------------------------------------------------------------- */

double cell_model_area(const cell_model *md)
{
  const cell_mesh *m = md->m;
  double A = 0;
  for (int e = 0; e < m->nelem; e++) {
    double X[8], ue[8];
    for (int I = 0; I < 4; I++)
      for (int c = 0; c < 2; c++) {
        X[2 * I + c] = m->X[2 * m->conn[4 * e + I] + c];
        ue[2 * I + c] = md->ut[2 * m->conn[4 * e + I] + c];
      }
    A += cell_element_area(X, ue);
  }
  return A;
}

double cell_model_reaction(cell_model *md, int pl)
{
  if (md->pl[pl].control == BC_ABSENT) return 0;
  return bc_contact_forces(md->ct, pl, &md->pl[pl], md->fint, md->lambda[pl]);
}

double cell_model_contact_length(cell_model *md, int pl, int *ntied)
{
  bc_contact_forces(md->ct, pl, &md->pl[pl], md->fint, md->lambda[pl]);
  return bc_contact_length(md->ct, pl, &md->pl[pl], md->x, md->lambda[pl], ntied);
}

double cell_model_cell_size(const cell_model *md, int pl)
{
  if (md->pl[pl].control != BC_ABSENT) return bc_plane_position(&md->pl[pl]);
  /* no plane: the extent of the particle along that axis */
  double L = 0;
  int c = md->pl[pl].comp;
  for (int n = 0; n < md->nnode; n++) L = fmax(L, md->x[2 * n + c]);
  return L;
}

int cell_model_failed_layer(const cell_model *md)
{
  int n = 0;
  for (int e = 0; e < md->nelem; e++) n += md->efailed[e] && md->m->eset[e] == CELL_SET_LAYER;
  return n;
}

void cell_model_profile(cell_model *md, int pl, double *coord, double *p)
{
  bc_contact_forces(md->ct, pl, &md->pl[pl], md->fint, md->lambda[pl]);
  bc_pressure(md->ct, pl, md->x, md->lambda[pl], md->kind, coord, p);
}

/* ---- checkpoints ---------------------------------------------------------------------------- */

int cell_model_save(const cell_model *md, cell_checkpoint *ck)
{
  const cell_mesh *m = md->m;
  if (!ck->u) CW_CALL(cell_checkpoint_alloc(ck, m->nnode, m->nelem, m->n_arc));
  memcpy(ck->u, md->u, md->ndof * sizeof(double));
  memcpy(ck->gp, md->gp, md->ngp * sizeof(mat_state));
  memcpy(ck->sig, md->sig, 4 * md->ngp * sizeof(double));
  memcpy(ck->efailed, md->efailed, m->nelem);
  for (int p = 0; p < 2; p++) {
    ck->W[p] = md->W_c[p];
    memcpy(ck->tied[p], md->tied_c[p], m->n_arc);
  }
  ck->time = md->time;
  ck->damage_on = md->damage_on;
  return 0;
}

int cell_model_load(cell_model *md, const cell_checkpoint *ck)
{
  const cell_mesh *m = md->m;
  CW_CHECK(ck->nnode == m->nnode && ck->nelem == m->nelem && ck->n_arc == m->n_arc,
           CW_ERR_INPUT, "checkpoint does not match the mesh (%d nodes, %d elements; mesh has %d, %d)",
           ck->nnode, ck->nelem, m->nnode, m->nelem);
  memcpy(md->u, ck->u, md->ndof * sizeof(double));
  memcpy(md->gp, ck->gp, md->ngp * sizeof(mat_state));
  memcpy(md->gpt, ck->gp, md->ngp * sizeof(mat_state));
  memcpy(md->sig, ck->sig, 4 * md->ngp * sizeof(double));
  memcpy(md->sigt, ck->sig, 4 * md->ngp * sizeof(double));
  memcpy(md->efailed, ck->efailed, m->nelem);
  for (int p = 0; p < 2; p++) {
    md->W_c[p] = ck->W[p];
    memcpy(md->tied_c[p], ck->tied[p], m->n_arc);
  }
  md->time = ck->time;
  md->damage_on = ck->damage_on;
  md->n_commit++;
  /* held, frozen and blocked nodes follow from the failed and damaged elements */
  CW_CALL(cell_model_update_holds(md));
  cell_model_revert(md);
  return 0;
}
