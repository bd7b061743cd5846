"""``shakerdeck plugin``: where the pair-style plugin is and what it was built for."""

from __future__ import annotations

import argparse

from shakerdeck.plugins import plugin_info, plugin_path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plugin",
        help="show the LAMMPS pair-style plugin (path, style, LAMMPS version)",
        description="Show the compiled gran/hertz/viscoelastic plugin. In a hand-written deck: "
        "plugin load $(shakerdeck plugin --path)",
    )
    p.add_argument("--path", action="store_true", help="print only the absolute path of the .so")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.path:
        print(plugin_path())
        return 0
    info = plugin_info()
    print(f"path:     {info['path']}")
    print(f"style:    pair_style {info['style']}")
    print(f"built for LAMMPS {info['lammps_version']}")
    return 0
