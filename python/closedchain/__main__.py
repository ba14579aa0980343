"""``python -m closedchain``: tools of the Python package.

    python -m closedchain plot RUN.mcap [-o RUN.png] [--at T] [--frame-output FRAME.png] [--dpi N]
    python -m closedchain view RUN.mcap [-o RUN.html] [--fps N] [--mesh-dir DIR]

reads a log (``closedchain simulate`` or ``simulate(..., log=)``) with :func:`read_log`, writes
the overview of :func:`closedchain.plot` to ``-o`` (default ``RUN.png``) and the 3-D view of
:func:`closedchain.plot_frame` at time ``--at`` (default: the last sample) to
``--frame-output`` (default ``RUN_frame.png``, next to ``-o``). Renders with Agg (no display).

An unfinished log (its writer was killed) is plotted from the samples its complete chunks hold,
and a line on stderr says so (``log is incomplete: N samples recovered up to t = … s``).

``view`` writes the self-contained 3-D replay page of :func:`closedchain.view` (default
``RUN.html``): open it with a double click, no network needed.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import List, Optional


def _plot(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from closedchain._log import LogIncompleteWarning, read_log
    from closedchain.plot import plot, plot_frame

    log = Path(args.log)
    out = Path(args.output) if args.output else log.with_suffix(".png")
    frame_out = Path(args.frame_output) if args.frame_output else out.with_name(out.stem + "_frame" + out.suffix)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LogIncompleteWarning)
        result = read_log(log)
    if result.incomplete is not None:
        print(f"warning: {log}: {result.incomplete}", file=sys.stderr)
    plot(result).savefig(out, dpi=args.dpi)
    print(f"wrote {out}")
    if result.scenario is None:
        print("no 3-D frame: the scenario could not be rebuilt from the log", file=sys.stderr)
        return 0
    t = float(result.t[-1]) if args.at is None else args.at
    plot_frame(result, t).savefig(frame_out, dpi=args.dpi)
    print(f"wrote {frame_out} (t = {t:g} s)")
    return 0


def _view(args: argparse.Namespace) -> int:
    from closedchain.view import view

    log = Path(args.log)
    out = Path(args.output) if args.output else log.with_suffix(".html")
    v = view(log, fps=args.fps, mesh_dir=args.mesh_dir)
    v.save(out)
    print(f"wrote {out} ({v.frames} frames, {out.stat().st_size / 1e6:.2f} MB)")
    for note in v.notes:
        print(f"note: {note}", file=sys.stderr)
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m closedchain", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("plot", help="plot a run from its MCAP log")
    p.add_argument("log", help="the .mcap file")
    p.add_argument("-o", "--output", help="overview PNG (default: the log's name with .png)")
    p.add_argument("--at", type=float, default=None, help="time of the 3-D frame, s (default: the end)")
    p.add_argument("--frame-output", help="3-D frame PNG (default: <output>_frame.png)")
    p.add_argument("--dpi", type=int, default=100)
    p = sub.add_parser("view", help="write the 3-D replay page (HTML) of a run from its MCAP log")
    p.add_argument("log", help="the .mcap file")
    p.add_argument("-o", "--output", help="the page (default: the log's name with .html)")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second of the replay (default 30)")
    p.add_argument("--mesh-dir", default=None, help="folder of the URDFs' mesh files, if they have any")
    args = parser.parse_args(argv)
    try:
        if args.command == "plot":
            return _plot(args)
        if args.command == "view":
            return _view(args)
    except (OSError, ValueError, ImportError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 2  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
