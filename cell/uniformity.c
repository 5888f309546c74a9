/* uniformity.c -- `cellwork uniformity OUT.h5 [STAGE]`: how uniform the contact pressure
 * is, row by row (issue 3: "the top contact pressure becomes nearly uniform while
 * a < 0.5 R").  For each history row: RD, the contact lengths, and for each contact the
 * ratio max/min of the pressure over the nodes in the inner 80 % of the contact, and the
 * mean pressure over that part divided by sigma_y -- of the nodal pressures, and of the
 * pressures smoothed by a (1/4, 1/2, 1/4) average over neighbouring contact nodes: the
 * nodal values carry a node-to-node scatter of some 10 % that the irregular core mesh
 * under the one-element layer imprints on the contact forces, and the smoothed ratio
 * measures the shape of the profile rather than that scatter. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cell.h"
#include "cw_err.h"

/* max/min and mean of the pressure over the nodes with |coordinate| < 0.8 a, raw and
 * smoothed (arc neighbours i-1, i+1 that are in contact; at the ends, the node itself). */
static void inner_stats(const double *x, const double *p, int n, double a, double *ratio,
                        double *mean, double *ratio_s)
{
  double lo = INFINITY, hi = -INFINITY, los = INFINITY, his = -INFINITY, s = 0;
  int k = 0;
  for (int i = 0; i < n; i++) {
    if (p[i] == 0 || fabs(x[i]) >= 0.8 * a) continue;
    double pl = (i > 0 && p[i - 1] != 0) ? p[i - 1] : p[i];
    double pr = (i + 1 < n && p[i + 1] != 0) ? p[i + 1] : p[i];
    double ps = 0.25 * pl + 0.5 * p[i] + 0.25 * pr;
    lo = fmin(lo, p[i]);
    hi = fmax(hi, p[i]);
    los = fmin(los, ps);
    his = fmax(his, ps);
    s += p[i];
    k++;
  }
  *ratio = (k >= 2 && lo > 0) ? hi / lo : 0;
  *ratio_s = (k >= 2 && los > 0) ? his / los : 0;
  *mean = k ? s / k : 0;
}

int cell_cmd_uniformity(const char *path, const char *stage, FILE *out)
{
  cell_stage_record r;
  memset(&r, 0, sizeof r);
  int rc = cell_output_read_stage(path, stage, &r);
  if (rc > 0) rc = CW_ERROR(CW_ERR_INPUT, "%s: no stage \"%s\"", path, stage);
  if (rc) {
    cell_record_free(&r);
    return rc == CW_ERR_INPUT ? CELL_EXIT_INPUT : CELL_EXIT_ERROR;
  }
  fprintf(out, "increment,RD,a_top,a_side,top_max_over_min,top_smoothed_max_over_min,top_mean_p,"
               "side_max_over_min,side_smoothed_max_over_min,side_mean_p\n");
  for (int i = 0; i < r.nrow; i++) {
    const double *h = r.rows + (size_t)i * CELL_H_NCOL;
    double rt, mt, st, rs, ms, ss;
    inner_stats(r.top_x + (size_t)i * r.n_arc, r.top_p + (size_t)i * r.n_arc, r.n_arc,
                h[CELL_H_A_TOP], &rt, &mt, &st);
    /* the side contact runs along y from the x axis */
    inner_stats(r.side_y + (size_t)i * r.n_arc, r.side_p + (size_t)i * r.n_arc, r.n_arc,
                h[CELL_H_A_SIDE], &rs, &ms, &ss);
    fprintf(out, "%d,%.9g,%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", (int)h[CELL_H_INCREMENT],
            h[CELL_H_RD], h[CELL_H_A_TOP], h[CELL_H_A_SIDE], rt, st, mt, rs, ss, ms);
  }
  cell_record_free(&r);
  return 0;
}
