"""An error range: what a fill's error probably is, and what that statement rests on."""

from __future__ import annotations

from dataclasses import dataclass

COVERAGE = 0.8  # the share of fills whose true error an interval is meant to hold


@dataclass(frozen=True)
class ErrorRange:
    """A central estimate of a fill's RMS error and an interval meant to hold the true error
    for ``COVERAGE`` of such fills (lengths in the take's units, like ``GapFill.quality``)."""

    centre: float
    low: float
    high: float
    basis: str  # one line: what the range rests on
    tests: int = 0  # local tests of this take behind it
    similar: int = 0  # gaps of the calibration it was calibrated on

    def scaled(self, factor: float) -> ErrorRange:
        """The same range in another length unit (``factor``: new units per old)."""
        return ErrorRange(
            self.centre * factor, self.low * factor, self.high * factor, self.basis, self.tests, self.similar
        )

    def text(self, factor: float = 1.0, digits: int = 0) -> str:
        """ "12 mm, 7–20" style: centre, then the interval (``factor`` converts to the shown unit)."""
        c, lo, hi = (round(v * factor, digits) for v in (self.centre, self.low, self.high))
        fmt = f"{{:.{digits}f}}"
        return f"{fmt.format(c)}, {fmt.format(lo)}–{fmt.format(hi)}"

    def short(self, to_mm: float = 1.0) -> str:
        """As the gap table shows it, in mm: "12, 7–20" (one decimal below 10 mm)."""
        return self.text(to_mm, 1 if self.high * to_mm < 10 else 0)

    def said(self, to_mm: float = 1.0) -> str:
        """In one line with what it rests on: "error 12 mm, 80 % range 7–20 mm: 4 hold-out tests ..."."""
        d = 1 if self.high * to_mm < 10 else 0
        c, lo, hi = (f"{v * to_mm:.{d}f}" for v in (self.centre, self.low, self.high))
        return f"error {c} mm, {round(100 * COVERAGE)} % range {lo}–{hi} mm: {self.basis}"

    def as_dict(self) -> dict:
        return dict(self.__dict__)

    @classmethod
    def from_dict(cls, d: object) -> ErrorRange | None:
        """A range as stored (a review's autosave, a report); None when it is not one."""
        if not isinstance(d, dict):
            return None
        try:
            nums = [float(d[k]) for k in ("centre", "low", "high")]
            tests, similar = int(d.get("tests", 0)), int(d.get("similar", 0))
        except (KeyError, TypeError, ValueError):
            return None
        basis = d.get("basis", "")
        if not isinstance(basis, str) or not all(v >= 0 for v in nums) or not nums[1] <= nums[0] <= nums[2]:
            return None
        return cls(nums[0], nums[1], nums[2], basis, tests, similar)


@dataclass(frozen=True)
class FillRange:
    """What one fill says about its error: its marker's range and, when it vanished with others,
    the range of the group as one unit (the figure a group is accepted or rejected by)."""

    marker: ErrorRange
    group: ErrorRange | None = None
    group_size: int = 1

    def as_dict(self) -> dict:
        return {
            "marker": self.marker.as_dict(),
            "group": None if self.group is None else self.group.as_dict(),
            "group_size": self.group_size,
        }

    @classmethod
    def from_dict(cls, d: object) -> FillRange | None:
        if not isinstance(d, dict):
            return None
        marker = ErrorRange.from_dict(d.get("marker"))
        if marker is None:
            return None
        group = ErrorRange.from_dict(d.get("group")) if d.get("group") is not None else None
        size = d.get("group_size", 1)
        return cls(marker, group, int(size) if isinstance(size, int) and size >= 1 else 1)
