"""The biaxial templates' disc packings (templates/biaxial2d/disc_packing.py and discs.py,
their packing hooks' code, moved from cgscale.packing unchanged) and the core's radius
distribution."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.stats import truncnorm

from cgscale.deck.templates import template_module, templates_dir
from cgscale.packing import RadiusDistribution

_DISCS = template_module(templates_dir() / "biaxial2d", "disc_packing")
DEFAULT_LOOSE_FRACTION = _DISCS.DEFAULT_LOOSE_FRACTION
Packing = _DISCS.DiscPacking
default_growth_ratio = _DISCS.default_growth_ratio
expected_count = _DISCS.expected_count
generate_packing = _DISCS.generate_packing
mean_area = _DISCS.mean_area
packing_summary = _DISCS.packing_summary
read_packing = _DISCS.read_packing
write_packing = _DISCS.write_packing

WIDTH, HEIGHT, POROSITY = 6.0, 12.0, 0.2
RMIN, RMAX = 0.02, 0.04
SEED = 1
DIST = RadiusDistribution("gaussian", RMIN, RMAX)

# Table 2 of the paper: scale factor -> number of particles.
TABLE2 = {
    1.0: 20371,
    2.0: 5092,
    2.2: 4209,
    2.42: 3478,
    2.662: 2875,
    2.9282: 2375,
    3.2210: 1964,
    3.5430: 1622,
    4.0: 1273,
}


@pytest.fixture(scope="module")
def big() -> Packing:
    """The h = 1 sample of the paper (about 20 000 disks)."""
    return generate_packing(WIDTH, HEIGHT, POROSITY, DIST, SEED)


def count_overlaps(p: Packing, rel_tol: float = 1e-12) -> int:
    """Number of overlapping pairs of the initial (radius r * g) disks."""
    rg = p.r * p.growth_ratio
    pts = np.column_stack((p.x, p.y))
    pairs = cKDTree(pts).query_pairs(2.0 * rg.max(), output_type="ndarray")
    if pairs.size == 0:
        return 0
    i, j = pairs[:, 0], pairs[:, 1]
    d = np.hypot(p.x[i] - p.x[j], p.y[i] - p.y[j])
    return int(np.count_nonzero(d < (rg[i] + rg[j]) * (1.0 - rel_tol)))


def count_outside(p: Packing, tol: float = 1e-12) -> int:
    """Number of initial disks sticking out of the box."""
    rg = p.r * p.growth_ratio
    eps_x, eps_y = tol * p.width, tol * p.height
    bad = (
        (p.x - rg < -eps_x)
        | (p.x + rg > p.width + eps_x)
        | (p.y - rg < -eps_y)
        | (p.y + rg > p.height + eps_y)
    )
    return int(np.count_nonzero(bad))


# --------------------------------------------------------------------------- #
# Table 2
# --------------------------------------------------------------------------- #
def test_table2_is_mean_radius_count() -> None:
    # Sanity check of the reading of Table 2 used below.
    for h, n in TABLE2.items():
        est = (1 - POROSITY) * WIDTH * HEIGHT / (math.pi * (0.5 * (RMIN + RMAX) * h) ** 2)
        assert abs(est - n) <= 1.0, (h, est, n)


@pytest.mark.parametrize("h", sorted(TABLE2))
def test_table2_counts(h: float) -> None:
    dist = DIST.scaled(h)
    p = generate_packing(WIDTH, HEIGHT, POROSITY, dist, SEED)
    paper = TABLE2[h]
    # Coarse graining keeps the domain and scales the radii.
    assert (p.width, p.height) == (WIDTH, HEIGHT)
    assert p.rmin >= RMIN * h * (1 - 1e-12)
    assert p.rmax <= RMAX * h * (1 + 1e-12)
    assert abs(p.n_particles / paper - 1.0) < 0.02, (h, p.n_particles, paper)
    assert abs(expected_count(WIDTH, HEIGHT, POROSITY, dist) / paper - 1.0) < 0.02
    assert abs(p.porosity - POROSITY) < 0.005
    assert count_overlaps(p) == 0
    assert count_outside(p) == 0


def test_expected_count_values() -> None:
    # Exact E[pi r^2] of the +-3 sigma truncated Gaussian: 1.2 % below the
    # mean-radius count of the paper.
    assert expected_count(WIDTH, HEIGHT, POROSITY, DIST) == 20130
    # With zero spread the count is the paper's mean-radius one.
    mono = RadiusDistribution("gaussian", RMIN, RMAX, std=0.0)
    assert abs(expected_count(WIDTH, HEIGHT, POROSITY, mono) - 20371) <= 1
    # Counts scale as 1/h^2.
    assert expected_count(WIDTH, HEIGHT, POROSITY, DIST.scaled(2.0)) == round(20130 / 4)


# --------------------------------------------------------------------------- #
# Geometry of the big packing
# --------------------------------------------------------------------------- #
def test_no_overlap_and_inside_box(big: Packing) -> None:
    assert big.n_particles > 20000
    assert count_overlaps(big) == 0
    assert count_outside(big) == 0


def test_overlap_checker_can_fail(big: Packing) -> None:
    x = np.array(big.x)
    y = np.array(big.y)
    x[1], y[1] = x[0] + 0.5 * big.r[0] * big.growth_ratio, y[0]
    x[2] = -0.001
    bad = Packing.of(x, y, big.r, big.width, big.height, big.growth_ratio, big.seed)
    assert count_overlaps(bad) >= 1
    assert count_outside(bad) >= 1


def test_radii_within_bounds(big: Packing) -> None:
    assert big.r.dtype == np.float64
    assert big.rmin >= RMIN
    assert big.rmax <= RMAX
    # The Gaussian tails are actually populated.
    assert big.rmin < RMIN + 0.002
    assert big.rmax > RMAX - 0.002


def test_porosity_close_to_target(big: Packing) -> None:
    assert abs(big.porosity - POROSITY) < 0.005
    # Stronger: the last-particle rule keeps the error below half a disk area.
    assert abs(big.porosity - POROSITY) <= math.pi * RMAX**2 / (2 * WIDTH * HEIGHT)
    area = math.pi * np.sum(big.r**2)
    assert big.porosity == pytest.approx(1 - area / (WIDTH * HEIGHT), abs=1e-15)


def test_last_particle_rule() -> None:
    # The particle that first reaches the target area is kept only if that is
    # closer to the target; r[-1] is the last drawn radius (draw order kept).
    target = (1 - POROSITY) * 1.0 * 1.0
    kept = dropped = 0
    for seed in range(40):
        p = generate_packing(1.0, 1.0, POROSITY, DIST, seed)
        area = math.pi * float(np.sum(p.r**2))
        last = math.pi * float(p.r[-1]) ** 2
        if area >= target:
            kept += 1
            assert area - last < target
            assert area - target <= 0.5 * last
        else:
            dropped += 1
            assert target - area <= 0.5 * math.pi * RMAX**2
    assert kept > 5 and dropped > 5


def test_growth_ratio_default(big: Packing) -> None:
    g = default_growth_ratio(POROSITY)
    assert g == pytest.approx(math.sqrt(0.42 / 0.8))
    assert big.growth_ratio == g
    assert (1 - POROSITY) * g**2 == pytest.approx(DEFAULT_LOOSE_FRACTION)
    assert big.loose_fraction == pytest.approx(DEFAULT_LOOSE_FRACTION, abs=0.003)
    np.testing.assert_array_equal(big.initial_radii, big.r * g)


def test_radius_statistics_of_packing(big: Packing) -> None:
    # Standard error of the mean is ~2.3e-5; of the std ~0.5 %.
    assert abs(big.mean_radius - 0.03) < 1.2e-4
    assert big.r.std() == pytest.approx(DIST.truncated_std(), rel=0.03)
    assert big.r.std() == pytest.approx(DIST.std, rel=0.04)


# --------------------------------------------------------------------------- #
# Radius distribution
# --------------------------------------------------------------------------- #
def test_distribution_defaults() -> None:
    assert DIST.mean == pytest.approx(0.03)
    assert DIST.std == pytest.approx((RMAX - RMIN) / 6)
    a, b = -3.0, 3.0
    ref = truncnorm(a, b, loc=0.03, scale=DIST.std)
    assert DIST.truncated_mean() == pytest.approx(ref.mean(), rel=1e-12)
    assert DIST.truncated_std() == pytest.approx(ref.std(), rel=1e-10)
    assert mean_area(DIST) == pytest.approx(math.pi * ref.moment(2), rel=1e-10)


def test_sample_statistics_gaussian() -> None:
    rng = np.random.default_rng(7)
    r = DIST.sample(rng, 400_000)
    assert r.dtype == np.float64
    assert r.min() >= RMIN
    assert r.max() <= RMAX
    # Standard error of the mean is 5.2e-6, of the mean area 3.4e-4 (relative).
    assert r.mean() == pytest.approx(DIST.truncated_mean(), abs=2.5e-5)
    assert r.std() == pytest.approx(DIST.truncated_std(), rel=0.005)
    assert math.pi * np.mean(r**2) == pytest.approx(mean_area(DIST), rel=1.5e-3)


def test_sample_statistics_uniform_and_skewed() -> None:
    rng = np.random.default_rng(8)
    uni = RadiusDistribution("uniform", 1.0, 3.0)
    r = uni.sample(rng, 400_000)
    assert r.min() >= 1.0 and r.max() <= 3.0
    assert r.std() == pytest.approx(uni.truncated_std(), rel=0.005)
    assert mean_area(uni) == pytest.approx(math.pi * 13 / 3)
    assert math.pi * np.mean(r**2) == pytest.approx(mean_area(uni), rel=2e-3)

    skew = RadiusDistribution("gaussian", 1.0, 2.0, mean=1.2, std=0.5)
    r = skew.sample(rng, 400_000)
    ref = truncnorm((1.0 - 1.2) / 0.5, (2.0 - 1.2) / 0.5, loc=1.2, scale=0.5)
    assert r.min() >= 1.0 and r.max() <= 2.0
    assert skew.truncated_mean() == pytest.approx(ref.mean(), rel=1e-12)
    assert r.mean() == pytest.approx(ref.mean(), rel=2e-3)
    assert math.pi * np.mean(r**2) == pytest.approx(mean_area(skew), rel=3e-3)


def test_distribution_scaled() -> None:
    d = DIST.scaled(2.5)
    assert (d.rmin, d.rmax) == pytest.approx((0.05, 0.1))
    assert d.mean == pytest.approx(0.075)
    assert d.std == pytest.approx(DIST.std * 2.5)
    assert mean_area(d) == pytest.approx(mean_area(DIST) * 6.25)


def test_distribution_validation() -> None:
    with pytest.raises(ValueError):
        RadiusDistribution("lognormal", RMIN, RMAX)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        RadiusDistribution("gaussian", RMAX, RMIN)
    with pytest.raises(ValueError):
        DIST.scaled(0.0)


# --------------------------------------------------------------------------- #
# Determinism and exact scaling
# --------------------------------------------------------------------------- #
def test_determinism_bytes(tmp_path: Path) -> None:
    dist = DIST.scaled(2.0)
    files = []
    for k, seed in enumerate((SEED, SEED, SEED + 1)):
        p = generate_packing(WIDTH, HEIGHT, POROSITY, dist, seed)
        f = tmp_path / f"p{k}.txt"
        write_packing(p, f)
        files.append(f.read_bytes())
    assert files[0] == files[1]
    assert files[0] != files[2]


def test_determinism_arrays(big: Packing) -> None:
    again = generate_packing(WIDTH, HEIGHT, POROSITY, DIST, SEED)
    np.testing.assert_array_equal(again.x, big.x)
    np.testing.assert_array_equal(again.y, big.y)
    np.testing.assert_array_equal(again.r, big.r)
    other = generate_packing(WIDTH, HEIGHT, POROSITY, DIST, SEED + 1)
    assert other.n_particles != big.n_particles or not np.array_equal(other.r, big.r)
    assert not np.array_equal(other.x[:100], big.x[:100])


def test_exact_scaling(big: Packing) -> None:
    s = big.scaled(2)
    assert s.n_particles == big.n_particles
    assert (s.width, s.height) == (2 * WIDTH, 2 * HEIGHT)
    np.testing.assert_array_equal(s.x, 2.0 * big.x)
    np.testing.assert_array_equal(s.y, 2.0 * big.y)
    np.testing.assert_array_equal(s.r, 2.0 * big.r)
    assert s.growth_ratio == big.growth_ratio
    assert s.seed == big.seed
    assert s.porosity == big.porosity
    assert count_overlaps(s) == 0
    assert count_outside(s) == 0
    # Non-power-of-two factors scale to rounding.
    t = big.scaled(2.2)
    np.testing.assert_allclose(t.x, 2.2 * big.x, rtol=1e-15)
    assert t.porosity == pytest.approx(big.porosity, abs=1e-12)


def test_packing_is_read_only(big: Packing) -> None:
    with pytest.raises(ValueError):
        big.x[0] = 1.0


# --------------------------------------------------------------------------- #
# Failure modes
# --------------------------------------------------------------------------- #
def test_loose_fraction_too_high_rejected() -> None:
    # g = 1: the loose packing would already be at 80 % area fraction.
    with pytest.raises(ValueError, match="loose area fraction"):
        generate_packing(WIDTH, HEIGHT, POROSITY, DIST, SEED, growth_ratio=1.0)
    with pytest.raises(ValueError, match="loose area fraction"):
        generate_packing(WIDTH, HEIGHT, 0.05, DIST, SEED, growth_ratio=0.9)


def test_placement_failure_after_bounded_attempts() -> None:
    # Loose fraction 0.68: beyond RSA jamming, fails by the attempt bound.
    g = math.sqrt(0.68 / 0.8)
    with pytest.raises(ValueError, match="could not place"):
        generate_packing(1.0, 1.0, POROSITY, DIST, SEED, growth_ratio=g, max_attempts=2000)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"porosity": 1.0},
        {"porosity": -0.1},
        {"growth_ratio": 0.0},
        {"growth_ratio": 1.5},
        {"width": 0.05},
    ],
)
def test_invalid_arguments(kwargs: dict[str, float]) -> None:
    args: dict[str, float] = {"width": WIDTH, "height": HEIGHT, "porosity": POROSITY}
    g = kwargs.pop("growth_ratio", None)
    args.update(kwargs)
    with pytest.raises(ValueError):
        generate_packing(args["width"], args["height"], args["porosity"], DIST, SEED, g)


def test_low_porosity_with_default_growth_ratio_works() -> None:
    p = generate_packing(1.5, 1.5, 0.1, DIST, SEED)
    assert p.growth_ratio == pytest.approx(math.sqrt(0.42 / 0.9))
    assert abs(p.porosity - 0.1) < 0.005
    assert count_overlaps(p) == 0
    assert count_outside(p) == 0


# --------------------------------------------------------------------------- #
# I/O and summary
# --------------------------------------------------------------------------- #
def test_read_write_round_trip(big: Packing, tmp_path: Path) -> None:
    f = tmp_path / "big.txt"
    write_packing(big, f)
    text = f.read_text()
    assert text.startswith("# cgscale packing v1\n")
    assert f"# n {big.n_particles}\n" in text
    assert text.count("\n") == big.n_particles + 7
    back = read_packing(f)
    np.testing.assert_array_equal(back.x, big.x)
    np.testing.assert_array_equal(back.y, big.y)
    np.testing.assert_array_equal(back.r, big.r)
    assert (back.width, back.height) == (big.width, big.height)
    assert back.growth_ratio == big.growth_ratio
    assert back.seed == big.seed
    g = tmp_path / "again.txt"
    write_packing(back, g)
    assert g.read_bytes() == f.read_bytes()


def test_read_rejects_truncated(big: Packing, tmp_path: Path) -> None:
    f = tmp_path / "p.txt"
    write_packing(big.scaled(1.0), f)
    lines = f.read_text().splitlines(keepends=True)
    f.write_text("".join(lines[:-1]))
    with pytest.raises(ValueError, match="header says"):
        read_packing(f)


def test_packing_summary(big: Packing) -> None:
    s = packing_summary(big, 0.25)
    assert set(s) == {"n_particles", "porosity", "rmin", "rmax", "mean_radius", "seconds"}
    assert s["n_particles"] == big.n_particles
    assert isinstance(s["n_particles"], int)
    assert s["porosity"] == big.porosity
    assert s["rmin"] == big.rmin and s["rmax"] == big.rmax
    assert s["mean_radius"] == pytest.approx(0.03, abs=2e-4)
    assert s["seconds"] == 0.25
    assert json.loads(json.dumps(s)) == s
