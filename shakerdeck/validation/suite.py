"""Cross-checks of LAMMPS (plugin) against the in-house reference integrator and against theory.

Cases (``shakerdeck validate``):

1. head-on ε for γ_n ∈ {1e2, 2e2, 1e3, 2e3, 1e4} × v ∈ {1, 10, 251.3} cm/s, equal and unequal radii, with and
   without ``limit_damping``; theory: the Padé form where the contact ends when the force vanishes
   (``limit_damping``), the series where v* ≤ 0.3 for the literal eq. (1);
2. oblique collisions: tangential velocity change and spins when sliding (theory: the shear impulse is μ times
   the normal one) and when sticking (engines only);
3. a grain hit by a driven wall particle: ε (slow drive, theory Padé with m_eff = m_grain) and, at the paper's
   drive, rebound velocity and spin for ``wall_mass`` infinite and own;
4. a small shaken system (50 grains): trajectories agree over a short time and their difference shrinks with
   dt; mean kinetic energy and bed height over many cycles agree (the full suite adds the paper's 1000 grains);
5. the paper's claims: η ≈ 50 % at γ_n = 1e4 and ≈ 5 % at γ_n = 1e3 for v₀ = Aω against the incoming wall;
6. spin relaxation (:mod:`shakerdeck.validation.spin`): a grain held by z = 1…6 fixed contacts relaxes its slip at
   the paper's automatic step in both engines (the reference with its automatic sub-steps), to the theory's rate
   in the reference;
7. spin chatter: a settled 50-grain bed watched step by step in both engines shows no period-2 oscillation of ω;
8. 3D (:mod:`shakerdeck.validation.threed`): a head-on collision along a skew normal (ε against the Padé form), an
   oblique one with spins about all three axes and a grain thrown at the front plate (velocities and spin vectors
   after, engine against engine; ε against the theory), a grain held by 12 contacts relaxing its tilted spin
   (the rate (2/3) z γ_s m R²/I), a few grains thrown between smooth or periodic plates (50 ms), and the 3D slab
   of a spec (``spec``; default the tiny spec with rough plates) shaken from rest for 10 ms at the deck step and
   at half of it: trajectories agree and their difference shrinks with dt.

Every row carries the LAMMPS, reference and theory values it compares, the measured relative difference (the
largest over the pairs it has) and its tolerance. ``faults`` multiplies physical parameters seen by one engine
(e.g. ``{"reference": {"B": -1.0}}`` flips the sign of the damping force), so that tests can show the suite
fails when a force is wrong.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field

import numpy as np

from shakerdeck.reference.integrator import WallDrive, mass_and_inertia
from shakerdeck.validation.small_system import SmallSystem, open_engine, run_checked, small_box
from shakerdeck.validation.two_body import Collision, collide, sliding_theory

GAMMAS = (1e2, 2e2, 1e3, 2e3, 1e4)
VELOCITIES = (1.0, 10.0, 251.3)
RADII = ((1.0, 1.0), (0.6, 1.4))
TOL_EPS = 2e-4  # ε, LAMMPS vs reference vs Padé at t_c/2000 (both engines reach ~2e-5)
SERIES_V_STAR = 0.3  # the two-term series is compared only up to this v*
TOL_OBLIQUE = 2e-3
TOL_PAPER = 0.25  # the paper's η values carry one significant figure
Faults = dict[str, dict[str, float]]


@dataclass
class Row:
    """One compared quantity."""

    case: int
    quantity: str
    lammps: float | None
    reference: float | None
    theory: float | None
    rel_diff: float
    tolerance: float
    passed: bool
    note: str = ""


def rel_diff(values: Sequence[float | None], floor: float = 0.0) -> float:
    """Largest |a − b| / max(|b|, floor) over all pairs of the given values (``None`` skipped)."""
    vals = [float(v) for v in values if v is not None]
    worst = 0.0
    for a, b in itertools.combinations(vals, 2):
        den = max(abs(a), abs(b), floor)
        d = abs(a - b) / den if den > 0 else abs(a - b)
        worst = max(worst, d if math.isfinite(d) else math.inf)
    return worst


def _row(
    case: int,
    quantity: str,
    lmp: float | None,
    ref: float | None,
    th: float | None,
    tol: float,
    note: str = "",
    floor: float = 0.0,
) -> Row:
    d = rel_diff([lmp, ref, th], floor)
    ok = bool(d <= tol and all(v is None or math.isfinite(v) for v in (lmp, ref, th)))
    return Row(case, quantity, lmp, ref, th, d, tol, ok, note)


def _both(c: Collision, faults: Faults):
    return (collide(c, "lammps", faults.get("lammps")), collide(c, "reference", faults.get("reference")))


def case_head_on(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 1: ε of head-on collisions, both engines and theory."""
    rows = []
    for g, v, radii, limit in itertools.product(GAMMAS, VELOCITIES, RADII, (True, False)):
        c = Collision(gamma_n=g, v_n=v, radii=radii, limit_damping=limit)
        lmp, ref = _both(c, faults)
        th = c.theory()
        if limit:
            theory, tol, note = th["pade"], TOL_EPS, "Padé"
        elif th["v_star"] <= SERIES_V_STAR:
            # truncation error of the two-term series ~ (β v^{1/5})³ = v*⁶
            theory, note = th["series"], "series"
            tol = max(TOL_EPS, 2.0 * th["v_star"] ** 6)
        else:
            theory, tol, note = None, TOL_EPS, "no theory (v* > 0.3, attraction)"
        q = f"eps g_n={g:g} v={v:g} R={radii[0]:g},{radii[1]:g} {'limit' if limit else 'literal'}"
        rows.append(_row(1, q, lmp.epsilon, ref.epsilon, theory, tol, f"{note}; v*={th['v_star']:.3f}"))
    return rows


def case_oblique(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 2: tangential velocity change and spins, sliding and sticking."""
    rows = []
    # sliding: tangential speed 6 × normal, the contact slides throughout (limit_damping: F_N >= 0); speeds so
    # small that the orbital (centrifugal) term v_t²/d and the turn of the normal during contact are negligible
    v_n, v_t = 1e-4, 6e-4
    for g in (1e3, 1e4):
        c = Collision(gamma_n=g, v_n=v_n, v_t=v_t, limit_damping=True)
        lmp, ref = _both(c, faults)
        th = sliding_theory(c, c.theory()["pade"])
        vy0 = float(c.system().v[0, 1])
        values = {
            "dv_t0": (lmp.v_after[0][1] - vy0, ref.v_after[0][1] - vy0),
            "omega0": (lmp.omega_after[0][2], ref.omega_after[0][2]),
            "omega1": (lmp.omega_after[1][2], ref.omega_after[1][2]),
        }
        for key, label in (("dv_t0", "dv_t grain 0"), ("omega0", "omega_z grain 0"), ("omega1", "omega_z grain 1")):
            rows.append(
                _row(
                    2,
                    f"sliding g_n={g:g} v_n={v_n:g} v_t={v_t:g}: {label}",
                    *values[key],
                    th[key],
                    TOL_OBLIQUE,
                    "theory: shear impulse = mu x normal impulse",
                )
            )
    # sticking: small tangential speed, viscous shear stops the contact point
    for g in (1e3, 1e4):
        c = Collision(gamma_n=g, v_n=100.0, v_t=5.0, limit_damping=False)
        lmp, ref = _both(c, faults)
        v0 = c.system().v
        rows.append(
            _row(
                2,
                f"sticking g_n={g:g} v_n=100 v_t=5: dv_t grain 0",
                lmp.v_after[0][1] - v0[0, 1],
                ref.v_after[0][1] - v0[0, 1],
                None,
                TOL_OBLIQUE,
                "engines only",
            )
        )
        rows.append(
            _row(
                2,
                f"sticking g_n={g:g} v_n=100 v_t=5: omega_z grain 0",
                lmp.omega_after[0][2],
                ref.omega_after[0][2],
                None,
                TOL_OBLIQUE,
                "engines only",
            )
        )
    return rows


def case_wall(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 3: a grain hit by a driven wall particle."""
    rows = []
    for g in (1e3, 1e4):
        c = Collision(gamma_n=g, v_n=251.3, wall=True, limit_damping=True, drive_frequency=0.1)
        lmp, ref = _both(c, faults)
        rows.append(
            _row(
                3,
                f"wall eps g_n={g:g} v=251.3 (slow drive)",
                lmp.epsilon,
                ref.epsilon,
                c.theory()["pade"],
                1e-3,
                "Padé, m_eff = m_grain",
            )
        )
    for wm in ("infinite", "own"):
        c = Collision(gamma_n=1e4, v_n=251.3, v_t=50.0, wall=True, wall_mass=wm, drive_frequency=10.0)
        lmp, ref = _both(c, faults)
        rows.append(
            _row(
                3,
                f"wall A=4 f=10, v_t=50, wall_mass {wm}: grain v_x after",
                lmp.v_after[1][0],
                ref.v_after[1][0],
                None,
                1e-3,
                "engines only",
            )
        )
        rows.append(
            _row(
                3,
                f"wall A=4 f=10, v_t=50, wall_mass {wm}: grain omega_z after",
                lmp.omega_after[1][2],
                ref.omega_after[1][2],
                None,
                1e-3,
                "engines only",
            )
        )
    return rows


def _shaken(x, radius, is_wall, dt, amplitude, gamma_n=1e4) -> SmallSystem:
    return SmallSystem(
        x=x,
        v=np.zeros_like(x),
        radius=radius,
        is_wall=is_wall,
        dt=dt,
        gravity=981.0,
        B=gamma_n / 1e8,
        drive=WallDrive(amplitude, 10.0),
    )


def _statistics(
    system: SmallSystem,
    engine: str,
    fault,
    settle_cycles: int,
    cycles: int,
    samples_per_cycle: int = 20,
    drive: tuple[float, float] | None = None,
) -> dict[str, float]:
    """Mean grain kinetic energy (erg) and mean grain height (cm), with standard errors from 5 blocks.

    With ``drive`` = (A, f) the walls rest during the settling cycles and are shaken afterwards (the mean
    height at the end of settling is returned as ``settled_height``); otherwise ``system.drive`` applies
    throughout.
    """
    g = ~system.is_wall
    m, _ = mass_and_inertia(system.radius, system.density, system.mass_model)
    spc = round(0.1 / system.dt)
    every = max(1, spc // samples_per_cycle)
    r = open_engine(system, engine, fault)
    out = {}
    try:
        run_checked(r, settle_cycles * spc)
        out["settled_height"] = float(np.mean(r.positions[g, 1]))
        if drive is not None:
            r.start_drive(*drive)
        ke, h = [], []
        for _ in range(cycles * samples_per_cycle):
            run_checked(r, every)
            v = r.velocities[g]
            ke.append(0.5 * float(np.sum(m[g] * np.sum(v * v, axis=1))))
            h.append(float(np.mean(r.positions[g, 1])))
    finally:
        r.close()
    for name, a in (("ke", np.array(ke)), ("height", np.array(h))):
        blocks = a[: (len(a) // 5) * 5].reshape(5, -1).mean(axis=1)
        out[name] = float(a.mean())
        out[name + "_err"] = float(blocks.std(ddof=1) / math.sqrt(len(blocks)))
    return out


STAT_ALPHA = 1e-4  # false-failure probability of one ensemble check (two in --quick: 2e-4 per CI run)
STAT_SEEDS_QUICK, STAT_SEEDS_FULL = 8, 12
STAT_FLOOR = 0.02  # relative difference always accepted: the engines' own dt bias (measured, 8 paired seeds:
#                     heights +0.3 +- 0.6 % at dt0/2, +1.2 +- 0.9 % at dt0 = t_c/50; KE -2 +- 4 %, +4 +- 6 %)


def ensemble_row(
    case: int, label: str, lammps: Sequence[float], reference: Sequence[float], floor: float, alpha: float = STAT_ALPHA
) -> Row:
    """A paired-ensemble check: the relative mean difference of LAMMPS from the reference over seeds (each seed's
    two runs start from the same configuration) against max(``floor``, t_crit · SE), t_crit Student's for
    two-sided ``alpha`` and K − 1 degrees of freedom. When the engines agree within ``floor`` the row fails by
    chance with probability at most ``alpha``."""
    from scipy import stats

    lv, rv = np.asarray(lammps, float), np.asarray(reference, float)
    k = len(lv)
    d = (lv - rv) / abs(float(rv.mean()))
    mean, se = float(d.mean()), float(d.std(ddof=1) / math.sqrt(k))
    crit = float(stats.t.ppf(1.0 - alpha / 2.0, k - 1))
    tol = max(floor, crit * se)
    ok = bool(math.isfinite(mean) and abs(mean) <= tol)
    return Row(
        case,
        label,
        float(lv.mean()),
        float(rv.mean()),
        None,
        abs(mean),
        tol,
        ok,
        f"{k} paired seeds: mean rel. difference {mean:+.3%} +- {se:.3%} (SE over seeds); tolerance "
        f"max({floor:.0%}, t({1 - alpha / 2:g}, {k - 1}) = {crit:.2f} x SE): false failure <= {alpha:g}",
    )


def _ensemble_statistics(
    x: np.ndarray,
    radius: np.ndarray,
    is_wall: np.ndarray,
    dt: float,
    amplitude: float,
    faults: Faults,
    seeds: Sequence[int],
    settle_cycles: int,
    cycles: int,
    make=None,
) -> dict[str, dict[str, list[float]]]:
    """Per engine and observable (``ke``, ``height``), the values of the seeds' runs (see :func:`_statistics`)."""
    out: dict[str, dict[str, list[float]]] = {e: {"ke": [], "height": []} for e in ("lammps", "reference")}
    for seed in seeds:
        xs, rs, ws = (x, radius, is_wall) if make is None else make(seed)
        s = _shaken(xs, rs, ws, dt, amplitude)
        for e in out:
            st = _statistics(s, e, faults.get(e), settle_cycles, cycles)
            out[e]["ke"].append(st["ke"])
            out[e]["height"].append(st["height"])
    return out


def _stat_rows(stats: dict, label: str, floor: float) -> list[Row]:
    return [
        ensemble_row(4, f"{label}: {what}", stats["lammps"][key], stats["reference"][key], floor)
        for key, what in (("ke", "mean grain kinetic energy (erg)"), ("height", "mean grain height (cm)"))
    ]


def case_shaken(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 4: a small shaken system; the full suite adds the paper-sized one."""
    rows = []
    x, radius, is_wall = small_box()
    g = ~is_wall
    dt0 = 1.6835016835016837e-05  # t_c/50 of the paper spec (the first round's automatic step; auto is t_c/25 now)
    t_end = 0.03
    diffs, dts = [], []
    for k in (1, 2, 4):
        dt = dt0 / k
        s = _shaken(x, radius, is_wall, dt, 4.0)
        n = round(t_end / dt)
        pos = {}
        for e in ("lammps", "reference"):
            r = open_engine(s, e, faults.get(e))
            try:
                run_checked(r, n)
                pos[e] = r.positions[g]
            finally:
                r.close()
        d = float(np.max(np.linalg.norm(pos["lammps"] - pos["reference"], axis=1)))
        diffs.append(d)
        dts.append(dt)
        rows.append(
            Row(
                4,
                f"50 grains, A=4 f=10: max |x_L - x_R| at t={t_end} s, dt={dt:.4g} s",
                None,
                None,
                None,
                d,
                0.5,
                bool(math.isfinite(d) and d <= 0.5),
                "cm (absolute); from rest",
            )
        )
    order = float(np.polyfit(np.log(dts), np.log(np.maximum(diffs, 1e-300)), 1)[0])
    ok = bool(math.isfinite(order) and order >= 0.7 and all(b < a for a, b in itertools.pairwise(diffs)))
    rows.append(
        Row(
            4,
            "trajectory difference vs dt: fitted order (expect 1: LAMMPS's velocity Verlet with "
            "velocity-dependent forces)",
            None,
            None,
            1.0,
            order,
            0.7,
            ok,
            "pass: differences shrink monotonically and order >= 0.7",
        )
    )
    # statistics of a chaotic bed: an ensemble of initial configurations (seeds of the container), each run by
    # both engines; LAMMPS's velocity Verlet (damping from half-step velocities, first order) lifts the 50-grain
    # bed by +1.2 +- 0.9 % at t_c/50 (+0.3 % at dt0/2), so the comparison runs at dt0/2
    k, cycles = (STAT_SEEDS_QUICK, 10) if quick else (STAT_SEEDS_FULL, 40)
    seeds = range(seed_start, seed_start + k)
    stats = _ensemble_statistics(
        x, radius, is_wall, dt0 / 2, 1.0, faults, list(seeds), 2, cycles, make=lambda seed: small_box(seed=seed)
    )
    rows += _stat_rows(
        stats, f"50 grains, A=1 f=10, dt={dt0 / 2:.3g}, {cycles} cycles x {len(seeds)} seeds", STAT_FLOOR
    )
    if not quick:
        rows += _paper_system(faults, seed_start)
    return rows


def _paper_system(faults: Faults, seed_start: int = 1) -> list[Row]:
    """The paper's 1000 grains, three seeds: settled 0.5 s with the walls at rest (mean height), then shaken 5
    cycles (the same statistics, paired over the seeds)."""
    seeds = range(seed_start, seed_start + 3)
    settled: dict[str, list[float]] = {"lammps": [], "reference": []}
    stats: dict[str, dict[str, list[float]]] = {e: {"ke": [], "height": []} for e in settled}
    for seed in seeds:
        x, radius, is_wall = small_box(1000, 100.0, seed=seed)
        s = _shaken(x, radius, is_wall, 1.6835016835016837e-05, 4.0)
        s.drive = None
        for e in settled:
            st = _statistics(s, e, faults.get(e), 5, 5, samples_per_cycle=10, drive=(4.0, 10.0))
            settled[e].append(st["settled_height"])
            stats[e]["ke"].append(st["ke"])
            stats[e]["height"].append(st["height"])
    rows = [
        ensemble_row(
            4,
            "1000 grains settled 0.5 s (walls at rest): mean grain height (cm)",
            settled["lammps"],
            settled["reference"],
            0.02,
        )
    ]
    rows += _stat_rows(stats, "1000 grains, then A=4 f=10, 5 cycles from the start of shaking", 0.10)
    return rows


def case_paper(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 5: the paper's η ≈ 50 % (γ_n = 1e4) and ≈ 5 % (γ_n = 1e3) at v₀ = Aω."""
    rows = []
    v0 = 4.0 * 2.0 * math.pi * 10.0
    for g, claim in ((1e4, 0.5), (1e3, 0.05)):
        c = Collision(gamma_n=g, v_n=v0, radii=(1.0, 1.0), wall=True, limit_damping=False, drive_frequency=0.1)
        lmp, ref = _both(c, faults)
        m, _ = mass_and_inertia(np.array([1.0]), 2.0, "sphere")
        ell = (m[0] / 3.0 / (math.sqrt(c.r_eff) * c.B * g)) ** 2
        eq5 = 1.78 * (1.5 * c.B * v0 / ell) ** 0.2
        rows.append(
            _row(
                5,
                f"eta g_n={g:g} v0=A*omega={v0:.1f}, grain R=1 vs wall particle R=1",
                lmp.eta,
                ref.eta,
                claim,
                TOL_PAPER,
                f"theory = paper's claim; its eq. (5) gives {eq5:.3f}; literal eq. (1), sphere mass, m_eff = m_grain",
            )
        )
    return rows


PAPER_DT = 3.3670033670033675e-05  # the paper spec's automatic deck step (t_c/25, a whole number per period)
TOL_SPIN_RATIO = 1e-3  # the held grain's slip after 12/λ, relative to its start (exact: 6e-6; z = 1 rolls: 1e-4)
TOL_SPIN_RATE = 0.02  # the reference's fitted relaxation rate against z γ_s m R²/I (Gear: exact to 1e-4)
TOL_CHATTER = 0.005  # fraction of grain-steps with three sign flips of ω in a row (the old step: 0.10)


def case_spin(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 6: a grain held by z = 1…6 contacts relaxes its slip in both engines at the paper's step."""
    from shakerdeck.validation.spin import held_grain

    rows = []
    for z in range(1, 7):
        res = {e: held_grain(z, e, PAPER_DT, fault=faults.get(e)) for e in ("lammps", "reference")}
        worst = max(r.ratio for r in res.values())
        chatter = max(r.sign_flips for r in res.values())
        ok = bool(math.isfinite(worst) and worst <= TOL_SPIN_RATIO and chatter < 3)
        rows.append(
            Row(
                6,
                f"held by z={z}: slip after 12/lambda over slip at start (lambda = "
                f"{res['reference'].rate_theory:.4g} 1/s, dt = {PAPER_DT:.4g} s)",
                res["lammps"].ratio,
                res["reference"].ratio,
                math.exp(-12.0),
                worst,
                TOL_SPIN_RATIO,
                ok,
                f"pass: both below {TOL_SPIN_RATIO:g}, fewer than 3 sign flips in a row (longest: {chatter})",
            )
        )
        if z >= 2:
            ref = res["reference"]
            rows.append(
                _row(
                    6,
                    f"held by z={z}: reference relaxation rate (1/s)",
                    None,
                    ref.rate_fitted,
                    ref.rate_theory,
                    TOL_SPIN_RATE,
                    "theory: z gamma_s m R^2/I",
                )
            )
    return rows


def case_chatter(faults: Faults, quick: bool, seed_start: int = 1) -> list[Row]:
    """Case 7: no period-2 oscillation of the spins in a settled small bed, either engine."""
    from shakerdeck.validation.spin import bed_chatter

    seed = 6 + seed_start  # the container of seed 7 by default
    values = {e: bed_chatter(e, PAPER_DT, seed=seed, fault=faults.get(e)) for e in ("lammps", "reference")}
    worst = max(values.values())
    return [
        Row(
            7,
            f"50-grain bed settled 0.3 s at dt = {PAPER_DT:.4g} s: fraction of grain-steps with three "
            "sign flips of omega in a row",
            values["lammps"],
            values["reference"],
            0.0,
            worst,
            TOL_CHATTER,
            bool(worst <= TOL_CHATTER),
            "each engine's own steps (the reference's Gear sub-steps)",
        )
    ]


TOL_3D_ENGINES = 1e-3  # 3D collisions: engine against engine, relative to the largest component (measured 1e-5)
TOL_3D_FEW = 1e-3  # cm: few grains after 50 ms (measured 2-3e-4)
TOL_3D_SLAB = 0.01  # cm: the spec's slab after 10 ms from rest at the deck step (tiny slab: 1.9e-3)


def case_3d(faults: Faults, quick: bool, seed_start: int = 1, spec=None) -> list[Row]:
    """Case 8: 3D collisions, the front plate, the held grain with a vector spin, a slab from ``spec``."""
    from shakerdeck.validation import threed

    def ratio_row(label: str, lmp: np.ndarray, ref: np.ndarray, note: str) -> Row:
        scale = float(np.abs(ref).max())
        d = float(np.abs(lmp - ref).max() / scale) if scale > 0 else math.inf
        return Row(
            8,
            label,
            float(np.abs(lmp).max()),
            scale,
            None,
            d,
            TOL_3D_ENGINES,
            bool(math.isfinite(d) and d <= TOL_3D_ENGINES),
            note,
        )

    rows = []
    for g, v in ((1e3, 10.0), (1e4, 251.3)):
        res = {
            e: threed.collision_3d(e, g, v, v_t=0.0, spins=((0, 0, 0), (0, 0, 0)), fault=faults.get(e))
            for e in ("lammps", "reference")
        }
        rows.append(
            _row(
                8,
                f"3D head-on eps g_n={g:g} v={v:g} R=1,1.3 along (2,-1,2)/3",
                res["lammps"].epsilon,
                res["reference"].epsilon,
                threed.collision_theory(g, v),
                TOL_EPS,
                "Padé",
            )
        )
    res = {e: threed.collision_3d(e, fault=faults.get(e)) for e in ("lammps", "reference")}
    rows.append(
        ratio_row(
            "3D oblique g_n=1e4 v_n=50 v_t=10, spins on 3 axes: velocities after (cm/s)",
            res["lammps"].v_after,
            res["reference"].v_after,
            "engines only; max |diff| / max |v|",
        )
    )
    rows.append(
        ratio_row(
            "3D oblique: spin vectors after (rad/s)",
            res["lammps"].omega_after,
            res["reference"].omega_after,
            "engines only; max |diff| / max |omega|",
        )
    )
    res = {e: threed.plate_collision(e, fault=faults.get(e)) for e in ("lammps", "reference")}
    rows.append(
        _row(
            8,
            "front plate z=0: eps g_n=1e4 v_n=50 (sliding, spinning grain R=1)",
            res["lammps"].epsilon,
            res["reference"].epsilon,
            threed.collision_theory(1e4, 50.0, (1.0, 1.0), plate=True),
            TOL_EPS,
            "Padé, R_eff = R, m_eff = m",
        )
    )
    rows.append(
        ratio_row(
            "front plate: velocity and spin after",
            np.concatenate([res["lammps"].v_after.ravel(), res["lammps"].omega_after.ravel()]),
            np.concatenate([res["reference"].v_after.ravel(), res["reference"].omega_after.ravel()]),
            "engines only",
        )
    )
    held = {e: threed.held_grain_3d(e, PAPER_DT, fault=faults.get(e)) for e in ("lammps", "reference")}
    worst = max(h["ratio"] for h in held.values())
    rows.append(
        Row(
            8,
            f"held by 12 (icosahedron), spin about (1,2,2)/3: |omega| after 12/lambda over start "
            f"(dt = {PAPER_DT:.4g} s)",
            held["lammps"]["ratio"],
            held["reference"]["ratio"],
            math.exp(-12.0),
            worst,
            TOL_SPIN_RATIO,
            bool(math.isfinite(worst) and worst <= TOL_SPIN_RATIO),
            "pass: both below the tolerance",
        )
    )
    rows.append(
        _row(
            8,
            "held by 12: reference relaxation rate (1/s)",
            None,
            held["reference"]["rate"],
            held["reference"]["rate_theory"],
            TOL_SPIN_RATE,
            "theory: (2/3) z gamma_s m R^2/I",
        )
    )
    for front in ("smooth", "periodic"):
        pos = {e: threed.few_grains(e, front, 0.05, fault=faults.get(e))["x"] for e in ("lammps", "reference")}
        d = pos["lammps"] - pos["reference"]
        if front == "periodic":
            d[:, 2] -= 6.0 * np.round(d[:, 2] / 6.0)
        worst = float(np.abs(d).max())
        rows.append(
            Row(
                8,
                f"6 grains thrown between {front} plates: max |x_L - x_R| after 50 ms",
                None,
                None,
                None,
                worst,
                TOL_3D_FEW,
                bool(math.isfinite(worst) and worst <= TOL_3D_FEW),
                "cm (absolute)",
            )
        )
    diffs = []
    for factor in (1.0, 0.5):
        pos = {
            e: threed.slab_positions(e, spec, 0.01, fault=faults.get(e), dt_factor=factor)
            for e in ("lammps", "reference")
        }
        d = pos["lammps"] - pos["reference"]
        period = threed.slab_system(spec, drive=False).period_z
        if period:
            d[:, 2] -= period * np.round(d[:, 2] / period)
        diffs.append(float(np.abs(d).max()))
    name = "tiny slab" if spec is None else "the spec's slab"
    rows.append(
        Row(
            8,
            f"{name} shaken from rest: max |x_L - x_R| after 10 ms at the deck step",
            None,
            None,
            None,
            diffs[0],
            TOL_3D_SLAB,
            bool(math.isfinite(diffs[0]) and diffs[0] <= TOL_3D_SLAB),
            "cm (absolute)",
        )
    )
    rows.append(
        Row(
            8,
            f"{name}: the same at half the step over at the deck step (first order: 0.5)",
            None,
            None,
            0.5,
            diffs[1] / diffs[0] if diffs[0] > 0 else math.inf,
            0.75,
            bool(diffs[0] > 0 and diffs[1] / diffs[0] <= 0.75),
            "pass: the difference shrinks with dt",
        )
    )
    return rows


CASES: dict[int, tuple[str, Callable[..., list[Row]]]] = {  # (faults, quick, seed_start); case 8 also the spec
    1: ("head-on restitution", case_head_on),
    2: ("oblique collisions", case_oblique),
    3: ("grain on driven wall particle", case_wall),
    4: ("shaken system", case_shaken),
    5: ("paper's claims", case_paper),
    6: ("spin relaxation of a held grain", case_spin),
    7: ("spin chatter in a settled bed", case_chatter),
    8: ("3D: collisions, plates, vector spins, a slab", case_3d),
}


@dataclass
class Report:
    """Result of the suite."""

    rows: list[Row]
    quick: bool
    seconds: float
    faults: Faults = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True if every row passed."""
        return all(r.passed for r in self.rows)

    def failed_cases(self) -> set[int]:
        """Numbers of the cases with at least one FAIL."""
        return {r.case for r in self.rows if not r.passed}

    def as_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "passed": self.passed,
            "quick": self.quick,
            "seconds": self.seconds,
            "faults": self.faults,
            "failed_cases": sorted(self.failed_cases()),
            "rows": [asdict(r) for r in self.rows],
        }

    def to_json(self) -> str:
        """JSON text (non-finite numbers as null)."""

        def clean(o):
            if isinstance(o, float) and not math.isfinite(o):
                return None
            if isinstance(o, dict):
                return {k: clean(v) for k, v in o.items()}
            if isinstance(o, list):
                return [clean(v) for v in o]
            return o

        return json.dumps(clean(self.as_dict()), indent=1)

    def table(self) -> str:
        """Plain-text table."""

        def f(v: float | None) -> str:
            return "-" if v is None else f"{v:.6g}"

        head = ("case", "quantity", "LAMMPS", "reference", "theory", "rel. diff", "tolerance", "result")
        body = [
            (
                str(r.case),
                r.quantity,
                f(r.lammps),
                f(r.reference),
                f(r.theory),
                f"{r.rel_diff:.2e}",
                f"{r.tolerance:.2e}",
                "PASS" if r.passed else "FAIL",
            )
            for r in self.rows
        ]
        widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
        lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
        lines.append("  ".join("-" * w for w in widths))
        lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)) for b in body]
        n_fail = sum(not r.passed for r in self.rows)
        lines.append(
            f"{len(self.rows)} checks, {n_fail} FAIL, {self.seconds:.1f} s"
            + (f", faults injected: {self.faults}" if self.faults else "")
        )
        return "\n".join(lines)


def run_suite(
    quick: bool = True,
    cases: Sequence[int] | None = None,
    faults: Faults | None = None,
    progress: Callable[[str], None] | None = None,
    seed_start: int = 1,
    spec=None,
) -> Report:
    """Run the cross-check cases (all by default) and return the report.

    Parameters
    ----------
    quick
        Keep the suite under a minute (shorter averages, no paper-sized system).
    cases
        Case numbers to run (1-8).
    faults
        ``{"reference"|"lammps": {"B"|"gamma_s"|"mu"|"y_reduced"|"gravity": factor}}`` multiplies those
        parameters for that engine only (the plugin rejects negative B, gamma_s, mu).
    progress
        Called with each case's title before it runs.
    seed_start
        First seed of the ensembles of chaotic systems (cases 4, 7): another start runs every statistical check
        on other initial data.
    spec
        A 3D :class:`~shakerdeck.specification.schema.Spec` whose slab case 8 shakes in both engines (default: the tiny
        spec as a slab).
    """
    faults = faults or {}
    bad = set(faults) - {"reference", "lammps"}
    if bad:
        raise ValueError(f"faults may target 'reference' or 'lammps', not {sorted(bad)}")
    chosen = sorted(CASES) if cases is None else sorted(set(cases))
    for c in chosen:
        if c not in CASES:
            raise ValueError(f"no validation case {c}; cases are {sorted(CASES)}")
    t0 = time.perf_counter()
    rows: list[Row] = []
    for c in chosen:
        title, fn = CASES[c]
        if progress:
            progress(f"case {c}: {title}")
        try:
            rows += fn(faults, quick, seed_start, spec) if c == 8 else fn(faults, quick, seed_start)
        except (RuntimeError, FloatingPointError) as exc:
            rows.append(Row(c, f"{title}: run failed", None, None, None, math.inf, 0.0, False, str(exc)[:200]))
    return Report(rows=rows, quick=quick, seconds=time.perf_counter() - t0, faults=faults)
