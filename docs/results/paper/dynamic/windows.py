"""The paper study's answer over every strain window its curves allow, from the curves alone.

    .venv/bin/python docs/results/paper/dynamic/windows.py

Reads ``curves.csv.gz`` (every loading curve of the 180 runs), ``samples.csv`` and
``summary.json`` (this folder) and runs cgscale's window scan
(:func:`cgscale.stats.windows.window_scan`, what ``cgscale report`` writes for every
campaign): for each series of the average contact force (the deck's thermo mean, every
0.01 % of strain; the exact mean of the contact dump, every 0.05 %) and every window
[0, end] with an end at one of the series' points, every run's gradient, the slope of
e = a (h - 1) with its 95 % interval (the h = 1 reference counted), h_max and the signed
bias at h = 4. Writes ``windows.csv``, ``windows.md`` and ``fig_windows.png`` / ``.svg``
beside this file; the campaign's window, [0, 0.1 %], is the one its analysis keys named.
"""

from __future__ import annotations

from pathlib import Path

from cgscale.stats.archive import Archive
from cgscale.stats.windows import write_windows

HERE = Path(__file__).resolve().parent


def main() -> None:
    archive = Archive.read(HERE, "biaxial2d")
    settings = archive.settings(archive.primary)
    samples = archive.measure_samples(settings)
    curves = {run: curve.reset_index(drop=True) for run, curve in archive.curves.groupby("run_id")}
    for path in write_windows(samples, curves, settings, HERE):
        print(path.name)


if __name__ == "__main__":
    main()
