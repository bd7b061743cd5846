"""``DIR/report.md`` and the self-contained ``DIR/report.html``: the claims table, the figures, the transitions,
the restitution table, the seeds' spread, the cost, versions, the commands that rebuild each figure and the run
folders behind every number, named relative to ``DIR`` (:mod:`.paths`; the spec too, the plugin by its file).
Everything is read from the reproduction's files (:mod:`.readings`); the figures go to ``DIR/figures/``.
"""

from __future__ import annotations

import json
import math
import re
import statistics
from pathlib import Path
from typing import Any

from shakerdeck import __version__
from shakerdeck.campaigns.paths import relative_text, shown
from shakerdeck.fileio import now_iso, write_json_atomic
from shakerdeck.reproduction import claims as claims_mod
from shakerdeck.reproduction import cost, figures, transitions
from shakerdeck.reproduction.document import Block, Bullets, Code, Heading, Image, Para, Table, to_html, to_markdown
from shakerdeck.reproduction.modes import get_mode
from shakerdeck.reproduction.readings import (
    HALF_PERIOD_DIR,
    SWEEPS,
    Reproduction,
    RunReading,
    read_reproduction,
    seed_analysis_dir,
)
from shakerdeck.reproduction.sections import RULES as SECTION_RULES
from shakerdeck.reproduction.verdicts import DISAGREES, INCONCLUSIVE, Verdict

REPORT_MD, REPORT_HTML, FIGURES_DIR, VERDICTS_FILE = "report.md", "report.html", "figures", "verdicts.json"


def _f(v: Any, fmt: str = ".3g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(v, fmt) if isinstance(v, int | float) else str(v)


def _band(f: RunReading, side: str) -> str:
    b = (f.pattern.get("wall_band_uy") or {}).get(side)
    return f"{b['mean']:+.2f} ± {b['sem']:.2f}" if isinstance(b, dict) and b.get("mean") is not None else "–"


def _walls(f: RunReading) -> str:
    wf = f.pattern.get("wall_flow") or {}
    return f"{wf.get('left')}/{wf.get('right')}"


def _header(study: Reproduction) -> list[Block]:
    rec = study.record
    mode = get_mode(rec["mode"])
    blocks: list[Block] = [Heading(1, f"Salueña & Pöschel (1999) reproduced — {mode.name} reproduction")]
    spec = shown(rec["spec_source"], study.outdir) if rec.get("spec_source") else "?"
    blocks.append(
        Para(
            f"Mode --{mode.name}: {mode.summary}. Spec {spec} (as run: spec.toml). Report written "
            f"{now_iso()} by shakerdeck {__version__}. Paths are relative to this report's folder (the "
            "reproduction folder); run the commands below from it."
        )
    )
    items = [
        f"Fig. 2: γ_n = {', '.join(f'{g:g}' for g in mode.fig2)}",
        f"Fig. 3: {len(mode.fig3)} values of γ_n in [{min(mode.fig3):g}, {max(mode.fig3):g}] (log-spaced)",
        f"seeds: {rec.get('seeds')} seed(s) at γ_n = {', '.join(f'{g:g}' for g in mode.seed_gammas)}",
    ]
    for k, v in (study.reductions or {}).items():
        items.append(f"reduced: run.{k} = {v['used']} (the spec says {v['spec']})")
    linked = [f"{name}/{s['point']}" for name in SWEEPS for s in study.states.get(name, []) if s["linked"]]
    if linked:
        items.append(
            f"{len(linked)} point(s) repeat an identical point of an earlier sweep and share its run folder "
            f"(run once): {', '.join(linked)}"
        )
    if mode.name == "quick":
        items.append(
            "a quick reproduction has far fewer averaged cycles and γ_n values than the paper: its "
            "numbers are noisy and its transitions coarse; --full runs the paper's study"
        )
    blocks.append(Bullets(tuple(items)))
    missing = []
    for name in SWEEPS:
        states = study.states.get(name, [])
        counts = {
            s: sum(1 for st in states if st["state"] == s)
            for s in ("done", "running", "pending", "failed", "cancelled")
        }
        undone = len(states) - counts["done"]
        if not states or undone:
            missing.append(f"{name}: {len(states)} points, " + ", ".join(f"{n} {s}" for s, n in counts.items() if n))
    if missing:
        blocks.append(
            Para(
                "INCOMPLETE: not every point has finished; the verdicts below use the finished ones only. "
                "Rerun the same shakerdeck reproduce command to complete it. " + "; ".join(missing)
            )
        )
    return blocks


def _claims(study: Reproduction, judged: list) -> list[Block]:
    rows = tuple((c.name, c.paper, v.value, v.verdict, c.rule) for c, v in judged)
    blocks: list[Block] = [
        Heading(2, "Claims"),
        Table(("claim", "the paper", "measured here", "verdict", "rule"), rows),
    ]
    bad = [(c, v) for c, v in judged if v.verdict == DISAGREES]
    if bad:
        blocks.append(Para("Where these data disagree with the paper:"))
        blocks.append(Bullets(tuple(f"{c.name}: the paper says {c.paper}; here, {v.value}." for c, v in bad)))
    unclear = [c.name for c, v in judged if v.verdict == INCONCLUSIVE]
    if unclear:
        blocks.append(
            Para(
                "Inconclusive (the readings differ between methods or seeds, or data are missing): "
                + ", ".join(unclear)
                + "."
            )
        )
    blocks.append(Para("Run folders and files behind each verdict:"))
    blocks.append(Bullets(tuple(f"{c.name}: {', '.join(v.sources) or '–'}" for c, v in judged)))
    return blocks


def _frame_rows(frames: list[RunReading]) -> tuple[tuple[str, ...], ...]:
    return tuple(
        (
            f"{f.gamma_n:g}",
            str(f.seed),
            f.pattern.get("pattern") or "–",
            _f(f.pattern.get("n_bulk_rolls")),
            _f(f.pattern.get("n_surface_rolls")),
            _walls(f),
            _band(f, "left"),
            _band(f, "right"),
            _f(f.pattern.get("surface_height"), ".1f"),
            _f(f.attrs.get("cycles_averaged"), "g"),
            str(f.rundir),
        )
        for f in frames
    )


FRAME_HEADER = (
    "γ_n",
    "seed",
    "pattern",
    "bulk rolls",
    "surface rolls",
    "wall flow L/R",
    "wall-band u_y left (cm/s)",
    "right (cm/s)",
    "surface (cm)",
    "cycles averaged",
    "run folder",
)


def _fields(frames: list[RunReading]) -> dict:
    import xarray as xr

    out = {}
    for f in frames:
        if f.rundir not in out:
            with xr.open_dataset(f.rundir / "analysis" / "fields.nc") as ds:
                out[f.rundir] = ds.load()
    return out


def _figures(study: Reproduction, figdir: Path) -> list[Block]:
    figdir.mkdir(parents=True, exist_ok=True)
    fig2, fig3 = study.frames.get("fig2", []), study.frames.get("fig3", [])
    fields = _fields(fig2 + fig3)
    blocks: list[Block] = [Heading(2, "Fig. 2: the velocity fields")]
    p = figures.fig2_panels(fig2, figdir / "fig2.png")
    if p:
        blocks.append(Image(p, "Fig. 2: cycle-averaged velocity, γ_n decreasing left to right, top to bottom"))
    blocks.append(Table(FRAME_HEADER, _frame_rows(fig2)) if fig2 else Para("No Fig. 2 run has been analysed yet."))
    blocks.append(Heading(2, "Fig. 2 at the highest γ_n, averaged two ways"))
    if fig2:
        p = figures.averaging_panels(fig2[0], study.half_period, figdir / "averaging.png", HALF_PERIOD_DIR)
        if p:
            blocks.append(Image(p, "period averaging (left) and half-period averaging (right)"))
        if study.half_period is None:
            blocks.append(
                Para(
                    "The half-period analysis (analyze --averaging half-period) is not available: "
                    f"{fig2[0].rundir / HALF_PERIOD_DIR} holds none."
                )
            )
        else:
            blocks.append(Table(FRAME_HEADER, _frame_rows([fig2[0], study.half_period])))
            blocks.append(
                Para(
                    "Rows: period averaging (displacement over one drive period), then half-period "
                    "averaging (displacement between consecutive snapshots, binned at the earlier one)."
                )
            )
    blocks.append(Heading(2, "Fig. 3: sections versus γ_n"))
    lines: dict[str, list[tuple[float, str]]] = {"ux": [], "uy": []}
    for key, panel in (("surface", "ux"), ("wall", "uy")):
        for where, t, _ in transitions.transition_readings(study, key)[:2]:
            if t and t.get("status") == "found":
                lines[panel].append((t["gamma_n"], "--" if "pattern" in where else ":"))
    paper = {"ux": transitions.TRANSITIONS["surface"].paper, "uy": transitions.TRANSITIONS["wall"].paper}
    p = figures.fig3_map(fig3, fields, figdir / "fig3.png", lines, paper)
    if p:
        blocks.append(
            Image(
                p,
                "Fig. 3: displacement per cycle, white positive (right, up), black negative; red "
                "dashed: transitions from pattern.json, red dotted: from the sections; orange: "
                "the paper's transitions (2000, 200); cyan: the free surface",
            )
        )
    else:
        blocks.append(Para("No Fig. 3 run has been analysed yet."))
    blocks.append(Heading(2, "Sections"))
    p = figures.sections_overlay(fig2 or fig3, fields, figdir / "sections.png")
    if p:
        blocks.append(Image(p, "u_x at x = 0.3 L and u_y at x = 0.1 L versus height, one line per γ_n"))
    rows = tuple(
        (
            f"{f.gamma_n:g}",
            str(f.seed),
            f.shades["surface_band"].text(),
            f.shades["subsurface_band"].text(),
            "yes" if f.shades["white_over_black"] else "no",
            f.wall["band"].text(),
            "yes" if f.wall["down"] else "no",
            str(f.bottom["rows"]),
            f.bottom["layer"].text(),
            f.bottom["above"].text(),
            "yes" if f.bottom["different"] else "no",
        )
        for f in fig3
    )
    if rows:
        blocks.append(
            Table(
                (
                    "γ_n",
                    "seed",
                    "u_x top rows (x = 0.3 L)",
                    "u_x rows beneath",
                    "white over black",
                    "u_y bed (x = 0.1 L)",
                    "black (down)",
                    "bottom layer rows",
                    "its u_x",
                    "u_x above it",
                    "moves differently",
                ),
                rows,
            )
        )
    blocks.append(
        Para(
            "How the sections are read (shakerdeck.reproduction.sections): "
            + ", ".join(f"{k} = {v}" for k, v in SECTION_RULES.items())
            + ". A band is white/black when its count-weighted mean exceeds SIG_FACTOR standard errors "
            "(× SEM_INFLATION)."
        )
    )
    return blocks


def _transitions(study: Reproduction) -> list[Block]:
    rows = []
    for key, tr in transitions.TRANSITIONS.items():
        for where, t, sampled in transitions.transition_readings(study, key):
            v = transitions.transition_verdict(t, tr.paper, sampled)
            rows.append((tr.prop, f"{tr.paper:g}", where, transitions.transition_text(t, key), v))
    for key, tr in transitions.TRANSITIONS.items():
        t = (study.transitions.get("fig2") or {}).get(tr.prop)
        rows.append(
            (
                tr.prop,
                f"{tr.paper:g}",
                "fig2 pattern.json",
                transitions.transition_text(t, key),
                "(Fig. 2's sampling, not judged)",
            )
        )
    return [
        Heading(2, "Transitions"),
        Para(
            "Detected two ways: from pattern.json (the sweep analysis's transitions.json: the first point, by "
            "decreasing γ_n, with n_surface_rolls > 0, and the first without downward flow at either wall), "
            "and from the sections as the paper reads its Fig. 3 (white top rows over black ones at x = 0.3 L; "
            "the x = 0.1 L column's u_y no longer significantly negative). The value is the geometric mean of "
            "the two bracketing points."
        ),
        Table(("transition", "paper γ_n", "where", "detected", "verdict"), tuple(rows)),
    ]


def _restitution(study: Reproduction) -> list[Block]:
    res = study.restitution
    if not res:
        return [Heading(2, "Restitution"), Para("restitution.json is missing.")]
    inp = res.get("inputs", {})
    rows = tuple(
        (
            f"{r['gamma_n']:g}",
            r["contact"],
            f"{r['radius']:g}",
            f"{r['eta']['theory_pade']:.2%}",
            f"{r['eta']['theory_series']:.2%}",
            f"{r['eta']['reference']:.2%}",
            f"{r['eta']['lammps']:.2%}",
            f"{r['paper_eta']:.0%}",
            f"{r['contact_time_s'] * 1e3:.3f}",
        )
        for r in res.get("rows", [])
    )
    return [
        Heading(2, "Restitution: η = 1 − ε² at v₀ = A·2πf"),
        Para(
            f"v₀ = {_f(inp.get('v0'), '.4g')} cm/s; {inp.get('shape')} masses, density {inp.get('density')}, "
            f"Y/(1−ν²) = {_f(inp.get('y_reduced'), 'g')}, limit_damping = {inp.get('limit_damping')}, wall_mass "
            f"= {inp.get('wall_mass')}; {res.get('method', '')}. From {study.outdir / 'restitution.json'}."
        ),
        Table(
            (
                "γ_n",
                "contact",
                "radius (cm)",
                "η theory (Padé)",
                "η theory (series)",
                "η reference",
                "η LAMMPS",
                "paper",
                "contact time (ms, LAMMPS)",
            ),
            rows,
        ),
    ]


def _seeds(study: Reproduction) -> list[Block]:
    frames = study.frames.get("seeds", [])
    blocks: list[Block] = [Heading(2, "Seeds")]
    if not frames:
        return [*blocks, Para("No seed run has been analysed yet.")]
    blocks.append(Table(FRAME_HEADER, _frame_rows(frames)))
    items = []
    for g in sorted({f.gamma_n for f in frames}, reverse=True):
        fs = [f for f in frames if math.isclose(f.gamma_n, g)]
        both = [
            b for f in fs if (b := ((f.pattern.get("wall_band_uy") or {}).get("both") or {}).get("mean")) is not None
        ]
        pats = ", ".join(sorted({str(f.pattern.get("pattern")) for f in fs}))
        spread = (
            (
                f"; both wall bands u_y mean {statistics.fmean(both):+.2f} cm/s, spread over seeds "
                f"{min(both):+.2f} … {max(both):+.2f}"
            )
            if both
            else ""
        )
        items.append(f"γ_n = {g:g}: {len(fs)} seed(s), patterns {pats}{spread}")
    blocks.append(Bullets(tuple(items)))
    return blocks


def _surfaces(study: Reproduction) -> list[Block]:
    values: dict[str, list[float]] = {}
    for f in study.distinct():
        hs = dict(f.pattern.get("surface_heights") or {})
        hs.setdefault("half_bulk_packing", f.pattern.get("surface_height"))
        for k, v in hs.items():
            if v is not None:
                values.setdefault(k, []).append(float(v))
    rows = tuple(
        (k, f"{min(v):.1f}", f"{statistics.median(v):.1f}", f"{max(v):.1f}", str(len(v))) for k, v in values.items()
    )
    return [
        Heading(2, "The free surface, by definition"),
        Para(
            "From pattern.json (surface_height = where the column-averaged packing falls to half its bulk "
            "value; the others from its surface_heights where present). The paper puts the surface at y ≈ 60."
        ),
        Table(("definition", "min (cm)", "median (cm)", "max (cm)", "runs"), rows),
    ]


def _cost(study: Reproduction) -> list[Block]:
    rows = []
    everything = {}
    for name in SWEEPS:
        own = [Path(s["rundir"]) for s in study.states.get(name, []) if not s["linked"]]
        costs = [cost.run_cost(d) for d in own]
        everything.update({c.rundir: c for c in costs})
        t = cost.total(costs)
        rows.append(
            (
                name,
                str(t["runs"]),
                f"{t['wall_s']:.1f}",
                f"{t['cpu_s']:.1f}",
                f"{t['periods']:.0f}",
                _f(t["periods_per_s"], ".3g"),
            )
        )
    t = cost.total(everything.values())
    rows.append(
        (
            "all",
            str(t["runs"]),
            f"{t['wall_s']:.1f}",
            f"{t['cpu_s']:.1f}",
            f"{t['periods']:.0f}",
            _f(t["periods_per_s"], ".3g"),
        )
    )
    sessions = study.record.get("sessions") or []
    srows = tuple(
        (
            s.get("started", ""),
            f"{s.get('wall_s', 0):.1f}",
            f"{s.get('cpu_s', 0):.1f}",
            str(s.get("scheduler")),
            str(s.get("np")),
            str(s.get("outcome")),
        )
        for s in sessions
    )
    wall = sum(s.get("wall_s", 0) for s in sessions)
    return [
        Heading(2, "Cost"),
        Para(
            "Per sweep, over the runs it ran itself (linked points count once, in the sweep they link to): "
            "LAMMPS loop wall time and CPU time (× MPI ranks) summed from log.lammps, simulated drive periods "
            "(settling included) and periods per second of loop time."
        ),
        Table(("sweep", "runs", "loop wall (s)", "CPU (s)", "periods", "periods/s"), tuple(rows)),
        Para(
            f"Sessions of shakerdeck reproduce on this folder (wall time {wall:.0f} s in all; CPU of the local "
            "runs, this process included):"
        ),
        Table(("started", "wall (s)", "CPU (s)", "scheduler", "np", "outcome"), srows),
    ]


_PLUGIN_DIR = re.compile(r"\((?:/[^/()]+)+/(?=[^/()]+\.so\))")


def _provenance(study: Reproduction) -> list[Block]:
    versions: dict[str, set[str]] = {}
    seeds = set()
    for f in study.distinct():
        m = f.attrs.get("manifest")
        man = json.loads(m) if isinstance(m, str) else (m or {})
        for k, v in (man.get("versions") or {}).items():
            versions.setdefault(k, set()).add(_PLUGIN_DIR.sub("(", str(v)))  # the plugin's file, not its folder
        if f.seed is not None:
            seeds.add(f.seed)
    d = study.outdir
    mode = study.record["mode"]
    seed_cmds = []
    for seed in sorted({s["seed"] for s in study.states.get("seeds", []) if s["seed"] is not None}):
        dirs = " ".join(str(d / "seeds" / s["point"]) for s in study.states["seeds"] if s["seed"] == seed)
        seed_cmds.append(f"shakerdeck analyze {dirs} -o {seed_analysis_dir(d, seed)}")
    inp = (study.restitution or {}).get("inputs") or {}
    cmds = "\n".join(
        [
            f"# the runs (every sweep resumes where it stopped): shakerdeck reproduce --{mode} -o {d}, or",
            f"shakerdeck submit {d / 'fig2'}; shakerdeck submit {d / 'fig3'}; shakerdeck submit {d / 'seeds'}",
            "# fields.nc, pattern.json, fig2.png, sections.png of each run; sweep.csv, transitions.json, fig3.png:",
            f"shakerdeck analyze {d / 'fig2'}",
            f"shakerdeck analyze {d / 'fig3'}",
            "# the seed sweep, one seed at a time:",
            *seed_cmds,
            "# Fig. 2 at the highest γ_n with half-period averaging: shakerdeck analyze RUNDIR "
            f"--averaging half-period -o RUNDIR/{HALF_PERIOD_DIR}",
            "# a grain-grain restitution row (grain-wall rows: shakerdeck.reproduction.restitution):",
            f"shakerdeck restitution --gamma-n 1e4 --velocity {inp.get('v0', 0):.6g} --radius 1 --shape "
            f"{inp.get('shape', 'sphere')}" + (" --limit-damping" if inp.get("limit_damping") else ""),
            f"# this report and its figures ({d / FIGURES_DIR}), from the files above only:",
            f"shakerdeck reproduce --{mode} -o {d} --report-only",
        ]
    )
    rows = [
        (
            name,
            s["point"],
            _f(s["gamma_n"], "g"),
            str(s["seed"]),
            s["state"],
            s["rundir"] + (" (linked: shared with an identical point)" if s["linked"] else ""),
            s.get("reason") or "",
        )
        for name in SWEEPS
        for s in study.states.get(name, [])
    ]
    return [
        Heading(2, "Versions and seeds"),
        Bullets(
            tuple(
                [f"{k}: {', '.join(sorted(v))}" for k, v in versions.items()]
                + [f"seeds: {', '.join(str(s) for s in sorted(seeds))}"]
            )
        ),
        Heading(2, "Rebuilding the figures"),
        Code(cmds),
        Heading(2, "Run folders"),
        Para(
            "Every point of every sweep; a linked point's folder is a symlink to an identical run of an "
            "earlier sweep (same resolved spec, seed, engine, model and deck template), run once."
        ),
        Table(("sweep", "point", "γ_n", "seed", "state", "run folder", "reason"), tuple(rows)),
    ]


def build(study: Reproduction) -> tuple[list[Block], list[tuple[claims_mod.Claim, Verdict]]]:
    """The report's blocks (figures written to ``DIR/figures``) and the judged claims."""
    judged = claims_mod.judge_all(study)
    blocks = _header(study) + _claims(study, judged) + _figures(study, study.outdir / FIGURES_DIR)
    blocks += _transitions(study) + _restitution(study) + _seeds(study) + _surfaces(study)
    blocks += _cost(study) + _provenance(study)
    return blocks, judged


def write_report(outdir: str | Path) -> dict[str, Path]:
    """Read the reproduction in ``outdir`` and write ``report.md``, ``report.html``, ``verdicts.json``."""
    study = read_reproduction(outdir)
    blocks, judged = build(study)
    d = study.outdir
    paths = {"md": d / REPORT_MD, "html": d / REPORT_HTML, "verdicts": d / VERDICTS_FILE}
    paths["md"].write_text(relative_text(to_markdown(blocks, d), d))
    paths["html"].write_text(relative_text(to_html(blocks, f"shakerdeck reproduction ({study.record['mode']})"), d))
    write_json_atomic(
        paths["verdicts"],
        relative_text(
            {
                "mode": study.record["mode"],
                "written": now_iso(),
                "claims": [
                    {
                        "name": c.name,
                        "paper": c.paper,
                        "rule": c.rule,
                        "value": v.value,
                        "verdict": v.verdict,
                        "sources": list(v.sources),
                    }
                    for c, v in judged
                ],
            },
            d,
        ),
    )
    return paths
