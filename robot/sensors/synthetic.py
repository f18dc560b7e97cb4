"""Synthetic GelSight Mini touches of fabrics (the embedded default sensor).

A touch takes the fabric's height map (:func:`robot.fabrics.catalogue.swatch`), cuts the
sensor's 320×240 field of view out of it at the pose's offset and yaw
(bilinear resampling), squashes its highest 1 % (cloth is compliant: a slub
or a stray fibre does not hold the gel off the rest), presses it ``depth_mm``
into the simulated gel and renders the GelSight Mini image with taxim's Mini
calibration (JAX backend on the CPU). Then the sensor's noise is added: a per-touch light gain
(``render.gain_jitter``) and pixel noise (``render.noise_sd`` grey levels).

Everything random about a touch is a function of the fabric's parameters and
the pose (the noise generator is seeded from the touch's cache key), so a
touch is a pure function of ``(fabric, pose)``: the same seeded poses give the
same images in any process, and rendered touches can be cached on disk
(:class:`robot.core.cache.TouchCache`). The cache key hashes the renderer version,
the fabric's physical parameters (:attr:`FabricParams.param_hash`), the render
settings, the pose and the versions of jax, jaxlib and taxim, so editing a fabric
in the catalogue re-renders it and only it. Pure down to the byte: every touch is
rendered alone by one single-threaded compiled program, whether it was asked for
alone or in a batch, in this process, a pool worker or a Ray worker (why:
:func:`_program`).

taxim's contact-boundary shadows are off by default: a fabric covers the whole
field of view, so there is almost no boundary to shade, and they cost ~8× the
render time. Turn them on with ``render: {shadow: true}`` in the catalogue.

Examples
--------
>>> import numpy as np, tempfile
>>> from robot.sensors.interface import sample_pose
>>> sensor = SyntheticSensor(cache_dir=tempfile.mkdtemp())  # doctest: +SKIP
>>> reading = sensor.touch("F01", sample_pose(np.random.default_rng(0)))  # doctest: +SKIP
>>> reading.image.shape, reading.image.dtype  # doctest: +SKIP
((240, 320, 3), dtype('uint8'))
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field
from scipy.ndimage import map_coordinates

from robot.core.cache import TouchCache, touch_key
from robot.core.errors import SensorError
from robot.fabrics.catalogue import (
    MM_PER_PX,
    PACKAGED_CATALOGUES,
    SWATCH_PX,
    AnyFabric,
    Catalogue,
    load_catalogue,
    swatch,
)
from robot.sensors.interface import (
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    Sensor,
    SensorSettings,
    TactileReading,
    TouchPose,
    register_sensor,
    simulated_duration,
)

__all__ = [
    "MAX_OFFSET_MM",
    "NOISE_SEEDS",
    "RENDERER_VERSION",
    "RENDER_OPTIONS",
    "SyntheticSensor",
    "SyntheticSettings",
    "no_contact_image",
    "render_software",
    "render_touch",
    "render_touches",
]

RENDERER_VERSION = "tart-synthetic-3"
"""Bump whenever the height-map model, the cropping or the rendering changes:
it is part of every cache key, so old cached touches are never reused.
(3: every touch through one single-threaded, one-touch program, issue 27.)"""

NOISE_SEEDS = "tart-synthetic-2"
"""The namespace of the touches' noise seeds (hashed with the fabric, the render
settings and the pose: :meth:`SyntheticSensor.touch_id`). Apart from
:data:`RENDERER_VERSION` so that a change of the rendering alone keeps the noise:
renderer 3 kept 2's seeds, so a touch whose pixels did not move keeps its image."""

MAX_OFFSET_MM = (SWATCH_PX / 2 - math.hypot(IMAGE_WIDTH, IMAGE_HEIGHT) / 2 - 2) * MM_PER_PX
"""Largest pose offset (mm) whose rotated field of view stays on the fabric sample."""

COMPLIANCE_PERCENTILE = 99.0
COMPLIANCE_SLOPE = np.float32(0.25)
"""Heights above this percentile of the field of view are compressed by this slope."""

_TAXIM: Any = None
_PROGRAMS: dict[bool, Any] = {}  # with_shadow -> the one compiled render program

RENDER_OPTIONS = {"xla_cpu_multi_thread_eigen": False}
"""XLA options every render program is compiled with (per program, not per process).

With XLA's multi-threaded Eigen (its default) taxim's convolutions and FFTs run
on a pool of the CPU's threads, and the same render of one touch came out as two
different images in four runs on one loaded 2-core machine; a batch also gave
other images on one CPU than on two. Single-threaded, a program's sums run in one
order: the same bits in every run (six runs, one to two CPUs, here and in Ray
and pool workers)."""


def render_software() -> dict[str, str]:
    """The versions of the libraries that compute a render (part of every cache key).

    A new jax, jaxlib or taxim may compile the renderer differently and so move
    pixels; keying on them means a cache filled by one version never feeds a
    run on another. Read from the installed packages' metadata (no import).
    """
    from importlib.metadata import PackageNotFoundError, version

    found = {}
    for name in ("jax", "jaxlib", "taxim"):
        try:
            found[name] = version(name)
        except PackageNotFoundError:  # pragma: no cover - depends on the install
            found[name] = "absent"
    return found


_SOFTWARE = render_software()


def compilation_cache_dir() -> Path | None:
    """Where XLA's compiled render programs are kept between processes, or ``None``.

    ``TART_XLA_CACHE_DIR`` names the folder (``off`` keeps none); by default
    ``$XDG_CACHE_HOME/tart/xla`` (``~/.cache/tart/xla``). Every process that
    renders (the driver, each pool or Ray worker, each test) otherwise compiles
    taxim's programs anew: about 13 s of a 25 s start on a loaded 2-core machine.
    This is jax's own persistent compilation cache, keyed by the program, the
    compiler options and the jax/jaxlib versions: a cached program is the same
    executable, so its images are the same bits (checked by
    ``tests/robot/test_synthetic.py``). It is not the touch cache: it holds no
    images, and an empty touch cache still renders every touch.
    """
    setting = os.environ.get("TART_XLA_CACHE_DIR", "").strip()
    if setting.lower() in ("off", "none", "0"):
        return None
    if setting:
        return Path(setting)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tart" / "xla"


def _use_compilation_cache() -> None:
    import jax

    if jax.config.jax_compilation_cache_dir:  # set by the caller: theirs stands
        return
    folder = compilation_cache_dir()
    if folder is None:
        return
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # a read-only home: compile in memory, as before
        return
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def _taxim() -> Any:
    """The shared taxim renderer (built once per process: it loads ~75 MB of calibration)."""
    global _TAXIM
    if _TAXIM is None:
        try:
            from taxim import CALIB_GELSIGHT_MINI, Taxim
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise SensorError("the synthetic sensor needs taxim and jax: "
                              "pip install 'tart-suite[sim]'") from exc
        _use_compilation_cache()  # before taxim's set-up, which compiles too
        # taxim's gradients are in pixels of its 640x480 calibration; at 320x240
        # one output pixel spans 2 * pixmm, so pixmm = MM_PER_PX / 2.
        with warnings.catch_warnings():  # taxim 1.4 passes device= to jax.jit (deprecated)
            warnings.simplefilter("ignore", DeprecationWarning)
            _TAXIM = Taxim(calib_folder=CALIB_GELSIGHT_MINI, backend="jax", device="cpu",
                           params={"sensor": {"pixmm": MM_PER_PX / 2}})
    return _TAXIM


def _field_of_view(height: np.ndarray, pose: TouchPose) -> np.ndarray:
    """The 240x320 patch of ``height`` under the sensor at ``pose`` (bilinear)."""
    rows, cols = np.mgrid[0:IMAGE_HEIGHT, 0:IMAGE_WIDTH].astype(np.float64)
    rows -= (IMAGE_HEIGHT - 1) / 2.0
    cols -= (IMAGE_WIDTH - 1) / 2.0
    yaw = math.radians(pose.yaw_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    centre_r = (height.shape[0] - 1) / 2.0 + pose.y_mm / MM_PER_PX
    centre_c = (height.shape[1] - 1) / 2.0 + pose.x_mm / MM_PER_PX
    src_r = c * rows - s * cols + centre_r
    src_c = s * rows + c * cols + centre_c
    return map_coordinates(height, [src_r, src_c], order=1, mode="nearest").astype(np.float32)


def _pressed_height(params: AnyFabric, pose: TouchPose) -> np.ndarray:
    """taxim's height map (mm; smaller = nearer the camera) of ``params`` pressed at ``pose``."""
    if math.hypot(pose.x_mm, pose.y_mm) > MAX_OFFSET_MM + 1e-9:
        raise SensorError(f"touch pose: offset ({pose.x_mm:.2f}, {pose.y_mm:.2f}) mm is off "
                          f"the {SWATCH_PX * MM_PER_PX:.1f} mm fabric sample "
                          f"(at most {MAX_OFFSET_MM:.2f} mm from its centre)")
    height = _field_of_view(swatch(params), pose)
    # Cloth is compliant: the few highest points (slubs, stray fibres) are squashed
    # rather than holding the whole gel off the rest of the field of view.
    top = np.float32(np.percentile(height, COMPLIANCE_PERCENTILE))
    height = np.where(height > top, top + COMPLIANCE_SLOPE * (height - top), height)
    # taxim's convention: smaller = nearer the camera, 0 = the gel's furthest point.
    # Pressing depth_mm puts the fabric's top depth_mm into the gel (what taxim's
    # own press_depth does, done here so that a batch can mix depths).
    return (height.max() - height - np.float32(pose.depth_mm)).astype(np.float32)


def _sensor_noise(image: np.ndarray, *, noise_sd: float, gain_jitter: float,
                  noise_seed: int) -> np.ndarray:
    """The Mini's light gain and pixel noise on a [0, 1] float render; uint8 out."""
    rng = np.random.default_rng(noise_seed)
    gain = 1.0 + gain_jitter * rng.standard_normal()
    out = image.astype(np.float32) * np.float32(255.0 * gain)
    if noise_sd > 0:
        out += rng.standard_normal(out.shape, dtype=np.float32) * np.float32(noise_sd)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def _program(shadow: bool) -> Any:
    """The render program: taxim on one 240x320 height map, compiled once per process.

    Every touch goes through this one program, whatever the batch it came in, the
    process or the machine's thread count, because a touch's pixels are bit-exact
    only within one program. Evidence (issue 27): taxim's float image of a touch
    rendered inside a ``vmap`` batch of 8 differed from the same touch rendered
    alone in ~60k of its 230k values, up to 0.05 (13 grey levels after
    quantisation), and a single render on XLA's default threads differed between
    runs. The difference starts as one float32 ulp (3e-8 mm) in taxim's blurred gel
    deformation (sums in another order); taxim then floors the gradient's
    magnitude and direction into bins of its polynomial table, and ``arctan2``
    wraps at +-pi, so one ulp becomes a different table entry and a visibly
    different pixel. No later quantisation can undo that, so the program is fixed
    instead: one shape (no batching: a batch compiles to another program), and
    single-threaded Eigen (:data:`RENDER_OPTIONS`, set per program, so it needs no
    environment variable in driver, pool or Ray workers and holds even where jax
    started before this module). What it costs (``benchmarks/bench_sensors.py``,
    taxim's own renderer against this program, interleaved in one process on a
    loaded 2-core machine): a touch alone 137 ms against 132 ms before; a batch,
    now rendered one by one, 137 ms per image against 72 ms in a ``vmap`` batch of 8.
    Bit-exact across processes of one machine and across machines of one CPU type;
    a CPU with other vector instructions may compile other code.
    """
    program = _PROGRAMS.get(shadow)
    if program is None:
        import jax

        renderer = _taxim()
        cpu = jax.devices("cpu")[0]
        spec = jax.ShapeDtypeStruct((IMAGE_HEIGHT, IMAGE_WIDTH), np.float32,
                                    sharding=jax.sharding.SingleDeviceSharding(cpu))
        program = jax.jit(lambda height: renderer.render(height, with_shadow=shadow)) \
            .lower(spec).compile(compiler_options=RENDER_OPTIONS)
        _PROGRAMS[shadow] = program
    return program


def _render_float(height: np.ndarray, shadow: bool) -> np.ndarray:
    """taxim's [0, 1] float32 image (240x320x3) of one pressed height map."""
    return np.asarray(_program(shadow)(np.ascontiguousarray(height, dtype=np.float32)))


def render_touches(
    touches: list[tuple[AnyFabric, TouchPose, int]], *, noise_sd: float = 1.5,
    gain_jitter: float = 0.02, shadow: bool = False,
) -> list[np.ndarray]:
    """Render ``(params, pose, noise_seed)`` touches, one by one through one program.

    Every image is byte-identical to what :func:`render_touch` gives for the same
    touch, in any process (see :func:`_program` for why there is no batching). Touches
    are independent, so several are rendered side by side on threads, one per CPU
    this process may use (:func:`render_threads`): the single-threaded program and
    numpy release the GIL, and no touch's bits depend on which thread drew it.
    """
    def one(touch: tuple[AnyFabric, TouchPose, int]) -> np.ndarray:
        params, pose, seed = touch
        image = _render_float(_pressed_height(params, pose), shadow)
        return _sensor_noise(image, noise_sd=noise_sd, gain_jitter=gain_jitter, noise_seed=seed)

    threads = min(len(touches), render_threads())
    if threads <= 1:
        return [one(touch) for touch in touches]
    _program(shadow)  # compile once, before the threads share it
    with ThreadPoolExecutor(threads) as pool:
        return list(pool.map(one, touches))


def render_threads() -> int:
    """Threads a batch of touches is rendered on: the CPUs this process may use.

    A trial renders one touch at a time (one thread); a batch (a touch set for
    pretraining, the difficulty survey, a contact sheet) uses them all. A pool or
    Ray worker pinned to one CPU therefore renders on one.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def render_touch(params: AnyFabric, pose: TouchPose, *, noise_sd: float = 1.5,
                 gain_jitter: float = 0.02, shadow: bool = False,
                 noise_seed: int = 0) -> np.ndarray:
    """Render one GelSight Mini image (uint8, 240x320x3) of ``params`` at ``pose``.

    Parameters
    ----------
    params
        The fabric.
    pose
        Where and how deep to press; ``hypot(x_mm, y_mm)`` must not exceed
        :data:`MAX_OFFSET_MM`.
    noise_sd, gain_jitter
        Pixel noise SD (grey levels) and SD of the per-touch light gain.
    shadow
        Use taxim's contact-boundary shadows.
    noise_seed
        Seed of the noise.
    """
    return render_touches([(params, pose, noise_seed)], noise_sd=noise_sd,
                          gain_jitter=gain_jitter, shadow=shadow)[0]


def no_contact_image(settings: Any = None) -> np.ndarray:
    """The Mini's frame with nothing pressed into the gel (uint8, 240x320x3, no noise):
    the background a touch is compared with when it is background-subtracted.

    ``settings`` is the catalogue's render settings (only ``shadow`` matters here).
    """
    shadow = bool(getattr(settings, "shadow", False))
    flat = np.full((IMAGE_HEIGHT, IMAGE_WIDTH), 1.0, dtype=np.float32)  # 1 mm clear of the gel
    rendered = _render_float(flat, shadow)
    return np.clip(np.rint(rendered * 255.0), 0, 255).astype(np.uint8)


class SyntheticSensor(Sensor):
    """GelSight Mini touches of the fabrics of a catalogue, rendered with taxim.

    Parameters
    ----------
    catalogue
        A :class:`~robot.fabrics.catalogue.Catalogue`, a path to a catalogue YAML, a
        packaged catalogue's name (``"wovens"``, ``"families"``), or ``None``
        for the packaged 25-fabric woven catalogue.
    cache_dir
        Where rendered touches are cached (default
        :func:`robot.core.cache.default_cache_dir`).
    use_cache
        ``False`` renders every touch afresh and writes nothing.
    dwell_s, press_speed_mm_s
        The simulated touch duration is ``dwell_s + 2 * depth_mm / press_speed_mm_s``
        (press, dwell, release), as an arm pressing at that speed would take.
    """

    name = "synthetic"

    def __init__(self, catalogue: Catalogue | str | Path | None = None, *,
                 cache_dir: str | Path | None = None, use_cache: bool = True,
                 dwell_s: float = 1.0, press_speed_mm_s: float = 2.0):
        if not isinstance(catalogue, Catalogue):
            catalogue = load_catalogue(catalogue)
        if dwell_s < 0 or press_speed_mm_s <= 0:
            raise SensorError("synthetic sensor: dwell_s must be >= 0 and press_speed_mm_s > 0")
        self.catalogue = catalogue
        self.cache = TouchCache(cache_dir) if use_cache else None
        self.dwell_s = float(dwell_s)
        self.press_speed_mm_s = float(press_speed_mm_s)
        self.hits = 0
        self.misses = 0
        self._no_contact: np.ndarray | None = None  # the frame, once read or rendered

    @property
    def fabrics(self) -> tuple[str, ...]:
        return tuple(self.catalogue)

    @staticmethod
    def _rounded(pose: TouchPose) -> TouchPose:
        """The pose as rendered and keyed: to 1e-6 deg / mm, so a key names one image."""
        return TouchPose(yaw_deg=round(pose.yaw_deg, 6), x_mm=round(pose.x_mm, 6),
                         y_mm=round(pose.y_mm, 6), depth_mm=round(pose.depth_mm, 6))

    def touch_id(self, fabric: str, pose: TouchPose) -> str:
        """What a touch is (:data:`NOISE_SEEDS`, fabric parameters, render settings,
        pose), hashed: its noise seed is the first 16 hex digits."""
        params = self._params(fabric)
        r = self._rounded(pose)
        return touch_key(
            renderer=NOISE_SEEDS,
            fabric=params.param_hash,
            render=self.catalogue.render.model_dump(),
            pose=[r.yaw_deg, r.x_mm, r.y_mm, r.depth_mm],
        )

    def key(self, fabric: str, pose: TouchPose) -> str:
        """The cache key of a touch: its :meth:`touch_id`, :data:`RENDERER_VERSION` and
        the versions of the libraries that render it (:func:`render_software`)."""
        return self._key(self.touch_id(fabric, pose))

    @staticmethod
    def _key(touch_id: str) -> str:
        return touch_key(touch=touch_id, renderer=RENDERER_VERSION, software=_SOFTWARE)

    def _params(self, fabric: str) -> AnyFabric:
        try:
            return self.catalogue[fabric]
        except KeyError:
            known = ", ".join(self.catalogue)
            where = self.catalogue.path or self.catalogue.name
            raise SensorError(f"fabric {fabric!r} is not in the catalogue {where} "
                              f"(known: {known})") from None

    def no_contact_frame(self) -> np.ndarray:
        """taxim's GelSight Mini frame with nothing pressed (see :func:`no_contact_image`),
        kept in the touch cache like a touch, so a process whose touches are all cached
        never builds the renderer (~7 s of set-up); held by the sensor after that, since
        every trial's learner asks for it."""
        if self._no_contact is not None:
            return self._no_contact
        shadow = bool(getattr(self.catalogue.render, "shadow", False))
        key = self._key(touch_key(frame="no-contact", shadow=shadow))
        frame = self.cache.get(key) if self.cache is not None else None
        if frame is None:
            frame = no_contact_image(self.catalogue.render)
            if self.cache is not None:
                self.cache.put(key, frame)
        self._no_contact = frame
        return frame

    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        return self.touch_many([(fabric, pose)])[0]

    def touch_many(self, requests: Sequence[tuple[str, TouchPose]]) -> list[TactileReading]:
        """Touches of several ``(fabric, pose)`` pairs: the same images as one
        :meth:`touch` each (cache misses are rendered one by one, see :func:`_program`)."""
        requests = list(requests)
        params = [self._params(fabric) for fabric, _ in requests]
        ids = [self.touch_id(fabric, pose) for fabric, pose in requests]
        keys = [self._key(i) for i in ids]
        images: list[np.ndarray | None] = [
            self.cache.get(key) if self.cache is not None else None for key in keys]
        cached = [image is not None for image in images]
        missing = [i for i, image in enumerate(images) if image is None]
        if missing:
            settings = self.catalogue.render
            rendered = render_touches(
                [(params[i], self._rounded(requests[i][1]), int(ids[i][:16], 16))
                 for i in missing],
                noise_sd=settings.noise_sd, gain_jitter=settings.gain_jitter,
                shadow=settings.shadow)
            for i, image in zip(missing, rendered, strict=True):
                images[i] = image
                if self.cache is not None:
                    self.cache.put(keys[i], image)
        self.misses += len(missing)
        self.hits += len(requests) - len(missing)
        readings = []
        for (fabric, pose), p, image, hit in zip(requests, params, images, cached, strict=True):
            assert image is not None
            duration = simulated_duration(pose, dwell_s=self.dwell_s,
                                          press_speed_mm_s=self.press_speed_mm_s)
            metadata = {
                "fabric": fabric,
                "pose": pose.as_dict(),
                "source": self.name,
                "cached": hit,
                "fabric_hash": p.param_hash,
                "renderer": RENDERER_VERSION,
            }
            readings.append(TactileReading(image=image, duration=duration, metadata=metadata))
        return readings


class SyntheticSettings(SensorSettings):
    """``sensor: {kind: synthetic, ...}``: rendered touches of a fabric catalogue."""

    catalogue: str | None = Field(None, description="Catalogue YAML (relative to the protocol), "
                                                    "or a packaged name (wovens, families; "
                                                    "default: wovens)")
    cache_dir: str | None = Field(None, description="Where rendered touches are cached")

    def build(self, base_dir: Path) -> Sensor:
        """The synthetic sensor of the catalogue (a file relative to ``base_dir``)."""
        catalogue = self.catalogue
        if catalogue and catalogue not in PACKAGED_CATALOGUES \
                and not Path(catalogue).is_absolute():
            catalogue = str(base_dir / catalogue)
        return SyntheticSensor(catalogue, cache_dir=self.cache_dir)


register_sensor("synthetic", SyntheticSensor, settings=SyntheticSettings)
