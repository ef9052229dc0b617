"""Simultaneous coverage, seed by seed: the two commands of a network fit at seeds 0 ... K-1.

For each seed k this runs, as subprocesses of the worktree's ``squeal`` (nothing imported
from the library does the fitting here, so it is the command a user types):

    squeal simulate --sites 3 --seed k --out DIR
    squeal fit --passes DIR/passes --weather DIR/weather.csv --sites DIR/sites.csv \
        --by site --json                       # the default bins fit
    squeal fit ... --by site --json --method mle

keeps from each JSON output the rows of :func:`squeal.studies.simultaneous_coverage.site_rows` (per
site:
estimates, intervals, targets and the covers flags ``squeal fit`` reports) and
:func:`squeal.studies.simultaneous_coverage.pooled_row` (the pooled beta), deletes DIR (tens of
MB), and
writes them sorted by seed, site and method:

    nice -n 15 .venv/bin/python benchmarks/bench_simultaneous_coverage.py --seeds 200 --workers 2 \
        --results benchmarks/results/simultaneous_coverage.csv \
        --pooled-results benchmarks/results/simultaneous_coverage_pooled.csv

Deterministic given the seeds: the same commit gives the same CSV files. Each seed's rows are
kept in ``--work`` (default ``data/generated/simultaneous_coverage/``, one JSON file per seed,
stamped
with a hash of the library's sources) so an interrupted run resumes; rows of other code are not
reused. To keep a long run's code fixed while the checkout moves, run it from an export
(``git archive HEAD | tar -x -C /tmp/run``, then ``PYTHONPATH=/tmp/run/src`` with this
``.venv``: the ``squeal`` subprocesses inherit it).
``--years`` (default: not passed, the command's own 3 years) is for quick trials only.
Every network here is SYNTHETIC.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd

from squeal import paths
from squeal.studies import simultaneous_coverage

METHODS = ("bins", "mle")


def source_hash() -> str:
    """SHA-256 of the library's sources (``src/squeal/**/*.py``, paths and contents): the
    stamp under which a seed's rows are kept, so rows of other code are never reused."""
    h = hashlib.sha256()
    src = paths.ROOT / "src" / "squeal"
    for f in sorted(src.rglob("*.py")):
        h.update(str(f.relative_to(src)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def run_seed(squeal: str, seed: int, years: float | None = None) -> dict:
    """The literal commands at ``seed``: ``{"outputs": {method: the JSON of squeal fit, its
    per-bin tables left out}, "seconds": wall time}``."""
    with tempfile.TemporaryDirectory(prefix=f"exact{seed}_") as tmp:
        net = Path(tmp) / "N"
        cmd = [squeal, "simulate", "--sites", "3", "--seed", str(seed), "--out", str(net)]
        if years is not None:
            cmd += ["--years", str(years)]
        start = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        outputs = {}
        for method in METHODS:
            fit = [squeal, "fit", "--passes", str(net / "passes"), "--weather",
                   str(net / "weather.csv"), "--sites", str(net / "sites.csv"), "--by", "site",
                   "--json"] + (["--method", method] if method != "bins" else [])
            done = subprocess.run(fit, capture_output=True, text=True)
            if done.returncode != 0:
                raise RuntimeError(f"seed {seed}, {method}: exit {done.returncode}: "
                                   f"{done.stderr.strip()}")
            out = json.loads(done.stdout)
            for s in out["sites"]:
                s.pop("bins", None)
            outputs[method] = out
        return {"outputs": outputs, "seconds": round(time.perf_counter() - start, 1)}


def rows_of(seed: int, kept: dict) -> tuple[list[dict], list[dict]]:
    """The per-site and pooled rows of one seed's outputs."""
    sites, pooled = [], []
    for method in METHODS:
        out = kept["outputs"][method]
        sites += simultaneous_coverage.site_rows(out, seed, method)
        pooled.append(simultaneous_coverage.pooled_row(out, seed, method))
    return sites, pooled


def cached_seed(work: Path, stamp: dict, squeal: str, seed: int, years,
                any_stamp: bool = False) -> dict:
    """``run_seed``, or its outputs kept in ``work`` by an earlier run of the same stamp
    (of any stamp with ``any_stamp``: assembling a finished run's files)."""
    path = work / f"seed_{seed:04d}.json"
    if path.exists():
        kept = json.loads(path.read_text())
        if any_stamp or kept.get("stamp") == stamp:
            return kept
    if any_stamp:
        raise SystemExit(f"{path}: missing")
    kept = run_seed(squeal, seed, years) | {"stamp": stamp}
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(kept))
    os.replace(tmp, path)
    return kept


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=200, help="K: seeds 0 ... K-1 (default 200)")
    p.add_argument("--first", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--workers", type=int, default=2, help="seeds at once (default 2)")
    p.add_argument("--years", type=float, help="campaign length (default: squeal's own)")
    p.add_argument("--squeal", default=str(Path(sys.executable).with_name("squeal")))
    p.add_argument("--work", type=Path, default=paths.GENERATED / "simultaneous_coverage")
    p.add_argument("--results", type=Path, help="write the per-site rows as CSV")
    p.add_argument("--pooled-results", type=Path, help="write the pooled rows as CSV")
    p.add_argument("--assemble", action="store_true",
                   help="only read the seeds' files kept in --work (all of one stamp)")
    args = p.parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    stamp = {"source": source_hash(), "years": args.years}
    seeds = range(args.first, args.first + args.seeds)
    start = time.perf_counter()

    def one(seed):
        kept = cached_seed(args.work, stamp, args.squeal, seed, args.years, args.assemble)
        rows = rows_of(seed, kept)
        flags = {(r["site"], r["method"]): r["alpha_covers"] and r["beta_covers"]
                 for r in rows[0]}
        print(f"seed {seed}: {kept['seconds']} s; "
              + " ".join(f"{s}/{m}:{'ok' if ok else 'MISS'}" for (s, m), ok in flags.items()),
              file=sys.stderr, flush=True)
        return kept["stamp"], rows

    with ThreadPoolExecutor(args.workers) as pool:
        done = list(pool.map(one, seeds))
    stamps = {json.dumps(s, sort_keys=True) for s, _ in done}
    if len(stamps) != 1:
        raise SystemExit(f"the seeds' files are of {len(stamps)} different stamps")
    stamp = json.loads(stamps.pop())
    sites = pd.DataFrame([r for _, (s, _) in done for r in s],
                         columns=list(simultaneous_coverage.SITE_COLUMNS))
    pooled = pd.DataFrame([r for _, (_, p) in done for r in p],
                          columns=list(simultaneous_coverage.POOLED_COLUMNS))
    sites = sites.sort_values(["seed", "site", "method"], kind="stable", ignore_index=True)
    pooled = pooled.sort_values(["seed", "method"], kind="stable", ignore_index=True)
    for frame, path in ((sites, args.results), (pooled, args.pooled_results)):
        if path:
            path.parent.mkdir(parents=True, exist_ok=True)
            frame.to_csv(path, index=False, lineterminator="\n")
    print(simultaneous_coverage.simultaneous_coverage_summary(sites, pooled))
    print(f"\n{len(seeds)} seeds in {time.perf_counter() - start:.0f} s (sources "
          f"{stamp['source']}, squeal from {simultaneous_coverage.__file__}; load "
          f"{os.getloadavg()[0]:.1f})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
