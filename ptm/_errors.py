"""The one exception type every room raises for bad input."""

from __future__ import annotations

__all__ = ["PtmError"]


class PtmError(ValueError):
    """Bad input: a malformed file, an invalid field, an impossible request.

    The message always names the problem. When known, it also names the file,
    the field, the byte offset and the line number, which are kept as
    attributes so callers (and tests) can inspect them without parsing text.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        field: str | None = None,
        offset: int | None = None,
        line: int | None = None,
    ) -> None:
        self.detail = message
        self.file = None if file is None else str(file)
        self.field = field
        self.offset = offset
        self.line = line
        super().__init__(self._compose())

    def _compose(self) -> str:
        where = []
        if self.file is not None:
            where.append(self.file)
        if self.line is not None:
            where.append(f"line {self.line}")
        if self.offset is not None:
            where.append(f"byte {self.offset}")
        prefix = ": ".join([", ".join(where)] if where else [])
        field = f"{self.field}: " if self.field else ""
        return f"{prefix}: {field}{self.detail}" if prefix else f"{field}{self.detail}"

    def with_file(self, file: str) -> "PtmError":
        """The same error, naming `file` (for parsers that work on bytes)."""
        return PtmError(self.detail, file=file, field=self.field, offset=self.offset, line=self.line)
