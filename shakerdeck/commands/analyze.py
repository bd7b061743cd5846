"""``shakerdeck analyze RUNDIR | SWEEPDIR | RUNDIR... | DUMP...``: cycle-averaged fields, rolls, Figs. 2 and 3."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from shakerdeck.commands._warnings import one_line_warnings
from shakerdeck.errors import UserError

if TYPE_CHECKING:
    from shakerdeck.api import Analysis


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "analyze",
        help="cycle-averaged velocity field, convection rolls and pictures of a run, a sweep or dump files",
        description="RUNDIR (has manifest.json): analyse its dump into RUNDIR/analysis (fields.nc, pattern.json, "
        "fig2.png, sections.png). SWEEPDIR (subfolders with manifest.json) or several RUNDIRs: analyse each "
        "and write sweep.csv, transitions.json, fig3.png. --averaging half-period: the paper's half-period "
        "displacements; --phases K: phase-resolved fields at the walls. DUMP files (LAMMPS/LIGGGHTS "
        "`dump custom` with id type x y z): give the drive with --frequency --amplitude --width --timestep.",
    )
    p.add_argument("paths", nargs="+", metavar="PATH", help="run folder, sweep folder, run folders or dump files")
    p.add_argument(
        "-o",
        "--outdir",
        help="output folder (default RUNDIR/analysis, SWEEPDIR/analysis, or 'analysis' next to the first dump)",
    )
    p.add_argument("--frequency", type=float, help="dump files: drive frequency f (Hz)")
    p.add_argument("--amplitude", type=float, help="dump files: drive amplitude A (cm)")
    p.add_argument("--width", type=float, help="dump files: inner container width L (cm)")
    p.add_argument("--timestep", type=float, help="dump files: MD timestep (s); frame time = timestep × step")
    p.add_argument(
        "--grain-types", default="1", help="dump files: atom types of the grains, comma-separated (default 1)"
    )
    p.add_argument(
        "--shake-start-step", type=int, default=0, help="dump files: step at which the drive phase is 0 (default 0)"
    )
    p.add_argument("--x-origin", type=float, default=0.0, help="dump files: x of the left inner wall at rest (cm)")
    p.add_argument("--y-origin", type=float, default=0.0, help="dump files: y of the floor (cm)")
    p.add_argument("--cell", type=float, help="dump files: cell size (cm; default mean grain diameter)")
    p.add_argument(
        "--reader",
        choices=["fast", "mdanalysis"],
        default="fast",
        help="MDAnalysis LAMMPSDUMP reader with numpy-parsed atom lines (fast, default) or MDAnalysis's "
        "stock line-by-line parser (same frames, ≈ 3× slower); text dumps only: a binary dump is read by "
        "shakerdeck's numpy reader",
    )
    p.add_argument(
        "--averaging",
        choices=["period", "half-period"],
        default="period",
        help="period (default): displacement over one drive period, binned at the midpoint; "
        "half-period: displacement between frames half a period apart, binned at the earlier position "
        "(the paper's wording; needs an even number of frames per period)",
    )
    p.add_argument(
        "--phases",
        type=int,
        metavar="K",
        help="also write the phase-resolved analysis in K bins of "
        "the drive phase (phases.nc, phases.json, phases.png); K must divide the frames per period "
        "([run] snapshots_per_cycle); one run folder or dump files only",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _grain_types(text: str) -> list[int]:
    try:
        types = [int(t) for t in text.replace(" ", "").split(",") if t]
    except ValueError as exc:
        raise UserError(f"--grain-types must be integers separated by commas (got {text!r}), e.g. 1,3") from exc
    if not types:
        raise UserError("--grain-types is empty; give e.g. --grain-types 1")
    return types


def run(args: argparse.Namespace) -> int:
    with one_line_warnings():
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from shakerdeck.api import Analysis, analyze

    paths = [Path(p) for p in args.paths]
    drive = {}
    if paths and all(p.exists() and not p.is_dir() for p in paths):  # dump files (devices are refused by name)
        drive = {
            "frequency": args.frequency,
            "amplitude": args.amplitude,
            "width": args.width,
            "timestep": args.timestep,
            "grain_types": _grain_types(args.grain_types),
            "shake_start_step": args.shake_start_step,
            "x_origin": args.x_origin,
            "y_origin": args.y_origin,
            "cell": args.cell,
        }
    out = analyze(
        paths,
        outdir=args.outdir,
        phases=args.phases,
        averaging=args.averaging,
        reader=args.reader,
        progress=not args.no_progress,
        **drive,
    )
    if isinstance(out, Analysis):
        _report(out)
        return 0
    print(f"sweep.csv:        {out.files['csv']}")
    print(f"transitions.json: {out.files['transitions']}")
    print(f"fig3.png:         {out.files['fig3']}")
    return 0


def _report(out: Analysis) -> None:
    res = out.pattern
    walls = res["wall_flow"]
    band = res["wall_band_uy"]
    print(
        f"pattern: {res['pattern']} ({res['n_bulk_rolls']} bulk, {res['n_surface_rolls']} surface rolls; "
        f"wall flow left {walls['left']}, right {walls['right']}; surface at y = {res['surface_height']}; "
        f"{res['averaging']} averaging)"
    )
    obs = res.get("wall_flow_observable")
    n_ph = f" (all {obs['n_phases']} phases of the dump)" if obs else ""
    print(
        f"wall-band u_y{n_ph}: "
        + ", ".join(
            f"{side} {band[side]['mean']:+.3g} ± {band[side]['sem']:.2g} cm/s" for side in ("left", "right", "both")
        )
    )
    if obs and not obs.get("phase_uniform", True):
        print(
            f"note: the dump holds {obs['n_phases']} frames per cycle, so the headline samples those phases only; "
            "dump at least 8 ([run] snapshots_per_cycle) for the phase-uniform value"
        )
    if obs:
        paper = obs["paper_averaging"]
        d = paper["difference"]["both"]
        print(
            f"paper_averaging (phases {', '.join(f'{p:g}' for p in paper['phases'])} of the period): both "
            f"{paper['both']['mean']:+.3g} ± {paper['both']['sem']:.2g} cm/s, minus the headline "
            f"{d['mean']:+.3g} ± {d['sem']:.2g}"
        )
        conv = "; ".join(
            f"K = {c['K']}: {c['both_mean_over_offsets']:+.3g} (spread {c['both_spread']:.2g})"
            for c in obs["convergence"]
        )
        print(f"phase convergence, both walls (mean over phase offsets): {conv}")
        pairs = next((c for c in obs["convergence"] if c["K"] == 2), None)
        if pairs is not None and len(pairs["offsets"]) > 1:
            print(
                "phase pairs (φ, φ + 1/2), both walls: "
                + ", ".join(f"{r['phases'][0]:.4g}: {r['both']['mean']:+.3g}" for r in pairs["offsets"])
            )
        dec = obs["decomposition"]
        print(
            "when the band's displacement happens (count-weighted, sums to the headline × T): "
            + "; ".join(
                f"{side} compression {dec[side]['compression_cm_per_cycle']:+.3g}, expansion "
                f"{dec[side]['expansion_cm_per_cycle']:+.3g} cm per cycle"
                for side in ("left", "right")
            )
        )
        cls = obs["wall_class"]
        print(
            "wall class (fluxes through cuts at 1/4, 1/2, 3/4 depth): "
            + ", ".join(
                f"{side} {cls[side]['class']}" + (f" ({cls[side]['layering']})" if cls[side]["layering"] else "")
                for side in ("left", "right", "both")
            )
        )
    if out.phase_summary is not None:
        for side in ("left", "right"):
            tr = out.phase_summary[side]["transport"]
            print(
                f"{side} wall band transport: compression {tr['compression']:+.3g}, expansion "
                f"{tr['expansion']:+.3g}, total {tr['total']:+.3g} cm per cycle (phases.json: every phase bin "
                "weighted alike)"
            )
    for path in out.files.values():
        print(f"{path.name + ':':14s}{path}")
