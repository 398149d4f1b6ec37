"""A tiny numpy rasteriser for the environments' ``render_mode="rgb_array"`` frames.

No screen, no pygame: a :class:`Canvas` maps a world rectangle onto an ``(H, W, 3)`` uint8 image
and fills polygons, thick line segments and discs with plain numpy masks.  It is enough to draw
the mountain car, the cart-pole and the octopus arm for reports and videos, and it is
deterministic (the same state always gives the same frame).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

Color = tuple[int, int, int]


class Canvas:
    """An image of ``width`` x ``height`` pixels showing the world box ``xlim`` x ``ylim``.

    World y points up; the image row 0 is the top.  Coordinates passed to the drawing methods
    are world coordinates; sizes called ``*_px`` are pixels.
    """

    def __init__(
        self,
        width: int,
        height: int,
        xlim: tuple[float, float],
        ylim: tuple[float, float],
        background: Color = (255, 255, 255),
    ) -> None:
        self.width = int(width)
        self.height = int(height)
        self.xlim = (float(xlim[0]), float(xlim[1]))
        self.ylim = (float(ylim[0]), float(ylim[1]))
        self.image = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self.image[:] = np.asarray(background, dtype=np.uint8)
        self._sx = self.width / (self.xlim[1] - self.xlim[0])
        self._sy = self.height / (self.ylim[1] - self.ylim[0])

    # -- coordinates -------------------------------------------------------------------------
    def to_px(self, points) -> np.ndarray:
        """World points (..., 2) to pixel coordinates (..., 2) as floats (column, row)."""
        p = np.asarray(points, dtype=np.float64)
        col = (p[..., 0] - self.xlim[0]) * self._sx
        row = (self.ylim[1] - p[..., 1]) * self._sy
        return np.stack([col, row], axis=-1)

    def scale_px(self, length: float) -> float:
        """A world length along x in pixels."""
        return float(length) * self._sx

    def _bbox(self, pts: np.ndarray, pad: float):
        c0 = int(max(np.floor(pts[:, 0].min() - pad), 0))
        c1 = int(min(np.ceil(pts[:, 0].max() + pad) + 1, self.width))
        r0 = int(max(np.floor(pts[:, 1].min() - pad), 0))
        r1 = int(min(np.ceil(pts[:, 1].max() + pad) + 1, self.height))
        if c0 >= c1 or r0 >= r1:
            return None
        cols = np.arange(c0, c1) + 0.5
        rows = np.arange(r0, r1) + 0.5
        cc, rr = np.meshgrid(cols, rows)
        return (slice(r0, r1), slice(c0, c1)), cc, rr

    # -- primitives --------------------------------------------------------------------------
    def fill_rect(self, x0: float, y0: float, x1: float, y1: float, color: Color) -> None:
        """Fill the axis-aligned world rectangle [x0, x1] x [y0, y1]."""
        self.fill_polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], color)

    def fill_polygon(self, points: Sequence[Sequence[float]], color: Color) -> None:
        """Fill a polygon (any orientation; even-odd rule for self-intersecting ones)."""
        pts = self.to_px(points)
        box = self._bbox(pts, 0.0)
        if box is None:
            return
        sl, cc, rr = box
        inside = np.zeros(cc.shape, dtype=bool)
        n = len(pts)
        for j in range(n):
            x0, y0 = pts[j]
            x1, y1 = pts[(j + 1) % n]
            if y0 == y1:
                continue
            crosses = (rr >= min(y0, y1)) & (rr < max(y0, y1))
            x_at = x0 + (rr - y0) * (x1 - x0) / (y1 - y0)
            inside ^= crosses & (cc < x_at)
        self.image[sl][inside] = np.asarray(color, dtype=np.uint8)

    def line(self, p0, p1, color: Color, width_px: float = 2.0) -> None:
        """A segment of ``width_px`` pixels with round caps."""
        a, b = self.to_px([p0, p1])
        half = max(width_px / 2.0, 0.5)
        box = self._bbox(np.stack([a, b]), half + 1.0)
        if box is None:
            return
        sl, cc, rr = box
        d = b - a
        dd = float(d @ d)
        if dd == 0.0:
            t = np.zeros_like(cc)
        else:
            t = np.clip(((cc - a[0]) * d[0] + (rr - a[1]) * d[1]) / dd, 0.0, 1.0)
        dist2 = (cc - (a[0] + t * d[0])) ** 2 + (rr - (a[1] + t * d[1])) ** 2
        self.image[sl][dist2 <= half * half] = np.asarray(color, dtype=np.uint8)

    def polyline(self, points, color: Color, width_px: float = 2.0, closed: bool = False) -> None:
        """Consecutive segments through ``points``."""
        pts = [tuple(p) for p in points]
        n = len(pts)
        for j in range(n if closed else n - 1):
            self.line(pts[j], pts[(j + 1) % n], color, width_px)

    def disc(self, center, radius_px: float, color: Color) -> None:
        """A filled disc of ``radius_px`` pixels around the world point ``center``."""
        c = self.to_px([center])[0]
        box = self._bbox(c[None, :], radius_px + 1.0)
        if box is None:
            return
        sl, cc, rr = box
        mask = (cc - c[0]) ** 2 + (rr - c[1]) ** 2 <= radius_px * radius_px
        self.image[sl][mask] = np.asarray(color, dtype=np.uint8)

    def frame(self) -> np.ndarray:
        """A copy of the image, (H, W, 3) uint8."""
        return self.image.copy()
