"""``make screenshots``: the demo's tabs and one replay, rendered by the real Rerun viewer.

The native viewer (``.venv/bin/rerun``) runs under Xvfb with Mesa's software Vulkan
(lavapipe) and ``--screenshot-to``; one PNG per demo tab (exercise, identification,
design, replay) and one of a replay recorded on its own land in ``docs/images/``.

What a machine needs (Debian/Ubuntu): ``apt-get install xvfb mesa-vulkan-drivers``. With
a desktop (``DISPLAY`` set) Xvfb is not needed. Where no display can be had the command
says so and exits 3, writing nothing.

    .venv/bin/python -m tasrobot.screenshots [--out docs/images] [--quick]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

TABS = ("exercise", "identification", "design", "replay")
#: Logical size of the viewer's window (the PNGs are scaled to it).
WINDOW = (1280, 800)
NO_DISPLAY = 3


@dataclass(frozen=True)
class Display:
    """How the viewer gets a screen: a command prefix (Xvfb) or the desktop's own."""

    prefix: tuple[str, ...]
    why: str


def find_display(env: dict[str, str] | None = None) -> Display | None:
    """Xvfb when installed, else the desktop's ``DISPLAY``; ``None`` when neither."""
    env = os.environ if env is None else env
    xvfb_run = shutil.which("xvfb-run", path=env.get("PATH"))
    if xvfb_run:
        # a screen larger than the window, so Xvfb's pointer (at the screen's centre)
        # rests outside it and no plot shows a hover tooltip
        w, h = WINDOW
        screen = f"-screen 0 {2 * w + 200}x{2 * h + 200}x24"
        return Display((xvfb_run, "-a", "-s", screen), "Xvfb")
    if env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"):
        return Display((), "the desktop's display")
    return None


def rerun_binary() -> Path:
    """The viewer the project installs, beside this interpreter."""
    return Path(sys.executable).with_name("rerun")


def render(display: Display, files: list[Path], png: Path, workdir: Path) -> None:
    """Open ``files`` in the native viewer and save what its window shows to ``png``."""
    env = dict(os.environ, XDG_RUNTIME_DIR=str(workdir), RUST_LOG="error")
    cmd = [
        *display.prefix,
        str(rerun_binary()),
        "--new",  # never hand the files to a viewer that is already running
        "--renderer",
        "vulkan",
        "--window-size",
        f"{WINDOW[0]}x{WINDOW[1]}",
        "--screenshot-to",
        str(png),
        *map(str, files),
    ]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    if done.returncode != 0 or not png.exists():
        tail = (done.stderr or done.stdout).strip().splitlines()[-3:]
        raise RuntimeError(f"the viewer made no screenshot ({done.returncode}): {' | '.join(tail)}")
    _shrink(png)


def _shrink(png: Path) -> None:
    """Scale a HiDPI capture down to the window's logical size (keeps the PNGs small)."""
    from PIL import Image

    with Image.open(png) as im:
        small = im.convert("RGB").resize(WINDOW, Image.Resampling.LANCZOS)
    small.save(png, optimize=True)


def record(workdir: Path, quick: bool) -> tuple[Path, list[Path], Path]:
    """The demo's recording, one blueprint per tab, and a replay recorded on its own."""
    from controllers.replay import demo_stage
    from tasrobot.commands.demo import STAGES, record_demo

    rec, _ = record_demo(list(STAGES), quick)
    demo = rec.save(workdir / "demo.rrd")
    blueprints = []
    for tab in TABS:
        path = workdir / f"demo_{tab}.rbl"
        rec.blueprint(active=tab).save(rec.app_id, path)
        blueprints.append(path)
    replay = workdir / "replay.rrd"
    demo_stage(workdir=workdir / "replay", cycles=2 if quick else 3, rrd=replay)
    return demo, blueprints, replay


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="screenshots", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/images"), help="folder for the PNGs")
    p.add_argument("--quick", action="store_true", help="the quick demo (for a first look)")
    args = p.parse_args(argv)
    display = find_display()
    if display is None:
        print(
            "screenshots: no display: install Xvfb and Mesa's Vulkan driver "
            "(apt-get install xvfb mesa-vulkan-drivers) or run on a desktop; nothing written",
            file=sys.stderr,
        )
        return NO_DISPLAY
    if not rerun_binary().exists():
        print(
            f"screenshots: no viewer at {rerun_binary()} (make .venv/.installed)", file=sys.stderr
        )
        return NO_DISPLAY
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="tasrobot-shots-") as tmp:
        work = Path(tmp)
        demo, blueprints, replay = record(work, args.quick)
        jobs = [
            ([demo, bp], args.out / f"demo_{tab}.png")
            for tab, bp in zip(TABS, blueprints, strict=True)
        ]
        jobs.append(([replay], args.out / "replay.png"))
        for files, png in jobs:
            try:
                render(display, files, work / png.name, work)
            except (RuntimeError, subprocess.TimeoutExpired) as exc:
                print(f"screenshots: {png.name}: {exc}", file=sys.stderr)
                return NO_DISPLAY
            shutil.move(work / png.name, png)
            print(f"screenshots: {png} (through {display.why})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
