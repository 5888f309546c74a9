/* cw_kind.h -- the kind of the unit-cell problem, below every module (cell/, bc/,
 * material/ may all include it): plane strain (a cylinder per unit thickness, the quarter
 * x, y >= 0) or axisymmetric (a sphere in the (r, z) plane, the axis at r = 0). */
#ifndef CW_KIND_H
#define CW_KIND_H

typedef enum { CW_PLANE_STRAIN = 0, CW_AXISYMMETRIC = 1 } cw_kind;

#endif
