"""The study report: out/studies/REPORT.md and its figures, from the HDF5 files alone.

    /usr/bin/python3 studies/report.py [--scale full|smoke] [--out out/studies]
                                       [--cases studies/cases.txt] [--bin bin/cellwork]

It reads the case list for the cases of the scale, and for each one its output
OUT/SCALE/NAME.h5 (and the marker NAME.done and log NAME.log that studies/run_case.sh
writes beside it, to tell a failed case from a missing one).  It writes OUT/REPORT.md, the
CSV tables and the PNG figures beside it (OUT/report-*.png, OUT/*.csv).  A study whose cases
are missing is reported with what is missing; nothing is invented.  Every number of the
report is read from a file or computed here from what a file holds (the formulas are
given where they are used); the thesis's statements (SPEC section 9) are each held against
the numbers with the criterion stated.

Exit 0 when the report was written (even with failed or missing cases: the report says
so), 1 when it could not be (no case of the scale has a file, or a file cannot be read).
"""
import argparse
import csv
import datetime
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cases as cases_list  # noqa: E402  (studies/cases.py: the case list's parser)

plt.rcParams.update({"font.size": 9, "legend.fontsize": 7.5, "legend.frameon": False,
                     "axes.grid": True, "grid.alpha": 0.25, "savefig.dpi": 130,
                     "lines.linewidth": 1.3})

T_NAMES = {"0.0333333333333333": "R/30", "0.0666666666666667": "R/15", "0.1": "R/10",
           "0.0166666666666667": "R/60", "0.00833333333333333": "R/120"}


def t_name(c):
    """The layer thickness of a case as the studies name it (R/30, ..., or w: square layer
    elements, t = (pi/2) R / N)."""
    t = c.key("geometry.layer_thickness")
    if t in T_NAMES:
        return T_NAMES[t]
    try:
        if abs(float(t) - math.pi / 2 * c.radius / c.N) < 1e-9:
            return "w"
    except (TypeError, ValueError):
        pass
    return t


# ---- the cases and their files ----------------------------------------------------------

def read_cases(path, scale):
    """The case list's cases of one scale (studies/cases.py), as the report uses them."""
    return [dict(name=n, studies=c["studies"], after=c["after"], scene_file=c["args"][0],
                 sets=c["sets"]) for n, c in cases_list.read_cases(path, scale).items()]


class Case:
    """One case: its line of the case list and what its files hold."""

    def __init__(self, c, d):
        self.__dict__.update(c)
        self.h5 = os.path.join(d, self.name + ".h5")
        self.done = os.path.join(d, self.name + ".done")
        self.log = os.path.join(d, self.name + ".log")
        self.ok = False
        self.status = "missing"
        self.why = "not run"
        self.stages = {}
        self.results = {}
        self.scene = {}
        self.attrs = {}
        if not os.path.exists(self.h5):
            if os.path.exists(self.log):
                self.status, self.why = "failed", "no output: " + last_line(self.log)
            return
        with h5py.File(self.h5, "r") as f:
            self.attrs = {k: str(v) for k, v in f.attrs.items()}
            self.scene = {k: str(v) for k, v in f["scene"].attrs.items()} if "scene" in f else {}
            self.nnode = int(f["mesh/nodes"].shape[0])
            self.radius = float(f["mesh"].attrs.get("radius", 1.0))
            st = f.get("stages", {})
            order = sorted((int(st[n].attrs.get("order", 0)), n) for n in st if "." not in n)
            for _, n in order:
                g = st[n]
                s = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
                s["status"] = str(s.get("status", ""))
                s["reason"] = str(s.get("reason", ""))
                s["end"] = str(s.get("end", ""))
                s["history"] = g["history"][()] if "history" in g else None
                if "profiles" in g:
                    s["profiles"] = {k: g["profiles"][k][()] for k in g["profiles"]}
                self.stages[n] = s
            self.results = {k: float(v) for k, v in f["results"].attrs.items()} \
                if "results" in f else {}
            self.validation = read_validation(f)
        done = open(self.done).read().strip() if os.path.exists(self.done) else ""
        stopped = [n for n, s in self.stages.items() if s["status"] != "converged"]
        if stopped and self.stages[stopped[0]]["end"] == "interrupted" and done != "exit 3":
            n = stopped[0]
            self.status = "incomplete"
            self.why = f"{n} interrupted by a signal (a rerun resumes it): {self.stages[n]['reason']}"
        elif stopped:
            n = stopped[0]
            self.status, self.why = "failed", f"{n} stopped: {self.stages[n]['reason']}"
        elif done == "exit 0":
            self.status, self.why, self.ok = "ok", "", True
        elif done:
            self.status, self.why = "failed", done
        else:
            # no marker: the log's last line tells a failed run from one still under way
            # (or killed: then a rerun goes on from its file)
            last = last_line(self.log, raw=True)
            m = re.match(r"run_case: \S+: exit (\d+)", last)
            if m:
                self.status, self.why = "failed", f"exit {m.group(1)}: " + last_line(self.log)
            else:
                self.status, self.why = "incomplete", "running, or killed (a rerun resumes it)"

    # the case's value of a scene key, as the run saw it (the file's /scene)
    def key(self, k, default=None):
        return self.scene.get(k, self.sets.get(k, default))

    def num(self, k, default=float("nan")):
        try:
            return float(self.key(k))
        except (TypeError, ValueError):
            return default

    @property
    def N(self):
        return int(self.num("geometry.hoop_elements", 360))

    @property
    def dofs(self):
        return 2 * getattr(self, "nnode", 0)

    def total(self, what, own=False):
        """Sum of a stage counter over the file's stages; own: only the stages this case
        ran, not the ones copied from the run it restarts from (root attribute
        restart_from: the stages up to it were copied)."""
        names = list(self.stages)
        rf = self.attrs.get("restart_from")
        if own and rf in names:
            names = names[names.index(rf) + 1:]
        return sum(float(self.stages[n].get(what, 0) or 0) for n in names)

    def hist(self, stage):
        s = self.stages.get(stage)
        return None if s is None or s["history"] is None or not len(s["history"]) else s["history"]

    def r(self, name):
        return self.results.get(name, float("nan"))


def read_validation(f):
    if "validation" not in f:
        return None
    g = f["validation"]
    v = {k: g.attrs[k] for k in g.attrs}
    for k, a in list(v.items()):
        if isinstance(a, bytes):
            v[k] = a.decode()
    return v


def last_line(path, raw=False):
    """The last line of a case's log: its own (raw), or the last one cellwork wrote."""
    try:
        lines = [x.strip() for x in open(path, errors="replace") if x.strip()]
    except OSError:
        return ""
    keep = lines if raw else [x for x in lines if not x.startswith("run_case:")] or lines
    return keep[-1][:300] if keep else ""


# ---- small numerics -------------------------------------------------------------------

def fmt(x, digits=4):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "--"
    if isinstance(x, (int, np.integer)):
        return str(x)
    return f"{x:.{digits}g}"


def pct(x):
    return "--" if x is None or not math.isfinite(x) else f"{100 * x:+.2f} %"


def richardson(ns, fs):
    """Observed order and extrapolated value of f(N) from the three finest of a sequence
    N1 < N2 < N3 with a constant ratio r (Roache's generalized Richardson extrapolation:
    p = ln((f1 - f2)/(f2 - f3)) / ln r, f_inf = f3 + (f3 - f2)/(r^p - 1)); with h = 1/N.
    None when the differences change sign (no asymptotic range) or there are fewer than 3."""
    pts = [(n, f) for n, f in zip(ns, fs) if math.isfinite(f)]
    if len(pts) < 3:
        return None, None
    (n1, f1), (n2, f2), (n3, f3) = pts[-3:]
    r12, r23 = n2 / n1, n3 / n2
    if abs(r12 - r23) > 1e-9 * r12 or f1 == f2 or f2 == f3 or (f1 - f2) * (f2 - f3) <= 0:
        return None, None
    p = math.log((f1 - f2) / (f2 - f3)) / math.log(r23)
    return p, f3 + (f3 - f2) / (r23 ** p - 1)


def md_table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return "\n".join(out)


def write_csv(path, head, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(head)
        w.writerows(rows)


def cohesion_name(c):
    m = c.key("cohesion.model", "partial")
    if m != "partial":
        return m
    g = c.key("cohesion.G", "")
    ln = c.key("damage.length", "thickness")
    return f"G = {g}" + (" (sqrt_area)" if ln == "sqrt_area" else "")


def post_peak(h, fcol, lcol):
    """Peak force, the travel at the peak, and the ductility of the drop: the travel from
    the peak until the force first falls to half the peak, over the travel to the peak
    (None when it never falls to half)."""
    d = h[lcol] - h[lcol][0]
    f = -h[fcol]
    i = int(np.argmax(f))
    if f[i] <= 0:
        return 0.0, 0.0, None
    after = np.nonzero(f[i:] <= 0.5 * f[i])[0]
    if not len(after):
        return f[i], d[i], None
    j = i + after[0]
    return f[i], d[i], (d[j] - d[i]) / d[i] if d[i] > 0 else None


# ---- the report -------------------------------------------------------------------------

class Report:
    def __init__(self, cases, outdir, scale):
        self.cases = cases
        self.by = {c.name: c for c in cases}
        self.dir = outdir
        self.scale = scale
        self.md = []
        self.figs = []
        self.verdicts = []

    def ok(self, study=None, pred=None):
        return [c for c in self.cases if c.ok and (study is None or study in c.studies)
                and (pred is None or pred(c))]

    def h(self, text):
        self.md.append("\n" + text + "\n")

    def p(self, text):
        self.md.append(text)

    def fig(self, fig, name, caption):
        path = os.path.join(self.dir, f"report-{name}.png")
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)
        self.figs.append(path)
        self.p(f"\n![{caption}](report-{name}.png)\n\n*{caption}*\n")

    def verdict(self, statement, agree, numbers, criterion):
        word = {True: "**agrees**", False: "**disagrees**", None: "not measured"}[agree]
        self.verdicts.append((statement, word, numbers, criterion))

    # ---- runs ------------------------------------------------------------------------
    def runs(self):
        self.h("## Runs")
        rows = []
        for c in self.cases:
            if not c.attrs:
                rows.append([c.name, ",".join(c.studies), c.N, "", "", "", "", "", c.status])
                continue
            rows.append([c.name, ",".join(c.studies), c.N, c.dofs, len(c.stages),
                         int(c.total("increments", True)), int(c.total("iterations", True)),
                         f"{c.total('t_wall', True):.1f}", c.status])
        self.p("\nIncrements, Newton iterations and wall time are the case's own stages' "
               "(not those of the compaction it restarts from).\n")
        self.p(md_table(["case", "studies", "N", "DOFs", "stages", "increments",
                         "Newton iterations", "wall s", "status"], rows))
        self.h("### Scene keys of every run")
        self.p("The keys each case sets on top of its scene file (every effective key is in "
               "the file's `/scene` group; `cellwork info FILE.h5 --json` prints them):\n")
        self.p(md_table(["case", "scene", "keys set"],
                        [[c.name, c.scene_file, " ".join(f"`{k}={v}`" for k, v in c.sets.items())]
                         for c in self.cases]))

    # ---- mesh ----------------------------------------------------------------------
    def mesh(self):
        self.h("## Mesh convergence (compact to a = 0.3 R, then the life)")
        cs = self.ok("mesh", lambda c: "probe-normal" in c.stages)
        if not cs:
            self.p("No complete case of the mesh study.")
            return
        groups = {}
        for c in cs:
            groups.setdefault((cohesion_name(c), c.key("geometry.layer_thickness")), []).append(c)
        rows, csvrows, fits = [], [], {}
        for (coh, t), g in sorted(groups.items()):
            g.sort(key=lambda c: c.N)
            ns = [c.N for c in g]
            for q in ("SN", "ST", "ST_over_SN"):
                p, finf = richardson(ns, [c.r(q) for c in g])
                fits[(coh, t, q)] = (p, finf)
            for c in g:
                pk, dpk, duct = post_peak(c.hist("probe-normal"), "Fy", "Ly")
                rows.append([coh, T_NAMES.get(t, t), c.N, c.dofs, fmt(c.r("SN")), fmt(c.r("ST")),
                             fmt(c.r("ST_over_SN")), fmt(duct, 3), f"{c.total('t_wall'):.0f}"])
                csvrows.append([coh, t, c.N, c.dofs, c.r("SN"), c.r("ST"), c.r("ST_over_SN"),
                                "" if duct is None else duct, c.total("t_wall")])
        self.p("SN and ST are the peaks of the probes (forces per unit thickness over R sigma_y). "
               "The drop's ductility is the probe-normal travel from the peak to half the peak "
               "over the travel to the peak (negative: a snap-back, the travel went back; -- : "
               "the force never fell to half within the probe).\n")
        self.p(md_table(["cohesion", "t", "N", "DOFs", "SN", "ST", "ST/SN", "drop ductility",
                         "wall s (with its compaction)"], rows))
        write_csv(os.path.join(self.dir, "mesh.csv"),
                  ["cohesion", "t", "N", "dofs", "SN", "ST", "ST_over_SN", "ductility", "wall_s"], csvrows)
        frows = []
        for (coh, t), g in sorted(groups.items()):
            for q in ("SN", "ST", "ST_over_SN"):
                p, finf = fits[(coh, t, q)]
                finest = g[-1].r(q)
                frows.append([coh, T_NAMES.get(t, t), q, fmt(finest), fmt(p, 3), fmt(finf),
                              pct(finest / finf - 1) if finf else "--"])
        self.p("\nObserved order of convergence p and extrapolated value (Richardson, from the "
               "three finest meshes; -- where the differences change sign, i.e. no asymptotic "
               "range):\n")
        if max(len(g) for g in groups.values()) < 3:
            self.p("(fewer than three meshes per series: no order can be observed)")
        else:
            self.p(md_table(["cohesion", "t", "result", "finest", "order p", "extrapolated",
                         "finest vs extrapolated"], frows))
        # figures: probe curves per mesh, and SN, ST/SN against N
        keys = sorted(groups)
        ncol = min(3, len(keys))
        nrow = (len(keys) + ncol - 1) // ncol
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.8 * nrow), squeeze=False)
        for ax in axes.flat[len(keys):]:
            ax.set_visible(False)
        for ax, k in zip(axes.flat, keys):
            for c in groups[k]:
                h = c.hist("probe-normal")
                ax.plot((h["Ly"] - h["Ly"][0]) / c.radius, -h["Fy"], label=f"N = {c.N}")
            ax.set(title=f"{k[0]}, t = {T_NAMES.get(k[1], k[1])}", xlabel="probe travel / R",
                   ylabel="-Fy / (R sigma_y)")
            ax.set_xlim(left=0)
            legend(ax)
        self.fig(fig, "mesh-probes", "Probe-normal force against travel per mesh (the thesis's "
                 "brittle against quasi-ductile drop)")
        fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
        for k in keys:
            g = groups[k]
            lab = f"{k[0]}, t = {T_NAMES.get(k[1], k[1])}"
            axes[0].semilogx([c.N for c in g], [c.r("SN") for c in g], "o-", label=lab)
            axes[1].semilogx([c.N for c in g], [c.r("ST_over_SN") for c in g], "o-", label=lab)
        axes[0].set(xlabel="N (layer elements)", ylabel="SN / (R sigma_y)")
        axes[1].set(xlabel="N (layer elements)", ylabel="ST / SN")
        legend(axes[1], fontsize=6)
        self.fig(fig, "mesh-convergence", "SN and ST/SN against N")
        self.mesh_verdict(groups)

    def mesh_verdict(self, groups):
        t30 = "0.0333333333333333"
        g = sorted(groups.get(("G = 0.0006 (sqrt_area)", t30), []), key=lambda c: c.N)
        gt = sorted(groups.get(("G = 0.0006", t30), []), key=lambda c: c.N)
        if len(g) >= 2 and g[-1].N < 1080 and self.scale == "full":
            self.verdict("Mesh: with t = R/30, 120 and 360 layer elements give a brittle drop "
                         "after the peak, 1080 a quasi-ductile one (sqrt_area, as the thesis)",
                         None, f"the finest complete mesh is N = {g[-1].N}", "needs N = 1080")
        elif len(g) >= 2:
            du = [(c.N, post_peak(c.hist("probe-normal"), "Fy", "Ly")[2]) for c in g]
            txt = ", ".join(f"N = {n}: {fmt(d, 3)}" for n, d in du)
            dut = [(c.N, post_peak(c.hist("probe-normal"), "Fy", "Ly")[2]) for c in gt]
            txt += "; with L = t: " + ", ".join(f"N = {n}: {fmt(d, 3)}" for n, d in dut)
            coarse = [d for n, d in du[:-1]]
            fine = du[-1][1]
            agree = None
            if all(d is not None for d in coarse):
                agree = (fine is None or fine > 2 * max(coarse))
            self.verdict("Mesh: with t = R/30, 120 and 360 layer elements give a brittle drop "
                         "after the peak, 1080 a quasi-ductile one (sqrt_area, as the thesis)",
                         agree, "drop ductility (sqrt_area) " + txt,
                         "quasi-ductile on the finest mesh: its ductility more than twice the "
                         "coarser ones', or no fall to half the peak")
        by_t = {}
        for (coh, t), gg in groups.items():
            if coh == "G = 0.0006":
                for c in gg:
                    by_t.setdefault(c.N, []).append(c.r("ST_over_SN"))
        if by_t:
            n = max(by_t)
            v = [x for x in by_t[n] if math.isfinite(x)]
            if len(v) >= 2:
                spread = (max(v) - min(v)) / np.mean(v)
                self.verdict("Layer thickness hardly changes ST/SN", spread < 0.10,
                             f"ST/SN over t = R/30, R/15, R/10 at N = {n} (G = 0.0006): "
                             + ", ".join(fmt(x) for x in v) + f"; spread {100 * spread:.1f} %",
                             "spread (max - min)/mean below 10 %")

    # ---- cohesion (Table 4.2) --------------------------------------------------------
    def cohesion(self):
        self.h("## Cohesion levels at RD 0.979 (thesis Table 4.2)")
        cs = self.ok("cohesion", lambda c: "life-" in c.name)
        if not cs:
            self.p("No complete case of the cohesion study.")
            return
        order = {"cohesionless": 0, "full": 1}
        head = ["N", "cohesion", "Rx", "Ry", "SN", "ST", "ST/SN", "failed layer elements",
                "springback", "side load after unloading"]
        rows = []
        for c in sorted(cs, key=lambda c: (c.N, order.get(c.key("cohesion.model"), 2),
                                          -c.num("cohesion.G", 0))):
            rows.append([c.N, cohesion_name(c), c.r("Rx"), c.r("Ry"), c.r("SN"), c.r("ST"),
                         c.r("ST_over_SN"), int(c.r("failed_layer_elements"))
                         if math.isfinite(c.r("failed_layer_elements")) else "",
                         c.r("springback"), c.r("side_load_after_unloading")])
        write_csv(os.path.join(self.dir, "cohesion.csv"), head, rows)
        self.p("Rx = A_top/Lx and Ry = A_side/Ly after ejection (the intact, tied part of each "
               "contact); SN, ST per unit thickness over R sigma_y. Also in `cohesion.csv`.\n")
        self.p(md_table(head, [[r[0], r[1]] + [fmt(x) if isinstance(x, float) else x for x in r[2:]]
                               for r in rows]))
        self.unloading_verdicts()

    def unloading_verdicts(self):
        lives = [c for c in self.ok("cohesion") if "life-" in c.name]
        if not lives:
            return
        # the mesh with the most complete cohesion levels (the finer one on a tie)
        n = max({c.N for c in lives}, key=lambda m: (sum(c.N == m for c in lives), m))
        full = self.by.get(f"life-full-rd0.979-n{n}")
        cl = self.by.get(f"life-cohesionless-rd0.979-n{n}")
        if full and cl and full.ok and cl.ok:
            ratio = cl.r("springback") / full.r("springback")
            self.verdict("Unloading from RD 0.979: cohesionless springback about 33 % larger "
                         "than full cohesion's", abs(ratio - 1.33) < 0.15,
                         f"N = {n}: springback {fmt(cl.r('springback'))} against "
                         f"{fmt(full.r('springback'))}, ratio {fmt(ratio, 3)}",
                         "ratio within 1.33 +- 0.15")
            nl = {c.name: nonlinearity(c.hist("unloading")) for c in (full, cl)}
            self.verdict("Full cohesion unloads almost linearly; cohesionless shows a large "
                         "nonlinearity", nl[cl.name] > 2 * nl[full.name] and nl[full.name] < 0.05,
                         f"N = {n}: largest deviation of Fy(Ly) from its chord, over the "
                         f"starting force: full {fmt(nl[full.name], 3)}, cohesionless "
                         f"{fmt(nl[cl.name], 3)}",
                         "full below 0.05 and cohesionless more than twice full's")
        side = [(cohesion_name(c), c.r("side_load_after_unloading"), c.hist("compaction"))
                for c in self.ok("cohesion", lambda c: c.N == n and "life-" in c.name)]
        cmp = self.by.get(f"cmp-rd0.979-n{n}")
        if side and cmp and cmp.ok:
            fx0 = cmp.hist("compaction")["Fx"][-1]
            v = np.array([s for _, s, _ in side])
            self.verdict("A large side load remains at the end of in-die unloading, independent "
                         "of the cohesion model",
                         bool(v.min() > 0.3 * fx0 and (v.max() - v.min()) < 0.05 * v.mean()),
                         f"N = {n}: side load after unloading {fmt(v.min())} to {fmt(v.max())} "
                         f"over {len(v)} cohesion levels, against {fmt(fx0)} at the end of "
                         "compaction", "above 30 % of the compaction side force, spread below 5 %")
        ej = []
        for c in self.ok("cohesion", lambda c: c.N == n and "life-" in c.name):
            h, hc = c.hist("ejection"), c.hist("compaction")
            if h is not None and hc is not None:
                dx, dy = h["Lx"][-1] - h["Lx"][0], h["Ly"][-1] - h["Ly"][0]
                ey = h["Ly"][-1] - hc["Ly"][-1]     # from the end of compaction
                ej.append((cohesion_name(c), dx, dy, ey))
        if ej:
            txt = "; ".join(f"{k}: {fmt(dy / dx, 3)}" for k, dx, dy, _ in ej if dx)
            txt2 = "; ".join(f"{k}: {fmt(ey / dx, 3)}" for k, dx, _, ey in ej if dx)
            agree = all(2 < dy / dx < 4 for _, dx, dy, _ in ej if dx)
            self.verdict("During ejection the expansion along the compaction direction is "
                         "about three times the side expansion", agree,
                         f"N = {n}, dLy/dLx over the ejection stage: {txt}. With the "
                         f"springback of unloading in dLy (end of compaction to ejected): {txt2}",
                         "dLy/dLx over the ejection between 2 and 4")
        parts, judged = [], None
        for lev in ("g0.0006", "g0.0001", "full"):
            rc = self.by.get(f"life-{lev}-rd0.979-n{n}")
            if not (rc and rc.ok):
                continue
            dx = rc.r("Rx_unloaded") / rc.r("Rx_compacted") - 1
            dy = rc.r("Ry_unloaded") / rc.r("Ry_compacted") - 1
            ex = rc.r("Rx") / rc.r("Rx_compacted") - 1
            ey = rc.r("Ry") / rc.r("Ry_compacted") - 1
            parts.append(f"{cohesion_name(rc)}: compacted to unloaded Rx {pct(dx)}, Ry {pct(dy)}; "
                         f"to ejected Rx {pct(ex)}, Ry {pct(ey)}")
            if judged is None and lev != "full":
                judged = bool(dx < -0.05 and abs(dy) < abs(dx) / 2)
        if parts:
            self.verdict("After unloading, Rx drops markedly while Ry stays: the top contact is "
                         "damaged more", judged, f"N = {n}, RD 0.979: " + "; ".join(parts),
                         "with a damaging layer (G = 0.0006, else 0.0001), from compacted to "
                         "unloaded Rx falls by more than 5 % and Ry changes by less than half "
                         "as much")

    # ---- density (Figs. 4.15-4.17) ----------------------------------------------------
    def density(self):
        self.h("## Density sweep (thesis Figs. 4.15-4.17)")
        cs = self.ok("density", lambda c: "life-" in c.name)
        if not cs:
            self.p("No complete case of the density study.")
            return
        levels = {}
        for c in cs:
            levels.setdefault((cohesion_name(c), c.N), []).append(c)
        head = ["cohesion", "N", "RD", "Rx unloaded", "Ry unloaded", "Rx ejected", "Ry ejected",
                "SN", "ST", "ST/SN"]
        rows = []
        for (coh, n), g in sorted(levels.items()):
            g.sort(key=lambda c: c.num("compaction.rd"))
            for c in g:
                rows.append([coh, n, c.num("compaction.rd"), c.r("Rx_unloaded"), c.r("Ry_unloaded"),
                             c.r("Rx"), c.r("Ry"), c.r("SN"), c.r("ST"), c.r("ST_over_SN")])
        write_csv(os.path.join(self.dir, "density.csv"), head, rows)
        self.p(md_table(head, [[r[0], r[1]] + [fmt(x) for x in r[2:]] for r in rows]))
        fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
        for (coh, n), g in sorted(levels.items()):
            rd = [c.num("compaction.rd") for c in g]
            for ax, key in zip(axes, ("unloaded", "ejected")):
                sx = "Rx" if key == "ejected" else "Rx_unloaded"
                sy = "Ry" if key == "ejected" else "Ry_unloaded"
                ax.plot(rd, [c.r(sx) for c in g], "o-", label=f"Rx, {coh}")
                ax.plot(rd, [c.r(sy) for c in g], "s--", label=f"Ry, {coh}")
                ax.set(title=f"after {'unloading' if key == 'unloaded' else 'ejection'}",
                       xlabel="RD", ylabel="residual contact ratio")
        legend(axes[1])
        self.fig(fig, "fig4.15", "Fig. 4.15: residual contact Rx and Ry after unloading and "
                 "after ejection against RD")
        fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
        for (coh, n), g in sorted(levels.items()):
            rd = [c.num("compaction.rd") for c in g]
            axes[0].plot(rd, [c.r("SN") for c in g], "o-", label=f"SN, {coh}")
            axes[0].plot(rd, [c.r("ST") for c in g], "s--", label=f"ST, {coh}")
            axes[1].plot(rd, [c.r("ST_over_SN") for c in g], "o-", label=coh)
        axes[0].set(xlabel="RD", ylabel="strength / (R sigma_y)", title="Fig. 4.16b")
        axes[1].set(xlabel="RD", ylabel="ST / SN", title="Fig. 4.17")
        axes[1].axhline(1, color="0.5", lw=0.6)
        legend(axes[0])
        legend(axes[1])
        self.fig(fig, "fig4.16-4.17", "Fig. 4.16b (SN and ST against RD) and Fig. 4.17 "
                 "(ST/SN against RD)")
        self.density_verdicts(levels)

    def density_verdicts(self, levels):
        full = next((sorted(g, key=lambda c: c.num("compaction.rd"))
                     for (coh, n), g in sorted(levels.items()) if coh == "full"), None)
        weak = next((sorted(g, key=lambda c: c.num("compaction.rd"))
                     for (coh, n), g in sorted(levels.items()) if coh == "G = 0.0006"), None)
        if full and len(full) >= 2:
            lo, hi = full[0], full[-1]
            a, b = lo.r("ST_over_SN"), hi.r("ST_over_SN")
            self.verdict("Full cohesion: ST/SN rises from about 0.80 at RD 0.87 to about 1 near "
                         "full density", bool(b > a and abs(a - 0.8) < 0.15 and abs(b - 1) < 0.15),
                         f"ST/SN {fmt(a)} at RD {fmt(lo.num('compaction.rd'))}, {fmt(b)} at RD "
                         f"{fmt(hi.num('compaction.rd'))}", "rises; within 0.15 of 0.80 and of 1")
        if weak and full and len(weak) >= 2:
            lo, hi = weak[0], weak[-1]
            fl = next((c for c in full if c.num("compaction.rd") == lo.num("compaction.rd")), None)
            sn_peak = max(weak, key=lambda c: c.r("SN"))
            like = fl is not None and abs(lo.r("ST_over_SN") / fl.r("ST_over_SN") - 1) < 0.15
            self.verdict("Weak cohesion (G = 0.0006): like full cohesion at low RD, then SN "
                         "falls and ST/SN rises above 1 at high RD",
                         bool(like and hi.r("SN") < sn_peak.r("SN") and hi.r("ST_over_SN") > 1),
                         f"ST/SN at RD {fmt(lo.num('compaction.rd'))}: {fmt(lo.r('ST_over_SN'))} "
                         f"(full {fmt(fl.r('ST_over_SN')) if fl else '--'}); SN peaks at RD "
                         f"{fmt(sn_peak.num('compaction.rd'))} ({fmt(sn_peak.r('SN'))}), "
                         f"{fmt(hi.r('SN'))} at RD {fmt(hi.num('compaction.rd'))}; ST/SN there "
                         f"{fmt(hi.r('ST_over_SN'))}",
                         "ST/SN within 15 % of full cohesion's at the lowest RD; SN at the "
                         "highest RD below its peak; ST/SN > 1 there")
        cmp = sorted(self.ok("density", lambda c: c.name.startswith("cmp-")),
                     key=lambda c: c.num("compaction.rd"))
        rows = []
        for c in cmp:
            h = c.hist("compaction")
            u = uniformity(c, "compaction", 0.5)
            rows.append((c.num("compaction.rd"), h["a_top"][-1], h["a_side"][-1], h["Fx"][-1],
                         h["Fy"][-1], u))
        if rows:
            smaller = all(r[2] < r[1] and r[3] < r[4] for r in rows)
            self.verdict("Compaction: the side contact grows smaller than the top one (wall "
                         "stress < compaction stress)", smaller,
                         "; ".join(f"RD {fmt(r[0])}: a_side/a_top {fmt(r[2] / r[1], 3)}, "
                                   f"Fx/Fy {fmt(r[3] / r[4], 3)}" for r in rows),
                         "a_side < a_top and Fx < Fy at the end of every compaction")
            us = [r[5] for r in rows if r[5] is not None]
            if us:
                worst = max(us, key=lambda u: u[1])
                self.verdict("Compaction: the contact pressure is quickly nearly uniform while "
                             "a < 0.5 R", worst[1] < 0.15,
                             f"largest RMS(p/mean - 1) over the inner 80 % of the top contact, "
                             f"over the increments with 0.1 R < a < 0.5 R: {fmt(worst[1], 3)} "
                             f"(at a = {fmt(worst[0], 3)} R)",
                             "RMS deviation below 0.15")

    # ---- validation ------------------------------------------------------------------
    def validation(self):
        self.h("## Contact validation (thesis Figs. 4.10-4.12)")
        cv = self.ok("validation", lambda c: c.name.startswith("cv-") and c.validation)
        if cv:
            levels = (0.75, 0.5, 0.25, 0.1)
            head = ["case", "kind", "N", "t", "a0/R", "P0/(pi a0^2) or P0/(2 a0)"] + \
                   [f"c/a0 FE (M&J) at {x}" for x in levels] + [f"RMS M&J at {x}" for x in levels]
            rows = []
            for c in sorted(cv, key=lambda c: (c.key("geometry.kind"), c.num("geometry.layer_thickness", 1 / 30), c.N)):
                v = c.validation
                P = np.atleast_1d(v.get("P_over_P0", []))
                cfe = np.atleast_1d(v.get("c_over_a0", []))
                cmj = np.atleast_1d(v.get("c_mj_over_a0", []))
                rms = np.atleast_1d(v.get("rms_mj", []))
                axi = c.key("geometry.kind") == "axisymmetric"
                a0, P0 = float(v.get("a0", np.nan)), float(v.get("P0", np.nan))
                pm = P0 / (math.pi * a0 ** 2) if axi else P0 / (2 * a0)
                cols, rcols = [], []
                for x in levels:
                    i = np.nonzero(np.abs(P - x) < 1e-6)[0]
                    cols.append(f"{cfe[i[0]]:.4f} ({cmj[i[0]]:.4f})" if len(i) else "--")
                    rcols.append(fmt(float(rms[i[0]]), 3) if len(i) else "--")
                rows.append([c.name, "axi" if axi else "plane strain", c.N,
                             T_NAMES.get(c.key("geometry.layer_thickness"), "R/30"), fmt(a0),
                             fmt(pm)] + cols + rcols)
            self.p("At the start of unloading (a0 = 0.31 R): the mean pressure, P0/(pi a0^2) in "
                   "axisymmetry and P0/(2 a0) in plane strain, and at each landed load level "
                   "P/P0 the FE contact radius against Mesarovic-Johnson's (non-adhesive) and the "
                   "RMS of p/p0 against M&J's profile (`cellwork compare`, stored in each "
                   "file's /validation group).\n")
            self.p(md_table(head, rows))
            fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
            for ax, kind in zip(axes, ("axisymmetric", "plane_strain")):
                g = sorted([c for c in cv if c.key("geometry.kind") == kind
                            and "geometry.layer_thickness" not in c.sets], key=lambda c: c.N)
                for c in g:
                    v = c.validation
                    ax.plot(np.atleast_1d(v["P_over_P0"]), np.atleast_1d(v["c_over_a0"]), "o-",
                            ms=3, label=f"FE N = {c.N}")
                if g:
                    v = g[-1].validation
                    ax.plot(np.atleast_1d(v["P_over_P0"]), np.atleast_1d(v["c_mj_over_a0"]), "k--",
                            label="M&J non-adhesive")
                ax.set(title=kind.replace("_", " "), xlabel="P / P0", ylabel="c / a0")
                legend(ax)
            self.fig(fig, "validation", "Contact radius during unloading against M&J, per mesh")
        hz = self.ok("validation", lambda c: c.name.startswith("hz-"))
        if hz:
            self.h("### Elastic contact at a = 0.05 R against Hertz")
            rows = []
            for c in sorted(hz, key=lambda c: (c.key("geometry.kind"), -c.num("geometry.layer_thickness"), c.N)):
                h = c.hist("compaction")
                axi = c.key("geometry.kind") == "axisymmetric"
                a, P, aH = h["a_top"][-1], *hertz_at_end(c)
                R = c.radius
                # at the given indentation (axisymmetric): Hertz's a = sqrt(R delta), delta
                # the top plane's travel (the sphere's approach to the plane; plane strain has
                # no indentation without a length scale, so none there)
                delta = h["Ly"][0] - h["Ly"][-1] if "Ly" in h.dtype.names else float("nan")
                ad = pct(a / math.sqrt(R * delta) - 1) if axi and delta > 0 else "--"
                rows.append([c.name, c.key("geometry.kind"), c.N, t_name(c),
                             fmt(a / (math.pi / 2 / c.N), 3),
                             fmt(c.num("geometry.layer_thickness") / a, 3), fmt(P), fmt(aH),
                             pct(a / aH - 1), ad])
            self.p("The FE contact radius a (landed at 0.05 R) against Hertz's at the FE load "
                   "(axisymmetric a_H^3 = 3PR/(4E*), plane strain a_H^2 = 4P'R/(pi E*) with "
                   "P' = 2 Fy, the full width); a/w is the contact radius in layer-element widths "
                   "w = (pi/2)R/N, t/a the layer thickness over it (t = w: square layer "
                   "elements). The particle is elastic, so the layer is only a band of the mesh: "
                   "one element through its thickness.\n")
            fits = []
            for kind in ("axisymmetric", "plane_strain"):
                g = [r for r in rows if r[1] == kind]
                if not g:
                    continue
                nmax = max(r[2] for r in g)
                pts = [(float(r[5]), float(r[8].split()[0]) / 100) for r in g if r[2] == nmax]
                if len(pts) >= 3:
                    x, y = np.array(pts).T
                    slope, icpt = np.polyfit(x, y, 1)
                    fits.append(f"{kind.replace('_', ' ')}, N = {nmax}: a/a_H - 1 = "
                                f"{100 * icpt:+.2f} % {100 * slope:+.2f} % x t/a over t/a = "
                                f"{x.min():.3g} ... {x.max():.3g} ({len(pts)} layer thicknesses)")
            if fits:
                self.p("Least-squares line of the error against t/a on the finest mesh: "
                       + "; ".join(fits) + ".\n")
            self.p("The last column compares at the given indentation instead: a against "
                   "sqrt(R delta), delta the top plane's travel (axisymmetric only).\n")
            self.p(md_table(["case", "kind", "N", "t", "a / w", "t / a", "P", "a_H",
                             "a / a_H - 1", "a / sqrt(R delta) - 1"], rows))

    # ---- speed against error -----------------------------------------------------------
    def speed(self):
        self.h("## Speed against error")
        series = []
        cmp = self.ok("speed", lambda c: c.name.startswith("spd-cmp-"))
        rows = []
        # two series: the mesh at the default step control (against the finest mesh), and
        # the step control on one mesh (against its smallest steps)
        by_mesh = sorted([c for c in cmp if "solver.target_iterations" not in c.sets], key=lambda c: c.N)
        n0 = by_mesh[1].N if len(by_mesh) > 1 else None
        by_step = sorted([c for c in cmp if c.N == n0],
                         key=lambda c: -c.num("solver.target_iterations", 12))
        for label, g in (("by mesh", by_mesh), (f"by step control, N = {n0}", by_step)):
            if len(g) < 2:
                continue
            ref = g[-1]
            fy_ref = ref.hist("compaction")["Fy"][-1]
            pts = []
            for c in g:
                fy = c.hist("compaction")["Fy"][-1]
                e = abs(fy / fy_ref - 1)
                ti = int(c.num("solver.target_iterations", 12))
                rows.append([f"compaction Fy at RD 0.90, {label}", c.name, c.N, c.dofs, ti,
                             int(c.total("increments")), int(c.total("iterations")),
                             f"{c.total('t_wall'):.2f}", fmt(fy, 6), fmt(e, 3) if c is not ref else "ref"])
                if c is not ref:
                    pts.append((c.total("t_wall"), c.dofs, e, f"N = {c.N}, target {ti}"))
            series.append((f"compaction force {label} (ref: {ref.name})", pts))
        for coh in ("full", "G = 0.0006"):
            g = sorted(self.ok("mesh", lambda c: cohesion_name(c) == coh and "probe-normal" in c.stages
                               and c.key("geometry.layer_thickness") == "0.0333333333333333"),
                       key=lambda c: c.N)
            if len(g) >= 2:
                r = g[-1].r("SN")
                pts = []
                for c in g:
                    e = abs(c.r("SN") / r - 1)
                    rows.append([f"SN, {coh}, t = R/30", c.name, c.N, c.dofs, "", int(c.total("increments")),
                                 int(c.total("iterations")), f"{c.total('t_wall'):.2f}",
                                 fmt(c.r("SN"), 6), fmt(e, 3) if c is not g[-1] else "ref"])
                    if c is not g[-1]:
                        pts.append((c.total("t_wall"), c.dofs, e, f"N = {c.N}"))
                series.append((f"mesh study SN, {coh}", pts))
        for kind in ("axisymmetric", "plane_strain"):
            g = sorted(self.ok("speed", lambda c: c.name.startswith("cv-") and c.key("geometry.kind") == kind
                               and c.validation), key=lambda c: c.N)
            if len(g) >= 2:
                r = float(g[-1].validation["P0"])
                pts = []
                for c in g:
                    e = abs(float(c.validation["P0"]) / r - 1)
                    rows.append([f"validation P0, {kind}", c.name, c.N, c.dofs, 3,
                                 int(c.total("increments")), int(c.total("iterations")),
                                 f"{c.total('t_wall'):.2f}", fmt(float(c.validation['P0']), 6),
                                 fmt(e, 3) if c is not g[-1] else "ref"])
                    if c is not g[-1]:
                        pts.append((c.total("t_wall"), c.dofs, e, f"N = {c.N}"))
                series.append((f"validation P0, {kind}", pts))
        # the elastic contact against the analytic solution (Hertz), square layer elements
        for kind in ("axisymmetric", "plane_strain"):
            g = sorted(self.ok("validation", lambda c: c.name.startswith("hz-") and c.name.endswith("-tw")
                               and c.key("geometry.kind") == kind), key=lambda c: c.N)
            pts = []
            for c in g:
                h = c.hist("compaction")
                _, aH = hertz_at_end(c)
                e = abs(h["a_top"][-1] / aH - 1)
                rows.append([f"Hertz a at a = 0.05 R, {kind}, t = w", c.name, c.N, c.dofs, "",
                             int(c.total("increments")), int(c.total("iterations")),
                             f"{c.total('t_wall'):.2f}", fmt(h["a_top"][-1], 6), fmt(e, 3) + " (Hertz)"])
                pts.append((c.total("t_wall"), c.dofs, e, f"N = {c.N}"))
            if pts:
                series.append((f"Hertz contact radius, {kind}", pts))
        if not rows:
            self.p("No complete case of the speed study.")
            return
        self.p("The error of each run against the finest (or most step-converged) run of its "
               "series, or against Hertz for the elastic contact, against its wall time (the machine's seconds, noisy when shared) and "
               "its degrees of freedom. The mesh-study times include the compaction the case "
               "restarts from.\n")
        head = ["quantity", "case", "N", "DOFs", "target iterations", "increments",
                "Newton iterations", "wall s", "value", "error"]
        self.p(md_table(head, rows))
        write_csv(os.path.join(self.dir, "speed.csv"), head, rows)
        fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
        for name, pts in series:
            pts = [p for p in pts if p[2] > 0]
            if not pts:
                continue
            axes[0].loglog([p[0] for p in pts], [p[2] for p in pts], "o-", label=name)
            axes[1].loglog([p[1] for p in pts], [p[2] for p in pts], "o-", label=name)
        axes[0].set(xlabel="wall time / s", ylabel="relative error")
        axes[1].set(xlabel="degrees of freedom", ylabel="relative error")
        legend(axes[1], fontsize=6)
        self.fig(fig, "speed", "Relative error against wall time and degrees of freedom")

    # ---- the thesis's statements -----------------------------------------------------
    def thesis(self):
        self.h("## The thesis's statements (SPEC section 9) against the numbers")
        if not self.verdicts:
            self.p("No statement could be checked: the cases it needs are missing.")
            return
        self.p(md_table(["statement", "verdict", "measured", "criterion"],
                        [list(v) for v in self.verdicts]))

    def summary(self):
        n = {s: sum(c.status == s for c in self.cases) for s in ("ok", "failed", "incomplete", "missing")}
        self.p(f"{len(self.cases)} cases of scale `{self.scale}`: {n['ok']} complete, "
               f"{n['failed']} failed, {n['incomplete']} incomplete, {n['missing']} not run.")
        vers = sorted({(c.attrs.get("version", "?"), c.attrs.get("commit", "(not recorded)"))
                       for c in self.cases if c.attrs})
        self.p("\nProgram versions and commits of the files: "
               + ", ".join(f"cellwork {v} (commit `{k}`)" for v, k in vers) + ".")
        bad = [c for c in self.cases if c.status != "ok"]
        if bad:
            self.h("### Cases that failed or did not run")
            self.p(md_table(["case", "status", "why"], [[c.name, c.status, c.why] for c in bad]))

    def write(self):
        now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        head = [f"# cellwork studies: report (scale `{self.scale}`)", "",
                f"Written {now} by `studies/report.py` (commit `{source_commit()}`) from the "
                f"HDF5 files in `{os.path.join(self.dir, self.scale)}/` alone."]
        self.summary()
        self.mesh()
        self.cohesion()
        self.density()
        self.validation()
        self.speed()
        self.thesis()
        self.runs()
        text = "\n".join(head) + "\n" + "\n".join(self.md) + "\n"
        path = os.path.join(self.dir, "REPORT.md")
        with open(path + ".part", "w") as f:
            f.write(text)
        os.replace(path + ".part", path)
        return path


def hertz_at_end(c):
    """Hertz's load and contact radius at the end of an elastic case's compaction: (P, a_H),
    P the FE load (plane strain: 2 Fy, as cell/validate.c, since Hertz's load per unit length
    counts the full width 2a and the quarter cell carries 0 <= x <= a); axisymmetric
    a_H^3 = 3PR/(4E*), plane strain a_H^2 = 4PR/(pi E*)."""
    axi = c.key("geometry.kind") == "axisymmetric"
    P = c.hist("compaction")["Fy"][-1] * (1 if axi else 2)
    Es = c.num("material.E", 100) / (1 - c.num("material.nu", 0.3) ** 2)
    aH = (3 * P * c.radius / (4 * Es)) ** (1 / 3) if axi else math.sqrt(4 * P * c.radius / (math.pi * Es))
    return P, aH


def source_commit():
    """The commit of the report's own source tree (git describe --always --dirty), or
    "unknown" outside git."""
    import subprocess
    try:
        r = subprocess.run(["git", "-C", os.path.dirname(os.path.abspath(__file__)), "describe",
                            "--always", "--dirty", "--abbrev=12"], capture_output=True,
                           text=True, timeout=10)
        return r.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def legend(ax, **kw):
    """A legend when the panel has labelled curves (a study with missing cases may not)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def nonlinearity(h):
    """Largest distance of Fy(Ly) from the chord between the stage's ends, over the force
    at its start (0: linear)."""
    if h is None or len(h) < 3:
        return float("nan")
    x, y = h["Ly"], h["Fy"]
    t = (x - x[0]) / (x[-1] - x[0]) if x[-1] != x[0] else np.zeros_like(x)
    chord = y[0] + t * (y[-1] - y[0])
    return float(np.max(np.abs(y - chord)) / abs(y[0])) if y[0] else float("nan")


def uniformity(c, stage, amax):
    """Worst RMS deviation of p from its mean over the inner 80 % of the top contact, over
    the increments with 0.1 R < a_top < amax R: (a at the worst, the RMS)."""
    s = c.stages.get(stage)
    if not s or "profiles" not in s:
        return None
    h = s["history"]
    x, p = s["profiles"]["top_x"], s["profiles"]["top_p"]
    worst = None
    for i in range(len(h)):
        a = h["a_top"][i]
        if not (0.1 * c.radius < a < amax * c.radius):
            continue
        m = (p[i] > 0) & (np.abs(x[i]) <= 0.8 * a)
        if m.sum() < 3:
            continue
        q = p[i][m]
        rms = float(np.sqrt(np.mean((q / q.mean() - 1) ** 2)))
        if worst is None or rms > worst[1]:
            worst = (a / c.radius, rms)
    return worst


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scale", default=None, help="full or smoke (default: the last one run)")
    ap.add_argument("--out", default="out/studies")
    ap.add_argument("--cases", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "cases.txt"))
    a = ap.parse_args(argv)
    scale = a.scale
    if scale is None:
        try:
            scale = open(os.path.join(a.out, "last-scale")).read().strip()
        except OSError:
            scale = "full"
    if scale not in ("full", "smoke"):
        print(f"report: scale '{scale}' is neither full nor smoke", file=sys.stderr)
        return 2
    d = os.path.join(a.out, scale)
    try:
        cases = [Case(c, d) for c in read_cases(a.cases, scale)]
    except (OSError, KeyError, ValueError) as e:
        print(f"report: {e}", file=sys.stderr)
        return 1
    if not any(c.attrs for c in cases):
        print(f"report: no output of scale {scale} in {d} (run `make studies SCALE={scale}`)",
              file=sys.stderr)
        return 1
    path = Report(cases, a.out, scale).write()
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
