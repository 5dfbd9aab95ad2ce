"""Make the README's pictures of the biaxial test from a real LIGGGHTS run.

    .venv/bin/python docs/make_figures.py [--campaign campaigns/smoke.yaml] [--out DIR]

Renders the first run of the campaign (h = 1, seed 0), runs it with cgscale's runner,
and writes ``docs/img/packing.png`` (the loose packing as generated and the sample after
growth and consolidation) and ``docs/img/force_strain.png`` (mean normal contact force
and wall stresses against axial strain during loading).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle

from cgscale.deck.render import render_campaign
from cgscale.dispatch.run_one import run_one
from cgscale.parse.log import iter_markers, read_log
from cgscale.spec.load import load_campaign

ROOT = Path(__file__).resolve().parents[1]


def _data_file(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    start = lines.index("Atoms") + 2
    rows = [line.split() for line in lines[start:] if line.strip()]
    return np.array([[float(r[4]), float(r[5]), 0.5 * float(r[2])] for r in rows])


def _atom_dump(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    names = lines[header].split()[2:]
    rows = np.array([[float(v) for v in line.split()] for line in lines[header + 1 :]])
    col = {n: i for i, n in enumerate(names)}
    return rows[:, [col["x"], col["y"], col["radius"]]]


def _contact_means(path: Path) -> list[tuple[int, float]]:
    """(step, mean |f_n|) of every frame of the contact dump."""
    means = []
    lines = iter(path.read_text().splitlines())
    for line in lines:
        if line.startswith("ITEM: TIMESTEP"):
            step = int(next(lines))
        elif line.startswith("ITEM: NUMBER OF ENTRIES"):
            n = int(next(lines))
        elif line.startswith("ITEM: ENTRIES"):
            f = np.array([[float(v) for v in next(lines).split()[2:5]] for _ in range(n)])
            means.append((step, float(np.linalg.norm(f, axis=1).mean()) if n else 0.0))
    return means


def _disks(ax, xyr: np.ndarray, title: str, w: float, h: float, rmin: float, rmax: float):
    patches = [Circle((x, y), r) for x, y, r in xyr]
    coll = PatchCollection(patches, cmap="viridis", edgecolor="k", linewidth=0.2)
    coll.set_array(xyr[:, 2])
    coll.set_clim(rmin, rmax)
    ax.add_collection(coll)
    ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color="0.4", lw=0.8, ls="--")
    ax.set_xlim(-0.05 * w, 1.05 * w)
    ax.set_ylim(-0.05 * h, 1.05 * h)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]")
    return coll


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", type=Path, default=ROOT / "campaigns" / "smoke.yaml")
    parser.add_argument("--out", type=Path, default=None, help="run directory root (temp)")
    parser.add_argument("--img", type=Path, default=ROOT / "docs" / "img")
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="cgscale-figures-"))
    spec = load_campaign(args.campaign)
    first = render_campaign(spec, out)[0]
    outcome = run_one(first.run_dir, timeout=spec.execution.timeout)
    if outcome.status != "done":
        raise SystemExit(f"run failed: {outcome.reason}")
    run_dir = first.run_dir
    record = json.loads((run_dir / "statepoint.json").read_text())
    p = record["statepoint"]["parameters"]
    args.img.mkdir(parents=True, exist_ok=True)

    loose = _data_file(run_dir / "particles.data")
    dense = _atom_dump(run_dir / "particles_start.dump")
    fig, axes = plt.subplots(1, 2, figsize=(7.5, 6.2), sharey=True)
    w, h = p["width"], p["height"]
    title = f"generated, loose: {len(loose)} disks\nto grow by x {p['growth_ratio']:.3f}"
    _disks(axes[0], loose, title, w, h, p["radius_min"], p["radius_max"])
    title = f"after growth and consolidation\nto {p['confining_stress'] / 1e3:g} kPa"
    coll = _disks(axes[1], dense, title, w, h, p["radius_min"], p["radius_max"])
    axes[0].set_ylabel("y [m]")
    fig.colorbar(coll, ax=axes, shrink=0.6, label="radius [m]")
    fig.suptitle(
        f"campaign {spec.campaign}, run {record['run_id']} (h = {record['factor']:g}, "
        f"seed {record['seed']})",
        fontsize=10,
    )
    fig.savefig(args.img / "packing.png", dpi=110)
    plt.close(fig)

    log = read_log(run_dir / "screen.txt")
    loading = log[(log["phase"] == 3) & ~log["boundary"]]
    dump = _contact_means(run_dir / "contacts.dump")
    start = next(
        int(m.fields["step"])
        for m in iter_markers(run_dir / "screen.txt")
        if m.event == "loading_start"
    )
    eps_of_step = p["axial_strain_rate"] * p["timestep"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.5, 6.5), sharex=True)
    ax1.plot(loading["eps"], loading["fn_mean"], lw=1.2, label="thermo (centre-distance weighted)")
    ax1.plot(
        [(s - start) * eps_of_step for s, _ in dump],
        [m for _, m in dump],
        "o",
        ms=4,
        label="contact dump (exact mean)",
    )
    ax1.set_ylabel("mean normal contact force [N]")
    ax1.legend(fontsize=8)
    for name in ("s_left", "s_right", "s_top", "s_bot"):
        ax2.plot(loading["eps"], loading[name] / 1e3, lw=1, label=name)
    ax2.axhline(p["confining_stress"] / 1e3, color="k", lw=0.6, ls=":")
    ax2.set_ylabel("wall stress [kPa]")
    ax2.set_xlabel("axial strain")
    ax2.legend(fontsize=8, ncol=4)
    fig.suptitle(
        f"biaxial loading, {record['n_particles']} particles, h = {record['factor']:g}", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(args.img / "force_strain.png", dpi=110)
    plt.close(fig)
    print(f"wrote {args.img / 'packing.png'} and {args.img / 'force_strain.png'} from {run_dir}")


if __name__ == "__main__":
    main()
