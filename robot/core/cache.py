"""An on-disk cache of rendered tactile images, keyed by content hashes.

Each image is an uncompressed ``.npy`` file (230 kB) at
``<root>/<key[:2]>/<key>.npy``, written atomically (temp file, fsync, rename)
so a killed run never leaves half an image. Uncompressed because the sensor
noise makes the images nearly incompressible and decoding a PNG of one costs
~6 ms, over the 5 ms budget of a cached touch; ``np.load`` takes ~0.1 ms.
The key is a hash of everything that determines the image (see
:func:`touch_key`); nothing is ever stale, so the cache needs no index and can
be deleted at any time. That holds only if a key names one image, byte for
byte, whoever renders it: a sensor that caches here must render deterministically
(the synthetic sensor renders every touch through one single-threaded program,
and keys on its renderer version and the versions of the libraries that render,
:func:`robot.sensors.synthetic.render_software`), or a run would get whatever
image the process that filled the cache happened to make.

The default root is ``$TART_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/tart/touches`` (``~/.cache/tart/touches``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from protocols.atomic import atomic_write_bytes

__all__ = ["TouchCache", "default_cache_dir", "touch_key"]


def default_cache_dir() -> Path:
    """``$TART_CACHE_DIR``, else ``$XDG_CACHE_HOME/tart/touches`` (``~/.cache/tart/touches``)."""
    explicit = os.environ.get("TART_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tart" / "touches"


def touch_key(**parts: Any) -> str:
    """SHA-256 (hex) of the JSON of ``parts`` with sorted keys.

    Examples
    --------
    >>> touch_key(a=1, b=[2, 3]) == touch_key(b=[2, 3], a=1)
    True
    """
    text = json.dumps(parts, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _check_declared_size(handle: Any) -> None:
    """Raise ``ValueError`` unless the ``.npy`` header's shape fits the file's own bytes (a
    header of a few bytes may declare terabytes, which ``np.load`` would allocate); leaves
    ``handle`` at the start."""
    version = np.lib.format.read_magic(handle)
    if version == (1, 0):
        shape, _, dtype = np.lib.format.read_array_header_1_0(handle)
    else:
        shape, _, dtype = np.lib.format.read_array_header_2_0(handle)
    data_start = handle.tell()
    size = handle.seek(0, os.SEEK_END)
    handle.seek(data_start)
    if int(np.prod(shape, dtype=np.float64)) * dtype.itemsize != size - data_start:
        raise ValueError("the header's shape does not fit the file")
    handle.seek(0)


class TouchCache:
    """``.npy`` images under ``root`` keyed by :func:`touch_key` strings."""

    def __init__(self, root: str | Path | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()

    def path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.npy"

    def get(self, key: str) -> np.ndarray | None:
        """The cached image for ``key``, or ``None`` (also for a damaged entry)."""
        try:
            with open(self.path(key), "rb") as handle:
                _check_declared_size(handle)
                image = np.lib.format.read_array(handle, allow_pickle=False)
        except (FileNotFoundError, NotADirectoryError):
            return None
        except (OSError, ValueError, EOFError):  # damaged: a miss, rewritten by put()
            return None
        if image.dtype != np.uint8 or image.ndim != 3:
            return None
        return image

    def put(self, key: str, image: np.ndarray) -> Path:
        """Store ``image`` (uint8 HxWx3) under ``key``, atomically."""
        buffer = io.BytesIO()
        np.save(buffer, np.ascontiguousarray(image, dtype=np.uint8), allow_pickle=False)
        return atomic_write_bytes(self.path(key), buffer.getvalue())
