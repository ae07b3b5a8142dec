"""Reading the image files users give (map images, photos), refusing huge ones before decoding."""

from __future__ import annotations

import warnings
from pathlib import Path

from PIL import Image, UnidentifiedImageError


class ImageFileError(ValueError):
    """The image cannot be read, or is too large; the message names the file."""


def read_image(path: Path, *, max_pixels: int) -> Image.Image:
    """The decoded image in ``path``, its size checked from the header before any pixel is read.

    Args:
        path: the image file.
        max_pixels: the most width x height accepted.

    Raises:
        ImageFileError: no such file, not an image, a malformed one (e.g. a PGM with maxval
            70000), more than ``max_pixels`` pixels, or beyond Pillow's own limit (twice
            ``Image.MAX_IMAGE_PIXELS``), which Pillow checks first.
    """
    try:
        with warnings.catch_warnings():
            # Pillow warns past its own pixel limit and refuses at twice it, whatever
            # max_pixels is; we check ours below.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(path)
    except FileNotFoundError:
        raise ImageFileError(f"{path}: no such file") from None
    except Image.DecompressionBombError as error:
        raise ImageFileError(
            f"{path}: beyond Pillow's decompression-bomb limit ({error})"
        ) from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError) as error:
        raise ImageFileError(f"{path}: not a readable image ({_reason(error)})") from None
    with image:
        width, height = image.size
        if width * height > max_pixels:
            raise ImageFileError(
                f"{path}: more than the {max_pixels} pixels accepted: {width}x{height}"
            )
        try:
            image.load()
        except (OSError, ValueError, SyntaxError) as error:
            raise ImageFileError(f"{path}: not a readable image ({_reason(error)})") from None
    return image


def _reason(error: Exception) -> str:
    """Pillow's message, without the bytes repr some of its header errors carry (b'...')."""
    text = str(error)
    if len(error.args) == 1 and isinstance(error.args[0], bytes):
        text = error.args[0].decode("ascii", "replace")
    return text
