"""Byte layout of the OpenNI .oni recording format, version 1.0.1.0 (reference §14.2).

All integers little-endian, structures packed. A file is a 24-byte header followed by records;
each record is a 28-byte header, its fields, then an optional payload.
"""

from __future__ import annotations

import struct

FILE_MAGIC = b"NI10"
FILE_VERSION = (1, 0, 1, 0)  # major, minor, maintenance, build: 64-bit records and seek entries
OLDEST_PLAYABLE_VERSION = (1, 0, 0, 4)
FILE_HEADER = struct.Struct("<4sBBHIQI")  # magic, major, minor, maintenance, build, max ts, max id
RECORD_MAGIC = 0x0052494E  # "NIR\0"
RECORD_HEADER = struct.Struct("<IIIIIQ")  # magic, type, node id, fields size, payload size, undo
# NODE_ADDED after its name: node type, codec, frames, min ts, max ts, seek-table offset.
NODE_ADDED_FIELDS = struct.Struct("<i4sIQQQ")
SEEK_ENTRY = struct.Struct("<QIQ")  # timestamp, configuration id, NEW_DATA record offset
ALL_ONES_64 = 0xFFFF_FFFF_FFFF_FFFF

# Record types.
NODE_ADDED_1_0_0_4 = 0x02
INT_PROPERTY = 0x03
REAL_PROPERTY = 0x04
STRING_PROPERTY = 0x05
GENERAL_PROPERTY = 0x06
NODE_REMOVED = 0x07
NODE_DATA_BEGIN = 0x08
NODE_STATE_READY = 0x09
NEW_DATA = 0x0A
END = 0x0B
NODE_ADDED_1_0_0_5 = 0x0C
NODE_ADDED = 0x0D
SEEK_TABLE = 0x0E
RECORD_NAMES = {
    NODE_ADDED_1_0_0_4: "NODE_ADDED_1_0_0_4",
    INT_PROPERTY: "INT_PROPERTY",
    REAL_PROPERTY: "REAL_PROPERTY",
    STRING_PROPERTY: "STRING_PROPERTY",
    GENERAL_PROPERTY: "GENERAL_PROPERTY",
    NODE_REMOVED: "NODE_REMOVED",
    NODE_DATA_BEGIN: "NODE_DATA_BEGIN",
    NODE_STATE_READY: "NODE_STATE_READY",
    NEW_DATA: "NEW_DATA",
    END: "END",
    NODE_ADDED_1_0_0_5: "NODE_ADDED_1_0_0_5",
    NODE_ADDED: "NODE_ADDED",
    SEEK_TABLE: "SEEK_TABLE",
}

# Node types (XnProductionNodeType).
NODE_TYPE_DEPTH = 2
NODE_TYPE_IMAGE = 3
NODE_TYPE_IR = 5
NODE_NAMES = {NODE_TYPE_DEPTH: "Depth", NODE_TYPE_IMAGE: "Image", NODE_TYPE_IR: "IR"}

# Codec fourccs, as the 4 ASCII bytes appear in the file.
CODEC_NONE = b"NONE"
CODEC_16Z = b"16zP"
CODEC_16Z_TABLE = b"16zT"
CODEC_JPEG = b"JPEG"
CODEC_8Z = b"Im8z"
DEPTH_CODECS = {"NONE": CODEC_NONE, "16zP": CODEC_16Z, "16zT": CODEC_16Z_TABLE}
COLOR_CODECS = {"NONE": CODEC_NONE, "JPEG": CODEC_JPEG}

# Legacy XnPixelFormat values the recorder also writes ("xnPixelFormat").
XN_PIXEL_FORMAT = {"RGB888": 1, "YUV422": 2, "GRAY8": 3, "GRAY16": 4, "JPEG": 5}
XN_PIXEL_FORMAT.update({"DEPTH_1_MM": 4, "DEPTH_100_UM": 4})

# Property names (literal strings in the file).
PROP_MAP_OUTPUT_MODE = "xnMapOutputMode"  # general: width, height, fps (3 x uint32)
PROP_PIXEL_FORMAT = "oniPixelFormat"  # int: OniPixelFormat
PROP_XN_PIXEL_FORMAT = "xnPixelFormat"  # int: legacy format
PROP_SUPPORTED_PIXEL_FORMATS = "xnSupportedPixelFormats"  # general: 4-byte bit field
PROP_REQUIRED_FRAME_SIZE = "oniRequiredFrameSize"  # int: decoded bytes per frame
PROP_IS_GENERATING = "xnIsGenerating"  # int: 1
PROP_MAX_DEPTH = "xnDeviceMaxDepth"  # int: the depth stream's max value
PROP_SUPPORTED_MODES_COUNT = "xnSupportedMapOutputModesCount"  # int
PROP_SUPPORTED_MODES = "xnSupportedMapOutputModes"  # general: N x (w, h, fps)
PROP_FOV = "xnFOV"  # general: HFOV, VFOV (2 x float64 rad)
PROP_CROPPING_SUPPORTED = "Cropping"  # int: 1
PROP_CROPPING = "xnCropping"  # general: enabled uint32, x, y, width, height (4 x uint16)
PROP_MIRROR_SUPPORTED = "Mirror"  # int: 1
PROP_MIRROR = "xnMirror"  # int: 0 / 1

MAP_OUTPUT_MODE = struct.Struct("<III")
FIELD_OF_VIEW = struct.Struct("<dd")
CROPPING = struct.Struct("<IHHHH")

# What the player cannot do without (OpenNI2 2.2 drops every frame when xnCropping is absent).
REQUIRED_PROPERTIES = (PROP_MAP_OUTPUT_MODE, PROP_PIXEL_FORMAT, PROP_CROPPING)


def encode_string(text: str) -> bytes:
    """A record string: uint32 length including the NUL, the bytes, the NUL."""
    raw = text.encode("ascii") + b"\0"
    return struct.pack("<I", len(raw)) + raw
