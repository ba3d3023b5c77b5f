"""``kiriskin demo``: run the main job and write the report into a folder.

The main job (``make demo``): every step writes its part of the report into ``out/``.
A step is a function ``step(out_dir: Path) -> list[Path]`` returning the files it
wrote; :data:`STEPS` lists them in order, each imported only when the demo runs (so
importing the CLI stays cheap). Each capability adds its own step here, at the top
floor, which is the only one that knows every other.
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path
from typing import Callable

log = logging.getLogger(__name__)


def _catalogue():
    from kiriskin.report import catalogue_step
    return catalogue_step


def _maps():
    from kiriskin.maps.report import demo_step
    return demo_step


def _lab():
    from kiriskin.lab.report import demo_step
    return demo_step


def _mechanism():
    from kiriskin.mechanism.report import demo_step
    return demo_step


def _fab():
    from kiriskin.fab.report import demo_step
    return demo_step


def _sim():
    from kiriskin.sim.report import demo_step
    return demo_step


def _friction():
    from kiriskin.friction.report import demo_step
    return demo_step


def _locomotion():
    from kiriskin.locomotion.report import demo_step
    return demo_step


def _index():
    from kiriskin.report import index_step
    return index_step


def _index_html():
    from kiriskin.report_html import index_html_step
    return index_html_step


#: The demo's steps in order: (name, a function returning the step function).
STEPS: tuple[tuple[str, Callable[[], Callable[[Path], list[Path]]]], ...] = (
    ("catalogue", _catalogue),
    ("maps", _maps),
    ("lab", _lab),
    ("mechanism", _mechanism),
    ("fab", _fab),
    ("sim", _sim),
    ("friction", _friction),
    ("locomotion", _locomotion),
    ("index", _index),
    ("index.html", _index_html),
)


def run_demo(out_dir: str | Path, steps=STEPS, *, progress: bool = False, lines: bool | None = None) -> list[Path]:
    """Run the steps (default :data:`STEPS`) into ``out_dir``; the files written, in order.
    ``progress``: a tqdm bar over the steps on stderr. ``lines``: a line on stderr as each step
    starts (``None``: when there is no bar and stderr is not a terminal, i.e. a log file)."""
    from tqdm.auto import tqdm

    from kiriskin.figures import pdf_beside

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if lines is None:
        lines = not progress and not sys.stderr.isatty()
    for k, (name, get) in enumerate(tqdm(steps, desc="demo", unit=" steps", disable=not progress, leave=False)):
        func = get()
        start = time.perf_counter()
        if lines:
            print(f"[demo] step {k + 1}/{len(steps)}: {name} ...", file=sys.stderr, flush=True)
        with pdf_beside():  # every figure of the report gets its PDF, which the report links
            files = func(out)
        log.info("%s wrote %d files in %.1f s", name, len(files), time.perf_counter() - start)
        print(f"[demo] {name}: {len(files)} files ({time.perf_counter() - start:.1f} s)", flush=True)
        written.extend(files)
    return written


def register(sub) -> None:
    p = sub.add_parser("demo", help="run the main job: analyse the catalogue, write out/")
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.set_defaults(func=run)


def run(args) -> int:
    from kiriskin.cli._common import progress_enabled

    files = run_demo(args.out, progress=progress_enabled(args), lines=False if getattr(args, "quiet", False) else None)
    print(f"wrote {len(files)} files into {args.out}/")
    return 0
