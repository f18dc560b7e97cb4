"""An on-disk cache of rendered tactile images, keyed by content hashes.

Each image is a lossless PNG (fast zlib level 1) at
``<root>/<key[:2]>/<key>.png``, written atomically (temp file, fsync, rename)
so a killed run never leaves half an image. The key is a hash of everything
that determines the image (see :func:`touch_key`); nothing is ever stale, so
the cache needs no index and can be deleted at any time.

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
from PIL import Image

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


class TouchCache:
    """PNG files under ``root`` keyed by :func:`touch_key` strings."""

    def __init__(self, root: str | Path | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()

    def path(self, key: str) -> Path:
        return self.root / key[:2] / f"{key}.png"

    def get(self, key: str) -> np.ndarray | None:
        """The cached image for ``key``, or ``None`` (also for an unreadable entry)."""
        path = self.path(key)
        try:
            with Image.open(path) as im:
                return np.asarray(im.convert("RGB"))
        except (FileNotFoundError, NotADirectoryError):
            return None
        except OSError:  # a damaged entry is a miss; it will be rewritten
            return None

    def put(self, key: str, image: np.ndarray) -> Path:
        buffer = io.BytesIO()
        Image.fromarray(image).save(buffer, format="PNG", compress_level=1)
        return atomic_write_bytes(self.path(key), buffer.getvalue())
