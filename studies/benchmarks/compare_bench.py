#!/usr/bin/python3
"""Before/after ratios of `vrquad bench` runs: a change timed against the build before it.

Run the two builds in turns (before, after, before, after, ...) so that both see the same phases of
a shared machine, each `vrquad bench [--quick] --out DIR`, then

    compare_bench.py BEFORE_DIR[,BEFORE_DIR...] AFTER_DIR[,AFTER_DIR...]

prints, per composition and projection, the ratio after/before of each run pair for the packet
kernel's rate, the one-ray caster's rate and the one-ray caster over the plain loop, with their
geometric means, and the geometric mean over all rows. A ratio below 1 is a slowdown.
"""
import csv
import math
import statistics
import sys
from pathlib import Path

COLUMNS = ("samples_per_s_core", "scalar_samples_per_s_core", "vs_plain_loop")


def load(directory):
    with open(Path(directory) / "bench.csv", newline="") as f:
        return {(r["composition"], r["projection"]): r for r in csv.DictReader(f)}


def geomean(values):
    return math.exp(statistics.fmean(math.log(v) for v in values))


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    before, after = (s.split(",") for s in argv[1:])
    if len(before) != len(after):
        sys.exit("compare_bench.py: give as many runs after as before (they are paired in order)")
    ratios = {}
    for b_dir, a_dir in zip(before, after):
        b, a = load(b_dir), load(a_dir)
        for key in b.keys() & a.keys():
            for column in COLUMNS:
                ratios.setdefault(key, {}).setdefault(column, []).append(float(a[key][column]) / float(b[key][column]))
    print(f"{'composition':40s} {'projection':12s} " + " ".join(f"{c:>26s}" for c in COLUMNS))
    for key in sorted(ratios):
        cells = [f"{geomean(ratios[key][c]):.3f} ({min(ratios[key][c]):.2f}-{max(ratios[key][c]):.2f})" for c in COLUMNS]
        print(f"{key[0]:40s} {key[1]:12s} " + " ".join(f"{c:>26s}" for c in cells))
    overall = [geomean([geomean(ratios[k][c]) for k in ratios if k[0] != "plain_loop" or c != "vs_plain_loop"]) for c in COLUMNS]
    print(f"{'geometric mean over the rows':53s} " + " ".join(f"{v:>26.3f}" for v in overall))


if __name__ == "__main__":
    main(sys.argv)
