"""The real viewers, headless: MuJoCo's offscreen renderer and the rerun viewer's screenshot.

Both need system packages (EGL or OSMesa; Xvfb and a Vulkan software driver) that `.ci/run`
installs from Debian's packages (see docs/viewers.md). They run wherever those are present (under
`make test` too). Where one is missing, the test warns (pytest's warnings summary names the package
and the line that installs it) and skips; under CI (environment variable CI set) it fails instead.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from tests import REPO as ROOT
from validate.output.screenshots import INSTALL, missing, rerun_screenshot


def _need(viewer: str) -> None:
    """Warn and skip (CI: fail) when ``viewer``'s Debian packages are missing."""
    lacking = missing(viewer)
    if not lacking:
        return
    text = f"viewer test NOT RUN: Debian package(s) {', '.join(lacking)} missing; install: {INSTALL}"
    if os.environ.get("CI"):
        pytest.fail(text)
    warnings.warn(text, UserWarning, stacklevel=2)
    pytest.skip(text)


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
pc = R.T @ (data.site("toe_marker").xpos - c)
out["toe_marker"] = {"id": -1, "u": float(w / 2 + f * pc[0] / -pc[2]), "v": float(h / 2 - f * pc[1] / -pc[2]),
                     "rgba": model.site_rgba[model.site("toe_marker").id].tolist()}
print(json.dumps(out))
"""


@pytest.mark.parametrize("backend", ["egl", "osmesa"])
def test_mujoco_offscreen_render_shows_the_leg_where_its_geoms_project(backend: str, tmp_path: Path) -> None:
    _need({"egl": "mujoco", "osmesa": "osmesa"}[backend])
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
    # The toe marker (a site: no mass, no contact) shows in the toe's red just above the floor.
    toe = geoms.pop("toe_marker")
    u, v = int(round(toe["u"])), int(round(toe["v"]))
    patch = rgb[v - 6:v, u - 2:u + 3].reshape(-1, 3).astype(float) / 255.0
    assert ((patch[:, 0] > 0.45) & (patch[:, 0] > 2.0 * patch[:, 1]) & (patch[:, 0] > 2.0 * patch[:, 2])).any(), patch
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


def _not_blank(png: Path) -> np.ndarray:
    """The screenshot as (h, w, 3) floats, checked: window size (rerun saves at twice), many colours, bright
    pixels (text, lines) on the dark theme, and saturated pixels (the series' colours, not grey)."""
    from matplotlib.image import imread

    img = imread(png)[..., :3]
    assert img.shape[0] >= 1000 and img.shape[1] >= 1600
    grey = img.mean(axis=-1)
    assert len(np.unique((img * 255).astype(np.uint8).reshape(-1, 3)[::7], axis=0)) > 500
    assert (grey > 0.5).mean() > 0.002 and grey.std() > 0.03
    sat = img.max(axis=-1) - img.min(axis=-1)
    assert (sat > 0.4).mean() > 0.001
    return img


def _near(img: np.ndarray, rgb: tuple[int, int, int], tol: float = 0.12) -> float:
    """Fraction of pixels within ``tol`` (per channel, 0-1) of ``rgb``."""
    return float((np.abs(img - np.array(rgb) / 255.0).max(axis=-1) < tol).mean())


def test_rerun_viewer_screenshot_of_a_validation_recording_is_not_blank(tmp_path: Path) -> None:
    _need("rerun")
    from tests.validate.output.test_record import REPORT, synthetic_cases
    from validate.output.record import write_recording

    rrd = tmp_path / "validation.rrd"
    write_recording(rrd, synthetic_cases(60), REPORT)
    png = tmp_path / "shot.png"
    run = rerun_screenshot(rrd, png)
    assert run.returncode == 0 and png.is_file(), run.stderr[-2000:]
    _not_blank(png)


def test_rerun_viewer_screenshot_of_a_stride_recording_shows_every_leg(tmp_path: Path) -> None:
    """The stride recording's default blueprint, in the viewer: not blank, and every route's leg colour drawn
    (the legs open in view; the blueprint itself is read back in test_stride_recording)."""
    _need("rerun")
    from tests.validate.output.test_stride_recording import BW, rows_of, synthetic_route
    from validate.output.record_style import stride_route_rgb
    from validate.stride.recording import LEG_ROUTES, write_recording

    series = {"analytic": synthetic_route(2.5e-4), "mujoco": synthetic_route(1e-4, fourbar=True), "drake": synthetic_route(1e-4)}
    rrd = tmp_path / "stride.rrd"
    write_recording(rrd, series, series, {k: rows_of(v) for k, v in series.items()}, BW)
    png = tmp_path / "shot.png"
    run = rerun_screenshot(rrd, png)
    assert run.returncode == 0 and png.is_file(), run.stderr[-2000:]
    img = _not_blank(png)
    left = img[:, : img.shape[1] // 2]  # the legs' column
    for route in LEG_ROUTES:
        assert _near(left, stride_route_rgb(route)) > 2e-4, route


def test_a_missing_viewer_package_is_named_with_its_install_line(monkeypatch) -> None:
    """Outside CI a missing package warns (the warnings summary of any pytest run shows it) and skips; under CI it fails."""
    from validate.output import screenshots

    monkeypatch.setitem(screenshots.PACKAGES, "rerun", [("no-such-tool-for-the-test", "xvfb")])
    monkeypatch.delenv("CI", raising=False)
    with pytest.warns(UserWarning, match=r"xvfb missing; install: apt-get install .*\.ci/run"):
        with pytest.raises(pytest.skip.Exception):
            _need("rerun")
    monkeypatch.setenv("CI", "1")
    with pytest.raises(pytest.fail.Exception, match="xvfb"):
        _need("rerun")
