"""The h_max tables of every committed study folder, refitted from its committed curves.

    .venv/bin/python docs/results/refit.py

For each results folder below (a `cgscale report` output whose run directories are not
committed), every measure of every run is fitted again from ``curves.csv.gz`` and its h_max
table rebuilt with the current statistics (:func:`cgscale.stats.archive.refit_hmax`): the
slope's interval with the h = 1 reference's uncertainty, the step model and the lack-of-fit
tests. Writes ``hmax.csv``, ``hmax.md``, the h_max entries of ``summary.json`` and
``fig_hmax`` in each; the primary measure refitted must equal the folder's ``samples.csv``.
The dynamic paper study's folder is rebuilt by ``paper/dynamic/hmax.py`` (it also pools its
two replicates); the quasi-static one, ``paper/``, and the same study prepared faster,
``paper/prep_fast/`` and ``paper/prep_gain/``, are refitted here.
"""

from __future__ import annotations

from pathlib import Path

from cgscale.stats.archive import refit_hmax

HERE = Path(__file__).resolve().parent
#: (folder under docs/results, the template its campaign used)
FOLDERS = (
    ("rules", "biaxial2d"),
    ("rules/hooke", "biaxial2d"),
    ("causes/hooke", "biaxial2d"),
    ("causes/periodic", "biaxial2d_periodic"),
    ("causes/size", "biaxial2d"),
    ("paper/dynamic/rate_check/slow", "biaxial2d"),
    ("paper", "biaxial2d"),
    ("paper/prep_fast", "biaxial2d"),
    ("paper/prep_gain", "biaxial2d"),
    ("triaxial3d", "triaxial3d_periodic"),
    ("hopper/cg_narrow", "hopper3d"),
    ("hopper/cg_wide", "hopper3d"),
)


def main() -> None:
    for folder, template in FOLDERS:
        table = refit_hmax(HERE / folder, template)
        print(f"{folder}: {len(table)} fits")


if __name__ == "__main__":
    main()
