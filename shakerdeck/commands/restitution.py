"""``shakerdeck restitution``: ε and η of a head-on collision from theory, the reference integrator and LAMMPS."""

from __future__ import annotations

import argparse
import json

from shakerdeck.errors import UserError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "restitution",
        help="coefficient of restitution of a head-on collision: theory, reference integrator, LAMMPS",
        description="Head-on collision of two spheres (or discs) with the paper's contact law, eq. (1): ε from the "
        "Schwager-Pöschel series and Padé form, from the in-house reference integrator and from LAMMPS with the "
        "plugin, and η = 1 - ε² (LAMMPS). The Padé form is for contacts that end when the force vanishes "
        "(--limit-damping); without it eq. (1) is literal (attraction allowed) and ε is slightly lower; the "
        "series holds at small v* only. cgs units.",
    )
    p.add_argument("--gamma-n", type=float, required=True, help="normal damping γ_n = B·Y/(1-ν²)")
    p.add_argument("--velocity", type=float, required=True, help="normal impact speed (relative, cm/s)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--radius", type=float, help="radius of both particles (cm; default 1)")
    g.add_argument("--radii", type=float, nargs=2, metavar=("R1", "R2"), help="the two radii (cm)")
    p.add_argument(
        "--shape",
        choices=("sphere", "disc"),
        default="sphere",
        help="mass model: sphere 4/3 π r³ ρ, I = 2/5 m r²; disc π r² ρ, I = 1/2 m r² (default sphere)",
    )
    p.add_argument("--limit-damping", action="store_true", help="clamp the normal force at >= 0")
    p.add_argument("--y-reduced", type=float, default=1e8, help="Y/(1-ν²) in dyn/cm² (default 1e8)")
    p.add_argument("--density", type=float, default=2.0, help="density in g/cm³ (default 2)")
    p.add_argument(
        "--steps-per-contact",
        type=int,
        default=2000,
        help="time steps per Hertz contact time in both engines (default 2000)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from shakerdeck.validation.two_body import restitution_report

    if args.radii is not None:
        radii = (args.radii[0], args.radii[1])
    else:
        r = 1.0 if args.radius is None else args.radius
        radii = (r, r)
    if args.gamma_n is None or args.velocity is None:
        raise UserError("--gamma-n and --velocity are required")
    rep = restitution_report(
        args.gamma_n,
        args.velocity,
        radii,
        args.shape,
        args.limit_damping,
        args.y_reduced,
        args.density,
        args.steps_per_contact,
    )
    if args.json:
        print(json.dumps(rep, indent=1))
        return 0
    pade_note = "" if rep["limit_damping"] else "  (for limit_damping; literal eq. 1 gives a lower ε)"
    series_note = "" if rep["v_star"] <= 0.3 else "  (v* > 0.3: outside the series' range)"
    print(
        f"head-on {rep['shape']}s, radii {rep['radii'][0]:g}, {rep['radii'][1]:g} cm, density {rep['density']:g}, "
        f"Y/(1-nu^2) = {rep['y_reduced']:g}, gamma_n = {rep['gamma_n']:g} (B = {rep['B']:.4g} s), "
        f"v = {rep['velocity']:g} cm/s, {'limit_damping' if rep['limit_damping'] else 'literal eq. (1)'}"
    )
    print(f"  R_eff = {rep['r_eff']:.4g} cm, m_eff = {rep['m_eff']:.4g} g, v* = {rep['v_star']:.4f}")
    print(f"  epsilon  series    {rep['theory_series']:.6f}{series_note}")
    print(f"  epsilon  Pade      {rep['theory_pade']:.6f}{pade_note}")
    print(f"  epsilon  reference {rep['reference']:.6f}")
    print(f"  epsilon  LAMMPS    {rep['lammps']:.6f}")
    print(f"  eta = 1 - eps^2 (LAMMPS) {rep['eta']:.6f}")
    print(f"  contact time (LAMMPS) {rep['contact_time']:.5g} s; elastic Hertz {rep['contact_time_hertz']:.5g} s")
    return 0
