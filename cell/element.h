/* element.h -- the four-node F-bar quadrilateral of cellwork (part of the cell module).
 *
 * Total Lagrangian, large deformation, plane strain or axisymmetric from one code.  The
 * F-bar method (de Souza Neto, Peric, Dutko, Owen, IJSS 33 (1996) 3277) replaces the
 * volumetric part of F at each of the 2x2 Gauss points by the element-centre one,
 *     Fbar = (J0 / J)^(1/d) F,     d = 2 (plane strain, in-plane block), 3 (axisymmetric),
 * which removes volumetric locking under isochoric plastic flow.  We use the variational
 * form: the internal force is the derivative of the stored energy at Fbar,
 *     f_a = int P(Fbar) : dFbar/du_a dV0,
 * so the tangent is the exact second derivative (symmetric whenever dP/dF has major
 * symmetry, i.e. for hyperelastic Hencky), and element tangents are checked against
 * finite differences of f in the tests.
 */
#ifndef CELL_ELEMENT_H
#define CELL_ELEMENT_H

#include "mat.h"
#include "scene.h"

enum { CELL_ELEM_OK = 0, CELL_ELEM_CUT = 1 };

/* Everything an element evaluation needs besides its nodal arrays. */
typedef struct {
  cw_kind kind;        /* plane strain or axisymmetric */
  const mat_props *mat;  /* material of this element */
  mat_input in;          /* damage on/off, characteristic length, dt, tangent wanted */
  int fbar;              /* 1: F-bar (default); 0: standard displacement Q4 (tests) */
  int element_damage;    /* 1: one damage state per element, driven by the mean plastic
                            strain increment of its points; 0: per point */
  double *upl;           /* if not NULL (element damage): receives the increment of the
                            element's plastic displacement after initiation [8] and its
                            derivatives with respect to the 8 dofs [0..7] (with tangent);
                            left untouched by elements without active damage */
} cell_elem_ctx;

/* Internal force and tangent of one element.
 * X[8] reference coordinates (x1, y1, ..., x4, y4), counter-clockwise; u[8] nodal
 * displacements; old[4] committed states of the Gauss points (read-only).
 * Outputs: trial[4] states, f[8] internal force (per unit thickness in plane strain,
 * over the full circle 2 pi r in axisymmetry), K[64] tangent df/du row-major (only if
 * ec->in.tangent), sig[4][4] Cauchy stress {s11, s22, s12, s33} at the Gauss points
 * (may be NULL), *step_factor the smallest of the points' suggestions.
 * Returns CELL_ELEM_OK, or CELL_ELEM_CUT when a point rejects the deformation (J <= 0,
 * inverted element): the step must be cut.  Points that have failed (damage) carry
 * nothing and contribute nothing. */
int cell_element(const cell_elem_ctx *ec, const double X[8], const double u[8],
                 const mat_state old[4], mat_state trial[4], double f[8], double *K,
                 double sig[4][4], double *step_factor);

/* Reference area of the element (in-plane) and its current area. */
double cell_element_area(const double X[8], const double u[8]);

/* The x coordinate (r in axisymmetry) of the area centroid of the quadrilateral X. */
double cell_element_centroid_x(const double X[8]);

#endif
