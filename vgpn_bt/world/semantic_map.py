"""The semantic map: the annotated objects of the room (DESIGN.md §4).

File format (YAML)::

    map: room.yaml            # optional: the occupancy map YAML, relative to this file
    objects:
      - id: chair_1           # unique
        category: chair       # singular noun, as the user says it
        attributes: [black]   # adjectives (optional, default none)
        position: [2.0, 1.5]  # centre on the floor, map metres
        size: [0.5, 0.5, 0.9] # dx, dy, dz metres (dx along the object's own x axis)
        yaw: 0.0              # rad, optional

Every error names the file, the object (index and id) and the field.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vgpn_bt.language.vocabulary import Vocabulary
from vgpn_bt.yaml_file import YamlFileError, read_yaml

OBJECT_KEYS = frozenset({"id", "category", "attributes", "position", "size", "yaw"})
TOP_LEVEL_KEYS = frozenset({"map", "objects", "name", "description"})


class SemanticMapError(ValueError):
    """A semantic map that breaks the format.

    Args:
        message: what is wrong.
        path: the file (None for in-memory maps).
        index: the object's position in ``objects`` (None for top-level problems).
        object_id: the object's id, when it has a readable one.
        field: the key at fault.
    """

    def __init__(
        self,
        message: str,
        *,
        path: Path | str | None,
        index: int | None = None,
        object_id: str | None = None,
        field: str | None = None,
    ) -> None:
        self.path = None if path is None else Path(path)
        self.index = index
        self.object_id = object_id
        self.field = field
        parts = [str(self.path) if self.path is not None else "<semantic map>"]
        if index is not None:
            parts.append(f"objects[{index}]" + (f" (id {object_id!r})" if object_id else ""))
        if field is not None:
            parts.append(f"field '{field}'")
        super().__init__(": ".join(parts) + f": {message}")


@dataclass(frozen=True)
class WorldObject:
    """One annotated object: a box standing on the floor.

    Args:
        id: unique name ("chair_1").
        category: singular noun, lower case ("chair").
        attributes: adjectives, lower case ("black",).
        position: (x, y) of the box's centre on the floor, map metres.
        size: (dx, dy, dz) metres; dx along the object's own x axis (after ``yaw``).
        yaw: rotation of the box about z (rad).
    """

    id: str
    category: str
    attributes: tuple[str, ...] = ()
    position: tuple[float, float] = (0.0, 0.0)
    size: tuple[float, float, float] = (0.5, 0.5, 0.5)
    yaw: float = 0.0

    @property
    def xy(self) -> np.ndarray:
        """The centre on the floor as a (2,) array."""
        return np.asarray(self.position, dtype=float)

    @property
    def height(self) -> float:
        """The box's height dz (m)."""
        return self.size[2]

    def matches(self, category: str | None, attributes: Iterable[str] = ()) -> bool:
        """True when the category matches (None: any) and every given attribute is one of ours."""
        if category is not None and category.lower() != self.category:
            return False
        return all(a.lower() in self.attributes for a in attributes)

    def footprint(self) -> np.ndarray:
        """The box's four floor corners, (4, 2), counter-clockwise."""
        hx, hy = self.size[0] / 2.0, self.size[1] / 2.0
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return local @ np.array([[c, s], [-s, c]]) + self.xy

    def to_local(self, points: np.ndarray) -> np.ndarray:
        """Map-frame points (..., 3) into the box's frame (centre on the floor, axes along size)."""
        points = np.asarray(points, dtype=float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx = points[..., 0] - self.position[0]
        dy = points[..., 1] - self.position[1]
        return np.stack((c * dx + s * dy, -s * dx + c * dy, points[..., 2]), axis=-1)

    def distance_to_floor_point(self, x: float, y: float) -> float:
        """Distance (m) from a floor point to the box's footprint (0 inside it)."""
        local = self.to_local(np.array([x, y, 0.0]))
        ex = max(abs(local[0]) - self.size[0] / 2.0, 0.0)
        ey = max(abs(local[1]) - self.size[1] / 2.0, 0.0)
        return math.hypot(ex, ey)

    def to_json(self) -> dict[str, Any]:
        """A JSON-friendly dict in the file's format."""
        return {
            "id": self.id,
            "category": self.category,
            "attributes": list(self.attributes),
            "position": list(self.position),
            "size": list(self.size),
            "yaw": self.yaw,
        }


@dataclass(frozen=True)
class SemanticMap:
    """The room's objects, and where its occupancy map is.

    Args:
        objects: the annotated objects, in file order.
        map_path: the occupancy map YAML (resolved relative to the semantic map file), or None.
        source: the file it was read from, or None.
    """

    objects: tuple[WorldObject, ...] = ()
    map_path: Path | None = None
    source: Path | None = None
    _by_id: dict[str, WorldObject] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        for index, obj in enumerate(self.objects):
            if obj.id in self._by_id:
                raise SemanticMapError(
                    "duplicate id", path=self.source, index=index, object_id=obj.id, field="id"
                )
            self._by_id[obj.id] = obj

    def get(self, object_id: str) -> WorldObject:
        """The object with this id.

        Raises:
            KeyError: no object has this id.
        """
        try:
            return self._by_id[object_id]
        except KeyError:
            raise KeyError(f"no object with id {object_id!r} in the semantic map") from None

    def __contains__(self, object_id: object) -> bool:
        return object_id in self._by_id

    def __len__(self) -> int:
        return len(self.objects)

    def matching(
        self, category: str | None, attributes: Iterable[str] = ()
    ) -> tuple[WorldObject, ...]:
        """Every object whose category matches and that carries all the given attributes."""
        attributes = tuple(attributes)
        return tuple(o for o in self.objects if o.matches(category, attributes))

    def categories(self) -> frozenset[str]:
        """The categories present."""
        return frozenset(o.category for o in self.objects)

    def vocabulary(self) -> Vocabulary:
        """The words this world gives the parser: its categories and attributes."""
        return Vocabulary.of(
            categories=(o.category for o in self.objects),
            attributes=(a for o in self.objects for a in o.attributes),
        )

    def load_occupancy(self):
        """The occupancy map named by ``map:``.

        Raises:
            SemanticMapError: the file has no ``map:``.
            vgpn_bt.world.occupancy.MapError: the occupancy map cannot be loaded.
        """
        from vgpn_bt.world.occupancy import load_occupancy_map

        if self.map_path is None:
            raise SemanticMapError("no occupancy map given", path=self.source, field="map")
        return load_occupancy_map(self.map_path)


def _finite_numbers(value: Any, count: int) -> tuple[float, ...] | None:
    if not isinstance(value, list | tuple) or len(value) != count:
        return None
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        return None
    numbers = tuple(float(v) for v in value)
    return numbers if all(math.isfinite(v) for v in numbers) else None


def _word(value: Any) -> str | None:
    if not isinstance(value, str) or not value.strip() or any(ch.isspace() for ch in value.strip()):
        return None
    return value.strip().lower()


def parse_object(entry: Any, *, index: int, path: Path | None) -> WorldObject:
    """One ``objects`` entry, validated.

    Raises:
        SemanticMapError: naming the object's index, id and the field.
    """
    if not isinstance(entry, dict):
        raise SemanticMapError(f"expected a mapping, got {entry!r}", path=path, index=index)
    raw_id = entry.get("id")
    object_id = raw_id.strip() if isinstance(raw_id, str) else None

    def fail(message: str, key: str) -> SemanticMapError:
        return SemanticMapError(message, path=path, index=index, object_id=object_id, field=key)

    unknown = sorted(str(k) for k in set(entry) - OBJECT_KEYS)
    if unknown:
        raise fail(f"unknown key (allowed: {sorted(OBJECT_KEYS)})", unknown[0])
    if not object_id:
        raise fail(f"missing or not a non-empty string: {raw_id!r}", "id")
    for key in ("category", "position", "size"):
        if key not in entry:
            raise fail("missing (required)", key)
    category = _word(entry["category"])
    if category is None:
        raise fail(f"expected one word, got {entry['category']!r}", "category")
    attributes_value = entry.get("attributes", [])
    if attributes_value is None:
        attributes_value = []
    if not isinstance(attributes_value, list):
        raise fail(f"expected a list of words, got {attributes_value!r}", "attributes")
    attributes = []
    for value in attributes_value:
        word = _word(value)
        if word is None:
            raise fail(f"expected one word per attribute, got {value!r}", "attributes")
        attributes.append(word)
    position = _finite_numbers(entry["position"], 2)
    if position is None:
        raise fail(f"expected [x, y] in metres, got {entry['position']!r}", "position")
    size = _finite_numbers(entry["size"], 3)
    if size is None or min(size) <= 0.0:
        raise fail(f"expected [dx, dy, dz], three positive metres, got {entry['size']!r}", "size")
    yaw_value = entry.get("yaw", 0.0)
    yaw = _finite_numbers([yaw_value], 1)
    if yaw is None:
        raise fail(f"expected a number (rad), got {yaw_value!r}", "yaw")
    return WorldObject(
        id=object_id,
        category=category,
        attributes=tuple(attributes),
        position=(position[0], position[1]),
        size=(size[0], size[1], size[2]),
        yaw=yaw[0],
    )


def semantic_map_from_dict(doc: Any, *, path: Path | str | None = None) -> SemanticMap:
    """A SemanticMap from an already-parsed YAML document.

    Args:
        doc: the mapping with ``objects`` (and optional ``map``).
        path: the file it came from (for messages, and to resolve ``map:``).

    Raises:
        SemanticMapError: naming the file, object and field.
    """
    path = None if path is None else Path(path)
    if not isinstance(doc, dict):
        raise SemanticMapError("expected a mapping with 'objects' at the top level", path=path)
    unknown = sorted(str(k) for k in set(doc) - TOP_LEVEL_KEYS)
    if unknown:
        raise SemanticMapError(
            f"unknown top-level key (allowed: {sorted(TOP_LEVEL_KEYS)})",
            path=path,
            field=unknown[0],
        )
    entries = doc.get("objects")
    if entries is None:
        raise SemanticMapError("missing (required)", path=path, field="objects")
    if not isinstance(entries, list):
        raise SemanticMapError(f"expected a list, got {entries!r}", path=path, field="objects")
    objects = []
    seen: dict[str, int] = {}
    for index, entry in enumerate(entries):
        obj = parse_object(entry, index=index, path=path)
        if obj.id in seen:
            raise SemanticMapError(
                f"duplicate id (first used by objects[{seen[obj.id]}])",
                path=path,
                index=index,
                object_id=obj.id,
                field="id",
            )
        seen[obj.id] = index
        objects.append(obj)
    map_value = doc.get("map")
    map_path = None
    if map_value is not None:
        if not isinstance(map_value, str) or not map_value.strip():
            raise SemanticMapError(
                f"expected a file path, got {map_value!r}", path=path, field="map"
            )
        map_path = Path(map_value).expanduser()
        if not map_path.is_absolute() and path is not None:
            map_path = path.parent / map_path
    return SemanticMap(objects=tuple(objects), map_path=map_path, source=path)


def load_semantic_map(path: str | Path) -> SemanticMap:
    """Load and validate a semantic map YAML.

    Args:
        path: the file.

    Returns:
        The SemanticMap.

    Raises:
        SemanticMapError: unreadable file, bad YAML, or a malformed object (naming file, object
            index and id, and field).
    """
    path = Path(path)
    try:
        doc = read_yaml(path)
    except YamlFileError as error:
        raise SemanticMapError(str(error), path=path) from None
    return semantic_map_from_dict(doc, path=path)
