"""Calibration views as 8-bit grey images: arrays, image files and globs of them."""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TypeAlias

import cv2
import numpy as np

from ..errors import CalibrationError, ImageFormatError

#: What the intrinsic calibration accepts as one view: a path, a glob (``"photos/*.jpg"``) or an
#: image already in memory.
ImageInput: TypeAlias = np.ndarray | str | os.PathLike[str]


class _Unusable(Exception):
    """Why one view cannot be used (internal: becomes a SkippedView or, when strict, an error)."""


def _grey_or_raise(image: object) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise _Unusable(f"expected a numpy array, got {type(image).__name__}")
    if image.dtype not in (np.uint8, np.uint16):
        raise _Unusable(f"pixel type {image.dtype}; expected uint8 or uint16")
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim == 3 and image.shape[2] in (3, 4):
        code = cv2.COLOR_BGR2GRAY if image.shape[2] == 3 else cv2.COLOR_BGRA2GRAY
        image = cv2.cvtColor(np.ascontiguousarray(image), code)
    elif image.ndim != 2:
        raise _Unusable(f"shape {image.shape}; expected HxW, HxWx1, HxWx3 (BGR) or HxWx4 (BGRA)")
    if image.shape[0] < 2 or image.shape[1] < 2:
        raise _Unusable(f"image of {image.shape[1]}x{image.shape[0]} pixels is empty")
    if image.dtype == np.uint16:
        peak = int(image.max())
        scale = 255.0 / peak if peak > 0 else 0.0
        return np.round(image.astype(np.float64) * scale).astype(np.uint8)
    return image


def to_grey_u8(image: np.ndarray, name: str = "image") -> np.ndarray:
    """The 8-bit grey image that chessboard detection works on.

    Accepted: uint8 or uint16 pixels; HxW, HxWx1, HxWx3 (BGR, as OpenCV loads colour) or HxWx4
    (BGRA: the alpha channel is dropped). Colour becomes grey with :func:`cv2.cvtColor`'s
    weights. 16-bit grey is scaled so that its brightest pixel becomes 255 (``round(v·255/max)``),
    which keeps the whole contrast of a 10- or 12-bit sensor stored in 16 bits; corner positions
    do not depend on the grey scale. Anything else raises :class:`ImageFormatError` naming
    ``name``.
    """
    try:
        return _grey_or_raise(image)
    except _Unusable as e:
        raise ImageFormatError(f"{name}: {e}") from None


def _read_grey_or_raise(path: Path) -> np.ndarray:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise _Unusable("file not found") from None
    except IsADirectoryError:
        raise _Unusable("is a directory, not an image") from None
    except OSError as e:
        raise _Unusable(f"cannot read the file: {e.strerror or e}") from None
    # imdecode rather than imread: it reports nothing on stderr and takes any path Python can open.
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED) if data else None
    if image is None:
        raise _Unusable("not a readable image (empty, truncated or of an unknown format)")
    return _grey_or_raise(image)


def read_grey_image(path: str | os.PathLike[str]) -> np.ndarray:
    """Load an image file as 8-bit grey (converted as :func:`to_grey_u8` describes).

    Raises :class:`ImageFormatError` naming the file when it is missing, unreadable or not an
    image of a supported pixel type.
    """
    try:
        return _read_grey_or_raise(Path(path))
    except _Unusable as e:
        raise ImageFormatError(f"{os.fspath(path)}: {e}") from None


_GLOB_CHARS = re.compile(r"[*?\[]")


def _expand_inputs(images: ImageInput | Iterable[ImageInput]) -> list[tuple[str, Any]]:
    """``(name, array | Path | None)`` per view; None for a glob that matched no file."""
    items: Iterable[Any] = [images] if isinstance(images, str | os.PathLike) else images
    out: list[tuple[str, Any]] = []
    for k, item in enumerate(items):
        if isinstance(item, np.ndarray):
            out.append((f"array[{k}]", item))
            continue
        if not isinstance(item, str | os.PathLike):
            raise CalibrationError(
                f"images[{k}]: expected a path, a glob or a numpy array, got {type(item).__name__}"
            )
        text = os.fspath(item)
        if not isinstance(text, str):
            raise CalibrationError(f"images[{k}]: a bytes path; pass it as str or pathlib.Path")
        # A glob character in the name of a file that exists is taken literally.
        if isinstance(item, str) and _GLOB_CHARS.search(text) and not Path(text).exists():
            matches = sorted(glob.glob(text, recursive=True))
            out.extend((m, Path(m)) for m in matches)
            if not matches:
                out.append((text, None))
        else:
            out.append((text, Path(text)))
    return out
