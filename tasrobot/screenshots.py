"""``make screenshots``: the demo's tabs and one replay, rendered by the real Rerun viewer.

The native viewer (``.venv/bin/rerun``) runs under Xvfb with Mesa's software Vulkan
(lavapipe), driven through its client: each recording is opened, waited for until loaded,
and captured; one PNG per demo tab (exercise, identification, design, replay) and one of
a replay recorded on its own land in ``docs/images/``.

What a machine needs (Debian/Ubuntu): ``apt-get install xvfb mesa-vulkan-drivers``. With
a desktop (``DISPLAY`` set) Xvfb is not needed. Where no display can be had the command
says so and exits 3, writing nothing.

    .venv/bin/python -m tasrobot.screenshots [--out docs/images] [--quick]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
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
    render_all(display, [(files, png)], workdir)


def render_all(display: Display, jobs: list[tuple[list[Path], Path]], workdir: Path) -> None:
    """Render each ``(files, png)`` job in a native viewer, once it has loaded them.

    Each viewer opens its files (a recording that opens on its tab) under ``display`` on a
    free port, with a home of its own, and is driven through its own client
    (``rerun.experimental.ViewerClient``): wait until nothing is loading, give the views a
    moment to paint, take the screenshot. ``--screenshot-to`` alone took its picture while
    large recordings were still being indexed (legends and plots still empty).
    """
    for files, png in jobs:
        _render_one(display, files, png, workdir)


def _render_one(display: Display, files: list[Path], png: Path, workdir: Path) -> None:
    from rerun.experimental import ViewerClient

    port = _free_port()
    # a home of its own: no layout the viewer kept from an earlier session takes over
    home = workdir / "viewer-home"
    home.mkdir(exist_ok=True)
    env = dict(
        os.environ,
        HOME=str(home),
        XDG_CONFIG_HOME=str(home / ".config"),
        XDG_DATA_HOME=str(home / ".local/share"),
        XDG_CACHE_HOME=str(home / ".cache"),
        XDG_RUNTIME_DIR=str(workdir),
        RUST_LOG="error",
    )
    cmd = [
        *display.prefix,
        str(rerun_binary()),
        "--port",
        str(port),
        "--renderer",
        "vulkan",
        "--window-size",
        f"{WINDOW[0]}x{WINDOW[1]}",
        *map(str, files),
    ]
    log = (workdir / "viewer.log").open("w")
    # a process group of its own: xvfb-run and the rerun wrapper each start a child, and
    # ending only the first process left the viewer itself running
    proc = subprocess.Popen(
        cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
    )
    try:
        client = _connect(ViewerClient, port, proc)
        _wait_loaded(client)
        time.sleep(SETTLE_S)  # let every view query and paint its data
        png.write_bytes(client.take_screenshot())
        _shrink(png)
    finally:
        _end_group(proc)
        log.close()


def _end_group(proc: subprocess.Popen) -> None:
    """Stop ``proc`` and every process it started (its session's process group)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=10)
            break
        except subprocess.TimeoutExpired:
            continue
    deadline = time.monotonic() + 10.0  # the group's last members (the viewer) too
    while time.monotonic() < deadline:
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.1)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)


#: Seconds the views get to paint after the viewer reports everything loaded.
SETTLE_S = 4.0


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _connect(client_cls, port: int, proc: subprocess.Popen, timeout_s: float = 90.0):
    """The viewer's client, once the viewer answers (it starts in a few seconds)."""
    deadline = time.monotonic() + timeout_s
    while True:
        if proc.poll() is not None:
            raise RuntimeError(f"the viewer exited with {proc.returncode} before answering")
        try:
            client = client_cls.connect(f"rerun+http://127.0.0.1:{port}/proxy")
            client.get_state()
            return client
        except Exception as exc:  # the viewer's server is not up yet
            if time.monotonic() > deadline:
                raise RuntimeError(
                    f"the viewer did not answer in {timeout_s:.0f} s: {exc}"
                ) from exc
            time.sleep(1.0)


def _wait_loaded(client, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while client.get_state().loading:
        if time.monotonic() > deadline:
            raise RuntimeError(f"the viewer was still loading after {timeout_s:.0f} s")
        time.sleep(0.5)


def _shrink(png: Path) -> None:
    """Scale a HiDPI capture down to the window's logical size, in a 256-colour palette."""
    from PIL import Image

    with Image.open(png) as im:
        small = im.convert("RGB").resize(WINDOW, Image.Resampling.LANCZOS)
    # the viewer's dark theme has few colours: a 256-colour palette halves the file
    small = small.quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    small.save(png, optimize=True)


def record(workdir: Path, quick: bool) -> tuple[list[Path], Path]:
    """The demo's recording once per tab (opening on it), and a replay recorded on its own."""
    from tasrobot.demo.stages import STAGES, record_demo
    from tasrobot.demo.teach_replay import teach_compile_replay

    rec, _ = record_demo(list(STAGES), quick)
    demos = []
    for tab in TABS:  # one copy per tab, each opening on its tab
        rec.active_tab = tab
        demos.append(rec.save(workdir / f"demo_{tab}.rrd"))
    replay = workdir / "replay.rrd"
    teach_compile_replay(workdir=workdir / "replay", cycles=2 if quick else 3, rrd=replay)
    return demos, replay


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
        demos, replay = record(work, args.quick)
        jobs = [([d], args.out / f"demo_{tab}.png") for tab, d in zip(TABS, demos, strict=True)]
        jobs.append(([replay], args.out / "replay.png"))
        shots = [(files, work / png.name) for files, png in jobs]
        try:
            render_all(display, shots, work)
        except (RuntimeError, subprocess.TimeoutExpired) as exc:
            print(f"screenshots: {exc} (log: the viewer's output above)", file=sys.stderr)
            log = work / "viewer.log"
            if log.exists():
                sys.stderr.write("".join(log.read_text().splitlines(True)[-5:]))
            return NO_DISPLAY
        for _, png in jobs:
            shutil.move(work / png.name, png)
            print(f"screenshots: {png} (through {display.why})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
