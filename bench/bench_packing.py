"""Time the h = 1 biaxial packing of the paper (about 20 000 disks).

Usage::

    python bench/bench_packing.py [--repeat 3] [--seed 1] [--json]

Generates the W 6 x H 12, porosity 0.2, Gaussian 0.02-0.04 packing ``repeat``
times and reports the best wall-clock time and its ratio to the 5 s target
(ratio < 1 means the target is met).  Exit status is 1 if the target is missed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

try:
    from cgscale.deck.templates import template_module, templates_dir
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from cgscale.deck.templates import template_module, templates_dir
from cgscale.packing import RadiusDistribution

# the biaxial templates' disc generator (their packing.generate hook's code)
_DISCS = template_module(templates_dir() / "biaxial2d", "disc_packing")
generate_packing, packing_summary = _DISCS.generate_packing, _DISCS.packing_summary

TARGET_SECONDS = 5.0
WIDTH, HEIGHT, POROSITY = 6.0, 12.0, 0.2
DIST = RadiusDistribution("gaussian", 0.02, 0.04)
PAPER_COUNT = 20371


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; return the process exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs; the best is kept")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    times: list[float] = []
    packing = None
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        packing = generate_packing(WIDTH, HEIGHT, POROSITY, DIST, args.seed)
        times.append(time.perf_counter() - t0)
    assert packing is not None
    best = min(times)
    result = {
        "benchmark": "packing_h1",
        "seed": args.seed,
        "repeat": len(times),
        "times": times,
        "best_seconds": best,
        "target_seconds": TARGET_SECONDS,
        "ratio_to_target": best / TARGET_SECONDS,
        "paper_count": PAPER_COUNT,
        "growth_ratio": packing.growth_ratio,
        "loose_fraction": packing.loose_fraction,
        "summary": packing_summary(packing, best),
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(
            f"packing h=1: {packing.n_particles} disks (paper {PAPER_COUNT}), "
            f"porosity {packing.porosity:.5f}, growth ratio {packing.growth_ratio:.4f}"
        )
        print(f"best of {len(times)}: {best:.3f} s")
        print(f"ratio to {TARGET_SECONDS:g} s target: {best / TARGET_SECONDS:.3f}")
    return 0 if best <= TARGET_SECONDS else 1


if __name__ == "__main__":
    sys.exit(main())
