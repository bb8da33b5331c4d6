"""The OpenGL backend of offscreen rendering, chosen before MuJoCo is imported.

MuJoCo's Python bindings read `MUJOCO_GL` once, when `mujoco` is first imported,
and without it take GLFW, which needs a display. `sim/__init__.py` imports this
module first: when `MUJOCO_GL` is unset it tries EGL, then OSMesa, and sets
`MUJOCO_GL` to the first that gives a display (EGL) or a context (OSMesa). The
probes call the libraries through ctypes, the same calls `mujoco.egl` and
`mujoco.osmesa` make, rather than through PyOpenGL: PyOpenGL fixes its platform at
its first import, so it could not try EGL and then fall back to OSMesa.

`renderer` (RGB) and `segmentation_renderer` are the one place a `mujoco.Renderer` is
made: they raise `RenderingUnavailable` (exit 2 in the CLI) naming what was tried
when no backend works, instead of MuJoCo's `FatalError` traceback.
"""

from __future__ import annotations

import ctypes
import os
import sys
from typing import TYPE_CHECKING

import numpy as np

from itcm.errors import ItcmError

if TYPE_CHECKING:
    import mujoco

EGL_PLATFORM_DEVICE_EXT = 0x313F  # EGL_EXT_platform_device
OSMESA_RGBA = 0x1908  # = GL_RGBA
MAX_EGL_DEVICES = 16
OSMESA_LIBRARIES = ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so")


class RenderingUnavailable(ItcmError):
    """No OpenGL backend gives MuJoCo an offscreen context."""


def probe_egl() -> str | None:
    """None if an EGL device display initialises, else why not.

    The display is left initialised: EGL has one display per device and process,
    so terminating it would also end the one a `mujoco.Renderer` already uses.
    `mujoco.egl` initialises it again (a no-op) and terminates it at exit.
    """
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError as err:
        return f"EGL: {err}"
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    query_ptr = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    display_ptr = egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
    if not query_ptr or not display_ptr:
        return "EGL: the library has no device enumeration (EGL_EXT_device_enumeration)"
    query = ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_int)
    )(query_ptr)
    pointer = ctypes.c_void_p
    get_display = ctypes.CFUNCTYPE(pointer, ctypes.c_uint, pointer, pointer)(display_ptr)
    egl.eglInitialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    devices = (ctypes.c_void_p * MAX_EGL_DEVICES)()
    count = ctypes.c_int(0)
    if not query(MAX_EGL_DEVICES, devices, ctypes.byref(count)) or count.value == 0:
        return "EGL: no device"
    for device in devices[: count.value]:
        display = get_display(EGL_PLATFORM_DEVICE_EXT, device, None)
        if display and egl.eglInitialize(display, None, None):
            return None
    return f"EGL: none of {count.value} devices initialises"


def probe_osmesa() -> str | None:
    """None if OSMesa creates an RGBA context with a 24-bit depth buffer, else why not."""
    for name in OSMESA_LIBRARIES:
        try:
            osmesa = ctypes.CDLL(name)
            break
        except OSError:
            continue
    else:
        return f"OSMesa: none of {', '.join(OSMESA_LIBRARIES)} loads"
    osmesa.OSMesaCreateContextExt.restype = ctypes.c_void_p
    osmesa.OSMesaCreateContextExt.argtypes = [
        ctypes.c_uint,
        ctypes.c_int,
        ctypes.c_int,
        ctypes.c_int,
        ctypes.c_void_p,
    ]
    osmesa.OSMesaDestroyContext.argtypes = [ctypes.c_void_p]
    context = osmesa.OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, None)
    if not context:
        return "OSMesa: OSMesaCreateContextExt failed"
    osmesa.OSMesaDestroyContext(context)
    return None


PROBES = (("egl", probe_egl), ("osmesa", probe_osmesa))

problems: list[str] = []
"""Why each backend was passed over, when none was taken."""


def choose_backend() -> str | None:
    """Set `MUJOCO_GL` to the first working backend of `PROBES` unless it is set.

    Returns the backend in use (None: MUJOCO_GL unset and none works, or `mujoco`
    was imported before `sim` and has taken its default).
    """
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    problems.clear()
    if "mujoco" in sys.modules:
        problems.append("mujoco was imported before sim with MUJOCO_GL unset (GLFW)")
        return None
    for name, probe in PROBES:
        problem = probe()
        if problem is None:
            os.environ["MUJOCO_GL"] = name
            return name
        problems.append(problem)
    return None


def renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A `mujoco.Renderer` of `height` × `width` pixels (RGB), or `RenderingUnavailable`.

    With MUJOCO_GL unset and neither EGL nor OSMesa working, MuJoCo would take
    GLFW; without a display that cannot work, so the error comes first.
    """
    return _renderer(model, height, width, own_buffer=False)


def segmentation_renderer(model: mujoco.MjModel, height: int, width: int) -> SegmentationRenderer:
    """A `SegmentationRenderer` of `height` × `width` pixels, or `RenderingUnavailable`.

    It renders into an offscreen buffer of its own size without multisampling: MuJoCo
    draws segmentation without multisampling anyway, so the pixels are the same, but
    software GL then neither clears nor resolves the scene's 4-sample 1280 × 960
    buffer for each frame (measured: 9.1 → 4.5 ms a 240 × 180 frame of a trial). The
    buffer's size and samples are the model's visual settings when the renderer is
    made; they are restored after.
    """
    return SegmentationRenderer(_renderer(model, height, width, own_buffer=True))


def _renderer(model: mujoco.MjModel, height: int, width: int, own_buffer: bool) -> mujoco.Renderer:
    import mujoco

    backend = os.environ.get("MUJOCO_GL", "")
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if not backend and problems and not display:
        raise RenderingUnavailable(_unavailable("no display for GLFW"))
    vis = model.vis
    kept = (vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples)
    if own_buffer:
        vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples = width, height, 0
    try:
        return mujoco.Renderer(model, height, width)
    except (mujoco.FatalError, ImportError, RuntimeError, OSError) as err:
        raise RenderingUnavailable(_unavailable(f"MUJOCO_GL={backend!r}: {err}")) from err
    finally:
        vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples = kept


class SegmentationRenderer:
    """Segmentation frames: (H, W, 2) int32 per pixel, (object id, `mjtObj` type) of what
    is seen, -1 for nothing; the same pixels as `mujoco.Renderer`'s segmentation.

    The `mujoco.Renderer` it wraps draws with its scene's segmentation and ID-colour
    flags set, so its RGB image holds each pixel's segment id + 1 in 24 bits (0:
    nothing); one `np.take` per frame turns these into the pairs of the scene's geoms.
    MuJoCo's own decoding (a three-channel uint32 image and an advanced-index gather)
    took ~1 ms of a trial's 240 × 180 frame, a sixth of it (this machine, software GL).
    The ids are gathered into a buffer kept from frame to frame, the green and blue
    bytes only when a segment id needs them (ids ≥ 255; a scene of fewer geoms never
    does), and each pixel's pair is looked up as one 8-byte item: 160 → 100 µs a
    trial's frame.

    Args:
        renderer: the renderer to draw with (closed by `close`).
    """

    def __init__(self, renderer: mujoco.Renderer) -> None:
        import mujoco

        self.renderer = renderer
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        self._segment = np.empty((renderer.height, renderer.width), np.intp)

    @property
    def scene(self) -> mujoco.MjvScene:
        """The scene as last updated (its geoms may be edited before `render`)."""
        return self.renderer.scene

    def update_scene(self, data: mujoco.MjData, camera: str | mujoco.MjvCamera) -> None:
        """Update the scene from `data` as seen by `camera` (a named or free camera)."""
        self.renderer.update_scene(data, camera)

    def render(self) -> np.ndarray:
        """The segmentation of the scene (H, W, 2) int32, a new array."""
        rgb = self.renderer.render()  # (H, W, 3) uint8: segment id + 1, little-endian
        segment = self._segment  # (H, W) segment id + 1 of each pixel
        segment[...] = rgb[..., 0]
        if np.count_nonzero(rgb) != np.count_nonzero(segment):  # a green or blue byte
            high = rgb[..., 1].astype(np.intp)
            high <<= 8
            segment |= high
            high[...] = rgb[..., 2]
            high <<= 16
            segment |= high
        scene = self.renderer.scene
        n = scene.ngeom
        pairs = np.full((n + 1, 2), -1, np.int32)  # (object id, type) of segment id + 1
        seen = [(g.segid + 1, g.objid, g.objtype) for g in scene.geoms[:n] if g.segid != -1]
        if seen:
            rows = np.array(seen, np.int64)
            pairs[rows[:, 0]] = rows[:, 1:]
        # a pair's two int32 as one int64 item: a 1-D gather, then the same bytes as pairs
        decoded = pairs.view(np.int64)[:, 0].take(segment)
        return decoded.view(np.int32).reshape(*segment.shape, 2)

    def close(self) -> None:
        """Free the renderer's GL resources."""
        self.renderer.close()


def _unavailable(reason: str) -> str:
    tried = "".join(f"{p}; " for p in problems)
    return (
        f"no OpenGL context for offscreen rendering ({tried}{reason}). Install EGL "
        "(libegl1) or OSMesa (libosmesa6), or set MUJOCO_GL to a backend that works here"
    )


choose_backend()
