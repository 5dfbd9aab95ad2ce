"""A study's answer over every strain window its curves allow, from the committed curves alone.

    .venv/bin/python docs/results/windows.py docs/results/paper [--template biaxial2d]

Reads ``curves.csv.gz`` (every loading curve of the study's runs), ``samples.csv`` and
``summary.json`` of the results folder given and runs cgscale's window scan
(:func:`cgscale.stats.windows.window_scan`, what ``cgscale report`` writes for every
campaign): for each series of the primary measure (for biaxial2d the deck's thermo mean,
every 0.01 % of strain, and the exact mean of the contact dump, every 0.05 %) and every
window [0, end] with an end at one of the series' points, every run's gradient, the slope
of e = a (h - 1) with its 95 % interval (the h = 1 reference counted), h_max and the signed
bias at the largest h. Writes ``windows.csv``, ``windows.md`` and ``fig_windows.png`` /
``.svg`` into that folder; the campaign's own window is the one its analysis keys named.
Used for ``paper/`` (the quasi-static study) and ``paper/dynamic/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cgscale.stats.archive import Archive
from cgscale.stats.windows import write_windows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a committed results folder")
    parser.add_argument("--template", default="biaxial2d", help="the template its runs used")
    args = parser.parse_args()
    archive = Archive.read(args.folder, args.template)
    settings = archive.settings(archive.primary)
    samples = archive.measure_samples(settings)
    curves = {run: curve.reset_index(drop=True) for run, curve in archive.curves.groupby("run_id")}
    for path in write_windows(samples, curves, settings, args.folder):
        print(path.name)


if __name__ == "__main__":
    main()
