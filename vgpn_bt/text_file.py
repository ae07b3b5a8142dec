"""The bytes of a file users write as text (YAML, tree files), which must be UTF-8."""

from __future__ import annotations


class NotUtf8(ValueError):
    """Bytes that are not UTF-8: ``not UTF-8: byte 0xe9 at byte offset 5`` (no file name: the
    caller's error names the file).

    Attributes:
        offset: byte offset of the first byte that is not UTF-8.
        line: the 1-based line it is on.
    """

    def __init__(self, data: bytes, offset: int) -> None:
        super().__init__(f"not UTF-8: byte 0x{data[offset]:02x} at byte offset {offset}")
        self.offset = offset
        self.line = data.count(b"\n", 0, offset) + 1


def decode_utf8(data: bytes) -> str:
    """The text of UTF-8 bytes.

    Raises:
        NotUtf8: the first byte that is not UTF-8, with its offset and line.
    """
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise NotUtf8(data, error.start) from None
