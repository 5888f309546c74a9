"""cases.py -- the parser of the case list studies/cases.txt, for the workflow
(studies/Snakefile) and the report (studies/report.py): one reading of the format that
cases.txt's header describes.

    read_cases(path, scale, root=None) -> {name: dict(studies, after, args, sets, compare, line)}

args is the `cellwork run` command line after SCENE's position (args[0] the scene file),
sets the --set keys as {key: value}.  With root, a relative scene file is made absolute
from it.  A malformed line raises ValueError naming the file and line.
"""
import os
import re

STUDIES = ("mesh", "cohesion", "density", "validation", "speed")


def read_cases(path, scale, root=None):
    """The cases of one scale, in the list's order (see the module's doc)."""
    cases = {}
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            w = s.split()
            if len(w) < 5:
                raise ValueError(f"{path}:{lineno}: a case needs SCALE STUDIES NAME AFTER SCENE")
            if w[0] not in ("full", "smoke"):
                raise ValueError(f"{path}:{lineno}: scale '{w[0]}' is neither full nor smoke")
            if w[0] != scale:
                continue
            studies = w[1].split(",")
            bad = [t for t in studies if t not in STUDIES]
            if bad:
                raise ValueError(f"{path}:{lineno}: unknown study '{bad[0]}' (one of {', '.join(STUDIES)})")
            name, after = w[2], w[3]
            if not re.fullmatch(r"[A-Za-z0-9._-]+", name):
                raise ValueError(f"{path}:{lineno}: case name '{name}' must be letters, digits, . _ -")
            if name in cases:
                raise ValueError(f"{path}:{lineno}: case '{name}' twice in scale {scale}")
            compare = w[-1] == "+compare"
            args = w[4:-1] if compare else w[4:]
            if root is not None and not os.path.isabs(args[0]):
                args = [os.path.normpath(os.path.join(root, args[0]))] + args[1:]
            sets = {}
            for i, x in enumerate(args):
                if x == "--set" and i + 1 < len(args) and "=" in args[i + 1]:
                    k, v = args[i + 1].split("=", 1)
                    sets[k] = v
            cases[name] = dict(studies=studies, after=after, args=args, sets=sets,
                               compare=compare, line=lineno)
    for name, c in cases.items():
        if c["after"] != "-" and c["after"] not in cases:
            raise ValueError(f"{path}:{c['line']}: case '{name}' restarts from '{c['after']}', "
                             f"which is not a case of scale {scale}")
    return cases
