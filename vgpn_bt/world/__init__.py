"""The world model: semantic map (objects), occupancy map (map_server format), frames."""

from vgpn_bt.world.frames import (
    DEFAULT_CAMERA_MOUNT,
    FrameError,
    Pose2D,
    T_base_camera,
    T_map_base,
    matrix_to_pose,
    pose_to_matrix,
    wrap_angle,
)
from vgpn_bt.world.occupancy import MapError, OccupancyMap, load_occupancy_map
from vgpn_bt.world.semantic_map import (
    SemanticMap,
    SemanticMapError,
    WorldObject,
    load_semantic_map,
    semantic_map_from_dict,
)

__all__ = [
    "DEFAULT_CAMERA_MOUNT",
    "FrameError",
    "MapError",
    "OccupancyMap",
    "Pose2D",
    "SemanticMap",
    "SemanticMapError",
    "T_base_camera",
    "T_map_base",
    "WorldObject",
    "load_occupancy_map",
    "load_semantic_map",
    "matrix_to_pose",
    "pose_to_matrix",
    "semantic_map_from_dict",
    "wrap_angle",
]
