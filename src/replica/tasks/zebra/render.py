"""Offscreen pictures of the simulated cell (the stand-ins for the thesis's photographs).

Rendering needs an OpenGL context without a display: EGL (Mesa's software EGL is enough) or
OSMesa, chosen through ``MUJOCO_GL`` before mujoco is first imported (:mod:`replica.tasks.zebra`
picks ``egl`` when there is no display). :func:`available` says whether it works here;
:func:`render` and :func:`open_renderer` raise :class:`RenderingUnavailable` with the reason
when it does not.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

__all__ = ["RenderingUnavailable", "available", "open_renderer", "render", "VIEWS"]


class RenderingUnavailable(RuntimeError):
    """No OpenGL context could be made for offscreen rendering."""


#: named camera placements: (lookat relative to the tool or hole, distance, azimuth, elevation)
VIEWS = {
    "arm": dict(target="hole", lookat=(-0.17, 0.0, 0.12), distance=0.95, azimuth=120.0,
                elevation=-18.0),
    "gripper": dict(target="tool", lookat=(0.0, 0.0, 0.03), distance=0.22, azimuth=135.0,
                    elevation=-12.0),
    "hole": dict(target="hole", lookat=(0.0, 0.0, 0.0), distance=0.17, azimuth=90.0,
                 elevation=-60.0),
    "kinematics": dict(target="hole", lookat=(-0.18, 0.0, 0.17), distance=0.85, azimuth=90.0,
                       elevation=-5.0),
}


def available() -> tuple[bool, str]:
    """(True, backend) if an offscreen context can be made, else (False, the reason)."""
    backend = os.environ.get("MUJOCO_GL", "default")
    try:
        m = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        with mujoco.Renderer(m, 8, 8) as r:
            r.update_scene(mujoco.MjData(m))
            r.render()
    except Exception as exc:  # noqa: BLE001 - any failure means no rendering
        return False, f"{backend}: {type(exc).__name__}: {exc}"
    return True, backend


def _check_available() -> None:
    ok, why = available()
    if not ok:
        raise RenderingUnavailable(f"offscreen rendering does not work here ({why}); set "
                                   "MUJOCO_GL=egl or osmesa with the matching libraries")


def open_renderer(model: mujoco.MjModel, width: int = 800, height: int = 600) -> mujoco.Renderer:
    """An offscreen renderer of ``model`` at (height, width), to pass to :func:`render` for many
    pictures of one cell (one OpenGL context for all of them); the caller closes it."""
    _check_available()
    return mujoco.Renderer(model, height, width)


def render(model: mujoco.MjModel, data: mujoco.MjData, view: str = "arm",
           width: int = 800, height: int = 600, show_frames: bool = False,
           renderer: mujoco.Renderer | None = None) -> np.ndarray:
    """An RGB image (height, width, 3) of the cell from one of :data:`VIEWS`.

    ``show_frames`` draws the joint axes (for the kinematic drawing of Fig. A.1).
    ``renderer`` (from :func:`open_renderer`, of the same model and size) draws the picture
    instead of a renderer made and closed for this one call.
    """
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; expected one of {sorted(VIEWS)}")
    v = VIEWS[view]
    if renderer is None:
        _check_available()
    elif renderer.model is not model or (renderer.height, renderer.width) != (height, width):
        raise ValueError(f"renderer must draw this model at (height, width) = ({height}, "
                         f"{width}), got one at ({renderer.height}, {renderer.width})"
                         + ("" if renderer.model is model else " of another model"))
    cam = mujoco.MjvCamera()
    base = (data.site("tool").xpos if v["target"] == "tool" else data.site("hole").xpos)
    cam.lookat[:] = np.asarray(base) + np.asarray(v["lookat"])
    cam.distance = v["distance"]
    cam.azimuth = v["azimuth"]
    cam.elevation = v["elevation"]
    opt = mujoco.MjvOption()
    if show_frames:
        opt.flags[mujoco.mjtVisFlag.mjVIS_JOINT] = True
        model.vis.scale.jointlength = 2.0
        model.vis.scale.jointwidth = 0.25
    if renderer is not None:
        renderer.update_scene(data, camera=cam, scene_option=opt)
        return renderer.render().copy()
    with mujoco.Renderer(model, height, width) as r:
        r.update_scene(data, camera=cam, scene_option=opt)
        return r.render().copy()
