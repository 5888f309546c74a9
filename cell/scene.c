/* scene.c -- the scene of a run (see scene.h).
 *
 * One static const table, `keys`, drives everything: each entry names a section and a
 * key, its type, its default (written as a scene file would write it), its admissible
 * range, a one-line meaning and where its value lives in cell_scene.  Parsing (libinih
 * with a line-counting reader), defaults, validation, `--set` overrides,
 * cell_scene_foreach and cell_scene_print_keys all read that table; nothing about a key
 * is written twice.
 *
 * Conventions of a scene file (documented in studies/default.ini):
 *   - [section] headers, `key = value` lines (inih also accepts `key: value`);
 *   - comments: lines starting with '#' or ';', and inline after white space + '#' or ';';
 *   - leading white space is ignored (no continuation lines: a value is one line);
 *   - lists of numbers are comma separated, stage lists space separated;
 *   - `none` is the value of the compaction target that is not used (rd or
 *     contact_radius);
 *   - a line holds at most SCENE_LINE_MAX (4096) characters, a file at most
 *     SCENE_SIZE_MAX (1 MiB) bytes, no NUL byte.
 * The first error ends the load: one line "PATH:LINE: [section] key: message".
 */
#include "scene.h"

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include <ini.h>

#include "cw_err.h"
#include "mesh.h"

#define SCENE_PI_4 0.78539816339744830962 /* pi/4: the relative density of the start */
#define MSG_MAX 768                       /* one error message */
#define VALUE_MAX 2048                    /* one formatted value (lists included) */
#define PIECE_MAX 128                     /* one entry of a list */
#define NAMES_MAX 4 /* names of an enumeration key (the stages: stage_table.c) */
/* A scene is a few kB (studies/default.ini: 5 kB, its longest line 115 characters; a full
 * list of 32 numbers with a comment fits in 1500): a longer line or a larger file is not a
 * scene (`cellwork run /dev/zero` grew by 200 MB/s before these limits). */
#define SCENE_LINE_MAX 4096      /* characters of one line, its end excluded */
#define SCENE_SIZE_MAX (1 << 20) /* bytes of a scene file: 1 MiB */

/* Enumerations are stored through memcpy of an int: they must have the size of one. */
_Static_assert(sizeof(cw_kind) == sizeof(int), "cw_kind must have the size of int");
_Static_assert(sizeof(cell_cohesion) == sizeof(int), "cell_cohesion must have the size of int");
_Static_assert(sizeof(cell_stage_id) == sizeof(int), "cell_stage_id must have the size of int");

typedef enum {
  T_DOUBLE, /* one number */
  T_INT,    /* one integer */
  T_ENUM,   /* one name of `names`, stored as the matching `values` entry (an int) */
  T_LIST,   /* comma-separated numbers: count at off_n, entries at off */
  T_TABLE,  /* comma-separated eta:eps0 pairs: count at off_n, eta at off, eps0 at off2 */
  T_STAGES  /* space-separated stage names (stage_table.h): count at off_n, cell_stage_id
               at off */
} key_type;

enum { ORDER_NONE = 0, ORDER_INCREASING = 1, ORDER_DECREASING = -1 };

typedef struct {
  const char *section, *key;
  key_type type;
  const char *def;     /* the default as a scene would write it; NULL: derived */
  const char *def_doc; /* the documented default when it is derived */
  double (*derive)(const cell_scene *s); /* value when the key is not given (def NULL) */
  /* Admissible range of a number, of each entry of a list, of eps0 of a table. */
  double lo, hi;
  int lo_open, hi_open;
  const char *note;    /* conditions beyond [lo, hi] (cross-key checks), for the docs */
  int none_ok;         /* T_DOUBLE: "none" is admissible and stored as 0 */
  int order;           /* T_LIST: entries strictly increasing or decreasing */
  int nnames;          /* T_ENUM (T_STAGES: the stage table's) */
  const char *names[NAMES_MAX];
  int values[NAMES_MAX];
  size_t off, off_n, off2; /* where the value goes in cell_scene */
  int cap;             /* capacity of a list */
  const char *doc;     /* one-line meaning */
} scene_key;

/* The keys, in the order of the documentation and of cell_scene_foreach. */
enum {
  K_RADIUS, K_LAYER, K_HOOP, K_KIND, K_CORE_SIZE, K_CORE_GROWTH,
  K_E, K_NU, K_SIGMA_Y,
  K_RD, K_CONTACT, K_SIDE, K_PROFILES, K_COMP_STEP,
  K_UNLOAD_AT, K_UNLOAD_STEP,
  K_EJECT_STEP,
  K_PROBE_STEP, K_PROBE_DROP, K_PROBE_TRAVEL, K_PROBE_ARC,
  K_MODEL, K_G,
  K_INIT, K_LENGTH, K_SCOPE, K_DMAX, K_VISC,
  K_TOL_FORCE, K_TOL_DISP, K_MAX_IT, K_TARGET_IT, K_GROWTH, K_CUT, K_MIN_STEP, K_MAX_STEP,
  K_MAX_INC, K_LINEAR, K_KRYLOV, K_STEP_PLASTIC, K_STEP_PLASTIC_ZONE, K_PATH, K_PATH_CHORDS,
  K_STEP_DEQPS, K_STEP_DD,
  K_TOGGLES, K_RELEASE, K_KRYLOV_RTOL, K_BACKTRACKS, K_STALL, K_JUMPS, K_FALLBACKS, K_TIP_D,
  K_STAGES, K_FRAMES, K_CHECKPOINT,
  NKEY
};

static double derive_layer_thickness(const cell_scene *s) { return s->radius / 30.0; }

/* The crack-jump budget, 200 per 360 layer elements and never fewer than 200.  A crack
 * that runs along the same arc crosses N/360 times as many elements, and at N = 1080 it
 * arrests every few: the N = 1080, G = 0.002 probe-normal spent a flat 200 at increment
 * 304 and stopped at the minimum arc after 203 crack-tip failures (10.7 element shares);
 * with the budget unspent it completes on 219 jumps (session 17).  Coarser meshes keep
 * 200, which none of their runs has spent (the most in the N = 360 cohesion matrix and
 * density sweep at 418a6c0: 110, G = 0.0003 at RD 0.979). */
static double derive_crack_jumps(const cell_scene *s)
{
  return fmax(200, ceil(200.0 * s->hoop_elements / 360));
}

#define AT(m) .off = offsetof(cell_scene, m)
#define GT(a) .lo = (a), .lo_open = 1, .hi = INFINITY
#define GE(a) .lo = (a), .hi = INFINITY
#define OPEN(a, b) .lo = (a), .lo_open = 1, .hi = (b), .hi_open = 1
#define OPEN_CLOSED(a, b) .lo = (a), .lo_open = 1, .hi = (b)
#define KD(sec, k) .section = sec, .key = k, .type = T_DOUBLE
#define KI(sec, k) .section = sec, .key = k, .type = T_INT
#define KE(sec, k) .section = sec, .key = k, .type = T_ENUM
/* The mesher's element budget (mesh.h), a condition on four geometry keys. */
#define CORE_NOTE \
  "with the other geometry keys, a core of at most " CELL_MESH_MAX_CORE_TEXT " elements"

static const scene_key keys[NKEY] = {
  /* [geometry] */
  [K_RADIUS] = {KD("geometry", "radius"), .def = "1", .lo = 1e-6, .hi = 1e6, AT(radius),
                .doc = "particle radius R (the unit of length: the cell is meshed at R = 1 and "
                       "scaled, and results in R units do not depend on it; any unit from m to "
                       "um)"},
  [K_LAYER] = {KD("geometry", "layer_thickness"), .def_doc = "radius/30",
               .derive = derive_layer_thickness, GT(0), .note = "< radius",
               AT(layer_thickness),
               .doc = "thickness t of the surface (degradation) layer; thesis: R/30, R/15, R/10"},
  [K_HOOP] = {KI("geometry", "hoop_elements"), .def = "360", .lo = 4, .hi = CELL_MESH_MAX_N,
              .note = CORE_NOTE, AT(hoop_elements),
              .doc = "N, layer elements along the quarter arc; thesis: 120, 360, 1080"},
  [K_KIND] = {KE("geometry", "kind"), .def = "plane_strain", .nnames = 2,
              .names = {"plane_strain", "axisymmetric"},
              .values = {CW_PLANE_STRAIN, CW_AXISYMMETRIC}, AT(kind),
              .doc = "plane-strain unit cell, or axisymmetric (r, z) sphere"},
  [K_CORE_SIZE] = {KD("geometry", "core_size"), .def = "0.1", OPEN_CLOSED(0, 1),
                   .note = CORE_NOTE, AT(core_size),
                   .doc = "coarsest core element size, at the centre, over R"},
  [K_CORE_GROWTH] = {KD("geometry", "core_growth"), .def = "0.15", .lo = 0,
                     .hi = CELL_MESH_MAX_GROWTH, .note = CORE_NOTE, AT(core_growth),
                     .doc = "growth rate of the core element size away from the arc; 0 = "
                            "uniform, at the layer's size"},

  /* [material] */
  [K_E] = {KD("material", "E"), .def = "100", GT(0), AT(E),
           .doc = "Young's modulus, over the yield stress (E/sigma_y)"},
  [K_NU] = {KD("material", "nu"), .def = "0.3", OPEN(-1, 0.5), AT(nu),
            .doc = "Poisson's ratio"},
  [K_SIGMA_Y] = {KD("material", "sigma_y"), .def = "1", GE(0), AT(sigma_y),
                 .doc = "yield stress (the unit of stress); 0 = elastic"},

  /* [compaction] */
  [K_RD] = {KD("compaction", "rd"), .def = "0.9", OPEN(SCENE_PI_4, 1), .none_ok = 1,
            .note = "not with contact_radius", AT(rd),
            .doc = "target relative density of compaction; none when contact_radius is the "
                   "target"},
  [K_CONTACT] = {KD("compaction", "contact_radius"), .def = "none", OPEN(0, 1), .none_ok = 1,
                 .note = "not with rd", AT(contact_radius),
                 .doc = "target top contact radius a/R instead of rd (validation cell)"},
  [K_SIDE] = {KE("compaction", "side"), .def = "wall", .nnames = 2, .names = {"wall", "none"},
              .values = {1, 0}, .note = "wall for ejection and probe-transverse",
              AT(side_wall),
              .doc = "side plane: rigid die wall, or none (free radial expansion)"},
  [K_PROFILES] = {.section = "compaction", .key = "profiles_at", .type = T_LIST, .def = "",
                  OPEN(0, 1), .order = ORDER_INCREASING,
                  .note = "in (pi/4, rd), or (0, contact_radius); increasing",
                  AT(profiles_at), .off_n = offsetof(cell_scene, n_profiles_at),
                  .cap = CELL_MAX_LIST,
                  .doc = "RDs (or a/R) where the step control lands exactly, e.g. for "
                         "profiles"},
  [K_COMP_STEP] = {KD("compaction", "step"), .def = "0.002", OPEN(0, 1), AT(compaction_step),
                   .doc = "initial top-plane travel per increment, over R"},

  /* [unloading] */
  [K_UNLOAD_AT] = {.section = "unloading", .key = "at", .type = T_LIST, .def = "",
                   OPEN(0, 1), .order = ORDER_DECREASING, .note = "decreasing",
                   AT(unload_at), .off_n = offsetof(cell_scene, n_unload_at),
                   .cap = CELL_MAX_LIST,
                   .doc = "fractions of the starting top load where the step lands exactly"},
  [K_UNLOAD_STEP] = {KD("unloading", "step"), .def = "0.0005", OPEN(0, 1), AT(unloading_step),
                     .doc = "initial top-plane travel per increment, over R"},

  /* [ejection] */
  [K_EJECT_STEP] = {KD("ejection", "step"), .def = "0.0005", OPEN(0, 1), AT(ejection_step),
                    .doc = "initial side-plane travel per increment, over R"},

  /* [probe] */
  [K_PROBE_STEP] = {KD("probe", "step"), .def = "0.0005", OPEN(0, 1), AT(probe_step),
                    .doc = "initial probe travel per increment, over R"},
  [K_PROBE_DROP] = {KD("probe", "drop"), .def = "0.2", OPEN(0, 1), AT(probe_drop),
                    .doc = "a probe ends once its force has fallen below drop * peak"},
  [K_PROBE_TRAVEL] = {KD("probe", "max_travel"), .def = "0.1", GT(0), AT(probe_max_travel),
                      .doc = "a probe ends after this travel, over R"},
  [K_PROBE_ARC] = {KE("probe", "arclength"), .def = "on", .nnames = 2, .names = {"off", "on"},
                   .values = {0, 1}, AT(probe_arclength),
                   .doc = "past the peak, follow the force-displacement path by arc length "
                          "(it can snap back); off: displacement control throughout"},

  /* [cohesion] */
  [K_MODEL] = {KE("cohesion", "model"), .def = "partial", .nnames = 3,
               .names = {"cohesionless", "full", "partial"},
               .values = {CELL_COHESIONLESS, CELL_FULL, CELL_PARTIAL}, AT(cohesion),
               .doc = "contact after compaction: may separate; tied; tied with a damaging "
                      "layer"},
  [K_G] = {KD("cohesion", "G"), .def = "0.0006", GE(0), .note = "> 0 when model = partial",
           AT(G_over), .doc = "fracture energy G/(sigma_y R), the cohesion level"},

  /* [damage] */
  [K_INIT] = {.section = "damage", .key = "initiation", .type = T_TABLE,
              .def = "-0.3333333333333333:10, 0:0.1, 0.3333333333333333:0.01", GT(0),
              .note = "eta increasing; eps0 > 0", AT(init_eta),
              .off_n = offsetof(cell_scene, n_init), .off2 = offsetof(cell_scene, init_eps0),
              .cap = MAT_MAX_INIT,
              .doc = "initiation strain eps0 at triaxiality eta, linear between, constant "
                     "beyond (the project's choice: the thesis Table 4.1 is lost)"},
  [K_LENGTH] = {KE("damage", "length"), .def = "thickness", .nnames = 2,
                .names = {"sqrt_area", "thickness"}, .values = {0, 1}, AT(length_thickness),
                .doc = "characteristic length L of a layer element: the layer thickness (the "
                       "crack runs along the one-element layer, so only L = t dissipates G per "
                       "unit crack area on every mesh: SPEC section 4), or sqrt(area), the "
                       "ABAQUS-compatible option (G sqrt(t/w): it grows with N)"},
  [K_SCOPE] = {KE("damage", "scope"), .def = "element", .nnames = 2,
               .names = {"element", "point"}, .values = {0, 1}, AT(damage_point),
               .doc = "one damage state per layer element, driven by its mean plastic strain "
                      "(as ABAQUS's one-point elements; consistent with length sqrt_area), or "
                      "one per integration point"},
  [K_DMAX] = {KD("damage", "dmax"), .def = "0.99", OPEN(0, 1), AT(dmax),
              .doc = "an element has failed at D >= dmax"},
  [K_VISC] = {KD("damage", "viscosity"), .def = "0", GE(0), AT(viscosity),
              .doc = "viscous regularization time mu (pseudo-time); 0 = off"},

  /* [solver] */
  /* tol_force: the largest nodal residual over the largest nodal force (newton.c).  1e-5,
   * not 1e-8 (session 17): Fy at RD 0.90 moves by 2.4e-8 (N = 360) and 1.6e-8 (N = 120)
   * relative, four orders below its step error (3.4e-4), and compaction takes 11-20 %
   * fewer Newton iterations (N = 120 / 360 / 1080: 705 / 1083 / 1876 against 885 / 1315 /
   * 2099).  The default life, five copies (bench --spread 5): 4586 iterations on the mean
   * against 5501; SN 0.19691 against 0.19753 (ranges 1.6 and 3.4 %), ST 0.12810 against
   * 0.12809, springback 0.01148-0.01151 in both.  The last one or two iterations of a
   * converging increment are quadratic: what a tighter tolerance buys is rounding-level.
   * Scenes whose steps are sized by Newton's iteration count keep 1e-8 (the contact
   * validation, studies/contact-validation*.ini) */
  [K_TOL_FORCE] = {KD("solver", "tol_force"), .def = "1e-5", OPEN(0, 1), AT(tol_force),
                   .doc = "Newton: |residual| <= tol_force * reaction scale"},
  [K_TOL_DISP] = {KD("solver", "tol_disp"), .def = "1e-10", OPEN(0, 1), AT(tol_disp),
                  .doc = "a penetration below tol_disp * R is not acted on (no tie)"},
  /* 15, not 25 (session 24): an increment that needs more than 15 rarely converges
   * (7 of the default probe-normal's 135 accepted ones did), and a failed one runs to
   * the limit: the default life took 13 % fewer iterations on six copies, the damaging
   * stages of the N = 360 / 1080 RD 0.979 matrix 5-34 % fewer, every hard case
   * completes and the crack-tip failures at N = 1080 fall from 41 to 4 (README, under
   * "Limits, measured": "solver.max_iterations 15 instead of 25") */
  [K_MAX_IT] = {KI("solver", "max_iterations"), .def = "15", GE(1), AT(max_iterations),
                .doc = "Newton iterations before an increment is cut, counted from the last "
                       "release of tied nodes (at most 4 times this in all)"},
  [K_TARGET_IT] = {KI("solver", "target_iterations"), .def = "12", GE(1),
                   .note = "<= max_iterations", AT(target_iterations),
                   .doc = "the step grows when an increment needed fewer iterations"},
  [K_GROWTH] = {KD("solver", "step_growth"), .def = "1.5", GE(1), AT(step_growth),
                .doc = "step growth factor on easy convergence"},
  [K_CUT] = {KD("solver", "step_cut"), .def = "0.5", OPEN(0, 1), AT(step_cut),
             .doc = "step cut factor on failure"},
  [K_MIN_STEP] = {KD("solver", "min_step"), .def = "1e-4", OPEN_CLOSED(0, 1), AT(min_step),
                  .doc = "smallest step, relative to the stage's step: below it the run "
                         "stops"},
  [K_MAX_STEP] = {KD("solver", "max_step"), .def = "20", GE(1), AT(max_step),
                  .doc = "largest step, relative to the stage's step"},
  [K_MAX_INC] = {KI("solver", "max_increments"), .def = "5000", GE(1), AT(max_increments),
                 .doc = "increments per stage, a guard against runaway stages"},
  [K_LINEAR] = {KE("solver", "linear"), .def = "auto", .nnames = 4,
                .names = {"auto", "umfpack", "cholmod", "ldlt"}, .values = {0, 1, 2, 3},
                AT(linear_solver), .note = "ldlt needs krylov >= 1",
                .doc = "linear solver: umfpack (LU), cholmod (Cholesky, symmetric tangents), "
                       "ldlt (GMRES on the LDL' of the tangent's symmetric part); auto: "
                       "cholmod without plasticity, else ldlt, umfpack when krylov = 0"},
  [K_KRYLOV] = {KI("solver", "krylov"), .def = "30", GE(0), AT(krylov_maxit),
                .doc = "GMRES iterations, preconditioned by the last factorization, before the "
                       "tangent is factorized anew (0: factorize at every Newton iteration)"},
  [K_STEP_PLASTIC] = {KD("solver", "step_plastic"), .def = "5e-4", GE(0), AT(step_plastic),
                      .doc = "the next step is sized so that the plastic strain increment, "
                             "averaged over the particle's volume, stays near this (0 = off); "
                             "with path = parabola, the surface layer's plastic strain at the "
                             "end of the default compaction is 0.4 % short at 5e-4 (3.8 % "
                             "with the radial return), the compaction force at RD 0.90 within "
                             "0.01 %"},
  [K_STEP_PLASTIC_ZONE] = {KD("solver", "step_plastic_zone"), .def = "0", GE(0),
                           AT(step_plastic_zone),
                           .doc = "... and the plastic strain increment averaged over the "
                                  "flowing part of the particle near this, in stages without "
                                  "damage (0 = off): smaller steps while the plastic zone is "
                                  "small; compaction to RD 0.90, N = 360: 2e-3 takes 236 "
                                  "increments against 217 and the layer's plastic strain "
                                  "1.9 % below its step-converged value against 2.7 %"},
  [K_PATH] = {KE("solver", "path"), .def = "parabola", .nnames = 3,
              .names = {"radial", "chord", "parabola"}, .values = {0, 1, 2},
              AT(path_integration),
              .doc = "the material points' path over an increment: radial (the return "
                     "mapping at its end), chord (the flow integrated exactly along the "
                     "straight path of the elastic trial strain), parabola (along the "
                     "parabola through the last increment's start, in displacement-"
                     "controlled stages without damage; elsewhere the chord)"},
  [K_PATH_CHORDS] = {KI("solver", "path_chords"), .def = "4", .lo = 1, .hi = 16,
                     AT(path_chords),
                     .doc = "chords the parabola of path = parabola is cut into, each "
                            "integrated exactly"},
  [K_STEP_DEQPS] = {KD("solver", "step_deqps"), .def = "0", GE(0), AT(step_deqps),
                    .doc = "shrink the next step when a point's plastic strain increment "
                           "exceeds this (0 = off; the largest point sits at a contact edge "
                           "and grows with N: step_plastic is the mesh-objective control)"},
  [K_STEP_DD] = {KD("solver", "step_dD"), .def = "0.05", GE(0), AT(step_dD),
                 .doc = "shrink the next step when a point's damage grows by more than this "
                        "in one increment (0 = off); ST of the default scene is 2.3 % below "
                        "its step-converged value with 0.2, 0.15 % with 0.05"},
  [K_TOGGLES] = {KI("solver", "max_toggles"), .def = "3", GE(1), AT(max_toggles),
                 .doc = "changes of one node's contact state in an increment before it is frozen "
                        "tied (an active set that would cycle)"},
  /* 1e-2, not 1e-4 (session 15, ensembles of three copies, solver.krylov_rtol and
   * solver.step_plastic perturbed): the default life 6020 Newton iterations against 6758
   * (probe-normal 3103 against 3848), SN 0.199764 against 0.199755; compaction at N = 1080
   * to RD 0.86 1538 against 1656; at N = 360 / 120 to RD 0.90, five copies, 1302 / 882
   * against 1315 / 875.  Every converged state is checked at 1e-8 either way. */
  [K_RELEASE] = {KD("solver", "tol_release"), .def = "1e-2", GT(0), AT(tol_release),
                 .doc = "relative residual below which tied nodes with a tensile contact force "
                        "are released (unilateral contact); at or above solver.tol_force every "
                        "converged state is checked too"},
  [K_KRYLOV_RTOL] = {KD("solver", "krylov_rtol"), .def = "1e-10", OPEN(0, 1), AT(krylov_rtol),
                     .doc = "GMRES tolerance on an earlier factorization, and the tightest "
                            "forcing term of the inexact Newton"},
  [K_BACKTRACKS] = {KI("solver", "max_backtracks"), .def = "4", GE(0), AT(max_backtracks),
                    .doc = "halvings of a Newton update (an inverted element, no decrease of "
                           "the residual) before the increment is given up"},
  [K_STALL] = {KD("solver", "stall_step"), .def = "0.125", OPEN(0, 1), AT(stall_step),
               .doc = "a damaging stage whose step is cut below this fraction of its step has "
                      "stalled: its remedies start (crack jump, crack-tip failure, the arc)"},
  [K_JUMPS] = {KI("solver", "crack_jumps"), .def_doc = "max(200, 200 hoop_elements/360)",
               .derive = derive_crack_jumps, GE(0), AT(crack_jumps),
               .doc = "crack jumps resolved by relaxation per stage; then a stall at a "
                      "recognized mechanism fails its crack-tip element at once"},
  [K_FALLBACKS] = {KI("solver", "arc_fallbacks"), .def = "3", GE(0), AT(arc_fallbacks),
                   .doc = "returns from the arc to displacement control per stage before a "
                          "stalled arc fails a crack-tip element"},
  [K_TIP_D] = {KD("solver", "tip_damage"), .def = "0.5", OPEN(0, 1), AT(tip_damage),
               .doc = "damage from which a layer element no longer holds a crack-tip node "
                      "(Newton's mechanism test and the crack-tip remedy)"},

  /* [run] */
  [K_STAGES] = {.section = "run", .key = "stages", .type = T_STAGES,
                .def = "compaction unloading ejection probe-normal probe-transverse",
                .nnames = CELL_STAGE_COUNT,
                .note = "in this order (stages may be left out; a run may start later from "
                        "a checkpoint); the probes in either order; no duplicates",
                AT(stages), .off_n = offsetof(cell_scene, n_stages), .cap = CELL_MAX_STAGES,
                .doc = "the stages to run"},
  [K_FRAMES] = {KI("run", "frames_every"), .def = "0", GE(0), AT(frames_every),
                .doc = "field frames every k increments; 0 = at stage ends only"},
  [K_CHECKPOINT] = {KD("run", "checkpoint_every"), .def = "60", GE(0), AT(checkpoint_every),
                    .doc = "wall seconds between two checkpoints of the running stage, from "
                           "which `run --resume` continues a killed run; 0 = after every "
                           "increment"},
};

#undef AT
#undef GT
#undef GE
#undef OPEN
#undef OPEN_CLOSED
#undef KD
#undef KI
#undef KE
#undef CORE_NOTE

/* ---- access to the value of a key ---------------------------------------------------- */

static double *dbl_at(cell_scene *s, size_t off) { return (double *)(void *)((char *)s + off); }

/* A derived default (a number or an integer) into its place. */
static void set_derived(const scene_key *k, cell_scene *s)
{
  const double v = k->derive(s);
  if (k->type == T_INT) *(int *)(void *)((char *)s + k->off) = (int)v;
  else *dbl_at(s, k->off) = v;
}

static double dbl_get(const cell_scene *s, size_t off)
{
  double x;
  memcpy(&x, (const char *)s + off, sizeof x);
  return x;
}

static int int_get(const cell_scene *s, size_t off)
{
  int v;
  memcpy(&v, (const char *)s + off, sizeof v);
  return v;
}

static void int_put(cell_scene *s, size_t off, int v) { memcpy((char *)s + off, &v, sizeof v); }

/* ---- small string helpers ------------------------------------------------------------- */

static char *trim(char *p)
{
  while (*p && isspace((unsigned char)*p)) p++;
  size_t n = strlen(p);
  while (n > 0 && isspace((unsigned char)p[n - 1])) p[--n] = '\0';
  return p;
}

/* Copy user text into a message: control characters become '?', long text is cut. */
static const char *echo(const char *in, char *buf, size_t n)
{
  size_t i = 0, max = n > 4 ? n - 4 : 0;
  for (; in[i] && i < max; i++) buf[i] = iscntrl((unsigned char)in[i]) ? '?' : in[i];
  if (in[i]) {
    memcpy(buf + i, "...", 3);
    i += 3;
  }
  buf[i] = '\0';
  return buf;
}

/* The shortest decimal that reads back to exactly x: the fewest significant digits, plain
 * notation for integers up to 1e16, exponents without '+' or leading zeros ("1e-8"). */
static void fmt_double(double x, char *buf, size_t n)
{
  int p = 1;
  for (; p < 17; p++) {
    snprintf(buf, n, "%.*g", p, x);
    if (strtod(buf, NULL) == x) break;
  }
  double ax = fabs(x);
  if (ax >= 1 && ax < 1e16) {
    int digits = (int)floor(log10(ax)) + 1;
    if (p < digits) p = digits;
  }
  snprintf(buf, n, "%.*g", p, x);
  char *e = strchr(buf, 'e');
  if (e) {
    char *q = e + 1, *w = e + 1;
    if (*q == '+') q++;
    else if (*q == '-') *w++ = *q++;
    while (*q == '0' && q[1]) q++;
    memmove(w, q, strlen(q) + 1);
  }
}

/* Append to buf (capacity n, current length *len); truncates silently at the end. */
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static void append(char *buf, size_t n, size_t *len, const char *fmt, ...)
{
  if (*len >= n) return;
  va_list ap;
  va_start(ap, fmt);
  int r = vsnprintf(buf + *len, n - *len, fmt, ap);
  va_end(ap);
  if (r > 0) *len += (size_t)r;
  if (*len >= n) *len = n - 1;
}

static int lower(int c) { return tolower((unsigned char)c); }

/* Case-insensitive edit distance (Levenshtein), capped for long strings. */
static int edit_distance(const char *a, const char *b)
{
  enum { L = 48 };
  size_t na = strlen(a), nb = strlen(b);
  if (na >= L || nb >= L) return 1000;
  int prev[L + 1], cur[L + 1];
  for (size_t j = 0; j <= nb; j++) prev[j] = (int)j;
  for (size_t i = 1; i <= na; i++) {
    cur[0] = (int)i;
    for (size_t j = 1; j <= nb; j++) {
      int sub = prev[j - 1] + (lower(a[i - 1]) != lower(b[j - 1]));
      int del = prev[j] + 1, ins = cur[j - 1] + 1;
      cur[j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
    }
    memcpy(prev, cur, (nb + 1) * sizeof prev[0]);
  }
  return prev[nb];
}

/* A typo is "obvious" within this many edits. */
static int typo_limit(const char *name)
{
  size_t n = strlen(name);
  return n <= 3 ? 1 : n <= 8 ? 2 : 3;
}

/* ---- the sections --------------------------------------------------------------------- */

static int section_known(const char *sec)
{
  for (int k = 0; k < NKEY; k++)
    if (strcmp(keys[k].section, sec) == 0) return 1;
  return 0;
}

/* "geometry, material, ..." */
static void list_sections(char *buf, size_t n)
{
  size_t len = 0;
  buf[0] = '\0';
  for (int k = 0; k < NKEY; k++)
    if (k == 0 || strcmp(keys[k].section, keys[k - 1].section) != 0)
      append(buf, n, &len, "%s%s", k ? ", " : "", keys[k].section);
}

static void suggest_section(const char *sec, int dotted, char *buf, size_t n)
{
  int best = -1, bestd = 1000;
  for (int k = 0; k < NKEY; k++) {
    int d = edit_distance(sec, keys[k].section);
    if (d < bestd) {
      bestd = d;
      best = k;
    }
  }
  if (best >= 0 && bestd <= typo_limit(sec)) {
    snprintf(buf, n, dotted ? "; did you mean %s?" : "; did you mean [%s]?",
             keys[best].section);
  } else {
    char all[256];
    list_sections(all, sizeof all);
    snprintf(buf, n, " (sections: %s)", all);
  }
}

/* ---- the keys ------------------------------------------------------------------------- */

static int key_find(const char *sec, const char *name)
{
  for (int k = 0; k < NKEY; k++)
    if (strcmp(keys[k].section, sec) == 0 && strcmp(keys[k].key, name) == 0) return k;
  return -1;
}

static void key_ref(int k, int dotted, char *buf, size_t n)
{
  snprintf(buf, n, dotted ? "%s.%s" : "[%s] %s", keys[k].section, keys[k].key);
}

/* Suggest the closest key to `name` (unknown in section `sec`, which may be unknown or
 * empty): same section first, then any section.  `dotted`: write section.key. */
static void suggest_key(const char *sec, const char *name, int dotted, char *buf, size_t n)
{
  char ref[96];
  int best = -1, bestd = 1000, same = -1, samed = 1000;
  for (int k = 0; k < NKEY; k++) {
    int d = edit_distance(name, keys[k].key);
    if (strcmp(keys[k].section, sec) == 0 && d < samed) {
      samed = d;
      same = k;
    }
    if (d < bestd) {
      bestd = d;
      best = k;
    }
  }
  if (same >= 0 && samed <= typo_limit(name)) {
    snprintf(buf, n, "; did you mean '%s'?", keys[same].key);
    return;
  }
  if (best >= 0 && bestd <= typo_limit(name)) {
    /* Every section that has a key this close (e.g. "step"). */
    size_t len = 0;
    append(buf, n, &len, "; did you mean ");
    int first = 1;
    for (int k = 0; k < NKEY; k++) {
      if (edit_distance(name, keys[k].key) != bestd) continue;
      key_ref(k, dotted, ref, sizeof ref);
      append(buf, n, &len, "%s%s", first ? "" : " or ", ref);
      first = 0;
    }
    append(buf, n, &len, "?");
    return;
  }
  if (section_known(sec)) {
    size_t len = 0;
    append(buf, n, &len, " (keys of [%s]:", sec);
    int first = 1;
    for (int k = 0; k < NKEY; k++) {
      if (strcmp(keys[k].section, sec) != 0) continue;
      append(buf, n, &len, "%s %s", first ? "" : ",", keys[k].key);
      first = 0;
    }
    append(buf, n, &len, ")");
    return;
  }
  buf[0] = '\0';
}

/* ---- admissible ranges ---------------------------------------------------------------- */

static void fmt_bound(double x, char *buf, size_t n)
{
  if (fabs(x - SCENE_PI_4) < 1e-15) snprintf(buf, n, "pi/4");
  else fmt_double(x, buf, n);
}

/* "> 0", ">= 4", "(0, 1)", "(0, 1]", "any". */
static void range_text(const scene_key *k, char *buf, size_t n)
{
  char a[32], b[32];
  fmt_bound(k->lo, a, sizeof a);
  fmt_bound(k->hi, b, sizeof b);
  int has_lo = isfinite(k->lo), has_hi = isfinite(k->hi);
  if (has_lo && has_hi)
    snprintf(buf, n, "%s%s, %s%s", k->lo_open ? "(" : "[", a, b, k->hi_open ? ")" : "]");
  else if (has_lo) snprintf(buf, n, "%s %s", k->lo_open ? ">" : ">=", a);
  else if (has_hi) snprintf(buf, n, "%s %s", k->hi_open ? "<" : "<=", b);
  else snprintf(buf, n, "any");
}

static int in_range(const scene_key *k, double x)
{
  int ok_lo = k->lo_open ? x > k->lo : x >= k->lo;
  int ok_hi = k->hi_open ? x < k->hi : x <= k->hi;
  return ok_lo && ok_hi; /* NaN fails both */
}

/* "must be > 0" / "must be in (0, 1)" */
static void must_be(const scene_key *k, char *buf, size_t n)
{
  char r[80];
  range_text(k, r, sizeof r);
  snprintf(buf, n, "must be %s%s", (r[0] == '(' || r[0] == '[') ? "in " : "", r);
}

/* The i-th name of an enumeration key and its value: the key's own, or for the stage
 * list the stage table's (the stage id). */
static const char *name_of(const scene_key *k, int i)
{
  return k->type == T_STAGES ? cell_stage_name((cell_stage_id)i) : k->names[i];
}

static int value_of(const scene_key *k, int i) { return k->type == T_STAGES ? i : k->values[i]; }

static void names_text(const scene_key *k, const char *quote, char *buf, size_t n)
{
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < k->nnames; i++)
    append(buf, n, &len, "%s%s%s%s", i ? ", " : "", quote, name_of(k, i), quote);
}

/* ---- parsing values ------------------------------------------------------------------- */

/* Numbers are decimal: [sign] digits [. digits] [e|E [sign] digits], with a digit before
 * the exponent.  strtod alone also reads C's hexadecimal floats (0x1p3 = 8), which
 * integers (strtol in base 10) do not: "0x10" was a number but not an integer.  One
 * syntax for both, the one a scene and its echo (cell_scene_foreach) are written in. */
static int is_decimal(const char *v)
{
  const char *p = v + (*v == '+' || *v == '-');
  int digits = 0;
  while (isdigit((unsigned char)*p)) p++, digits++;
  if (*p == '.') {
    p++;
    while (isdigit((unsigned char)*p)) p++, digits++;
  }
  if (!digits) return 0;
  if (*p == 'e' || *p == 'E') {
    p++;
    p += *p == '+' || *p == '-';
    if (!isdigit((unsigned char)*p)) return 0;
    while (isdigit((unsigned char)*p)) p++;
  }
  return *p == '\0';
}

/* "0x..." or "-0X...": C's hexadecimal notation, for the message. */
static int looks_hex(const char *v)
{
  const char *p = v + (*v == '+' || *v == '-');
  return p[0] == '0' && (p[1] == 'x' || p[1] == 'X');
}

static int parse_double(const char *v, double *out, char *msg, size_t n)
{
  char e[64];
  if (!*v) {
    snprintf(msg, n, "empty value (expected a number)");
    return -1;
  }
  errno = 0;
  char *end;
  double x = strtod(v, &end);
  if (end == v || *end) {
    snprintf(msg, n, "'%s' is not a number", echo(v, e, sizeof e));
    return -1;
  }
  /* inf and nan are words strtod reads: told apart below, as not finite */
  const char *w = v + (*v == '+' || *v == '-');
  if (!isalpha((unsigned char)*w) && !is_decimal(v)) {
    snprintf(msg, n, "'%s' is not a decimal number%s", echo(v, e, sizeof e),
             looks_hex(v) ? " (hexadecimal is not read)" : "");
    return -1;
  }
  if (!isfinite(x)) {
    if (errno == ERANGE) snprintf(msg, n, "'%s' overflows a double", echo(v, e, sizeof e));
    else snprintf(msg, n, "'%s' is not a finite number", echo(v, e, sizeof e));
    return -1;
  }
  if (errno == ERANGE && (x == 0 || fabs(x) < DBL_MIN)) {
    snprintf(msg, n, "'%s' underflows a double", echo(v, e, sizeof e));
    return -1;
  }
  *out = x;
  return 0;
}

static int parse_int(const char *v, int *out, char *msg, size_t n)
{
  char e[64];
  if (!*v) {
    snprintf(msg, n, "empty value (expected an integer)");
    return -1;
  }
  errno = 0;
  char *end;
  long x = strtol(v, &end, 10);
  if (end == v || *end) {
    snprintf(msg, n, "'%s' is not %s", echo(v, e, sizeof e),
             looks_hex(v) ? "a decimal integer (hexadecimal is not read)" : "an integer");
    return -1;
  }
  if (errno == ERANGE || x > INT_MAX || x < INT_MIN) {
    snprintf(msg, n, "'%s' is out of the range of an integer", echo(v, e, sizeof e));
    return -1;
  }
  *out = (int)x;
  return 0;
}

/* Next piece of a list: up to the next separator (one of seps) or the end, trimmed,
 * into out.  *p advances past the separator; NULL at the end.  -1 if too long. */
static int next_piece(const char **p, const char *seps, char *out, size_t n)
{
  const char *s = *p, *q = s + strcspn(s, seps);
  size_t len = (size_t)(q - s);
  *p = *q ? q + 1 : NULL;
  if (len >= n) {
    memcpy(out, s, n - 1);
    out[n - 1] = '\0';
    return -1;
  }
  memcpy(out, s, len);
  out[len] = '\0';
  char *t = trim(out);
  memmove(out, t, strlen(t) + 1);
  return 0;
}

static int only_space(const char *v)
{
  for (; *v; v++)
    if (!isspace((unsigned char)*v)) return 0;
  return 1;
}

static int parse_list(const scene_key *k, const char *v, cell_scene *s, char *msg, size_t n)
{
  double tmp[CELL_MAX_LIST] = {0};
  char piece[PIECE_MAX], sub[MSG_MAX / 2], e[64];
  int cnt = 0;
  const char *p = only_space(v) ? NULL : v;
  while (p) {
    int bad = next_piece(&p, ",", piece, sizeof piece);
    if (!bad && !piece[0]) {
      snprintf(msg, n, "entry %d is empty (entries are separated by single commas)", cnt + 1);
      return -1;
    }
    if (cnt == k->cap) {
      snprintf(msg, n, "more than %d entries", k->cap);
      return -1;
    }
    if (bad) {
      snprintf(msg, n, "entry %d: '%s' is not a number", cnt + 1, echo(piece, e, sizeof e));
      return -1;
    }
    if (parse_double(piece, &tmp[cnt], sub, sizeof sub)) {
      snprintf(msg, n, "entry %d: %s%s", cnt + 1, sub,
               strpbrk(piece, " \t;") ? " (entries are separated by commas)" : "");
      return -1;
    }
    cnt++;
  }
  int_put(s, k->off_n, cnt);
  memcpy(dbl_at(s, k->off), tmp, (size_t)k->cap * sizeof tmp[0]);
  return 0;
}

static int parse_table(const scene_key *k, const char *v, cell_scene *s, char *msg, size_t n)
{
  double eta[MAT_MAX_INIT] = {0}, eps0[MAT_MAX_INIT] = {0};
  char piece[PIECE_MAX], sub[MSG_MAX / 2], e[64];
  int cnt = 0;
  const char *p = only_space(v) ? NULL : v;
  while (p) {
    int bad = next_piece(&p, ",", piece, sizeof piece);
    if (!bad && !piece[0]) {
      snprintf(msg, n, "entry %d is empty (entries eta:eps0 are separated by commas)",
               cnt + 1);
      return -1;
    }
    if (cnt == k->cap) {
      snprintf(msg, n, "more than %d entries", k->cap);
      return -1;
    }
    char *colon = strchr(piece, ':');
    if (bad || !colon || strchr(colon + 1, ':')) {
      snprintf(msg, n, "entry %d: '%s' is not eta:eps0", cnt + 1, echo(piece, e, sizeof e));
      return -1;
    }
    *colon = '\0';
    if (parse_double(trim(piece), &eta[cnt], sub, sizeof sub)) {
      snprintf(msg, n, "entry %d: eta: %s", cnt + 1, sub);
      return -1;
    }
    if (parse_double(trim(colon + 1), &eps0[cnt], sub, sizeof sub)) {
      snprintf(msg, n, "entry %d: eps0: %s", cnt + 1, sub);
      return -1;
    }
    cnt++;
  }
  int_put(s, k->off_n, cnt);
  memcpy(dbl_at(s, k->off), eta, (size_t)k->cap * sizeof eta[0]);
  memcpy(dbl_at(s, k->off2), eps0, (size_t)k->cap * sizeof eps0[0]);
  return 0;
}

static int parse_stages(const scene_key *k, const char *v, cell_scene *s, char *msg, size_t n)
{
  int ids[CELL_MAX_STAGES] = {0};
  char piece[PIECE_MAX], e[64], all[160];
  int cnt = 0;
  const char *p = v;
  while (p) {
    int bad = next_piece(&p, " \t,", piece, sizeof piece);
    if (!bad && !piece[0]) continue;
    int id = -1;
    for (int i = 0; i < k->nnames && !bad; i++)
      if (strcmp(piece, name_of(k, i)) == 0) id = value_of(k, i);
    if (id < 0) {
      names_text(k, "", all, sizeof all);
      snprintf(msg, n, "unknown stage '%s' (stages: %s)", echo(piece, e, sizeof e), all);
      return -1;
    }
    if (cnt == k->cap) {
      snprintf(msg, n, "more than %d stages", k->cap);
      return -1;
    }
    ids[cnt++] = id;
  }
  int_put(s, k->off_n, cnt);
  for (int i = 0; i < k->cap; i++)
    int_put(s, k->off + (size_t)i * sizeof(cell_stage_id), ids[i]);
  return 0;
}

/* Parse the text v of key k into s.  0, or -1 with a message. */
static int parse_value(const scene_key *k, const char *v, cell_scene *s, char *msg, size_t n)
{
  char r[96], e[64];
  switch (k->type) {
  case T_DOUBLE: {
    double x;
    if (k->none_ok && strcmp(v, "none") == 0) {
      *dbl_at(s, k->off) = 0;
      return 0;
    }
    if (parse_double(v, &x, msg, n)) return -1;
    if (k->none_ok && x == 0) { /* 0 is how none is stored: not a number to give */
      must_be(k, r, sizeof r);
      snprintf(msg, n, "0 is out of range: %s, or none", r);
      return -1;
    }
    *dbl_at(s, k->off) = x;
    return 0;
  }
  case T_INT: {
    int x;
    if (parse_int(v, &x, msg, n)) return -1;
    int_put(s, k->off, x);
    return 0;
  }
  case T_ENUM:
    for (int i = 0; i < k->nnames; i++)
      if (strcmp(v, k->names[i]) == 0) {
        int_put(s, k->off, k->values[i]);
        return 0;
      }
    names_text(k, "", r, sizeof r);
    snprintf(msg, n, "unknown value '%s' (allowed: %s)", echo(v, e, sizeof e), r);
    return -1;
  case T_LIST: return parse_list(k, v, s, msg, n);
  case T_TABLE: return parse_table(k, v, s, msg, n);
  case T_STAGES: return parse_stages(k, v, s, msg, n);
  }
  snprintf(msg, n, "internal error: unknown key type");
  return -1;
}

/* ---- formatting values ---------------------------------------------------------------- */

static const char *enum_name(const scene_key *k, int v)
{
  for (int i = 0; i < k->nnames; i++)
    if (value_of(k, i) == v) return name_of(k, i);
  return "?";
}

static void format_value(const scene_key *k, const cell_scene *s, char *buf, size_t n)
{
  char num[40];
  size_t len = 0;
  buf[0] = '\0';
  switch (k->type) {
  case T_DOUBLE: {
    double x = dbl_get(s, k->off);
    if (k->none_ok && x == 0) snprintf(buf, n, "none");
    else fmt_double(x, buf, n);
    return;
  }
  case T_INT: snprintf(buf, n, "%d", int_get(s, k->off)); return;
  case T_ENUM: snprintf(buf, n, "%s", enum_name(k, int_get(s, k->off))); return;
  case T_LIST: {
    int cnt = int_get(s, k->off_n);
    for (int i = 0; i < cnt && i < k->cap; i++) {
      fmt_double(dbl_get(s, k->off + (size_t)i * sizeof(double)), num, sizeof num);
      append(buf, n, &len, "%s%s", i ? ", " : "", num);
    }
    return;
  }
  case T_TABLE: {
    int cnt = int_get(s, k->off_n);
    char num2[40];
    for (int i = 0; i < cnt && i < k->cap; i++) {
      fmt_double(dbl_get(s, k->off + (size_t)i * sizeof(double)), num, sizeof num);
      fmt_double(dbl_get(s, k->off2 + (size_t)i * sizeof(double)), num2, sizeof num2);
      append(buf, n, &len, "%s%s:%s", i ? ", " : "", num, num2);
    }
    return;
  }
  case T_STAGES: {
    int cnt = int_get(s, k->off_n);
    for (int i = 0; i < cnt && i < k->cap; i++)
      append(buf, n, &len, "%s%s", i ? " " : "",
             enum_name(k, int_get(s, k->off + (size_t)i * sizeof(cell_stage_id))));
    return;
  }
  }
}

/* ---- validation ----------------------------------------------------------------------- */

/* Where a value came from, for messages: src 0 default (or set in code), 1 the scene file
 * (line = its line), 2 an override (line = its 1-based position). */
enum { SRC_DEFAULT = 0, SRC_FILE = 1, SRC_SET = 2 };
typedef struct {
  int src, line;
} scene_prov;

/* Of two keys, the one given last (an override after the file, a later line after an
 * earlier one); a when there is no provenance or on a tie. */
static int later(const scene_prov *prov, int a, int b)
{
  if (!prov) return a;
  if (prov[b].src > prov[a].src || (prov[b].src == prov[a].src && prov[b].line > prov[a].line))
    return b;
  return a;
}

/* The conditions on one key alone.  0, or -1 with a message. */
static int check_key(const scene_key *k, const cell_scene *s, char *msg, size_t n)
{
  char a[40], b[40], r[96];
  switch (k->type) {
  case T_DOUBLE: {
    double x = dbl_get(s, k->off);
    if (k->none_ok && x == 0) return 0;
    if (in_range(k, x)) return 0;
    fmt_double(x, a, sizeof a);
    must_be(k, r, sizeof r);
    snprintf(msg, n, "%s is out of range: %s%s", a, r, k->none_ok ? ", or none" : "");
    return -1;
  }
  case T_INT: {
    int x = int_get(s, k->off);
    if (in_range(k, x)) return 0;
    must_be(k, r, sizeof r);
    snprintf(msg, n, "%d is out of range: %s", x, r);
    return -1;
  }
  case T_ENUM: {
    int x = int_get(s, k->off);
    for (int i = 0; i < k->nnames; i++)
      if (k->values[i] == x) return 0;
    names_text(k, "", r, sizeof r);
    snprintf(msg, n, "invalid value %d (allowed: %s)", x, r);
    return -1;
  }
  case T_LIST: {
    int cnt = int_get(s, k->off_n);
    if (cnt < 0 || cnt > k->cap) {
      snprintf(msg, n, "%d entries: must be 0 to %d", cnt, k->cap);
      return -1;
    }
    for (int i = 0; i < cnt; i++) {
      double x = dbl_get(s, k->off + (size_t)i * sizeof(double));
      if (!in_range(k, x)) {
        fmt_double(x, a, sizeof a);
        must_be(k, r, sizeof r);
        snprintf(msg, n, "entry %d = %s is out of range: %s", i + 1, a, r);
        return -1;
      }
      if (i == 0 || k->order == ORDER_NONE) continue;
      double y = dbl_get(s, k->off + (size_t)(i - 1) * sizeof(double));
      if (k->order == ORDER_INCREASING ? !(x > y) : !(x < y)) {
        fmt_double(x, a, sizeof a);
        fmt_double(y, b, sizeof b);
        snprintf(msg, n, "entries must %s: entry %d = %s is not %s entry %d = %s",
                 k->order == ORDER_INCREASING ? "increase" : "decrease", i + 1, a,
                 k->order == ORDER_INCREASING ? "above" : "below", i, b);
        return -1;
      }
    }
    return 0;
  }
  case T_TABLE: {
    int cnt = int_get(s, k->off_n);
    if (cnt == 0) {
      snprintf(msg, n, "empty table (give 1 to %d entries eta:eps0)", k->cap);
      return -1;
    }
    if (cnt < 1 || cnt > k->cap) {
      snprintf(msg, n, "%d entries: must be 1 to %d entries eta:eps0", cnt, k->cap);
      return -1;
    }
    for (int i = 0; i < cnt; i++) {
      double eta = dbl_get(s, k->off + (size_t)i * sizeof(double));
      double eps0 = dbl_get(s, k->off2 + (size_t)i * sizeof(double));
      if (!in_range(k, eps0)) {
        fmt_double(eps0, a, sizeof a);
        must_be(k, r, sizeof r);
        snprintf(msg, n, "entry %d: eps0 = %s is out of range: %s", i + 1, a, r);
        return -1;
      }
      if (!isfinite(eta)) {
        snprintf(msg, n, "entry %d: eta is not finite", i + 1);
        return -1;
      }
      double prev = i ? dbl_get(s, k->off + (size_t)(i - 1) * sizeof(double)) : 0;
      if (i && !(eta > prev)) {
        fmt_double(eta, a, sizeof a);
        fmt_double(prev, b, sizeof b);
        snprintf(msg, n, "eta must increase: entry %d has eta = %s, not above %s of entry %d",
                 i + 1, a, b, i);
        return -1;
      }
    }
    return 0;
  }
  case T_STAGES: {
    int cnt = int_get(s, k->off_n);
    if (cnt == 0) {
      snprintf(msg, n, "empty stage list");
      return -1;
    }
    if (cnt < 0 || cnt > k->cap) {
      snprintf(msg, n, "%d stages: must be 1 to %d", cnt, k->cap);
      return -1;
    }
    int id[CELL_MAX_STAGES];
    for (int i = 0; i < cnt; i++) {
      id[i] = int_get(s, k->off + (size_t)i * sizeof(cell_stage_id));
      if (id[i] < 0 || id[i] >= CELL_STAGE_COUNT) {
        snprintf(msg, n, "stage %d: invalid stage id %d", i + 1, id[i]);
        return -1;
      }
      for (int j = 0; j < i; j++)
        if (id[j] == id[i]) {
          snprintf(msg, n, "stage '%s' is given twice", cell_stage_name((cell_stage_id)id[i]));
          return -1;
        }
      if (i && cell_stage_rank((cell_stage_id)id[i]) < cell_stage_rank((cell_stage_id)id[i - 1])) {
        snprintf(msg, n,
                 "stage '%s' cannot come after '%s' (order: compaction unloading ejection, "
                 "then the probes in either order)",
                 cell_stage_name((cell_stage_id)id[i]), cell_stage_name((cell_stage_id)id[i - 1]));
        return -1;
      }
    }
    return 0;
  }
  }
  snprintf(msg, n, "internal error: unknown key type");
  return -1;
}

/* Every condition of a scene: each key alone (table order), then across keys.  prov may be
 * NULL.  0, or -1 with the key to blame in *bad and a message. */
static int scene_verify(const cell_scene *s, const scene_prov *prov, int *bad, char *msg,
                        size_t n)
{
  char a[40], b[40];
  for (int k = 0; k < NKEY; k++)
    if (check_key(&keys[k], s, msg, n)) {
      *bad = k;
      return -1;
    }

  if (!(s->layer_thickness < s->radius)) {
    fmt_double(s->layer_thickness, a, sizeof a);
    fmt_double(s->radius, b, sizeof b);
    *bad = later(prov, K_LAYER, K_RADIUS);
    snprintf(msg, n, "layer_thickness = %s must be less than radius = %s", a, b);
    return -1;
  }

  /* the mesher's element budget: a scene that passes meshes (mesh.c) */
  double core = cell_mesh_core_estimate(s);
  if (!(core <= CELL_MESH_MAX_CORE)) {
    *bad = later(prov, later(prov, later(prov, K_HOOP, K_CORE_GROWTH), K_CORE_SIZE), K_LAYER);
    snprintf(msg, n,
             "hoop_elements = %d, core_growth = %g, core_size = %g and layer_thickness = %g R "
             "would need about %.3g core elements, more than the mesher's %s (fewer hoop "
             "elements, a larger core_growth or core_size)", s->hoop_elements, s->core_growth,
             s->core_size, s->layer_thickness / s->radius, core, CELL_MESH_MAX_CORE_TEXT);
    return -1;
  }

  if (s->rd > 0 && s->contact_radius > 0) {
    *bad = later(prov, K_CONTACT, K_RD);
    snprintf(msg, n, "give either rd or contact_radius as the target of compaction, not both");
    return -1;
  }
  if (s->rd == 0 && s->contact_radius == 0) {
    *bad = later(prov, K_RD, K_CONTACT);
    snprintf(msg, n, "no target of compaction: give rd or contact_radius");
    return -1;
  }

  int by_rd = s->rd > 0;
  double lo = by_rd ? SCENE_PI_4 : 0, hi = by_rd ? s->rd : s->contact_radius;
  for (int i = 0; i < s->n_profiles_at; i++) {
    double x = s->profiles_at[i];
    fmt_double(x, a, sizeof a);
    if (!(x > lo)) {
      *bad = K_PROFILES;
      snprintf(msg, n, "entry %d = %s must be above %s", i + 1, a,
               by_rd ? "pi/4 (the density at the start)" : "0");
      return -1;
    }
    if (!(x < hi)) {
      fmt_double(hi, b, sizeof b);
      *bad = later(prov, K_PROFILES, by_rd ? K_RD : K_CONTACT);
      snprintf(msg, n, "profiles_at entry %d = %s must be below the target %s = %s", i + 1, a,
               by_rd ? "rd" : "contact_radius", b);
      return -1;
    }
  }

  if (s->cohesion == CELL_PARTIAL && !(s->G_over > 0)) {
    fmt_double(s->G_over, a, sizeof a);
    *bad = later(prov, K_G, K_MODEL);
    snprintf(msg, n, "partial cohesion needs G > 0 (G = %s)", a);
    return -1;
  }

  if (!s->side_wall)
    for (int i = 0; i < s->n_stages; i++)
      if (cell_stage_info_of(s->stages[i])->side_wall) {
        *bad = later(prov, K_STAGES, K_SIDE);
        snprintf(msg, n, "stage '%s' drives the side plane: it needs side = wall",
                 cell_stage_name(s->stages[i]));
        return -1;
      }

  if (s->linear_solver == 3 && s->krylov_maxit == 0) {
    *bad = later(prov, K_LINEAR, K_KRYLOV);
    snprintf(msg, n, "linear = ldlt needs GMRES: krylov must be at least 1");
    return -1;
  }

  if (s->target_iterations > s->max_iterations) {
    *bad = later(prov, K_TARGET_IT, K_MAX_IT);
    snprintf(msg, n, "target_iterations = %d must not exceed max_iterations = %d",
             s->target_iterations, s->max_iterations);
    return -1;
  }
  return 0;
}

/* ---- public: names, defaults, check --------------------------------------------------- */

void cell_scene_defaults(cell_scene *s)
{
  char msg[MSG_MAX];
  memset(s, 0, sizeof *s);
  for (int k = 0; k < NKEY; k++)
    if (keys[k].def) (void)parse_value(&keys[k], keys[k].def, s, msg, sizeof msg);
  for (int k = 0; k < NKEY; k++)
    if (keys[k].derive) set_derived(&keys[k], s);
}

int cell_scene_check(const cell_scene *s, const char *path)
{
  char msg[MSG_MAX];
  int bad = 0;
  if (!scene_verify(s, NULL, &bad, msg, sizeof msg)) return 0;
  fprintf(stderr, "%s: [%s] %s: %s\n", path && *path ? path : "scene", keys[bad].section,
          keys[bad].key, msg);
  return CW_ERR_INPUT;
}

/* ---- loading -------------------------------------------------------------------------- */

typedef struct {
  cell_scene *s;
  const char *path; /* the file, for messages */
  FILE *fp;
  char raw[SCENE_LINE_MAX + 1]; /* the current line, whole, without its end */
  long bytes;       /* read from the file so far */
  char *cur;        /* the current line without leading white space */
  int lineno;
  int long_line;    /* the current line did not fit inih's buffer */
  char section[64]; /* the current section, for messages */
  scene_prov given[3][NKEY]; /* [SRC_FILE], [SRC_SET]: where each key was given */
  int numeric[3][NKEY];      /* a none_ok key was given a number (not "none") */
  int failed;
  char err[MSG_MAX + 256];
} load_ctx;

/* Record the first error: "SRC:LINE: [section] key: message" (parts left out when
 * unknown: line <= 0, section NULL, key NULL). */
#if defined(__GNUC__)
__attribute__((format(printf, 6, 7)))
#endif
static void fail(load_ctx *c, const char *src, int line, const char *section, const char *key,
                 const char *fmt, ...)
{
  if (c->failed) return;
  c->failed = 1;
  char es[80], ek[80];
  size_t len = 0, n = sizeof c->err;
  if (line > 0) append(c->err, n, &len, "%s:%d: ", src, line);
  else append(c->err, n, &len, "%s: ", src);
  if (section) {
    append(c->err, n, &len, "[%s]", echo(section, es, sizeof es));
    if (key) append(c->err, n, &len, " %s", echo(key, ek, sizeof ek));
    append(c->err, n, &len, ": ");
  } else if (key) {
    append(c->err, n, &len, "%s: ", echo(key, ek, sizeof ek));
  }
  va_list ap;
  va_start(ap, fmt);
  if (len < n) {
    int r = vsnprintf(c->err + len, n - len, fmt, ap);
    if (r > 0) len += (size_t)r;
  }
  va_end(ap);
  /* One line, whatever the user wrote. */
  for (char *p = c->err; *p; p++)
    if (*p == '\n' || *p == '\r') *p = ' ';
}

static const char *src_name(const load_ctx *c, int src) { return src == SRC_SET ? "--set" : c->path; }

/* Strip an inline comment (white space, then '#' or ';') and trim, in place. */
static char *strip_value(char *v)
{
  v = trim(v);
  if (*v == '#' || *v == ';') return v + strlen(v);
  for (char *p = v + 1; *p; p++)
    if ((*p == '#' || *p == ';') && isspace((unsigned char)p[-1])) {
      *p = '\0';
      break;
    }
  return trim(v);
}

/* One key = value from the file or an override. */
static void apply_key(load_ctx *c, int src, int line, const char *section, const char *name,
                      const char *value)
{
  const char *where = src_name(c, src);
  char sug[MSG_MAX / 2], msg[MSG_MAX], ref[96];
  int dotted = src == SRC_SET;
  if (!*name) {
    fail(c, where, line, *section ? section : NULL, NULL, "missing key name before '='");
    return;
  }
  if (!*section) {
    int k = -1;
    for (int i = 0; i < NKEY && k < 0; i++)
      if (strcmp(keys[i].key, name) == 0) k = i;
    if (k >= 0) key_ref(k, dotted, ref, sizeof ref);
    fail(c, where, line, NULL, name, "key outside any section%s%s%s", k >= 0 ? " (did you mean " : "",
         k >= 0 ? ref : "", k >= 0 ? "?)" : "");
    return;
  }
  if (!section_known(section)) {
    suggest_section(section, dotted, sug, sizeof sug);
    fail(c, where, line, section, name, "unknown section%s", sug);
    return;
  }
  int k = key_find(section, name);
  if (k < 0) {
    suggest_key(section, name, dotted, sug, sizeof sug);
    fail(c, where, line, section, name, "unknown key%s", sug);
    return;
  }
  scene_prov *g = &c->given[src][k];
  if (g->line) {
    if (src == SRC_SET) fail(c, where, line, section, name, "duplicate override (first: --set %d)", g->line);
    else fail(c, where, line, section, name, "duplicate key (first given at line %d)", g->line);
    return;
  }
  g->src = src;
  g->line = line;
  if (parse_value(&keys[k], value, c->s, msg, sizeof msg)) {
    fail(c, where, line, section, name, "%s", msg);
    return;
  }
  c->numeric[src][k] = keys[k].none_ok && strcmp(value, "none") != 0;
}

/* The next line of the file into c->raw, without its end ("\n", "\r\n"), numbered in
 * c->lineno: 1, or 0 at the end of the file or after an error (recorded).  Bounded: a
 * line of more than SCENE_LINE_MAX characters, a file of more than SCENE_SIZE_MAX bytes or
 * a NUL byte ends the load at once, whatever the file holds after it. */
static int read_line(load_ctx *c)
{
  const char *sec = c->section[0] ? c->section : NULL;
  size_t n = 0;
  int ch = EOF;
  c->lineno++;
  errno = 0;
  while ((ch = getc(c->fp)) != EOF && ch != '\n') {
    if (++c->bytes > SCENE_SIZE_MAX) {
      fail(c, c->path, c->lineno, sec, NULL,
           "scene file too large: more than %d bytes (a scene is a few kB)", SCENE_SIZE_MAX);
      return 0;
    }
    if (ch == '\0') {
      fail(c, c->path, c->lineno, sec, NULL, "line contains a NUL byte");
      return 0;
    }
    if (n == SCENE_LINE_MAX) {
      fail(c, c->path, c->lineno, sec, NULL, "line too long: more than %d characters",
           SCENE_LINE_MAX);
      return 0;
    }
    c->raw[n++] = (char)ch;
  }
  if (ch == EOF && ferror(c->fp)) {
    fail(c, c->path, 0, NULL, NULL, "cannot read scene file: %s", strerror(errno));
    return 0;
  }
  if (ch == '\n' && ++c->bytes > SCENE_SIZE_MAX) {
    fail(c, c->path, c->lineno, sec, NULL,
         "scene file too large: more than %d bytes (a scene is a few kB)", SCENE_SIZE_MAX);
    return 0;
  }
  if (ch == EOF && n == 0) return 0;
  if (n > 0 && c->raw[n - 1] == '\r') n--;
  c->raw[n] = '\0';
  return 1;
}

/* inih's reader: one whole line per call, counted; sections and the shape of a line are
 * checked here, where the line number is known. */
static char *scene_reader(char *str, int num, void *stream)
{
  load_ctx *c = stream;
  if (c->failed || !read_line(c)) return NULL;
  char *p = c->raw;
  if (c->lineno == 1 && (unsigned char)p[0] == 0xEF && (unsigned char)p[1] == 0xBB &&
      (unsigned char)p[2] == 0xBF)
    p += 3; /* UTF-8 byte order mark */
  while (*p && isspace((unsigned char)*p)) p++;
  c->cur = p;
  c->long_line = 0;
  const char *sec = c->section[0] ? c->section : NULL;

  if (*p == '[') {
    char *close = strchr(p, ']');
    if (!close) {
      fail(c, c->path, c->lineno, NULL, NULL, "section header without ']'");
      return NULL;
    }
    char name[64], sug[MSG_MAX / 2];
    size_t nlen = (size_t)(close - p - 1);
    if (nlen >= sizeof name) nlen = sizeof name - 1;
    memcpy(name, p + 1, nlen);
    name[nlen] = '\0';
    char *t = trim(name);
    char *rest = close + 1;
    while (*rest && isspace((unsigned char)*rest)) rest++;
    if (*rest && *rest != '#' && *rest != ';') {
      fail(c, c->path, c->lineno, t, NULL, "unexpected text after the section header");
      return NULL;
    }
    if (!section_known(t)) {
      suggest_section(t, 0, sug, sizeof sug);
      fail(c, c->path, c->lineno, t, NULL, "unknown section%s", sug);
      return NULL;
    }
    snprintf(c->section, sizeof c->section, "%s", t);
  } else if (*p && *p != '#' && *p != ';') {
    size_t eq = strcspn(p, "=:");
    if (!p[eq]) {
      char e[64];
      fail(c, c->path, c->lineno, sec, NULL,
           "cannot parse '%s': expected key = value, a [section] or a comment",
           echo(p, e, sizeof e));
      return NULL;
    }
    if (eq + 3 > (size_t)num) {
      fail(c, c->path, c->lineno, sec, NULL, "key name too long");
      return NULL;
    }
  }
  size_t n = strlen(p);
  if (n + 2 > (size_t)num) { /* inih's buffer: the handler takes the value from c->cur */
    c->long_line = 1;
    n = (size_t)num - 2;
  }
  memcpy(str, p, n);
  str[n] = '\n';
  str[n + 1] = '\0';
  return str;
}

static int scene_handler(void *user, const char *section, const char *name, const char *value)
{
  load_ctx *c = user;
  if (c->failed) return 1;
  char sec[64]; /* inih keeps the blanks of "[ geometry ]"; the reader trimmed them */
  snprintf(sec, sizeof sec, "%s", section);
  section = trim(sec);
  if (c->long_line) {
    char *v = c->cur + strcspn(c->cur, "=:");
    if (*v) v++;
    apply_key(c, SRC_FILE, c->lineno, section, name, strip_value(v));
  } else {
    char v[VALUE_MAX];
    snprintf(v, sizeof v, "%s", value ? value : "");
    apply_key(c, SRC_FILE, c->lineno, section, name, strip_value(v));
  }
  return 1;
}

static void load_file(load_ctx *c, const char *path)
{
  c->fp = fopen(path, "r");
  if (!c->fp) {
    fail(c, path, 0, NULL, NULL, "cannot open scene file: %s", strerror(errno));
    return;
  }
  int rc = ini_parse_stream(scene_reader, c, scene_handler, c);
  if (!c->failed && rc > 0)
    fail(c, path, rc, NULL, NULL, "cannot parse this line (expected key = value or [section])");
  else if (!c->failed && rc < 0)
    fail(c, path, 0, NULL, NULL, "cannot read scene file (inih error %d)", rc);
  fclose(c->fp);
  c->fp = NULL;
}

static void load_sets(load_ctx *c, int nsets, char **sets)
{
  char e[64];
  for (int i = 0; i < nsets && !c->failed; i++) {
    int pos = i + 1;
    if (!sets || !sets[i]) {
      fail(c, "--set", pos, NULL, NULL, "missing override");
      return;
    }
    /* an override is held to a scene line's limit, in a buffer of the loader's own: the
     * parser allocates nothing, so it has no out-of-memory path to misreport as bad input
     * (make allocfail found exit 2 there) */
    size_t n = strlen(sets[i]);
    if (n > SCENE_LINE_MAX) {
      fail(c, "--set", pos, NULL, NULL, "the override is longer than %d characters",
           SCENE_LINE_MAX);
      return;
    }
    char *copy = c->raw;
    memcpy(copy, sets[i], n + 1);
    char *eq = strchr(copy, '=');
    char *lhs = copy, *value = NULL;
    if (eq) {
      *eq = '\0';
      value = trim(eq + 1);
    }
    lhs = trim(lhs);
    char *dot = strchr(lhs, '.');
    if (!dot) {
      fail(c, "--set", pos, NULL, NULL, "'%s': expected section.key=value", echo(sets[i], e, sizeof e));
    } else {
      *dot = '\0';
      char *section = trim(lhs), *key = trim(dot + 1);
      if (!value) fail(c, "--set", pos, section, key, "no '=value' (expected section.key=value)");
      else apply_key(c, SRC_SET, pos, section, key, value);
    }
  }
}

/* After every source: choose the target of compaction, fill derived defaults. */
static void resolve(load_ctx *c)
{
  cell_scene *s = c->s;
  for (int src = SRC_FILE; src <= SRC_SET && !c->failed; src++) {
    if (c->numeric[src][K_RD] && c->numeric[src][K_CONTACT]) {
      int k = later(c->given[src], K_CONTACT, K_RD), other = k == K_RD ? K_CONTACT : K_RD;
      fail(c, src_name(c, src), c->given[src][k].line, keys[k].section, keys[k].key,
           "give either rd or contact_radius as the target of compaction, not both "
           "(%s is given %s %d)", keys[other].key, src == SRC_SET ? "by override" : "at line",
           c->given[src][other].line);
      return;
    }
  }
  int rd_num = c->numeric[SRC_FILE][K_RD] || c->numeric[SRC_SET][K_RD];
  int cr_num = c->numeric[SRC_FILE][K_CONTACT] || c->numeric[SRC_SET][K_CONTACT];
  if (rd_num && cr_num) { /* one in the file, the other overridden: the override wins */
    if (c->numeric[SRC_SET][K_RD]) s->contact_radius = 0;
    else s->rd = 0;
  } else if (cr_num) {
    s->rd = 0;
  } else if (rd_num) {
    s->contact_radius = 0;
  }
  for (int k = 0; k < NKEY; k++)
    if (keys[k].derive && !c->given[SRC_FILE][k].line && !c->given[SRC_SET][k].line)
      set_derived(&keys[k], s);
}

int cell_scene_load(cell_scene *s, const char *path, int nsets, char **sets)
{
  load_ctx ctx;
  load_ctx *c = &ctx;
  memset(c, 0, sizeof *c);
  cell_scene_defaults(s);
  c->s = s;
  c->path = path ? path : "scene";
  if (path) {
    if (strlen(path) >= sizeof s->path) fail(c, path, 0, NULL, NULL, "scene file path too long");
    else snprintf(s->path, sizeof s->path, "%s", path);
  }
  if (path && !c->failed) load_file(c, path);
  if (!c->failed) load_sets(c, nsets, sets);
  if (!c->failed) resolve(c);
  if (!c->failed) {
    scene_prov eff[NKEY];
    for (int k = 0; k < NKEY; k++)
      eff[k] = c->given[SRC_SET][k].line ? c->given[SRC_SET][k] : c->given[SRC_FILE][k];
    char msg[MSG_MAX];
    int bad = 0;
    if (scene_verify(s, eff, &bad, msg, sizeof msg))
      fail(c, eff[bad].src == SRC_DEFAULT ? c->path : src_name(c, eff[bad].src), eff[bad].line,
           keys[bad].section, keys[bad].key, "%s", msg);
  }
  int rc = 0;
  if (c->failed) {
    fprintf(stderr, "%s\n", c->err);
    rc = CW_ERR_INPUT;
  }
  return rc;
}

/* ---- echo and documentation ----------------------------------------------------------- */

int cell_scene_foreach(const cell_scene *s,
                       int (*cb)(const char *section, const char *key, const char *value,
                                 void *ctx),
                       void *ctx)
{
  char buf[VALUE_MAX];
  for (int k = 0; k < NKEY; k++) {
    format_value(&keys[k], s, buf, sizeof buf);
    int rc = cb(keys[k].section, keys[k].key, buf, ctx);
    if (rc) return rc;
  }
  return 0;
}

static const char *type_text(const scene_key *k)
{
  switch (k->type) {
  case T_DOUBLE: return "number";
  case T_INT: return "integer";
  case T_ENUM: return "choice";
  case T_LIST: return "numbers, comma separated";
  case T_TABLE: return "eta:eps0, comma separated";
  case T_STAGES: return "stage names, space separated";
  }
  return "?";
}

/* One Markdown table cell: '|' escaped. */
static void md_cell(FILE *out, const char *pre, const char *text, const char *post)
{
  fputs(pre, out);
  for (const char *p = text; *p; p++) {
    if (*p == '|') fputc('\\', out);
    fputc(*p, out);
  }
  fputs(post, out);
}

void cell_scene_print_keys(FILE *out)
{
  char range[512], names[160];
  fprintf(out, "| key | type | default | admissible | meaning |\n");
  fprintf(out, "|---|---|---|---|---|\n");
  for (int k = 0; k < NKEY; k++) {
    const scene_key *e = &keys[k];
    switch (e->type) {
    case T_ENUM:
    case T_STAGES:
      names_text(e, "`", names, sizeof names);
      snprintf(range, sizeof range, "%s%s%s", names, e->note ? "; " : "", e->note ? e->note : "");
      break;
    case T_LIST: {
      char r[96];
      range_text(e, r, sizeof r);
      snprintf(range, sizeof range, "entries %s%s%s%s", r[0] == '(' || r[0] == '[' ? "in " : "", r, e->note ? "; " : "",
               e->note ? e->note : "");
      break;
    }
    case T_TABLE: snprintf(range, sizeof range, "1 to %d entries; %s", e->cap, e->note); break;
    default: {
      char r[96];
      range_text(e, r, sizeof r);
      snprintf(range, sizeof range, "%s%s%s%s", r, e->none_ok ? ", or `none`" : "",
               e->note ? "; " : "", e->note ? e->note : "");
      break;
    }
    }
    const char *def = e->def ? e->def : e->def_doc;
    fprintf(out, "| `%s.%s` | %s | ", e->section, e->key, type_text(e));
    if (*def) md_cell(out, "`", def, "` | ");
    else fputs("(empty) | ", out);
    md_cell(out, "", range, " | ");
    md_cell(out, "", e->doc, " |\n");
  }
}
