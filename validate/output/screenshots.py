"""Screenshots of the recordings and the MuJoCo scene, headless, for the README (docs/screenshots/*.png).

``python -m validate.output.screenshots [--validation RRD] [--stride RRD] [--out DIR]`` opens each
recording in the real rerun viewer (0.41) under Xvfb on Mesa's software Vulkan driver and saves what
its default blueprint shows at 1600x1000 (docs/viewers.md has the recipe), and renders
models/scene.xml's keyframe ``stance`` through the camera ``side`` with MuJoCo's offscreen renderer
(EGL). Without ``--validation`` / ``--stride`` it takes the newest ``artifacts/validate-*/validation.rrd``
and ``artifacts/stride-*/stride.rrd``. Needs the Debian packages of ``.ci/run`` (:data:`PACKAGES`);
a missing one is named with the line that installs it (exit 2). Software rendering is slow: about
10-60 s a screenshot on 2 cores.
"""

from __future__ import annotations

import argparse
import ctypes.util
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

from leglab.cli import guarded
from leglab.errors import ConfigError

REPO = Path(__file__).resolve().parents[2]
LAVAPIPE_ICD = Path("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")
WINDOW = (1600, 1000)
INSTALL = ("apt-get install -y xvfb xauth x11-utils mesa-vulkan-drivers libgl1-mesa-dri libegl1 libvulkan1 libglfw3 "
           "libgl1 libosmesa6  (the VIEWER_PACKAGES line of .ci/run; add xdotool to keep the pointer out of the screenshots)")
# what each viewer needs -> (how it is found, the Debian package that provides it)
PACKAGES = {
    "rerun": [("xvfb-run", "xvfb"), ("xauth", "xauth"), (str(LAVAPIPE_ICD), "mesa-vulkan-drivers"), ("libvulkan", "libvulkan1")],
    "mujoco": [("libEGL", "libegl1")],
    "osmesa": [("libOSMesa", "libosmesa6")],
}


def _present(what: str) -> bool:
    if what.startswith("/"):
        return Path(what).is_file()
    if what.startswith("lib"):
        return ctypes.util.find_library(what[3:]) is not None
    return shutil.which(what) is not None


def missing(viewer: str) -> list[str]:
    """The Debian packages ``viewer`` ("rerun", "mujoco" (EGL) or "osmesa") needs that are not installed."""
    return [pkg for what, pkg in PACKAGES[viewer] if not _present(what)]


def _free_port() -> int:
    # A free port of our own, never the default 9876: a viewer there would take our file.
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def rerun_screenshot(rrd: Path, png: Path, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """The rerun viewer's screenshot of ``rrd`` (its default blueprint) in a 1600x1000 window, to ``png``
    (rerun writes it at twice the window size)."""
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    env = dict(os.environ, WGPU_BACKEND="vulkan", VK_ICD_FILENAMES=str(LAVAPIPE_ICD), RERUN_ANALYTICS="0")
    w, h = WINDOW
    viewer = [rerun, str(Path(rrd).resolve()), "--port", str(_free_port()), "--window-size", f"{w}x{h}",
              "--screenshot-to", str(Path(png).resolve())]
    if shutil.which("xdotool"):
        # Xvfb starts with the pointer at the screen's centre, where it would hover (and open a tooltip
        # over) whatever the blueprint puts there: park it in the bottom-left corner first.
        viewer = ["sh", "-c", f'xdotool mousemove 0 {h - 1}; exec "$@"', "sh", *viewer]
    cmd = ["xvfb-run", "-a", "-s", f"-screen 0 {w}x{h}x24", *viewer]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout, cwd=Path(png).resolve().parent)


# Runs in a child process: MUJOCO_GL is read when mujoco's GL context is first created.
_RENDER = r"""
import sys
import mujoco
from matplotlib.image import imsave
model = mujoco.MjModel.from_xml_path(sys.argv[1])
data = mujoco.MjData(model)
mujoco.mj_resetDataKeyframe(model, data, model.key("stance").id)
mujoco.mj_forward(model, data)
with mujoco.Renderer(model, height=720, width=1280) as r:
    r.update_scene(data, camera="side")
    imsave(sys.argv[2], r.render())
"""


def mujoco_screenshot(scene: Path, png: Path, backend: str = "egl", timeout: float = 120.0) -> subprocess.CompletedProcess:
    """MuJoCo's offscreen render (1280x720) of ``scene``'s keyframe ``stance`` through camera ``side``."""
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    env.update(MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    return subprocess.run([sys.executable, "-c", _RENDER, str(scene), str(png)], capture_output=True, text=True,
                          env=env, timeout=timeout)


def shrink(png: Path, size: tuple[int, int] = WINDOW) -> None:
    """Resize ``png`` in place to ``size`` (rerun saves at twice the window)."""
    from PIL import Image  # matplotlib's dependency

    with Image.open(png) as img:
        if img.size != size:
            img.convert("RGB").resize(size, Image.LANCZOS).save(png, optimize=True)


def _newest(pattern: str) -> Path | None:
    found = sorted((REPO / "artifacts").glob(pattern), key=lambda p: p.stat().st_mtime)
    return found[-1] if found else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m validate.output.screenshots", description=__doc__.split("\n\n")[0])
    parser.add_argument("--validation", type=Path, help="validation.rrd (default: the newest under artifacts/validate-*)")
    parser.add_argument("--stride", type=Path, help="stride.rrd (default: the newest under artifacts/stride-*)")
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "screenshots", help="folder of the PNGs (default docs/screenshots)")
    args = parser.parse_args(argv)
    return guarded(_run, args)


def _run(args: argparse.Namespace) -> int:
    recordings = {"validation": args.validation or _newest("validate-*/validation.rrd"),
                  "stride": args.stride or _newest("stride-*/stride.rrd")}
    for name, rrd in recordings.items():
        if rrd is None:
            raise ConfigError(f"--{name}: no recording given and none under artifacts/; allowed: a {name} .rrd file "
                              f"(run `python -m validate{' stride' if name == 'stride' else ''}` first)")
        if not Path(rrd).is_file():
            raise ConfigError(f"--{name} = {rrd}: no such file; allowed: an existing .rrd")
    for viewer in ("rerun", "mujoco"):
        if missing(viewer):
            raise ConfigError(f"the {viewer} screenshot needs the Debian package(s) {', '.join(missing(viewer))}; install: {INSTALL}")
    args.out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, rrd in recordings.items():
        png = args.out / f"{name}.png"
        print(f"screenshots: {rrd} -> {png} (rerun viewer, software Vulkan: tens of seconds)", flush=True)
        run = rerun_screenshot(Path(rrd), png)
        if run.returncode != 0 or not png.is_file():
            print(f"screenshots: rerun failed on {rrd}: {run.stderr[-1500:]}", file=sys.stderr)
            return 4
        shrink(png)
        written.append(png)
    png = args.out / "mujoco_scene.png"
    print(f"screenshots: models/scene.xml -> {png} (MuJoCo, EGL)", flush=True)
    run = mujoco_screenshot(REPO / "models" / "scene.xml", png)
    if run.returncode != 0 or not png.is_file():
        print(f"screenshots: MuJoCo's render failed: {run.stderr[-1500:]}", file=sys.stderr)
        return 4
    written.append(png)
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
