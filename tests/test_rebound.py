"""Rebound and rest of a grain dropped on a crystal (``seg_env.lab.rebound``): the measure, the
CA's drops against the collision rule's arithmetic, and the DEM's drops."""

from __future__ import annotations

import numpy as np
import pytest

from seg_env.lab import rebound

pytest.importorskip("pymunk")


def test_the_measure_reads_the_first_bounce_and_the_climb_over_the_fall():
    # released at 10, lands at 2, bounces to 4, back to 2, bounces to 2.5, rests at 2
    z = [10, 8, 5, 2, 3, 4, 3, 2, 2.5, 2, 2 + 0.01, 2]  # the last rise is jitter
    d = rebound.measure(np.array(z))
    assert d.fall == 8
    assert d.first_rebound == pytest.approx(2 / 8)
    assert d.climbed == pytest.approx((2 + 0.5) / 8)


def test_a_grain_that_never_bounces_measures_zero_and_a_release_below_rest_is_refused():
    assert rebound.measure(np.array([6, 4, 2, 2])) == rebound.Drop(0.0, 0.0, 4.0)
    with pytest.raises(ValueError, match="release"):
        rebound.measure(np.array([2, 3, 2]))


def test_the_ca_grain_rebounds_by_the_restitution_times_its_fall():
    """Without the friction branch a fall of 4 rows lands at speed 4 and rebounds
    floor(4 r) = 2 rows at r = 0.5, then 1 row: first 2/4 and climbed 3/4 on every seed."""
    for seed in range(1000, 1004):
        d = rebound.ca_drop(4, seed, restitution=0.5, friction=0.0)
        assert (d.first_rebound, d.climbed, d.fall) == (0.5, 0.75, 4.0)


def test_the_ca_friction_branch_stops_the_grain_where_it_lands():
    for seed in range(1000, 1004):
        assert rebound.ca_drop(8, seed, friction=1.0).first_rebound == 0.0


def test_a_ca_drop_needs_an_even_height():
    with pytest.raises(ValueError, match="h: got 3"):
        rebound.ca_drop(3, 1000)


def test_the_dem_disc_bounces_higher_when_its_contacts_are_more_elastic():
    soft = [rebound.dem_drop(4, (i + 0.5) / 4, restitution=0.3) for i in range(4)]
    hard = [rebound.dem_drop(4, (i + 0.5) / 4, restitution=0.9) for i in range(4)]
    assert all(abs(d.fall - 4) < 1 for d in soft + hard)  # it rests in a hollow of the top
    assert all(0 < d.first_rebound < 1 for d in soft + hard)
    assert np.mean([d.first_rebound for d in soft]) < np.mean([d.first_rebound for d in hard])


def test_the_rebound_section_lists_every_height_and_the_nearest_pair():
    text = rebound.rebound_section(range(1000, 1002), points=2)
    assert text.startswith("## Rebound and rest of a dropped grain")
    rows = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    heights = [int(r.split("|")[1]) for r in rows[: len(rebound.DROP_HEIGHTS)]]
    assert heights == list(rebound.DROP_HEIGHTS)
    assert "Nearest each DEM (bold)" in text and "| `rigid` |" in text


def test_a_capped_fall_rebounds_short_and_the_default_cap_binds_in_no_container():
    """The capped fall (8 rows, the first release's cap) takes the speed of a longer fall (a
    first rebound of 8 x 0.5 rows whatever the fall, so 4/h); the default cap lies beyond the
    tallest fall of every shipped container (its inner height and headroom), so there it is no
    cap."""
    from seg_env.scenario import Dynamics, available_scenarios, load_scenario

    for h in (16, 24):
        capped = rebound.ca_drop(h, 1000, rebound.LONG_CRYSTAL_WIDTH,
                                 max_speed=rebound.CAPPED_MAX_SPEED)  # fmt: skip
        free = rebound.ca_drop(h, 1000, rebound.LONG_CRYSTAL_WIDTH)
        assert capped.first_rebound == pytest.approx(4 / h)
        assert free.first_rebound == pytest.approx(0.5)
    containers = [load_scenario(n).container for n in available_scenarios()]
    assert Dynamics.max_speed > max(c.height + c.headroom for c in containers)


def test_the_long_falls_table_lists_every_height():
    text = rebound.long_falls_markdown(range(1000, 1002), points=2)
    rows = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert [int(r.split("|")[1]) for r in rows] == list(rebound.LONG_DROP_HEIGHTS)
