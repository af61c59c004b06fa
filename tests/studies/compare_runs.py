#!/usr/bin/env python3
"""Compares two `vrquad reproduce` runs into ONE and OTHER (e.g. one process and MPI ranks).

  compare_runs.py [--skipped STUDY,...] ONE OTHER

Every CSV file one run wrote the other wrote too, with the same header and the same cells, the
columns of times and rates left out (they are the machine's, not the computation's); and the
report's list of every expectation is the same, line for line. With --skipped, OTHER ran without
those studies: ONE's files under their folders are not looked for, and OTHER's expectations must
be ONE's in the same order with some left out (each line is read back from a study's CSV, which
is compared cell by cell). Exits 1 naming each difference.
"""
import csv
import re
import sys
from pathlib import Path

TIMING = re.compile(r"second|^s to |per_s|speedup|vs_plain_loop|ratio_to")


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, name in enumerate(rows[0]) if not TIMING.search(name)]
    return [[row[i] if i < len(row) else "" for i in keep] for row in rows]


def expectations(report):
    text = report.read_text()
    return text[text.index("## Every expectation"):].splitlines()


def subsequence(short, long):
    it = iter(long)
    return all(any(line == x for x in it) for line in short)


def main(one, other, skipped=()):
    differences = []
    files = sorted(p.relative_to(one) for p in one.rglob("*.csv") if p.relative_to(one).parts[0] not in skipped)
    if not files:
        differences.append(f"{one} holds no CSV file")
    for rel in files:
        if not (other / rel).exists():
            differences.append(f"{rel}: missing from {other}")
            continue
        a, b = table(one / rel), table(other / rel)
        if a[0] != b[0]:
            differences.append(f"{rel}: header {a[0]} against {b[0]}")
        elif len(a) != len(b):
            differences.append(f"{rel}: {len(a) - 1} rows against {len(b) - 1}")
        else:
            for n, (x, y) in enumerate(zip(a, b)):
                if x != y:
                    differences.append(f"{rel}, row {n}: {x} against {y}")
    extra = sorted(p.relative_to(other) for p in other.rglob("*.csv") if not (one / p.relative_to(other)).exists())
    differences += [f"{rel}: only in {other}" for rel in extra]
    mine, theirs = expectations(one / "report.md"), expectations(other / "report.md")
    if not (subsequence(theirs, mine) if skipped else mine == theirs):
        differences.append("report.md: the lists of expectations differ")
    for d in differences:
        print("DIFFERENT:", d)
    print(f"compared {len(files)} CSV files and the report's expectations: "
          f"{'the same' if not differences else str(len(differences)) + ' differences'}")
    return 1 if differences else 0


if __name__ == "__main__":
    args = sys.argv[1:]
    skipped = ()
    if len(args) == 4 and args[0] == "--skipped":
        skipped, args = tuple(args[1].split(",")), args[2:]
    if len(args) != 2:
        sys.exit("usage: compare_runs.py [--skipped STUDY,...] ONE OTHER")
    sys.exit(main(Path(args[0]), Path(args[1]), skipped))
