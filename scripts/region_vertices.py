#!/usr/bin/env python3
"""Counts the vertices of sampled critical regions of an empc solution file by brute force.

    scripts/region_vertices.py SOLUTION [--samples K] [--seed S] [--max-facets F]

Every p of a region's facets that meet in one point give a candidate vertex; it is a vertex when it
satisfies every facet within 1e-9 (rows normalised, relative to the Chebyshev centre). Regions with
more than F facets are skipped (C(F, p) systems each). Prints one line per region: index, facets,
vertices. This is the measurement behind "vertex enumeration is not a shortcut" in
docs/benchmarks.md (POP100 036, its first 200 000 regions, --samples 6 --seed 1).
"""
import argparse
import itertools
import json
import sys

import numpy as np


def read_regions(path):
    with open(path, encoding="utf-8") as f:
        f.readline()  # header: format, version, bytes, checksum
        body = json.loads(f.readline())
    return body["regions"]


def vertex_count(region):
    E = np.asarray(region["E"], dtype=float)
    e = np.asarray(region["e"], dtype=float)
    c = np.asarray(region["center"], dtype=float)
    f, p = E.shape
    norms = np.linalg.norm(E, axis=1)
    E, e = E / norms[:, None], e / norms
    slack = e - E @ c
    count = 0
    combos = itertools.combinations(range(f), p)
    while True:  # in batches, to bound the memory
        batch = np.array(list(itertools.islice(combos, 200000)))
        if batch.size == 0:
            return f, count
        A, b = E[batch], slack[batch]
        regular = np.abs(np.linalg.det(A)) > 1e-12
        points = np.linalg.solve(A[regular], b[regular][..., None])[..., 0]
        worst = (points @ E.T - slack[None, :]).max(axis=1)
        count += int((worst <= 1e-9).sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("solution")
    ap.add_argument("--samples", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-facets", type=int, default=33)
    args = ap.parse_args()
    regions = read_regions(args.solution)
    rng = np.random.default_rng(args.seed)
    picks = rng.choice(len(regions), min(args.samples, len(regions)), replace=False)
    for i in picks:
        facets = len(regions[i]["E"])
        if facets > args.max_facets:
            print(f"{i} {facets} skipped")
            continue
        f, v = vertex_count(regions[i])
        print(f"{i} {f} {v}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
