"""The default visibility method on real terrain: no false "visible" beyond 0.5 % of a region.

A false "visible" is the dangerous error of a region: the plan counts on a
fix that never comes. On two real elevation grids at rover scale (no
network: matplotlib's sample data, see ``_visibility_reference``) and on a
synthetic one, for several landmarks and ranges, the cells the ``sweep``
region calls visible are compared with the ``exact`` method and with an
independent ray march at res/8 (numpy, in the test code). The measured
numbers are in ``benchmarks/results-2026-12-19-visibility.md``.
"""

from __future__ import annotations

import math

import pytest

from _visibility_reference import false_visible, jacksboro_rover, landmarks_on, topobathy_rover
from roughnav import Hill, synthetic_terrain
from roughnav.sensing.visibility import SensorParams

#: name -> (terrain builder, ranges d_max [m], landmarks, seed)
CASES = {
    # SRTM tile, 1:50 in all three axes (the real slopes), 1 m cells (one source cell ~ 1.5 x 1.8 cells)
    "jacksboro": (jacksboro_rover, (15.0, 30.0), 6, 4),
    # topography/bathymetry grid, one source cell per 0.25 m cell, 3 m of relief
    "topobathy": (topobathy_rover, (5.0, 10.0, 15.0), 6, 2),
    "synthetic": (
        lambda: synthetic_terrain(
            (240, 240), 0.1, seed=0, roughness=0.08, hills=(Hill(8.0, 9.0, 1.5, 2.5), Hill(17.0, 15.0, 1.0, 1.5)),
            rocks=20,
        ).terrain,
        (4.0, 8.0),
        3,
        3,
    ),
}  # fmt: skip


def region_totals(case: str) -> dict[str, float]:
    """The counts of :func:`false_visible` summed over the landmarks and ranges of ``case``."""
    build, ranges, n, seed = CASES[case]
    terrain = build()
    tot: dict[str, float] = {}
    for d_max in ranges:
        # the head 1.2 m over the fitted plane, free to tilt: the bound is on line of sight alone
        sensor = SensorParams(
            mount_height=1.2, d_min=1.0, d_max=d_max, margin=0.3, tilt_min=-math.pi / 2, tilt_max=math.pi / 2
        )
        for lm in landmarks_on(terrain, n, seed, 0.3):
            for key, v in false_visible(terrain, lm, sensor).items():
                tot[key] = tot.get(key, 0.0) + v
    return tot


@pytest.mark.parametrize("case", sorted(CASES))
def test_sweep_false_visible_within_bound(case):
    tot = region_totals(case)
    # the terrain hides a good part of the range (the test is about line of sight, not range)
    assert 0.2 < tot["exact"] / tot["in_range"] < 0.97, tot
    # exact never sees through terrain the ray march finds in the way
    assert tot["exact_vs_ref"] == 0, tot
    # the default method: a false "visible" on at most 0.5 % of its region, against both
    assert tot["sweep_vs_exact"] <= 0.005 * tot["sweep"], tot
    assert tot["sweep_vs_ref"] <= 0.005 * tot["sweep"], tot
    # the price, on the safe side: cells exact sees and the sweep does not (below F, not re-checked)
    assert tot["sweep_hidden"] <= 0.01 * tot["exact"], tot
