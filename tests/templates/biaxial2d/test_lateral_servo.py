"""The lateral walls' control law during loading (`loading.lateral_servo`), real LIGGGHTS.

On stiff grains loaded fast the proportional law's speed limit sigma_c / sqrt(rho E) is
below the speed at which the dilating sample pushes the lateral walls, and the lateral
stress rises (to 1.27 sigma_c at 0.5 % strain in the paper campaign); the PID law holds it.
On the tiny campaign's sample (0.6 x 1.2 m, about 200 discs): it shows what the smoke
campaign's 1.2 x 2.4 m does, at up to half the cost (seeds 0-2 measured below).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
import yaml

from cgscale.stats import read_curve
from tests.conftest import ROOT, need_liggghts, run_and_report_tables

TINY = ROOT / "tests" / "campaigns" / "tiny.yaml"


def _lateral_ratio(tmp_path: Path, law: str, template: str = "biaxial2d") -> pd.Series:
    raw = yaml.safe_load(TINY.read_text())
    raw.update(campaign=f"servo_{law}", scale_factors=[1], seeds=1, template=template)
    raw["material"].update(youngs_modulus="2 GPa", friction=1.0)
    raw["loading"].update(axial_strain_rate="0.1 1/s", lateral_servo=law)
    raw["analysis"]["sample_counts"] = [1]
    # the paper campaign's preparation (the smoke campaign's does not converge on stiff grains)
    raw["sample"]["porosity_basis"] = "global"
    if template == "biaxial2d_periodic":
        raw["sample"]["porosity"] = 0.18  # no loose wall layer: the cell packs denser
    raw["preparation"] = {"porosity_control": True, "servo_speed_factor": 5}
    raw["consolidation"] = {"kinetic_energy_tolerance": 0.1}
    campaign = tmp_path / f"servo_{law}.yaml"
    campaign.write_text(yaml.safe_dump(raw))
    (run_dir,) = (run_and_report_tables(campaign, tmp_path) / "runs").iterdir()
    if template == "biaxial2d":
        deck = (run_dir / "in.biaxial2d").read_text()
        assert ("servo/ctrlParam 0.5 " in deck) == (law == "pid")
    else:
        deck = (run_dir / "in.biaxial2d_periodic").read_text()
        assert ("fix e_int all ave/time" in deck) == (law == "pid")
    curve = read_curve(run_dir).dropna(subset=["s_left", "s_right"])
    return ((curve["s_left"] + curve["s_right"]) / 2.0e5).iloc[1:]


@pytest.mark.liggghts
def test_pid_lateral_servo_holds_the_confining_stress(tmp_path: Path) -> None:
    """Measured on seeds 0-2: PID within 3.6-5.5 % (mean 1.003), proportional up to 16-23 %."""
    need_liggghts()
    pid = _lateral_ratio(tmp_path, "pid")
    proportional = _lateral_ratio(tmp_path, "proportional")
    assert (pid - 1.0).abs().max() < 0.08, pid.describe()
    assert abs(pid.mean() - 1.0) < 0.02, pid.describe()
    # the proportional law falls behind on these stiff, fast-loaded grains
    assert (proportional - 1.0).abs().max() > 2 * (pid - 1.0).abs().max()


@pytest.mark.liggghts
def test_pid_lateral_servo_of_the_periodic_cell(tmp_path: Path) -> None:
    """The same PID law for the cell's x length (fix deform): measured on seeds 0-2 at
    1.002-1.005 sigma_c on average (within 3.7-4.8 %), the proportional law at 1.017-1.024
    (up to 6.5 %); on the smoke campaign's sample 1.017 (0.98-1.05) and up to 1.10."""
    need_liggghts()
    pid = _lateral_ratio(tmp_path, "pid", "biaxial2d_periodic")
    proportional = _lateral_ratio(tmp_path, "proportional", "biaxial2d_periodic")
    assert (pid - 1.0).abs().max() < 0.08, pid.describe()
    assert abs(pid.mean() - 1.0) < 0.03, pid.describe()
    assert abs(pid.mean() - 1.0) < abs(proportional.mean() - 1.0), proportional.describe()
