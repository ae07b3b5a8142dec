"""The occupancy map: a ROS map_server / Nav2 YAML + image pair, read with Nav2's semantics.

What Nav2's ``map_io`` does, and so what this does (reference §4.1):

* YAML keys ``image`` (absolute, or relative to the YAML file's directory), ``resolution``
  (m/pixel), ``origin`` [x, y, yaw] (the pose of the lower-left pixel's corner; exactly three
  values), ``occupied_thresh``, ``free_thresh``, ``negate`` (0/1 or a bool), optional ``mode``
  (``trinary`` default, ``scale``, ``raw``).
* Each pixel's colour channels are averaged to a shade in [0, 1]; in trinary mode an image with
  alpha averages the alpha in as a fourth channel. Occupancy ``p = 1 - shade`` (``shade`` when
  ``negate``). Trinary: ``p > occupied_thresh`` -> 100, ``p < free_thresh`` -> 0, else -1.
  Scale: a pixel that is not fully opaque -> -1; thresholds as trinary; between them
  ``rint((p - free) / (occupied - free) * 100)``. Raw: ``round(shade * 255)`` used as is, values
  above 100 -> -1 (negate does not apply).
* Image row 0 is the top of the map: grid row ``r`` is image row ``height - 1 - r``.

Cells are addressed ``(row, col)`` with row 0 at the bottom (smallest y in the map's own frame);
``grid[row, col]``. Cell centres are at ``origin ⊕ ((col + 0.5) res, (row + 0.5) res)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from PIL import Image

from vgpn_bt.image_file import ImageFileError, read_image
from vgpn_bt.world.frames import Pose2D
from vgpn_bt.yaml_file import YamlFileError, read_yaml

OCCUPIED = 100
FREE = 0
UNKNOWN = -1
MODES = ("trinary", "scale", "raw")
# 4096 x 4096 cells: 200 m square at 5 cm (the shipped worlds are 160 x 120). Reading one takes
# 8 bytes per cell and channel as floats, so a larger image is refused before it is decoded.
MAX_MAP_CELLS = 4096 * 4096


class MapError(ValueError):
    """An occupancy map that cannot be loaded; the message names the file and the field.

    Args:
        message: what is wrong.
        path: the YAML (or image) file.
        field: the YAML key at fault, if any.
    """

    def __init__(self, message: str, *, path: Path | str, field: str | None = None) -> None:
        self.path = Path(path)
        self.field = field
        where = f"{self.path}" + (f": field '{field}'" if field else "")
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """An occupancy grid in the map frame.

    Args:
        grid: (height, width) int8, values 0..100 (occupancy %) or -1 unknown; row 0 at the bottom.
        resolution: metres per cell.
        origin: the pose of cell (0, 0)'s lower-left corner in the map frame (yaw included).
        occupied_thresh, free_thresh: the thresholds the map was read with (probabilities).
        source: the YAML file it came from, if any.
    """

    grid: np.ndarray
    resolution: float
    origin: Pose2D
    occupied_thresh: float = 0.65
    free_thresh: float = 0.25
    source: Path | None = None

    @property
    def height(self) -> int:
        """Number of rows."""
        return int(self.grid.shape[0])

    @property
    def width(self) -> int:
        """Number of columns."""
        return int(self.grid.shape[1])

    @property
    def occupied_level(self) -> int:
        """Grid values at or above this count as occupied (100 in trinary maps)."""
        return OCCUPIED

    def world_to_map_frame(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Map-frame points to the grid's own metric frame (origin at cell (0,0)'s corner)."""
        dx = np.asarray(x, dtype=float) - self.origin.x
        dy = np.asarray(y, dtype=float) - self.origin.y
        c, s = math.cos(self.origin.theta), math.sin(self.origin.theta)
        return np.stack((c * dx + s * dy, -s * dx + c * dy), axis=-1)

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """The (row, col) of the cell containing map point (x, y); may lie outside the grid."""
        local = self.world_to_map_frame(x, y)
        return int(math.floor(local[1] / self.resolution)), int(
            math.floor(local[0] / self.resolution)
        )

    def world_to_cells(self, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised ``world_to_cell``: integer (rows, cols) arrays."""
        local = self.world_to_map_frame(xs, ys)
        rows = np.floor(local[..., 1] / self.resolution).astype(np.int64)
        cols = np.floor(local[..., 0] / self.resolution).astype(np.int64)
        return rows, cols

    def cell_to_world(self, row: float, col: float) -> tuple[float, float]:
        """The map-frame centre of cell (row, col)."""
        u = (col + 0.5) * self.resolution
        v = (row + 0.5) * self.resolution
        c, s = math.cos(self.origin.theta), math.sin(self.origin.theta)
        return self.origin.x + c * u - s * v, self.origin.y + s * u + c * v

    def cells_to_world(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Vectorised ``cell_to_world``: (N, 2) map-frame centres."""
        u = (np.asarray(cols, dtype=float) + 0.5) * self.resolution
        v = (np.asarray(rows, dtype=float) + 0.5) * self.resolution
        c, s = math.cos(self.origin.theta), math.sin(self.origin.theta)
        return np.stack((self.origin.x + c * u - s * v, self.origin.y + s * u + c * v), axis=-1)

    def in_bounds(self, row: int, col: int) -> bool:
        """True when (row, col) is a cell of the grid."""
        return 0 <= row < self.height and 0 <= col < self.width

    def value_at(self, x: float, y: float) -> int:
        """The grid value at map point (x, y); -1 (unknown) outside the grid."""
        row, col = self.world_to_cell(x, y)
        return int(self.grid[row, col]) if self.in_bounds(row, col) else UNKNOWN

    def is_occupied(self, x: float, y: float) -> bool:
        """True when the cell under (x, y) is occupied; outside the grid counts as unknown."""
        return self.value_at(x, y) >= self.occupied_level

    def is_free(self, x: float, y: float) -> bool:
        """True when the cell under (x, y) is known free (value 0)."""
        return self.value_at(x, y) == FREE

    def occupied_mask(self) -> np.ndarray:
        """Boolean (height, width): occupied cells."""
        return self.grid >= self.occupied_level

    def unknown_mask(self) -> np.ndarray:
        """Boolean (height, width): unknown cells."""
        return self.grid < 0

    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the grid's axis-aligned bounding box in the map frame."""
        corners = np.array(
            [
                self.cell_to_world(r, c)
                for r in (-0.5, self.height - 0.5)
                for c in (-0.5, self.width - 0.5)
            ]
        )
        return (
            float(corners[:, 0].min()),
            float(corners[:, 0].max()),
            float(corners[:, 1].min()),
            float(corners[:, 1].max()),
        )

    @classmethod
    def from_grid(
        cls, grid: np.ndarray, *, resolution: float, origin: Pose2D | tuple = (0.0, 0.0, 0.0)
    ) -> OccupancyMap:
        """An occupancy map from an in-memory grid (row 0 at the bottom), for tests and the sim."""
        origin = origin if isinstance(origin, Pose2D) else Pose2D(*origin)
        return cls(
            grid=np.asarray(grid, dtype=np.int8), resolution=float(resolution), origin=origin
        )


def _number(doc: dict, key: str, path: Path) -> float:
    if key not in doc:
        raise MapError("missing (required)", path=path, field=key)
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MapError(f"expected a number, got {value!r}", path=path, field=key)
    return float(value)


def _negate(doc: dict, path: Path) -> bool:
    if "negate" not in doc:
        raise MapError("missing (required; 0 or 1)", path=path, field="negate")
    value = doc["negate"]
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    raise MapError(f"expected 0 or 1, got {value!r}", path=path, field="negate")


def _image_arrays(image_path: Path, yaml_path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """The image as (shade in [0,1] per channel: (H, W, C)) and alpha in [0,1] or None."""
    try:
        image = read_image(image_path, max_pixels=MAX_MAP_CELLS)
    except ImageFileError as error:
        raise MapError(f"cannot read image {error}", path=yaml_path, field="image") from None
    mode = image.mode
    if mode in ("I;16", "I;16B", "I;16L", "I"):
        # 16-bit grey PGM (maxval > 255): scale by the 16-bit range.
        grey = np.asarray(image, dtype=np.float64) / 65535.0
        return grey[..., None], None
    if mode == "F":
        raise MapError(f"float image mode {mode!r} is not a map image", path=image_path)
    has_alpha = mode in ("LA", "RGBA", "PA", "La", "RGBa") or (
        mode == "P" and "transparency" in image.info
    )
    if mode in ("1", "L"):
        array = np.asarray(image.convert("L"), dtype=np.float64)[..., None]
        return array / 255.0, None
    converted = image.convert("RGBA" if has_alpha else "RGB")
    array = np.asarray(converted, dtype=np.float64) / 255.0
    if has_alpha:
        return array[..., :3], array[..., 3]
    return array, None


def occupancy_from_image(
    shades: np.ndarray,
    alpha: np.ndarray | None,
    *,
    mode: str,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
) -> np.ndarray:
    """Nav2's pixel interpretation: channel shades (H, W, C) in [0,1] -> int8 grid, image order.

    Args:
        shades: colour channels scaled to [0, 1].
        alpha: the alpha channel in [0, 1] (1 = opaque), or None.
        mode: trinary, scale or raw.
        negate: swap the meaning of black and white.
        occupied_thresh, free_thresh: probabilities.

    Returns:
        (H, W) int8 with image row 0 first (not yet flipped).
    """
    channels = shades
    if mode == "trinary" and alpha is not None:
        channels = np.concatenate((shades, alpha[..., None]), axis=-1)
    shade = channels.mean(axis=-1)
    if mode == "raw":
        value = np.round(shade * 255.0)
        return np.where(value <= OCCUPIED, value, UNKNOWN).astype(np.int8)
    occ = shade if negate else 1.0 - shade
    grid = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    occupied = occupied_thresh < occ
    free = occ < free_thresh
    grid[occupied] = OCCUPIED
    grid[free] = FREE
    if mode == "scale":
        between = ~occupied & ~free
        scaled = np.rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100.0)
        grid[between] = scaled[between].astype(np.int8)
        if alpha is not None:
            grid[alpha < 1.0] = UNKNOWN
    return grid


def load_occupancy_map(yaml_path: str | Path) -> OccupancyMap:
    """Load a map_server / Nav2 map YAML and its image.

    Args:
        yaml_path: the map's YAML file.

    Returns:
        The OccupancyMap (grid row 0 = bottom of the image).

    Raises:
        MapError: unreadable file, missing or malformed key, unreadable image; the message names
            the file and the key.
    """
    path = Path(yaml_path)
    try:
        doc: Any = read_yaml(path)
    except YamlFileError as error:
        raise MapError(str(error), path=path) from None
    if not isinstance(doc, dict):
        raise MapError("expected a mapping of map keys at the top level", path=path)

    image_value = doc.get("image")
    if not isinstance(image_value, str) or not image_value.strip():
        raise MapError(f"missing or not a file name: {image_value!r}", path=path, field="image")
    image_path = Path(image_value).expanduser()
    if not image_path.is_absolute():
        image_path = path.parent / image_path

    resolution = _number(doc, "resolution", path)
    if resolution <= 0.0:
        raise MapError(f"must be > 0, got {resolution}", path=path, field="resolution")

    origin_value = doc.get("origin")
    if (
        not isinstance(origin_value, list | tuple)
        or len(origin_value) != 3
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in origin_value
        )
    ):
        raise MapError(
            f"expected [x, y, yaw] (exactly 3 numbers), got {origin_value!r}",
            path=path,
            field="origin",
        )

    occupied_thresh = _number(doc, "occupied_thresh", path)
    free_thresh = _number(doc, "free_thresh", path)
    for key, value in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if not 0.0 <= value <= 1.0:
            raise MapError(f"must be within [0, 1], got {value}", path=path, field=key)
    if free_thresh > occupied_thresh:
        raise MapError(
            f"free_thresh {free_thresh} exceeds occupied_thresh {occupied_thresh}",
            path=path,
            field="free_thresh",
        )

    mode = doc.get("mode", "trinary")
    if not isinstance(mode, str) or mode.lower() not in MODES:
        raise MapError(f"expected one of {MODES}, got {mode!r}", path=path, field="mode")
    mode = mode.lower()
    negate = _negate(doc, path)

    shades, alpha = _image_arrays(image_path, path)
    image_grid = occupancy_from_image(
        shades,
        alpha,
        mode=mode,
        negate=negate,
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
    )
    return OccupancyMap(
        grid=np.ascontiguousarray(image_grid[::-1]),
        resolution=resolution,
        origin=Pose2D(*(float(v) for v in origin_value)),
        occupied_thresh=occupied_thresh,
        free_thresh=free_thresh,
        source=path,
    )


def save_occupancy_map(
    occupancy: OccupancyMap, yaml_path: str | Path, *, image_name: str | None = None
) -> Path:
    """Write a trinary PGM + YAML the way Nav2's map saver does (0 occupied, 254 free, 205 unknown).

    Args:
        occupancy: the map (values <= 25 written free, >= 65 occupied, the rest unknown).
        yaml_path: where to write the YAML; the PGM goes next to it.
        image_name: the PGM's file name (default: the YAML's stem + ``.pgm``).

    Returns:
        The YAML path.
    """
    yaml_path = Path(yaml_path)
    image_name = image_name or f"{yaml_path.stem}.pgm"
    # 0.196 (the ROS 1 saver's value), not Nav2's 0.25: with 0.25 the grey 205 reloads as free.
    occupied_thresh, free_thresh = 0.65, 0.196
    pixels = np.full(occupancy.grid.shape, 205, dtype=np.uint8)
    known = occupancy.grid >= 0
    pixels[known & (occupancy.grid <= free_thresh * 100.0)] = 254
    pixels[occupancy.grid >= occupied_thresh * 100.0] = 0
    Image.fromarray(pixels[::-1]).save(yaml_path.parent / image_name)
    doc = {
        "image": image_name,
        "mode": "trinary",
        "resolution": occupancy.resolution,
        "origin": [occupancy.origin.x, occupancy.origin.y, occupancy.origin.theta],
        "negate": 0,
        "occupied_thresh": occupied_thresh,
        "free_thresh": free_thresh,
    }
    yaml_path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return yaml_path
