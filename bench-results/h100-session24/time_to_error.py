#!/usr/bin/env python3
# Time to relMSE 1e-3 and 3e-4 of `candela bench` CSVs (columns time_s, relmse), the log-log
# interpolation between consecutive rungs in rung order (past the last rung: relMSE ∝ 1/t from
# it). Usage: python3 time_to_error.py LADDER.csv...
import csv, math, sys
def tte(path, target):
    rows = list(csv.DictReader(open(path)))
    pts = [(float(r['time_s']), float(r['relmse'])) for r in rows]
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if e0 >= target >= e1:
            if e0 == e1: return t0
            f = (math.log(e0) - math.log(target)) / (math.log(e0) - math.log(e1))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    if pts and pts[0][1] <= target: return pts[0][0]
    # extrapolate at relMSE ∝ 1/t from the last rung
    t, e = pts[-1]
    return t * e / target
for p in sys.argv[1:]:
    print(f"{p:40s} " + "  ".join(f"{x}: {tte(p, x):.4f}" for x in (1e-3, 3e-4)))
