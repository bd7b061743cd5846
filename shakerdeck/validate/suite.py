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
5. the paper's claims: η ≈ 50 % at γ_n = 1e4 and ≈ 5 % at γ_n = 1e3 for v₀ = Aω against the incoming wall.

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

from shakerdeck.reference.integrator import Drive, mass_and_inertia
from shakerdeck.validate.small_system import SmallSystem, open_engine
from shakerdeck.validate.two_body import Collision, collide, sliding_theory

GAMMAS = (1e2, 2e2, 1e3, 2e3, 1e4)
VELOCITIES = (1.0, 10.0, 251.3)
RADII = ((1.0, 1.0), (0.6, 1.4))
TOL_EPS = 2e-4          # ε, LAMMPS vs reference vs Padé at t_c/2000 (both engines reach ~2e-5)
SERIES_V_STAR = 0.3     # the two-term series is compared only up to this v*
TOL_OBLIQUE = 2e-3
TOL_PAPER = 0.25        # the paper's η values carry one significant figure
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


def _row(case: int, quantity: str, lmp: float | None, ref: float | None, th: float | None, tol: float,
         note: str = "", floor: float = 0.0) -> Row:
    d = rel_diff([lmp, ref, th], floor)
    ok = bool(d <= tol and all(v is None or math.isfinite(v) for v in (lmp, ref, th)))
    return Row(case, quantity, lmp, ref, th, d, tol, ok, note)


def _both(c: Collision, faults: Faults):
    return (collide(c, "lammps", faults.get("lammps")), collide(c, "reference", faults.get("reference")))


def case_head_on(faults: Faults, quick: bool) -> list[Row]:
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
        q = (f"eps g_n={g:g} v={v:g} R={radii[0]:g},{radii[1]:g} "
             f"{'limit' if limit else 'literal'}")
        rows.append(_row(1, q, lmp.epsilon, ref.epsilon, theory, tol, f"{note}; v*={th['v_star']:.3f}"))
    return rows


def case_oblique(faults: Faults, quick: bool) -> list[Row]:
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
        values = {"dv_t0": (lmp.v_after[0][1] - vy0, ref.v_after[0][1] - vy0),
                  "omega0": (lmp.omega_after[0][2], ref.omega_after[0][2]),
                  "omega1": (lmp.omega_after[1][2], ref.omega_after[1][2])}
        for key, label in (("dv_t0", "dv_t grain 0"), ("omega0", "omega_z grain 0"),
                           ("omega1", "omega_z grain 1")):
            rows.append(_row(2, f"sliding g_n={g:g} v_n={v_n:g} v_t={v_t:g}: {label}", *values[key], th[key],
                             TOL_OBLIQUE, "theory: shear impulse = mu x normal impulse"))
    # sticking: small tangential speed, viscous shear stops the contact point
    for g in (1e3, 1e4):
        c = Collision(gamma_n=g, v_n=100.0, v_t=5.0, limit_damping=False)
        lmp, ref = _both(c, faults)
        v0 = c.system().v
        rows.append(_row(2, f"sticking g_n={g:g} v_n=100 v_t=5: dv_t grain 0",
                         lmp.v_after[0][1] - v0[0, 1], ref.v_after[0][1] - v0[0, 1], None, TOL_OBLIQUE,
                         "engines only"))
        rows.append(_row(2, f"sticking g_n={g:g} v_n=100 v_t=5: omega_z grain 0", lmp.omega_after[0][2],
                         ref.omega_after[0][2], None, TOL_OBLIQUE, "engines only"))
    return rows


def case_wall(faults: Faults, quick: bool) -> list[Row]:
    """Case 3: a grain hit by a driven wall particle."""
    rows = []
    for g in (1e3, 1e4):
        c = Collision(gamma_n=g, v_n=251.3, wall=True, limit_damping=True, drive_frequency=0.1)
        lmp, ref = _both(c, faults)
        rows.append(_row(3, f"wall eps g_n={g:g} v=251.3 (slow drive)", lmp.epsilon, ref.epsilon,
                         c.theory()["pade"], 1e-3, "Padé, m_eff = m_grain"))
    for wm in ("infinite", "own"):
        c = Collision(gamma_n=1e4, v_n=251.3, v_t=50.0, wall=True, wall_mass=wm, drive_frequency=10.0)
        lmp, ref = _both(c, faults)
        rows.append(_row(3, f"wall A=4 f=10, v_t=50, wall_mass {wm}: grain v_x after",
                         lmp.v_after[1][0], ref.v_after[1][0], None, 1e-3, "engines only"))
        rows.append(_row(3, f"wall A=4 f=10, v_t=50, wall_mass {wm}: grain omega_z after",
                         lmp.omega_after[1][2], ref.omega_after[1][2], None, 1e-3, "engines only"))
    return rows


def small_box(n_grains: int = 50, width: float = 20.0, seed: int = 7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (n, 3), radii and wall flags of a generated container (``shakerdeck.deck.geometry``)."""
    from shakerdeck.deck import geometry
    from shakerdeck.spec.schema import spec_from_dict

    spec = spec_from_dict({"system": {"n_grains": n_grains, "width": width}, "run": {"seed": seed}})
    conf = geometry.build(spec, seed=seed)
    x = np.column_stack([conf.x, conf.y, np.zeros(len(conf.x))])
    return x, np.asarray(conf.radius, float), np.asarray(conf.is_wall, bool)


V_RUNAWAY = 1e4  # cm/s: forty times the drive velocity; beyond it a run has blown up


def run_checked(runner, nsteps: int, chunk: int = 500) -> None:
    """Advance ``runner`` by ``nsteps`` in chunks, stopping with RuntimeError if the grains run away."""
    done = 0
    while done < nsteps:
        k = min(chunk, nsteps - done)
        runner.run(k)
        done += k
        v = runner.velocities
        if not np.all(np.isfinite(v)) or float(np.max(np.abs(v))) > V_RUNAWAY:
            raise RuntimeError(f"{type(runner).__name__}: grains ran away (|v| > {V_RUNAWAY:g} cm/s) "
                               f"at step {runner.step}")


def _shaken(x, radius, is_wall, dt, amplitude, gamma_n=1e4) -> SmallSystem:
    return SmallSystem(x=x, v=np.zeros_like(x), radius=radius, is_wall=is_wall, dt=dt, gravity=981.0,
                       B=gamma_n / 1e8, drive=Drive(amplitude, 10.0))


def _statistics(system: SmallSystem, engine: str, fault, settle_cycles: int, cycles: int,
                samples_per_cycle: int = 20, drive: tuple[float, float] | None = None) -> dict[str, float]:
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


def _stat_rows(stats: dict, label: str, floor: float) -> list[Row]:
    rows = []
    for key, what in (("ke", "mean grain kinetic energy (erg)"), ("height", "mean grain height (cm)")):
        lv, rv = stats["lammps"][key], stats["reference"][key]
        err = math.hypot(stats["lammps"][key + "_err"], stats["reference"][key + "_err"]) / abs(rv)
        tol = max(floor, 3.0 * err)
        rows.append(_row(4, f"{label}: {what}", lv, rv, None, tol,
                         f"tolerance max({floor:.0%}, 3 sigma); sigma = {err:.3f} from 5 block averages"))
    return rows


def case_shaken(faults: Faults, quick: bool) -> list[Row]:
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
        rows.append(Row(4, f"50 grains, A=4 f=10: max |x_L - x_R| at t={t_end} s, dt={dt:.4g} s", None, None,
                        None, d, 0.5, bool(math.isfinite(d) and d <= 0.5), "cm (absolute); from rest"))
    order = float(np.polyfit(np.log(dts), np.log(np.maximum(diffs, 1e-300)), 1)[0])
    ok = bool(math.isfinite(order) and order >= 0.7 and all(b < a for a, b in itertools.pairwise(diffs)))
    rows.append(Row(4, "trajectory difference vs dt: fitted order (expect 1: LAMMPS's velocity Verlet with "
                    "velocity-dependent forces)", None, None, 1.0, order, 0.7, ok,
                    "pass: differences shrink monotonically and order >= 0.7"))
    # statistics: at t_c/50 LAMMPS's velocity Verlet (damping from half-step velocities, first order) lifts the
    # 50-grain bed by about 5 %, so the comparison runs at dt0/2 (quick) or dt0/4 (full)
    cycles, k = (40, 2) if quick else (200, 4)
    s = _shaken(x, radius, is_wall, dt0 / k, 1.0)
    stats = {e: _statistics(s, e, faults.get(e), 2, cycles) for e in ("lammps", "reference")}
    rows += _stat_rows(stats, f"50 grains, A=1 f=10, dt={dt0 / k:.3g}, {cycles} cycles", 0.05)
    if not quick:
        rows += _paper_system(faults)
    return rows


def _paper_system(faults: Faults) -> list[Row]:
    """The paper's 1000 grains: settle 0.5 s with the walls at rest, then shake 5 cycles; same statistics."""
    x, radius, is_wall = small_box(1000, 100.0, seed=1)
    s = _shaken(x, radius, is_wall, 1.6835016835016837e-05, 4.0)
    s.drive = None
    stats = {e: _statistics(s, e, faults.get(e), 5, 5, samples_per_cycle=10, drive=(4.0, 10.0))
             for e in ("lammps", "reference")}
    lv, rv = stats["lammps"]["settled_height"], stats["reference"]["settled_height"]
    rows = [_row(4, "1000 grains settled 0.5 s (walls at rest): mean grain height (cm)", lv, rv, None, 0.02)]
    rows += _stat_rows(stats, "1000 grains, then A=4 f=10, 5 cycles from the start of shaking", 0.10)
    return rows


def case_paper(faults: Faults, quick: bool) -> list[Row]:
    """Case 5: the paper's η ≈ 50 % (γ_n = 1e4) and ≈ 5 % (γ_n = 1e3) at v₀ = Aω."""
    rows = []
    v0 = 4.0 * 2.0 * math.pi * 10.0
    for g, claim in ((1e4, 0.5), (1e3, 0.05)):
        c = Collision(gamma_n=g, v_n=v0, radii=(1.0, 1.0), wall=True, limit_damping=False, drive_frequency=0.1)
        lmp, ref = _both(c, faults)
        m, _ = mass_and_inertia(np.array([1.0]), 2.0, "sphere")
        ell = (m[0] / 3.0 / (math.sqrt(c.r_eff) * c.B * g)) ** 2
        eq5 = 1.78 * (1.5 * c.B * v0 / ell) ** 0.2
        rows.append(_row(5, f"eta g_n={g:g} v0=A*omega={v0:.1f}, grain R=1 vs wall particle R=1", lmp.eta,
                         ref.eta, claim, TOL_PAPER,
                         f"theory = paper's claim; its eq. (5) gives {eq5:.3f}; literal eq. (1), "
                         "sphere mass, m_eff = m_grain"))
    return rows


CASES: dict[int, tuple[str, Callable[[Faults, bool], list[Row]]]] = {
    1: ("head-on restitution", case_head_on),
    2: ("oblique collisions", case_oblique),
    3: ("grain on driven wall particle", case_wall),
    4: ("shaken system", case_shaken),
    5: ("paper's claims", case_paper),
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
        return {"passed": self.passed, "quick": self.quick, "seconds": self.seconds, "faults": self.faults,
                "failed_cases": sorted(self.failed_cases()), "rows": [asdict(r) for r in self.rows]}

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
        body = [(str(r.case), r.quantity, f(r.lammps), f(r.reference), f(r.theory), f"{r.rel_diff:.2e}",
                 f"{r.tolerance:.2e}", "PASS" if r.passed else "FAIL") for r in self.rows]
        widths = [max(len(x[i]) for x in [head, *body]) for i in range(len(head))]
        lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True))]
        lines.append("  ".join("-" * w for w in widths))
        lines += ["  ".join(c.ljust(w) for c, w in zip(b, widths, strict=True)) for b in body]
        n_fail = sum(not r.passed for r in self.rows)
        lines.append(f"{len(self.rows)} checks, {n_fail} FAIL, {self.seconds:.1f} s"
                     + (f", faults injected: {self.faults}" if self.faults else ""))
        return "\n".join(lines)


def run_suite(quick: bool = True, cases: Sequence[int] | None = None, faults: Faults | None = None,
              progress: Callable[[str], None] | None = None) -> Report:
    """Run the cross-check cases (all by default) and return the report.

    Parameters
    ----------
    quick
        Keep the suite under a minute (shorter averages, no paper-sized system).
    cases
        Case numbers to run (1-5).
    faults
        ``{"reference"|"lammps": {"B"|"gamma_s"|"mu"|"y_reduced"|"gravity": factor}}`` multiplies those
        parameters for that engine only (the plugin rejects negative B, gamma_s, mu).
    progress
        Called with each case's title before it runs.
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
            rows += fn(faults, quick)
        except (RuntimeError, FloatingPointError) as exc:
            rows.append(Row(c, f"{title}: run failed", None, None, None, math.inf, 0.0, False, str(exc)[:200]))
    return Report(rows=rows, quick=quick, seconds=time.perf_counter() - t0, faults=faults)

