"""``shakerdeck movie RUNDIR``: the grains of a run folder's dumps as a GIF, an MP4 or one PNG."""

from __future__ import annotations

import argparse

from shakerdeck.commands._warnings import one_line_warnings


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "movie",
        help="the grains as discs of their true radii, frame by frame (GIF, MP4 or one PNG)",
        description="Draw a run folder's dump frames: grains as discs of their true radii coloured by one "
        "quantity, wall particles grey, the flat walls as lines, all moving with the drive; time and drive "
        "phase in a corner. Reads the movie dump ([run] movie_every in the spec: every atom, e.g. 20 frames "
        "per cycle for a smooth movie) when there is one, else the analysis dump (2 frames per cycle by "
        "default: a stroboscopic movie). GIF always; MP4 needs ffmpeg.",
    )
    p.add_argument("rundir", metavar="RUNDIR", help="run folder with dumps (shakerdeck run)")
    p.add_argument(
        "-o",
        "--output",
        help="movie.gif or movie.mp4 (default RUNDIR/movie.gif); with --frame a .png (default RUNDIR/frame-T.png)",
    )
    p.add_argument(
        "--cycles",
        metavar="A:B",
        help="frames with A <= drive cycles since the shake start < B "
        "(A: or :B leave an end open; default every frame)",
    )
    p.add_argument("--every", type=int, default=1, metavar="K", help="every K-th of those frames (default 1)")
    p.add_argument(
        "--color", default="speed", help="speed, ux, uy (container frame, cm/s; scale ±A ω) or type (default speed)"
    )
    p.add_argument(
        "--frame",
        type=float,
        metavar="T",
        help="write one PNG of the frame nearest to time T (s since the shake start)",
    )
    p.add_argument("--fps", type=float, default=20.0, help="movie frames per second (default 20)")
    p.add_argument("--ymax", type=float, help="top of the view, cm (default three settled bed heights)")
    p.add_argument("--highlight", default="", metavar="ID,...", help="atom ids drawn in magenta (tracers)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _ids(text: str) -> list[int]:
    from shakerdeck.errors import UserError

    try:
        return [int(w) for w in text.split(",") if w.strip()]
    except ValueError:
        raise UserError(f"--highlight must be atom ids separated by commas, e.g. 3,17 (got {text!r})") from None


def run(args: argparse.Namespace) -> int:
    from shakerdeck.animation import make_movie, make_still

    highlight = _ids(args.highlight)
    with one_line_warnings():
        if args.frame is not None:
            if args.cycles is not None or args.every != 1:
                from shakerdeck.errors import UserError

                raise UserError("--frame T writes one picture; leave out --cycles and --every")
            w = make_still(args.rundir, args.frame, args.output, color=args.color, ymax=args.ymax, highlight=highlight)
            print(f"wrote {w.path}: the frame at t = {w.first_time:.6g} s ({w.size[0]}x{w.size[1]} px) from {w.dump}")
            return 0
        w = make_movie(
            args.rundir,
            args.output,
            cycles=args.cycles,
            every=args.every,
            color=args.color,
            fps=args.fps,
            ymax=args.ymax,
            highlight=highlight,
            progress=not args.no_progress,
        )
    kind = "every atom" if w.source == "movie" else "grains only, the analysis dump"
    print(
        f"wrote {w.path}: {w.frames} frames, t = {w.first_time:.6g} to {w.last_time:.6g} s "
        f"({w.size[0]}x{w.size[1]} px, {args.fps:g} fps) from {w.dump} ({kind})"
    )
    return 0
