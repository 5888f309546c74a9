"""The results of a run and the figures beside it, as `make run` ends with them.

    /usr/bin/python3 plots/summary.py OUT.h5

prints SN, ST, ST/SN, the springback of unloading, the side load left after unloading,
Rx and Ry (thesis Fig. 4.15) from the file's /results, each stage's status, and the paths of
the figures plots/plot_all.py wrote beside it (OUT-*.png).  An undefined result (ST/SN of
a cohesionless compact) is printed as "undefined".  Exit 1 when the file cannot be read.
"""
import glob
import os
import sys

import h5py

ROWS = [  # result, label, what it is
    ("SN", "SN", "strength along the compaction direction, R sigma_y (per unit thickness)"),
    ("ST", "ST", "strength across it"),
    ("ST_over_SN", "ST/SN", "anisotropy of strength"),
    ("springback", "springback", "top-plane travel of in-die unloading, R"),
    ("side_load_after_unloading", "side load", "side-plane force left after unloading"),
    ("Rx", "Rx", "intact top contact after ejection, A_top/Lx"),
    ("Ry", "Ry", "intact side contact after ejection, A_side/Ly"),
]


def main(path):
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        print(f"summary: {path}: {e}", file=sys.stderr)
        return 1
    with f:
        res = dict(f["results"].attrs) if "results" in f else {}
        st = f.get("stages", {})
        stages = sorted((int(st[n].attrs.get("order", 0)), n) for n in st if "." not in n)
        print(f"results of {path}:")
        for _, n in stages:
            a = st[n].attrs
            print(f"  {n:17s} {str(a.get('status', '')):10s} {a.get('reason', '')}")
        for key, label, what in ROWS:
            v = res.get(key)
            print(f"  {label:12s} {'undefined' if v is None else f'{float(v):.6g}':>12s}   {what}")
    base = os.path.splitext(path)[0]
    figs = sorted(glob.glob(glob.escape(base) + "-*.png"))
    print("figures:" if figs else "figures: none")
    for p in figs:
        print("  " + p)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__.strip().split("\n\n")[1], file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
