"""A contact sheet of a fabric catalogue: several touches of each fabric side by side.

One cell per fabric, in catalogue order, ``columns`` cells to a row; a cell
shows the fabric's id and name above ``touches`` touches at seeded random
poses (:func:`robot.sensors.interface.sample_pose`), so a person can judge at a glance
how real the images look and how alike the fabrics are.
"""

from __future__ import annotations

import io
import math
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from protocols.atomic import atomic_write_bytes
from robot.core.errors import SensorError
from robot.sensors.interface import IMAGE_HEIGHT, IMAGE_WIDTH, PoseLimits, Sensor, sample_pose

__all__ = ["contact_sheet", "write_contact_sheet"]

_LABEL_PX = 16
_GAP_PX = 6


def contact_sheet(
    sensor: Sensor,
    fabrics: Sequence[str],
    *,
    names: dict[str, str] | None = None,
    touches: int = 4,
    seed: int = 0,
    scale: float = 0.5,
    columns: int = 5,
    limits: PoseLimits | None = None,
) -> Image.Image:
    """Build the contact sheet image.

    Parameters
    ----------
    sensor
        Any :class:`~robot.sensors.interface.Sensor`.
    fabrics
        Fabric ids, in the order shown.
    names
        Optional description per fabric id, printed after the id.
    touches
        Touches per fabric, laid out in a near-square block.
    seed
        Seed of the poses; a fabric's poses come from
        ``numpy.random.default_rng([seed, crc32(fabric id)])``, so they do not
        depend on which other fabrics are shown; the sensor is reset with ``seed``.
    scale
        Size of each touch relative to 320x240.
    columns
        Fabric cells per row of the sheet.
    limits
        Pose ranges (default :class:`~robot.sensors.interface.PoseLimits`).
    """
    if touches < 1 or columns < 1 or not 0.05 <= scale <= 1.0:
        raise SensorError("contact sheet: touches and columns must be >= 1 and scale in "
                          "[0.05, 1]")
    if not fabrics:
        raise SensorError("contact sheet: no fabrics to show")
    names = names or {}
    tw, th = max(1, round(IMAGE_WIDTH * scale)), max(1, round(IMAGE_HEIGHT * scale))
    per_row = math.ceil(math.sqrt(touches))
    block_rows = math.ceil(touches / per_row)
    cell_w = per_row * tw
    cell_h = _LABEL_PX + block_rows * th
    grid_cols = min(columns, len(fabrics))
    grid_rows = math.ceil(len(fabrics) / grid_cols)
    sheet = Image.new("RGB", (grid_cols * cell_w + (grid_cols + 1) * _GAP_PX,
                              grid_rows * cell_h + (grid_rows + 1) * _GAP_PX), (24, 24, 24))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default()
    requests = []
    for fabric in fabrics:
        rng = np.random.default_rng([seed, zlib.crc32(fabric.encode("utf-8"))])
        requests += [(fabric, sample_pose(rng, limits)) for _ in range(touches)]
    sensor.reset(seed=seed)
    readings = sensor.touch_many(requests)  # batched where the backend can
    for index, fabric in enumerate(fabrics):
        gx, gy = index % grid_cols, index // grid_cols
        x0 = _GAP_PX + gx * (cell_w + _GAP_PX)
        y0 = _GAP_PX + gy * (cell_h + _GAP_PX)
        label = f"{fabric}  {names.get(fabric, '')}".strip()
        max_chars = max(4, cell_w // 6)
        draw.text((x0 + 2, y0 + 2), label[:max_chars], fill=(235, 235, 235), font=font)
        for k in range(touches):
            thumb = Image.fromarray(readings[index * touches + k].image)
            if (tw, th) != (IMAGE_WIDTH, IMAGE_HEIGHT):
                thumb = thumb.resize((tw, th), Image.Resampling.LANCZOS)
            sheet.paste(thumb, (x0 + (k % per_row) * tw, y0 + _LABEL_PX + (k // per_row) * th))
    return sheet


def write_contact_sheet(path: str | Path, sheet: Image.Image, *, colors: int | None = None) -> Path:
    """Write ``sheet`` as PNG atomically; ``colors`` quantises it (smaller files)."""
    image = (sheet.quantize(colors=colors, method=Image.Quantize.MEDIANCUT,
                            dither=Image.Dither.NONE) if colors else sheet)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    return atomic_write_bytes(path, buffer.getvalue())
