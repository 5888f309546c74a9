/* validate.h -- the finite-element contact against the analytic solutions (part of the
 * cell module; SPEC section 8): used by the tests, `make bench` and `cellwork compare`.
 *
 * Two comparisons:
 *  - Hertz at one row of an elastic compaction (cell_hertz_compare);
 *  - the contact-validation cell (SPEC section 1, thesis 4.4.2, Figs. 4.10-4.12): a sphere
 *    (axisymmetric) or cylinder (plane strain) pressed by the top plane to the contact
 *    radius a0, side plane absent, then unloaded; each recorded load level of the unloading
 *    stage is compared with the Mesarovic-Johnson non-adhesive solution (M&J "singular"
 *    with w = 0) and with a Hertz profile (cell_validation_*; `cellwork compare`).
 *
 * Normalizations of the unloading comparison (CONTACT-MODELS.md "Elastic unloading ...",
 * bc_analytic.h), with Fy the top reaction of the history and a = a_top:
 *   axisymmetric   P = Fy (the whole force),            P0 = Fy0, p0 = P0/(pi a0^2);
 *   plane strain   P = 2 Fy (the quarter cell carries    P0 = 2 Fy0, p0 = P0/(2 a0)
 *                  the half 0 <= x <= a of the width 2a)  (= Fy0/a0);
 * so that P0 = pi a0^2 p0 (3D) and P0 = 2 a0 p0 (2D) are exactly bc_mj_P0 of a bc_mj
 * handle built with this p0 and a0 (checked at run time), and P/P0 = Fy/Fy0 in both.
 */
#ifndef CELL_VALIDATE_H
#define CELL_VALIDATE_H

#include <stdio.h>

#include "record.h"
#include "scene.h"

/* Hertz at one history row of an elastic compaction (top contact, side plane absent). */
typedef struct {
  double P;       /* load of the full contact: 2 Fy per unit thickness (plane strain: the
                     quarter carries half the width), Fy (axisymmetric, full circle) */
  double a_fe;    /* FE contact size (interpolated edge) */
  double a_hertz; /* Hertz contact size at P */
  double err_a;   /* (a_fe - a_hertz) / a_hertz */
  double pmax;    /* Hertz centre pressure at P */
  double rms_p;   /* RMS over the FE contact nodes of (p_fe - p_hertz), over pmax */
  int nodes;      /* FE nodes in contact */
} cell_hertz_cmp;

/* Compare row `row` of record r (a compaction of scene sc) with Hertz. */
int cell_hertz_compare(const cell_scene *sc, const cell_stage_record *r, int row,
                       cell_hertz_cmp *out);

/* ---- the contact-validation cell during unloading -------------------------------------- */

/* Positive outcome of cell_validation_compute: the scene / record is not a contact-
 * validation run (the reason is in cell_validation.why; nothing else is set). */
enum { CELL_VAL_NOT_VALIDATION = 1 };

/* What a compared row is. */
typedef enum {
  CELL_VAL_START = 0,  /* the first unloading row: P/P0 = 1, c = a0 */
  CELL_VAL_LANDED = 1, /* a row where the step control landed on an unloading.at fraction */
  CELL_VAL_END = 2     /* the last row of unloading (P ~ 0); not drawn as an analytic profile */
} cell_val_kind;

#define CELL_VAL_MAX_LEVELS (CELL_MAX_LIST + 2)
#define CELL_VAL_INNER 0.8 /* the start's non-uniformity is measured over r <= 0.8 a0 */
#define CELL_VAL_LAND_TOL 1e-2 /* a row is "landed" on a target when |P/P0 - at| <= this:
                                  the driver lands to 1e-6 (control_disp.c) except across a jump
                                  of the reaction (a node that comes into contact at the
                                  tensile edge of a tied contact), where it brackets the
                                  jump to 1e-10 R; the row's own P/P0 is what is compared */

/* One compared row.  Pressures are over p0, lengths over a0.  RMS values are taken over
 * the FE contact nodes of the row (arc nodes with p != 0, i.e. tied), unweighted. */
typedef struct {
  cell_val_kind kind;
  double target;        /* requested P/P0: 1 (start), the unloading.at value, 0 (end) */
  int row, increment;   /* history row and its increment number */
  double P_over_P0;     /* FE Fy/Fy0 */
  double c_over_a0;     /* FE contact radius a_top/a0 */
  double c_mj_over_a0;  /* M&J non-adhesive contact radius at this P/P0 (clamped to [0,1]) */
  double dc;            /* c_over_a0 - c_mj_over_a0 */
  double P_mj_over_P0;  /* M&J non-adhesive P/P0 at the FE's c (the load curve, Fig. 4.10c) */
  double dP;            /* P_over_P0 - P_mj_over_P0: well conditioned where c(P) is not
                           (2D: dc/d(P/P0) = (1 - P/P0)/c grows as the load falls) */
  double rms_mj;        /* RMS of p_fe/p0 - M&J non-adhesive p/p0 at the FE's c */
  double rms_mj_load;   /* ... - M&J non-adhesive p/p0 at M&J's c(P/P0) (the drawn curve) */
  double rms_hertz;     /* ... - Hertz p/p0 with the FE load and the FE contact size:
                           pmax = 3P/(2 pi c^2) (3D), 2P/(pi c) (2D, P over 2c) */
  int nodes;            /* FE contact nodes */
  double p_min, r_p_min;/* smallest FE pressure (most negative: peak tension) and its r */
  double p_max, r_p_max;/* largest FE pressure and its r */
  int failed;           /* failed layer elements (history column) */
} cell_val_level;

typedef struct {
  int dim;                /* 3 axisymmetric, 2 plane strain */
  cell_cohesion cohesion;
  int N;                  /* hoop elements */
  double R, E, nu, Estar, sigma_y;
  double Fy0, a0, P0, p0; /* P0 the full load (3D Fy0, 2D 2 Fy0), p0 the FE mean pressure */
  /* The FE pressure at the start of unloading, over p0: */
  int start_nodes;        /* contact nodes at the start */
  int inner_nodes;        /* of them with r <= CELL_VAL_INNER a0 */
  double inner_max, inner_min, inner_rms; /* max, min, RMS(p/p0 - 1) over the inner nodes */
  double inner_mean;      /* mean p/p0 over the inner nodes */
  double start_max, r_start_max; /* max over the whole contact and where */
  double edge_p, r_edge;  /* the outermost contact node */
  int nlevel;
  cell_val_level lev[CELL_VAL_MAX_LEVELS];
  int nmissing;           /* unloading.at targets with no landed row (a stopped stage) */
  double missing[CELL_MAX_LIST];
  int stage_status;       /* 0 converged, 1 stopped */
  char stage_reason[256];
  char why[256];          /* CELL_VAL_NOT_VALIDATION: the reason */
} cell_validation;

/* Compare the unloading record `unl` of scene sc (a contact-validation run: compaction to
 * contact_radius, side = none) with M&J and Hertz.  Returns 0, CELL_VAL_NOT_VALIDATION
 * (v->why says why), or a negative error. */
int cell_validation_compute(const cell_scene *sc, const cell_stage_record *unl,
                            cell_validation *v);

/* Write the group /validation into an existing cellwork output file (opened read-write),
 * replacing an older one (built as /validation.partial, then renamed).  Layout: see
 * validate.c (the top comment) and studies/output-layout.md. */
int cell_validation_write(const char *path, const cell_validation *v);

/* Print the comparison: a human table (json = 0) or exactly one JSON object (json = 1). */
int cell_validation_print(const cell_validation *v, const char *path, int json, FILE *out);

/* The scene of an output file, rebuilt from its /scene attributes (every key, as written
 * by cellwork run).  CW_ERR_INPUT if the file is not a cellwork output. */
int cell_validation_read_scene(const char *path, cell_scene *sc);

/* `cellwork compare OUT.h5 [--json]`: reads the scene and the unloading stage, compares,
 * writes /validation and prints.  Returns an exit status: 0; 2 bad arguments, a missing
 * file, not a cellwork output, or not a contact-validation run (with a message); 1 a
 * failure reading or writing an existing file. */
int cell_cmd_compare(int argc, char **argv, FILE *out);

#endif
