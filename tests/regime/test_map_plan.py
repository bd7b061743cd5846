"""``shakerdeck map`` without running anything: the grid and the refinement's point lists (exact), the derived drive
axes (Γ, Aω/√(gL) → A or f in the manifest), the bisection against a synthetic u_y(x) with a known sign change, the
zero line of a synthetic field with a known boundary, the boundary records with seeds, and the one-line errors
before anything is written."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from helpers.batch_helpers import TINY, map_plan
from helpers.manifests import manifest_view

from shakerdeck.cli import main
from shakerdeck.errors import UserError
from shakerdeck.regime import boundary as bnd
from shakerdeck.regime.axes import (
    AMPLITUDE,
    DRIVE_VELOCITY,
    FREQUENCY,
    GAMMA,
    drive_from,
    drive_quantities,
    log_spaced,
)
from shakerdeck.regime.folder import open_map
from shakerdeck.regime.plan import (
    GRID,
    SEEDS,
    MapPoint,
    extend_stage,
    next_refinement,
    refine_stage,
    seed_extension,
    seed_points,
)

G, L = 981.0, 20.0  # tiny.toml: gravity (default), width


def test_the_grid_is_every_x_in_each_row_y_slowest():
    plan = map_plan(TINY, "amplitude=1,2,4", "gamma_n=1e3,1e4")
    got = [(p.id, p.x, p.y, p.seed, p.stage, p.params) for p in plan.grid()]
    assert got == [
        ("p0000", 1, 1e3, None, GRID, {AMPLITUDE: 1, "material.gamma_n": 1e3}),
        ("p0001", 2, 1e3, None, GRID, {AMPLITUDE: 2, "material.gamma_n": 1e3}),
        ("p0002", 4, 1e3, None, GRID, {AMPLITUDE: 4, "material.gamma_n": 1e3}),
        ("p0003", 1, 1e4, None, GRID, {AMPLITUDE: 1, "material.gamma_n": 1e4}),
        ("p0004", 2, 1e4, None, GRID, {AMPLITUDE: 2, "material.gamma_n": 1e4}),
        ("p0005", 4, 1e4, None, GRID, {AMPLITUDE: 4, "material.gamma_n": 1e4}),
    ]
    assert plan.x.log and plan.y.log  # ratios even, differences not
    assert not map_plan(TINY, "mu=0.1,0.3,0.5,0.7", "walls.bottom=rough,smooth").x.log


@pytest.mark.parametrize(
    "values, declared, log",
    [
        ([1e2, 3e2, 1e3, 3e3, 1e4], False, True),
        ([0.5, 1, 1.5, 2, 3, 4, 6], False, True),
        ([1, 2, 3, 4, 5], False, False),
        ([0.1, 0.5], False, False),
        ([1, 10], False, True),
        ([1, 2], True, True),
        ([0.0, 1.0, 2.0], False, False),
        (["rough", "smooth"], False, False),
    ],
)
def test_log_spacing(values, declared, log):
    assert log_spaced(values, declared) is log


@pytest.mark.parametrize(
    "pair",
    [
        (AMPLITUDE, FREQUENCY),
        (AMPLITUDE, GAMMA),
        (AMPLITUDE, DRIVE_VELOCITY),
        (FREQUENCY, GAMMA),
        (FREQUENCY, DRIVE_VELOCITY),
        (GAMMA, DRIVE_VELOCITY),
    ],
)
def test_any_two_drive_quantities_give_the_drive(pair):
    a, f = 1.7, 13.0
    w = 2 * math.pi * f
    q = {AMPLITUDE: a, FREQUENCY: f, GAMMA: a * w * w / G, DRIVE_VELOCITY: a * w / math.sqrt(G * L)}
    assert drive_quantities(a, f, G, L) == pytest.approx(q, rel=1e-12)
    assert drive_from({k: q[k] for k in pair}, G, L) == pytest.approx((a, f), rel=1e-12)


def _manifests(root, points):
    return [manifest_view(root / p.id) for p in points]


def test_derived_axes_write_both_drive_fields_to_the_manifest(tmp_path):
    # Γ at the spec's frequency (10 Hz): A = Γ g / ω²
    plan = map_plan(TINY, "gamma=4,16", "gamma_n=1e3,1e4")
    assert plan.hold == FREQUENCY
    root, points = open_map(plan, str(TINY), tmp_path / "gamma", progress=False)
    w = 2 * math.pi * 10.0
    for p, m in zip(points, _manifests(root, points), strict=True):
        assert m["spec"]["drive"]["frequency"] == 10.0
        assert m["spec"]["drive"]["amplitude"] == pytest.approx(p.x * G / w**2, rel=1e-12)
        assert m["derived"]["Gamma"] == pytest.approx(p.x, rel=1e-12)
        assert m["spec"]["material"]["gamma_n"] == p.y
    # Γ at a frequency fixed by --at (5 Hz): the points' params carry it (their rerun commands too)
    plan = map_plan(TINY, "gamma=4,16", "gamma_n=1e3,1e4", at=["frequency=5", "walls.bottom=smooth"])
    root, points = open_map(plan, str(TINY), tmp_path / "gamma-f5", progress=False)
    w5 = 2 * math.pi * 5.0
    for p, m in zip(points, _manifests(root, points), strict=True):
        assert m["spec"]["drive"]["frequency"] == 5.0 and m["spec"]["walls"]["bottom"] == "smooth"
        assert m["spec"]["drive"]["amplitude"] == pytest.approx(p.x * G / w5**2, rel=1e-12)
        assert p.params[FREQUENCY] == 5.0 and p.params["walls.bottom"] == "smooth"
    # Aω/√(gL) at the spec's amplitude (4 cm): f = v √(gL) / (2π A)
    plan = map_plan(TINY, "drive_velocity=0.5,1", "mu=0.3,0.5", hold="amplitude")
    root, points = open_map(plan, str(TINY), tmp_path / "velocity", progress=False)
    for p, m in zip(points, _manifests(root, points), strict=True):
        assert m["spec"]["drive"]["amplitude"] == 4.0
        assert m["spec"]["drive"]["frequency"] == pytest.approx(p.x * math.sqrt(G * L) / (2 * math.pi * 4.0))
        assert m["derived"]["froude_like"] == pytest.approx(p.x, rel=1e-12)
    # over f at the spec's Aω/√(gL) (A = 4, f = 10): A = v √(gL) / ω
    plan = map_plan(TINY, "frequency=5,20", "mu=0.3,0.5", hold="drive_velocity")
    root, points = open_map(plan, str(TINY), tmp_path / "f-at-v", progress=False)
    for p, m in zip(points, _manifests(root, points), strict=True):
        assert m["spec"]["drive"]["frequency"] == p.x
        assert m["spec"]["drive"]["amplitude"] == pytest.approx(4.0 * 10.0 / p.x, rel=1e-12)
        assert m["derived"]["froude_like"] == pytest.approx(4.0 * 2 * math.pi * 10 / math.sqrt(G * L))


def _run_rounds(plan, u):
    """Plan the grid and every refinement round against a synthetic ``u(x, y)``; returns the points."""
    points = plan.grid()
    for r in range(1, plan.refine + 1):
        values = {p.id: u(float(p.x), p.y) for p in points}
        for x, y in next_refinement(plan, points, values, r):
            points.append(plan.point(len(points), x, y, None, refine_stage(r)))
    return points, {p.id: u(float(p.x), p.y) for p in points}


def test_refinement_point_list_and_tolerance():
    # u_y = ln x − ln x0(y): sign change at x0 = 3 (row 1e3) and 5.5 (row 1e4); none in row 1e5 (all positive)
    x0 = {1e3: 3.0, 1e4: 5.5, 1e5: 0.5}
    plan = map_plan(TINY, "amplitude=1,2,4,8", "gamma_n=1e3,1e4,1e5", refine=3, seeds=3)

    def u(x, y):
        return math.log(x) - math.log(x0[y])

    points, values = _run_rounds(plan, u)
    s2 = math.sqrt(2)
    expect = [
        (2 * s2, 1e3, "refine-1"),
        (s2 * 4, 1e4, "refine-1"),  # √(2·4), √(4·8)
        (2 * 2**0.75, 1e3, "refine-2"),
        (4 * 2**0.25, 1e4, "refine-2"),
        (2 * 2**0.625, 1e3, "refine-3"),
        (4 * 2**0.375, 1e4, "refine-3"),
    ]
    got = [(p.x, p.y, p.stage) for p in points[12:]]
    assert [(pytest.approx(x, rel=1e-12), y, s) for x, y, s in expect] == got
    # after N rounds the zero lies in a bracket of 2^-N of the (log) grid step, and the crossing is near it
    for y in (1e3, 1e4):
        row = sorted((float(p.x), values[p.id]) for p in points if p.y == y)
        (xa, ua), (xb, ub) = next((a, b) for a, b in itertools.pairwise(row) if a[1] * b[1] < 0)
        assert xa < x0[y] < xb and math.log(xb / xa) == pytest.approx(math.log(2) / 2**3)
        assert bnd.crossing(xa, ua, xb, ub, log=True) == pytest.approx(x0[y], rel=1e-12)  # u linear in ln x
    # the seeds: both ends of each final bracket, seeds 8 and 9 (the spec's is 7)
    extra = seed_points(plan, points, values)
    ends = {1e3: (2 * 2**0.5, 2 * 2**0.625), 1e4: (4 * 2**0.375, 4 * 2**0.5)}
    assert [(pytest.approx(x), y, s) for x, y, s in extra] == [
        (e, y, s) for y in (1e3, 1e4) for e in ends[y] for s in (8, 9)
    ]


def test_with_ses_only_sign_changes_that_decided_points_enclose_are_refined_and_seeded():
    plan = map_plan(TINY, "amplitude=1,2,4,8,16", "gamma_n=1e3,1e4", refine=1, seeds=2)
    u = {
        1e3: [-2.0, -0.1, 0.1, -0.1, 3.0],  # noise about zero between decided −2 and +3: three sign changes
        1e4: [-2.0, -1.0, 0.2, 3.0, 5.0],
    }  # one, between 2 (decided) and 4 (not): enclosed by 2 … 8
    grid = plan.grid()
    values = {p.id: u[p.y][[1, 2, 4, 8, 16].index(p.x)] for p in grid}
    sems = {p.id: 0.3 for p in grid}
    assert next_refinement(plan, grid, values, 1, sems) == [(pytest.approx(2 * 2**0.5), 1e4)]
    assert len(next_refinement(plan, grid, values, 1)) == 4  # without SEs: every sign change
    assert seed_points(plan, grid, values, sems) == [(2, 1e4, 8), (4, 1e4, 8)]
    # a decided point of the wrong sign beyond an undecided end does not enclose it
    values2 = {**values, **{p.id: (-1.0 if p.x == 8 else values[p.id]) for p in grid if p.y == 1e4}}
    assert next_refinement(plan, grid, values2, 1, sems) == [(pytest.approx(8 * 2**0.5), 1e4)]


def test_refinement_on_a_linear_axis_and_a_point_without_value():
    plan = map_plan(TINY, "mu=0.1,0.3,0.5,0.7", "gamma_n=1e3,1e4", refine=2)
    values = {p.id: (p.x - 0.42 if p.y == 1e3 else None if p.x == 0.5 else p.x - 0.42) for p in plan.grid()}
    got = next_refinement(plan, plan.grid(), values, 1)
    assert got == [(pytest.approx(0.4), 1e3)]  # the row with a failed point next to the change is not bisected


def _rows(plan, data):
    """``map.csv``-like rows of ``(x, y, seed, stage, u, sem, n_surface)``."""
    return [
        {
            plan.x.name: x,
            plan.y.name: y,
            "seed": seed,
            "stage": stage,
            "wall_band_uy_both": u,
            "wall_band_uy_both_sem": sem,
            "pattern": "bulk",
            "n_surface_rolls": ns,
        }
        for x, y, seed, stage, u, sem, ns in data
    ]


def test_boundary_records_with_seeds_spread_and_drive():
    plan = map_plan(TINY, "amplitude=1,2,4", "gamma_n=1e3,1e4", seeds=2)
    rows = _rows(
        plan,
        [
            (1, 1e3, 7, GRID, -4.0, 0.5, 0),
            (2, 1e3, 7, GRID, 4.0, 0.5, 0),
            (4, 1e3, 7, GRID, 8.0, 0.5, 1),
            (1, 1e4, 7, GRID, -2.0, 0.5, 0),
            (2, 1e4, 7, GRID, -1.0, 0.5, 0),
            (4, 1e4, 7, GRID, 1.0, 0.8, 0),
            (1, 1e3, 8, "seeds", -2.0, 0.5, 0),
            (2, 1e3, 8, "seeds", 6.0, 0.5, 0),
        ],
    )
    bounds = bnd.boundaries(plan, rows)
    row_1e3 = next(b for b in bounds if b["kind"] == "wall_flow" and b["along"] == "x" and b["fixed_value"] == 1e3)
    # seeds' mean: −3 at A = 1, +5 at A = 2 → ln A* = 3/8 ln 2; seed 7 alone: ½ ln 2, seed 8: ¼ ln 2
    assert row_1e3["value"] == pytest.approx(2**0.375)
    assert (row_1e3["value_min"], row_1e3["value_max"]) == (pytest.approx(2**0.25), pytest.approx(2**0.5))
    assert row_1e3["decided"] is True and row_1e3["n_seeds"] == 2 and row_1e3["n_seeds_crossing"] == 2
    w = 2 * math.pi * 10.0
    assert row_1e3["Gamma"] == pytest.approx(2**0.375 * w * w / G)
    assert row_1e3["amplitude_over_d"] == pytest.approx(2**0.375 / 2.0)  # tiny: radii 0.6 … 1.4, d̄ = 2
    row_1e4 = next(b for b in bounds if b["kind"] == "wall_flow" and b["along"] == "x" and b["fixed_value"] == 1e4)
    assert row_1e4["value"] == pytest.approx(2 * 2**0.5) and row_1e4["decided"] is False  # 1.0 < 2 × 0.8
    column = [b for b in bounds if b["kind"] == "wall_flow" and b["along"] == "y"]
    assert [(b["fixed_value"], b["direction"]) for b in column] == [(2, "+-")]
    assert column[0]["value"] == pytest.approx(10 ** (3 + 4 / 5))  # +4 at 1e3, −1 at 1e4, in log γ_n
    surf = [(b["along"], b["fixed_value"], b["value"]) for b in bounds if b["kind"] == "surface_rolls"]
    assert surf == [("x", 1e3, pytest.approx(2 * 2**0.5)), ("y", 4, pytest.approx(10**3.5))]


def _with_seeds(plan, base: dict, extra: dict):
    """Points and values: the spec's seed at ``base`` {x: u}, seeds at ``extra`` {(x, seed): u} (stage seeds)."""
    points = [plan.point(i, x, plan.y.values[0], None, GRID) for i, x in enumerate(base)]
    for x, sd in extra:
        points.append(plan.point(len(points), x, plan.y.values[0], sd, SEEDS))
    values = {p.id: (base[p.x] if p.seed is None else extra[(p.x, p.seed)]) for p in points}
    return points, values


def test_seed_extension_follows_the_seeds_mean_beyond_the_bracket():
    plan = map_plan(TINY, "amplitude=1,2,4,8", "gamma_n=1e3,1e4", seeds=3)  # spec seed 7, extra seeds 8, 9
    y = 1e3
    base = {1: -3.0, 2: -1.0, 4: 0.5, 8: 5.0}  # the spec's seed crosses between 2 and 4
    # seeds 8, 9 sink at 4 as well: the mean (−0.5) keeps lo's sign → its zero is above 4 → seeds at 8
    points, values = _with_seeds(plan, base, {(2, 8): -2.0, (2, 9): -1.5, (4, 8): -1.0, (4, 9): -1.0})
    assert seed_extension(plan, points, values) == [(8, y, 8), (8, y, 9)]
    # with those run and the mean positive at 8, the mean's sign change is enclosed: nothing more
    points, values = _with_seeds(
        plan, base, {(2, 8): -2.0, (2, 9): -1.5, (4, 8): -1.0, (4, 9): -1.0, (8, 8): 4.0, (8, 9): 6.0}
    )
    assert seed_extension(plan, points, values) == []
    # the mean keeps hi's sign (seeds 8, 9 rise at 2): its zero is below 2 → seeds at 1
    points, values = _with_seeds(plan, base, {(2, 8): 1.0, (2, 9): 1.0, (4, 8): 1.0, (4, 9): 1.0})
    assert seed_extension(plan, points, values) == [(1, y, 8), (1, y, 9)]
    # the mean changes sign across the bracket: nothing; one seed: nothing
    points, values = _with_seeds(plan, base, {(2, 8): -2.0, (2, 9): -1.5, (4, 8): 1.0, (4, 9): 1.0})
    assert seed_extension(plan, points, values) == []
    one = map_plan(TINY, "amplitude=1,2,4,8", "gamma_n=1e3,1e4")
    assert seed_extension(one, *_with_seeds(one, base, {})) == []
    assert extend_stage(1) == "seeds-2"


def test_boundary_follows_the_seeds_mean_and_is_decided_by_enclosing_points():
    plan = map_plan(TINY, "amplitude=1,2,4,8", "gamma_n=1e3,1e4", seeds=3)
    y = 1e3
    data = [
        (1, y, 7, GRID, -3.0, 0.3, 0),
        (2, y, 7, GRID, -0.4, 0.3, 0),
        (4, y, 7, GRID, 0.3, 0.3, 0),
        (8, y, 7, GRID, 5.0, 0.3, 0),
        (2, y, 8, "seeds", -0.5, 0.3, 0),
        (2, y, 9, "seeds", -0.3, 0.3, 0),
        (4, y, 8, "seeds", -0.6, 0.3, 0),
        (4, y, 9, "seeds", 0.0, 0.3, 0),
        (8, y, 8, "seeds-2", 4.0, 0.3, 0),
        (8, y, 9, "seeds-2", 6.0, 0.3, 0),
    ]
    rec = [b for b in bnd.boundaries(plan, _rows(plan, data)) if b["kind"] == "wall_flow" and b["along"] == "x"]
    # the seeds' mean: −3 (1), −0.4 ± 0.17 (2), −0.1 (4), +5 (8): one sign change, between 4 and 8 (not the spec
    # seed's 2 … 4); its end 4 is undecided, but 2 is: decided, enclosed by the decided points 2 … 8
    assert [(b["lo"], b["hi"], b["direction"]) for b in rec] == [(4, 8, "-+")]
    b = rec[0]
    assert b["value"] == pytest.approx(math.exp(math.log(4) + 0.1 / 5.1 * math.log(2)))
    assert b["decided"] is True and b["ends_decided"] is False and (b["outer_lo"], b["outer_hi"]) == (2, 8)
    # each seed's own crossing on the line, nearest the mean's: seed 7 between 2 and 4, seed 8 between 4 and 8,
    # seed 9 has u = 0 at 4 (no sign change through zero) → between 2 and 8 is not counted: 2 of 3 seeds
    own7 = bnd.crossing(2, -0.4, 4, 0.3, log=True)
    own8 = bnd.crossing(4, -0.6, 8, 4.0, log=True)
    assert (b["value_min"], b["value_max"]) == (pytest.approx(own7), pytest.approx(own8))
    assert b["n_seeds"] == 3 and b["n_seeds_crossing"] == 2
    lo, hi = b["value_2se_lo"], b["value_2se_hi"]
    assert lo < b["value"] < hi
    # the ± 2 SE of the crossing: σ_t² = (u1² s0² + u0² s1²)/(u0 − u1)⁴ in log x
    m4, s4 = -0.1, max(0.3 * math.sqrt(3) / 3, np.std([0.3, -0.6, 0.0], ddof=1) / math.sqrt(3))
    m8, s8 = 5.0, max(0.3 * math.sqrt(3) / 3, np.std([5.0, 4.0, 6.0], ddof=1) / math.sqrt(3))
    st = math.sqrt(m8**2 * s4**2 + m4**2 * s8**2) / (m4 - m8) ** 2
    assert math.log(hi / lo) == pytest.approx(4 * st * math.log(2))
    assert b["Gamma_2se_lo"] == pytest.approx(lo * (20 * math.pi) ** 2 / G)


def test_a_seeds_own_crossing_counts_for_the_mean_crossing_nearest_it():
    plan = map_plan(TINY, "amplitude=1,2,4,8,16", "gamma_n=1e3,1e4", seeds=2)
    y = 1e3
    data = [
        (1, y, 7, GRID, 1.0, 0.3, 0),
        (2, y, 7, GRID, -1.0, 0.3, 0),
        (4, y, 7, GRID, -1.0, 0.3, 0),
        (8, y, 7, GRID, 1.0, 0.3, 0),
        (16, y, 7, GRID, 2.0, 0.3, 0),
        (4, y, 8, "seeds", -1.0, 0.3, 0),
        (8, y, 8, "seeds", 1.0, 0.3, 0),
    ]
    rec = [b for b in bnd.boundaries(plan, _rows(plan, data)) if b["kind"] == "wall_flow" and b["along"] == "x"]
    # the mean crosses between 1 and 2 and between 4 and 8; seed 8's only crossing (4 … 8) belongs to the second
    assert [(b["lo"], b["hi"], b["n_seeds_crossing"]) for b in rec] == [(1, 2, 1), (4, 8, 2)]
    assert rec[0]["value_min"] == rec[0]["value_max"] == pytest.approx(2**0.5)


def test_crossing_2se_against_sampling():
    rng = np.random.default_rng(5)
    u0, s0, u1, s1 = -1.0, 0.1, 3.0, 0.25
    lo, hi = bnd.crossing_2se(2.0, u0, s0, 6.0, u1, s1, log=False)
    a, b = u0 + s0 * rng.standard_normal(200_000), u1 + s1 * rng.standard_normal(200_000)
    xs = 2.0 + a / (a - b) * 4.0
    assert (hi - lo) / 4 == pytest.approx(np.std(xs), rel=0.02)  # first order: good for small SEs
    assert (lo + hi) / 2 == pytest.approx(bnd.crossing(2.0, u0, 6.0, u1, log=False))


def test_a_sign_change_among_undecided_points_is_not_decided():
    plan = map_plan(TINY, "amplitude=1,2,4,8,16", "gamma_n=1e3,1e4")
    y = 1e3
    # decided −2 at 1, then noise −0.1, +0.1, −0.1 and a decided +3 at 16: three sign changes between them
    data = [
        (1, y, 7, GRID, -2.0, 0.3, 0),
        (2, y, 7, GRID, -0.1, 0.3, 0),
        (4, y, 7, GRID, 0.1, 0.3, 0),
        (8, y, 7, GRID, -0.1, 0.3, 0),
        (16, y, 7, GRID, 3.0, 0.3, 0),
    ]
    rec = [b for b in bnd.boundaries(plan, _rows(plan, data)) if b["kind"] == "wall_flow" and b["along"] == "x"]
    assert [(b["lo"], b["decided"]) for b in rec] == [(2, False), (4, False), (8, False)]
    data[3] = (8, y, 7, GRID, 0.2, 0.3, 0)  # one sign change left (2 … 4), enclosed by the decided 1 and 16
    rec = [b for b in bnd.boundaries(plan, _rows(plan, data)) if b["kind"] == "wall_flow" and b["along"] == "x"]
    assert [(b["lo"], b["decided"], b["outer_lo"], b["outer_hi"]) for b in rec] == [(2, True, 1, 16)]


def test_zero_line_of_a_synthetic_field_lies_on_the_known_boundary():
    # u = ln x − ln x0(y) with ln x0 = a + b ln y: linear in (log x, log y), so the interpolated line is exact
    xs = np.array([0.5, 1, 2, 4, 8, 16])
    ys = np.array([1e2, 3e2, 1e3, 3e3, 1e4])

    def x0(y):
        return 0.8 * (y / 1e2) ** 0.35

    u = np.log(xs[None, :]) - np.log(x0(ys[:, None]))
    u[0, 5] = np.nan  # a missing point far from the line changes nothing
    lines = bnd.zero_line(xs, ys, u, log_x=True, log_y=True)
    assert len(lines) == 1 and len(lines[0]) >= len(ys)
    seg = lines[0]
    np.testing.assert_allclose(seg[:, 0], x0(seg[:, 1]), rtol=1e-9)
    assert seg[:, 1].min() == pytest.approx(1e2) and seg[:, 1].max() == pytest.approx(1e4)
    # on linear axes a linear field: u = x − (2 + y/2)
    xl, yl = np.linspace(0, 10, 6), np.linspace(0, 8, 5)
    seg = bnd.zero_line(xl, yl, xl[None, :] - (2 + yl[:, None] / 2))[0]
    np.testing.assert_allclose(seg[:, 0], 2 + seg[:, 1] / 2, atol=1e-12)


def _error(capsys, args, *needles):
    rc = main(["map", *args, "--no-progress"])
    out, err = capsys.readouterr()
    assert rc == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("shakerdeck: error:"), err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--x", "frobnicate=1,2", "--y", "gamma_n=1e3,1e4"], ["--x frobnicate=1,2", "unknown spec field"]),
        (["--x", "amplitude=1,-2", "--y", "gamma_n=1e3,1e4"], ["amplitude", "must be > 0"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,glass"], ["gamma_n = glass", "must be a number"]),
        (["--x", "amplitude=1", "--y", "gamma_n=1e3,1e4"], ["--x amplitude=1", "the x axis needs at least two values"]),
        (["--x", "amplitude=1,2", "--y", "amplitude=3,4"], ["--y amplitude=3,4", "same key"]),
        (["--x", "gamma=4,-1", "--y", "gamma_n=1e3,1e4"], ["--x gamma=4,-1", "must be a number > 0"]),
        (["--x", "gamma=4,8", "--y", "gamma_n=1e3,1e4", "--hold", "gamma"], ["--hold gamma", "it is the axis"]),
        (["--x", "gamma=4,8", "--y", "frequency=5,10", "--hold", "amplitude"], ["--hold amplitude", "both axes"]),
        (["--x", "mu=0.1,0.2", "--y", "gamma_n=1e3,1e4", "--hold", "frequency"], ["--hold frequency", "drop --hold"]),
        (["--x", "gamma=4,8", "--y", "gamma_n=1e3,1e4", "--hold", "mass"], ["--hold mass", "amplitude, frequency"]),
        (["--x", "seed=1,2", "--y", "gamma_n=1e3,1e4"], ["--x seed=1,2", "--seeds"]),
        (["--x", "walls.bottom=rough,smooth", "--y", "gamma_n=1e3,1e4", "--refine", "1"], ["--refine 1", "numeric"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--seeds", "0"], ["--seeds 0", "at least 1"]),
        (
            ["--x", "average_cycles=2,4", "--y", "gamma_n=1e3,1e4", "--refine", "2"],
            ["--refine 2", "cannot be bisected", "integer"],
        ),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--phases", "4"], ["--phases 4", "snapshots_per_cycle"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--scheduler", "condor"], ["condor", "local"]),
        (["--x", "amplitude=1,2"], ["needs SPEC, --x KEY=VALUES and --y"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--at", "mu=0.1,0.2"], ["--at mu=0.1,0.2", "one value"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--at", "amplitude=3"], ["--at amplitude=3", "the axis"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--at", "mu=-1"], ["--at mu=-1", "must be >= 0"]),
        (["--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--refine", "-1"], ["--refine -1", "≥ 0"]),
    ],
)
def test_bad_options_are_one_line_errors_before_anything_is_written(tmp_path, capsys, args, needles):
    _error(capsys, [str(TINY), *args, "-o", str(tmp_path / "map")], *needles)
    assert list(tmp_path.iterdir()) == []


def test_a_folder_of_another_map_is_refused(tmp_path, capsys):
    plan = map_plan(TINY, "amplitude=1,2", "gamma_n=1e3,1e4")
    open_map(plan, str(TINY), tmp_path / "m", progress=False)
    before = sorted(p.name for p in (tmp_path / "m").iterdir())
    _error(
        capsys,
        [str(TINY), "--x", "amplitude=1,3", "--y", "gamma_n=1e3,1e4", "-o", str(tmp_path / "m")],
        "other --x values",
    )
    _error(
        capsys,
        [str(TINY), "--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "--refine", "1", "-o", str(tmp_path / "m")],
        "other --refine values",
    )
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine\n")
    _error(
        capsys,
        [str(TINY), "--x", "amplitude=1,2", "--y", "gamma_n=1e3,1e4", "-o", str(tmp_path / "other")],
        "is not a map folder",
    )
    _error(capsys, ["--collapse", str(tmp_path / "other"), "-o", str(tmp_path / "c")], "not a map folder")
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == before
    assert MapPoint.from_json(json.loads((tmp_path / "m" / "map.json").read_text())["points"][0]).id == "p0000"


def test_failed_grid_points_are_marked_in_the_figure(tmp_path):
    """A failed run (e.g. lost atoms) is a grey cell with a star, not a hole that looks like an unmapped point."""
    from PIL import Image

    from shakerdeck.regime.figure import failed_cells, map_png

    plan = map_plan(TINY, "amplitude=1,2,4", "gamma_n=1e3,1e4")
    xn, yn, seed = plan.x.name, plan.y.name, plan.base_seed
    rows = []
    for j, g in enumerate(plan.y.values):
        for i, a in enumerate(plan.x.values):
            failed = (j, i) in ((0, 2), (1, 2))
            rows.append(
                {
                    xn: a,
                    yn: g,
                    "stage": GRID,
                    "seed": seed,
                    "state": "failed" if failed else "done",
                    "wall_band_uy_both": None if failed else a - 2.0 + j,
                    "wall_band_uy_both_sem": 0.1,
                    "pattern": None if failed else "bulk",
                }
            )
    rows.append({xn: 4.0, yn: 1e3, "stage": "seeds", "seed": seed + 1, "state": "failed"})  # not a grid cell
    assert failed_cells(plan, rows) == [(0, 2), (1, 2)]
    path = map_png(plan, rows, [], tmp_path / "map.png")
    with Image.open(path) as img:
        pixels = np.asarray(img.convert("RGB")).reshape(-1, 3)
    grey = np.all(np.abs(pixels.astype(int) - 204) <= 1, axis=1).sum()  # colour "0.8"
    rows = [r for r in rows if r["state"] == "done"]
    with Image.open(map_png(plan, rows, [], tmp_path / "ok.png")) as img:
        pixels = np.asarray(img.convert("RGB")).reshape(-1, 3)
    assert grey > 1000 and grey > 10 * np.all(np.abs(pixels.astype(int) - 204) <= 1, axis=1).sum()


def test_the_band_width_systematic_of_a_crossing():
    """``map.csv``'s narrow and wide band values give each crossing's ``value_narrow`` / ``value_wide`` (the seeds'
    mean crossing nearest the headline's), ``width_sys`` = half their range in ln A and the total SE."""
    plan = map_plan(TINY, "amplitude=1,2,4,8", "gamma_n=1e3,1e4", seeds=2)
    y = 1e3
    data = [
        (1, y, 7, GRID, -3.0, 0.3, 0),
        (2, y, 7, GRID, -1.0, 0.3, 0),
        (4, y, 7, GRID, 1.0, 0.3, 0),
        (8, y, 7, GRID, 3.0, 0.3, 0),
        (2, y, 8, "seeds", -1.0, 0.3, 0),
        (4, y, 8, "seeds", 1.0, 0.3, 0),
    ]
    rows = _rows(plan, data)
    # narrow band: crosses between 4 and 8 (−0.5 at 4 averaged over both seeds, +1 at 8); wide: between 1 and 2
    narrow = {(1, 7): -4.0, (2, 7): -2.0, (4, 7): -0.2, (8, 7): 1.0, (2, 8): -2.0, (4, 8): -0.8}
    wide = {(1, 7): -0.5, (2, 7): 0.5, (4, 7): 2.0, (8, 7): 4.0, (2, 8): 0.5, (4, 8): 2.0}
    for r in rows:
        r["wall_band_uy_both_narrow"] = narrow[(r["amplitude"], r["seed"])]
        r["wall_band_uy_both_wide"] = wide[(r["amplitude"], r["seed"])]
    b = next(
        b
        for b in bnd.boundaries(plan, rows)
        if b["kind"] == "wall_flow" and b["along"] == "x" and b["fixed_value"] == y
    )
    assert b["value"] == pytest.approx(2**1.5)  # −1 at 2, +1 at 4
    assert b["value_narrow"] == pytest.approx(bnd.crossing(4, -0.5, 8, 1.0, log=True))
    assert b["value_wide"] == pytest.approx(bnd.crossing(1, -0.5, 2, 0.5, log=True))
    logs = [math.log(v) for v in (b["value"], b["value_narrow"], b["value_wide"])]
    assert b["width_sys"] == pytest.approx(0.5 * (max(logs) - min(logs)))
    assert b["value_se_total"] == pytest.approx(math.hypot(b["value_se"], b["width_sys"]))
    # a row without the band-width columns (an older table) has none of them
    for r in rows:
        del r["wall_band_uy_both_narrow"], r["wall_band_uy_both_wide"]
    b = next(
        b
        for b in bnd.boundaries(plan, rows)
        if b["kind"] == "wall_flow" and b["along"] == "x" and b["fixed_value"] == y
    )
    assert b["value_narrow"] is None and b["width_sys"] is None and b["value_se_total"] is None


def test_a_one_seed_map_grows_seeds_but_nothing_else(tmp_path):
    """Rerun with --seeds K, a one-seed map keeps its grid and records K; any other change is still refused, and
    a map whose seeds already grew is refused with its old (one-seed) command."""
    root, grid = open_map(map_plan(TINY, "amplitude=1,2", "gamma_n=1e3"), str(TINY), tmp_path / "m", progress=False)
    before = {p.id: (root / p.id / "manifest.json").read_bytes() for p in grid}
    with pytest.raises(UserError, match=r"other --(seeds|refine)"):
        open_map(map_plan(TINY, "amplitude=1,2", "gamma_n=1e3", seeds=3, refine=1), str(TINY), root, progress=False)
    assert json.loads((root / "map.json").read_text())["seeds"] == 1  # a refused call writes nothing
    again, points = open_map(map_plan(TINY, "amplitude=1,2", "gamma_n=1e3", seeds=3), str(TINY), root, progress=False)
    assert again == root and [p.id for p in points] == [p.id for p in grid]
    assert json.loads((root / "map.json").read_text())["seeds"] == 3
    assert {p.id: (root / p.id / "manifest.json").read_bytes() for p in grid} == before
    with pytest.raises(UserError, match="other --seeds"):
        open_map(map_plan(TINY, "amplitude=1,2", "gamma_n=1e3"), str(TINY), root, progress=False)
