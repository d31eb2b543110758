"""One allowance of bytes for everything a file makes the loader allocate:
buffers read, accessors decoded, images decoded, morph targets converted.
Each is charged before it is made, so a small hostile file (huge counts
over a tiny buffer, one image referenced many times) cannot exhaust memory."""

from __future__ import annotations

from .document import Document


class Budget:
    """Bytes left of ``LoadOptions.max_bytes`` for one file."""

    def __init__(self, doc: Document, limit: int):
        self.doc = doc
        self.limit = limit
        self.spent = 0

    @property
    def left(self) -> int:
        """Bytes that may still be allocated."""
        return self.limit - self.spent

    def charge(self, nbytes: int, pointer: str, what: str) -> None:
        """Spend ``nbytes`` on ``what`` (at ``pointer``), or refuse with an AssetError naming it."""
        if nbytes > self.left:
            raise self.doc.error(pointer, f"{what} needs {nbytes} bytes, more than the {self.left} left of the "
                                 f"file's limit of {self.limit} bytes (LoadOptions.max_bytes)",
                                 hint="raise LoadOptions.max_bytes if the file is genuine")
        self.spent += nbytes
