"""The real viewers, headless: MuJoCo's offscreen renderer and the rerun viewer's screenshot.

Both need system packages (EGL or OSMesa; Xvfb and a Vulkan software driver) that `.ci/run`
installs from Debian's packages (see docs/viewers.md). Without them the tests skip, except
under CI (environment variable CI set), where a missing package is a failure.
"""

from __future__ import annotations

import ctypes.util
import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests import REPO as ROOT

LAVAPIPE_ICD = Path("/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")


def _need(ok: bool, what: str) -> None:
    """Skip without ``what``; under CI fail instead (the packages are part of the CI set-up)."""
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{what} is missing; .ci/run installs it (apt-get, see docs/viewers.md)")
    pytest.skip(f"{what} is missing (install it as .ci/run does)")


# Runs in a child process: MUJOCO_GL is read when mujoco's GL context is first created.
_RENDER = r"""
import json, sys
import mujoco, numpy as np
model = mujoco.MjModel.from_xml_path(sys.argv[1])
data = mujoco.MjData(model)
mujoco.mj_resetDataKeyframe(model, data, model.key("stance").id)
mujoco.mj_forward(model, data)
w, h = 1280, 720
cam = model.camera("side").id
with mujoco.Renderer(model, height=h, width=w) as r:
    r.update_scene(data, camera=cam)
    rgb = r.render().copy()
    r.enable_segmentation_rendering()
    r.update_scene(data, camera=cam)
    seg = r.render().copy()
np.save(sys.argv[2], rgb)
np.save(sys.argv[3], seg)
# Pinhole projection of each segment's centre through the named camera (MuJoCo's camera looks
# along its -z, image y up along its +y).
f = 0.5 * h / np.tan(np.deg2rad(model.cam_fovy[cam]) / 2)
R, c = data.cam_xmat[cam].reshape(3, 3), data.cam_xpos[cam]
out = {}
for name in ("thigh", "shank", "foot", "crank", "coupler", "rack"):
    pc = R.T @ (data.geom(name).xpos - c)
    out[name] = {"id": int(model.geom(name).id), "u": float(w / 2 + f * pc[0] / -pc[2]),
                 "v": float(h / 2 - f * pc[1] / -pc[2]), "rgba": model.mat_rgba[model.geom(name).matid[0]].tolist()}
print(json.dumps(out))
"""


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_mujoco_offscreen_render_shows_the_leg_where_its_geoms_project(backend: str, tmp_path: Path) -> None:
    lib = {"egl": "EGL", "osmesa": "OSMesa"}[backend]
    _need(ctypes.util.find_library(lib) is not None, f"lib{lib} (MUJOCO_GL={backend})")
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    env.update(MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    rgb_path, seg_path = tmp_path / "rgb.npy", tmp_path / "seg.npy"
    run = subprocess.run([sys.executable, "-c", _RENDER, str(ROOT / "models" / "scene.xml"), str(rgb_path), str(seg_path)],
                         capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    geoms = json.loads(run.stdout.strip().splitlines()[-1])
    rgb, seg = np.load(rgb_path), np.load(seg_path)
    assert rgb.shape == (720, 1280, 3)  # the scene's offwidth x offheight allow 720p
    if os.environ.get("LEGLAB_KEEP_RENDER"):
        from matplotlib.image import imsave

        imsave(os.environ["LEGLAB_KEEP_RENDER"], rgb)
    geom_type = int(__import__("mujoco").mjtObj.mjOBJ_GEOM)
    for name, g in geoms.items():
        if name == "crank":
            continue  # inside the (translucent) rack box, which covers it in the segmentation
        u, v = int(round(g["u"])), int(round(g["v"]))
        assert 0 <= u < 1280 and 0 <= v < 720, (name, u, v)  # the whole leg is in the picture
        patch = seg[v - 2:v + 3, u - 2:u + 3]
        hit = (patch[..., 0] == g["id"]) & (patch[..., 1] == geom_type)
        assert hit.any(), f"{name}: no pixel of geom {g['id']} at its projection ({u}, {v}): {np.unique(patch[..., 0])}"
    # The segments are drawn in their own colours: the pixel at each segment's centre is closer
    # to its material's colour than to the other segments'.
    for name in ("thigh", "shank", "foot"):
        u, v = int(round(geoms[name]["u"])), int(round(geoms[name]["v"]))
        px = rgb[v, u].astype(float) / 255.0
        dist = {n: np.linalg.norm(px / max(px.max(), 1e-3) - np.array(geoms[n]["rgba"][:3]) / max(geoms[n]["rgba"][:3]))
                for n in ("thigh", "shank", "foot")}
        assert min(dist, key=dist.get) == name, (name, px, dist)


def _rerun_screenshot(rrd: Path, png: Path) -> subprocess.CompletedProcess:
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    env = dict(os.environ, WGPU_BACKEND="vulkan", VK_ICD_FILENAMES=str(LAVAPIPE_ICD), RERUN_ANALYTICS="0")
    # A free port of our own, never the default 9876: a viewer on the default port receives what any
    # other `rerun FILE` on the machine sends it, and one already there would take our file.
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", rerun, str(rrd), "--port", str(port), "--window-size", "1600x1000",
           "--screenshot-to", str(png)]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120, cwd=png.parent)


def test_rerun_viewer_screenshot_of_a_validation_recording_is_not_blank(tmp_path: Path) -> None:
    _need(shutil.which("xvfb-run") is not None, "xvfb-run (Debian package xvfb)")
    _need(LAVAPIPE_ICD.is_file(), f"{LAVAPIPE_ICD} (Debian package mesa-vulkan-drivers)")
    _need(ctypes.util.find_library("vulkan") is not None, "libvulkan (Debian package libvulkan1)")
    from matplotlib.image import imread

    from tests.test_record import REPORT, synthetic_cases
    from validate.output.record import write_recording

    rrd = tmp_path / "validation.rrd"
    write_recording(rrd, synthetic_cases(60), REPORT)
    png = tmp_path / "shot.png"
    run = _rerun_screenshot(rrd, png)
    assert run.returncode == 0 and png.is_file(), run.stderr[-2000:]
    img = imread(png)[..., :3]
    assert img.shape[0] >= 1000 and img.shape[1] >= 1600
    # Not blank: many distinct colours, and bright pixels (text, plot lines) on the dark theme.
    grey = img.mean(axis=-1)
    assert len(np.unique((img * 255).astype(np.uint8).reshape(-1, 3)[::7], axis=0)) > 500
    assert (grey > 0.5).mean() > 0.002 and grey.std() > 0.03
    # The plot lines are there: pixels of the recording's series colours (saturated, not grey).
    sat = img.max(axis=-1) - img.min(axis=-1)
    assert (sat > 0.4).mean() > 0.001
