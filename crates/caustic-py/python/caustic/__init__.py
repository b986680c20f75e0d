"""caustic: a physically based renderer built around photon mapping.

    import caustic
    scene = caustic.load("scenes/cornell_caustic.xml", res=128)   # <default> values as keywords
    img = caustic.render(scene, integrator="sppm", spp=16, photons_per_pass=50_000)
    caustic.write("out.exr", img)                                 # .exr, .pfm or .png

``render`` returns a float32 numpy array of shape (height, width, 3) (linear RGB, row 0 at
the top). The GIL is released while rendering; Ctrl-C stops the render after the current
tile or pass and returns what was completed (with a warning). Scene errors raise
:class:`SceneError` with the file, line and element in the message.

Passes as units of work: :func:`render_passes` renders passes ``first .. first+count`` of a
pass-independent estimator (path, photonmapper, pppm, the bidirectional family) into a
:class:`PassBuffer`; buffers merge (``a.merge(b)``) into the estimate of one process that
rendered the same passes. :mod:`caustic.distributed` runs batches of passes on a Ray cluster.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Callable, Iterable, Optional, Union

import numpy as np

from . import _caustic
from ._caustic import (
    DEFAULT_SCENE_NAME,
    DEFAULT_SCENE_XML,
    INTEGRATORS,
    PassBuffer,
    Scene,
    SceneError,
)

__version__ = _caustic.VERSION

__all__ = [
    "CausticWarning",
    "DEFAULT_SCENE_XML",
    "INTEGRATORS",
    "PassBuffer",
    "Scene",
    "SceneError",
    "load",
    "load_default",
    "load_string",
    "merge",
    "read",
    "render",
    "render_passes",
    "write",
]

PathLike = Union[str, "os.PathLike[str]"]


class CausticWarning(UserWarning):
    """Something the loader or renderer did not like but worked around."""


def _defaults(defaults: dict) -> list:
    out = []
    for k, v in defaults.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        out.append((str(k), str(v)))
    return out


def _non_negative(**values: Optional[int]) -> None:
    for k, v in values.items():
        if v is not None and v < 0:
            raise ValueError(f"{k} must be >= 0, got {v}")


def _warn_scene(scene: Scene) -> Scene:
    for w in scene.warnings:
        warnings.warn(w, CausticWarning, stacklevel=3)
    return scene


def load(path: PathLike, **defaults: Any) -> Scene:
    """Loads a Mitsuba 3 XML scene. Keyword arguments set the scene's ``<default>`` values
    (``spp=64, res=128``), as ``-D name=value`` on the command line."""
    return _warn_scene(_caustic.load(os.fspath(path), _defaults(defaults)))


def load_string(xml: str, base_dir: PathLike = ".", name: str = "<string>", **defaults: Any) -> Scene:
    """Loads a scene from XML text; ``base_dir`` resolves relative file names, ``name``
    names the text in error messages."""
    return _warn_scene(_caustic.load_string(xml, name, os.fspath(base_dir), _defaults(defaults)))


def load_default(**defaults: Any) -> Scene:
    """The built-in default scene (a Cornell box with a glass sphere)."""
    return load_string(DEFAULT_SCENE_XML, name=DEFAULT_SCENE_NAME, **defaults)


ProgressCallback = Callable[[int, Optional[int], float], Optional[bool]]


def render(
    scene: Scene,
    integrator: Optional[str] = None,
    time: Optional[float] = None,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    progress: Optional[ProgressCallback] = None,
    return_info: bool = False,
    **params: Any,
):
    """Renders ``scene`` and returns a float32 array (H, W, 3).

    integrator -- a name of :data:`INTEGRATORS` (default: the scene's). Keyword ``params`` are
        that integrator's XML parameters (``photons_per_pass=10**5, alpha=0.7``), checked as in
        a scene file; with no ``integrator`` they apply to the scene's integrator type (its
        other settings then take their defaults). max_depth and rr_depth stay the scene's
        unless given.
    spp -- samples per pixel; passes for ppm/sppm/pppm; iterations for the bidirectional
        family. Default: the scene's sample_count (progressive: its ``passes``).
    time -- a time budget in seconds (the render stops after the pass in which it runs out).
    seed -- the sampler seed (default: the scene's, i.e. its sampler's ``seed``, usually 0).
    threads -- worker threads (default: all cores).
    progress -- ``progress(done, total, seconds)`` called from this thread as passes finish
        (``total`` is None under a time budget without spp); returning False stops the render.
    return_info -- also return a dict: spp, seconds, interrupted, keyboard_interrupt,
        invalid_samples, samples_per_second, and channels: the extra channels of the ``moment``
        and ``aov`` integrators as {Mitsuba's name: float32 array (H, W)} (empty for the others).
    """
    _non_negative(spp=spp, seed=seed, threads=threads)
    img, info = _caustic.render(scene, integrator, time, spp, seed, threads, progress, params or None)
    if info["keyboard_interrupt"]:
        warnings.warn(
            f"render interrupted (Ctrl-C) after {info['spp']} passes; returning the partial image",
            CausticWarning,
            stacklevel=2,
        )
    if info["invalid_samples"]:
        warnings.warn(
            f"{info['invalid_samples']} samples were NaN/Inf/negative and were replaced by black",
            CausticWarning,
            stacklevel=2,
        )
    return (img, info) if return_info else img


def render_passes(
    scene: Scene,
    first: int,
    count: int,
    integrator: Optional[str] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    **params: Any,
) -> PassBuffer:
    """Renders passes ``first .. first+count`` (global pass indices) of a pass-independent
    estimator into a :class:`PassBuffer`. Passes are keyed on (seed, pass index), never on
    the process: buffers of disjoint passes rendered anywhere merge into the estimate of one
    render of the same passes. ppm and sppm are refused (use pppm)."""
    _non_negative(first=first, count=count, seed=seed, threads=threads)
    return _caustic.render_passes(scene, first, count, integrator, seed, threads, params or None)


def merge(buffers: Iterable[PassBuffer]) -> PassBuffer:
    """Merges buffers of disjoint passes of one render (ValueError on overlap or mismatch)."""
    it = iter(buffers)
    try:
        acc = PassBuffer.from_bytes(next(it).to_bytes())
    except StopIteration:
        raise ValueError("merge() needs at least one buffer") from None
    for b in it:
        acc.merge(b)
    return acc


def write(path: PathLike, image: Any, exposure: float = 0.0) -> None:
    """Writes an (H, W, 3) image; the format follows the extension: .exr, .pfm (linear
    float), .png (sRGB 8 bit, ``exposure`` in stops). Written atomically."""
    arr = np.ascontiguousarray(image, dtype=np.float32)
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ValueError(f"expected an image of shape (H, W, 3), got {arr.shape}")
    _caustic.write(os.fspath(path), arr, float(exposure))


def read(path: PathLike) -> np.ndarray:
    """Reads an .exr, .pfm, .hdr or .png image as float32 (H, W, 3), linear values as stored."""
    return _caustic.read(os.fspath(path))
