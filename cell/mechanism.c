/* mechanism.c -- the crack-tip mechanism: which arc nodes are held by nothing but
 * damaged layer elements, and the remedy that fails the most damaged of them (see
 * model.h, cell_model_fail_crack_tip).  The damage threshold is one option,
 * cell_newton_opts.mechanism_D, for Newton's mechanism test and for the remedy. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cw_err.h"
#include "model_impl.h"

int cell_model_held_by_damage(const cell_model *md, int n, double Dmin)
{
  const cell_mesh *m = md->m;
  int any = 0; /* live elements at n */
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    int has = 0;
    for (int I = 0; I < 4; I++) has |= m->conn[4 * e + I] == n;
    if (!has) continue;
    double De = 0;
    for (int g = 0; g < 4; g++) De = fmax(De, md->gp[4 * e + g].Dv);
    if (m->eset[e] != CELL_SET_LAYER || De < Dmin) return 0;
    any = 1;
  }
  if (!any) return 0;
  for (int k = 0; k < m->n_arc; k++)
    if (m->arc[k] == n) return 1;
  return 0;
}

int cell_model_fail_crack_tip(cell_model *md, int node, double Dmin, double *D_failed)
{
  const cell_mesh *m = md->m;
  /* per node: held by firm elements (not layer, or D < Dmin)?  its most damaged element */
  unsigned char *firm = calloc(m->nnode, 1);
  int *worst = malloc(m->nnode * sizeof(int));
  double *Dworst = calloc(m->nnode, sizeof(double));
  if (!firm || !worst || !Dworst) {
    free(firm), free(worst), free(Dworst);
    return CW_ERROR(CW_ERR_MEM, "out of memory");
  }
  for (int n = 0; n < m->nnode; n++) worst[n] = -1;
  for (int e = 0; e < m->nelem; e++) {
    if (md->efailed[e]) continue;
    double De = 0;
    for (int g = 0; g < 4; g++) De = fmax(De, md->gp[4 * e + g].Dv);
    for (int I = 0; I < 4; I++) {
      const int n = m->conn[4 * e + I];
      if (m->eset[e] != CELL_SET_LAYER || De < Dmin) firm[n] = 1;
      if (worst[n] < 0 || De > Dworst[n]) worst[n] = e, Dworst[n] = De;
    }
  }
  int best = -1;
  double Dbest = 0;
  for (int k = 0; k < m->n_arc; k++) {
    const int n = m->arc[k];
    if (node >= 0 && n != node) continue;
    if (worst[n] >= 0 && !firm[n] && Dworst[n] > Dbest) Dbest = Dworst[n], best = worst[n];
  }
  free(firm), free(worst), free(Dworst);
  if (best < 0) return 0;
  md->efailed[best] = 1;
  md->n_commit++;
  /* the committed state, failed; the trial too -- points and stresses -- which the
   * assembly no longer writes for this element and the next commit copies (it held the
   * thrown-away trial: a resumed run, whose trial starts as the committed state, then
   * wrote other stresses for the element; tests/cell/test_resume.c) */
  for (int g = 0; g < 4; g++) {
    md->gp[4 * best + g].failed = 1;
    md->gpt[4 * best + g] = md->gp[4 * best + g];
    memcpy(md->sigt + 4 * (4 * best + g), md->sig + 4 * (4 * best + g), 4 * sizeof(double));
  }
  *D_failed = Dbest;
  CW_CALL(cell_model_update_holds(md));
  cell_model_revert(md);
  return 1;
}
