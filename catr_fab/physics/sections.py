"""Cross-section integrals of a patterned tube (docs/model.md §2; paper Eq. 2 and the ``I_o`` integral).

The spine is the annular sector ``R_i <= r <= R_o``, ``|phi| <= beta/2`` (symmetric about the
+x axis).  With ``a = R_o² - R_i²``, ``c = R_o³ - R_i³``, ``q = R_o⁴ - R_i⁴``:

* area ``A = beta a / 2``
* neutral-layer offset (centroid distance from the tube axis; Eq. 2 with the erratum of
  docs/model.md §2 fixed) ``d = 4 sin(beta/2) c / (3 beta a)``
* lateral second moment (``∫ y² dA``, the paper's ``I`` in ``f2``) ``I_lat = q (beta - sin beta) / 8``
* ``∫ x² dA = q (beta + sin beta) / 8``; about the spine's own centroid
  ``I_bend = q (beta + sin beta) / 8 - A d²``
* full annulus ``I = π q / 4``.

All functions accept scalars or numpy arrays (broadcast) and are exact at ``beta = 0`` and
``beta = 2π``: ``sin(beta/2)/beta`` is evaluated through ``numpy.sinc`` and ``beta - sin beta``
through its Taylor series below ``beta = 0.1``, so nothing is divided by zero and no digits
cancel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catr_fab.errors import GeometryError

__all__ = [
    "SpineSection",
    "spine_section",
    "spine_area",
    "neutral_offset",
    "lateral_moment",
    "axis_moment_x",
    "bend_moment",
    "annulus_moment",
    "annulus_area",
    "spine_fibre_distance",
    "PolygonMoments",
    "polygon_moments",
]

_SERIES_BELOW = 0.1


def _check_radii(R_o, R_i):
    """``R_o``, ``R_i`` as float arrays; :class:`GeometryError` unless ``0 ≤ R_i < R_o``, both finite."""
    R_o = np.asarray(R_o, dtype=float)
    R_i = np.asarray(R_i, dtype=float)
    # Written as "not (good)" so that a NaN radius fails too (every comparison with NaN is False).
    bad = ~((R_i >= 0) & (R_o > R_i) & np.isfinite(R_o))
    if np.any(bad):
        k = np.unravel_index(int(np.argmax(bad)), bad.shape) if bad.ndim else ()
        ro, ri = np.broadcast_to(R_o, bad.shape)[k], np.broadcast_to(R_i, bad.shape)[k]
        raise GeometryError(f"tube radii R_o = {float(ro):g} mm, R_i = {float(ri):g} mm: need finite 0 ≤ R_i < R_o "
                            "(docs/model.md §2)")
    return R_o, R_i


def _beta_minus_sin(beta):
    """``beta - sin(beta)`` without cancellation for small ``beta``."""
    beta = np.asarray(beta, dtype=float)
    b2 = beta * beta
    # beta^3/6 - beta^5/120 + beta^7/5040 - beta^9/362880 + beta^11/39916800: at beta = 0.1 the
    # first omitted term is 1.6e-23 relative to beta^3/6, below double precision.
    series = beta * b2 / 6.0 * (1 - b2 / 20.0 * (1 - b2 / 42.0 * (1 - b2 / 72.0 * (1 - b2 / 110.0))))
    return np.where(np.abs(beta) < _SERIES_BELOW, series, beta - np.sin(beta))


def spine_area(R_o, R_i, beta):
    """Spine area ``A = beta (R_o² - R_i²) / 2`` (mm²; docs/model.md §2).

    Examples
    --------
    >>> round(float(spine_area(1.0, 0.0, 2 * np.pi)), 12) == round(np.pi, 12)
    True
    """
    R_o, R_i = _check_radii(R_o, R_i)
    return np.asarray(beta, dtype=float) * (R_o**2 - R_i**2) / 2.0


def neutral_offset(R_o, R_i, beta):
    """Neutral-layer offset ``d = 4 sin(beta/2) c / (3 beta a)`` (mm; paper Eq. 2, docs/model.md §2 erratum).

    Limits: ``2 c / (3 a)`` as ``beta → 0`` (a radial strip), ``0`` at ``beta = 2π``.

    Examples
    --------
    >>> float(neutral_offset(1.0, 0.0, np.pi)) == 4 / (3 * np.pi)   # half disc: 4R/(3π)
    True
    """
    R_o, R_i = _check_radii(R_o, R_i)
    beta = np.asarray(beta, dtype=float)
    a = R_o**2 - R_i**2
    c = R_o**3 - R_i**3
    # 4 sin(b/2)/(3 b) = (2/3) * sinc(b / 2π) with numpy's normalised sinc.
    return (2.0 / 3.0) * np.sinc(beta / (2.0 * np.pi)) * c / a


def lateral_moment(R_o, R_i, beta):
    """Lateral second moment ``I_lat = ∫ y² dA = q (beta - sin beta) / 8`` (mm⁴; docs/model.md §2)."""
    R_o, R_i = _check_radii(R_o, R_i)
    return (R_o**4 - R_i**4) / 8.0 * _beta_minus_sin(beta)


def axis_moment_x(R_o, R_i, beta):
    """``∫ x² dA = q (beta + sin beta) / 8`` about the tube axis (mm⁴; docs/model.md §2)."""
    R_o, R_i = _check_radii(R_o, R_i)
    beta = np.asarray(beta, dtype=float)
    return (R_o**4 - R_i**4) / 8.0 * (beta + np.sin(beta))


def bend_moment(R_o, R_i, beta):
    """In-plane second moment about the spine's own centroid ``q(beta + sin beta)/8 - A d²`` (mm⁴).

    docs/model.md §2: the bending stiffness of the spine in the deformation plane.  ``A d²`` is written
    as ``(8/9) c² sin²(beta/2) / (a beta)``, i.e. ``(2/9) c² beta sinc²(beta/2π) / a``, which is
    finite at ``beta = 0`` (where ``I_bend = 0``).
    """
    R_o, R_i = _check_radii(R_o, R_i)
    beta = np.asarray(beta, dtype=float)
    a = R_o**2 - R_i**2
    c = R_o**3 - R_i**3
    q = R_o**4 - R_i**4
    A_d2 = (2.0 / 9.0) * c * c * beta * np.sinc(beta / (2.0 * np.pi)) ** 2 / a
    return q / 8.0 * (beta + np.sin(beta)) - A_d2


def annulus_moment(R_o, R_i):
    """Second moment of the full annulus (rigid section) ``I = π (R_o⁴ - R_i⁴) / 4`` (mm⁴)."""
    R_o, R_i = _check_radii(R_o, R_i)
    return np.pi / 4.0 * (R_o**4 - R_i**4)


def annulus_area(R_o, R_i):
    """Area of the full annulus ``π (R_o² - R_i²)`` (mm²)."""
    R_o, R_i = _check_radii(R_o, R_i)
    return np.pi * (R_o**2 - R_i**2)


def spine_fibre_distance(R_o, R_i, beta):
    """Distance from the spine's neutral layer to its farthest fibre, ``c`` (mm; vectorised).

    The spine is the sector ``R_i ≤ r ≤ R_o``, ``|φ| ≤ β/2`` with its neutral layer at
    ``x = d`` (Eq. 2, docs/model.md §2).  Its extreme fibres are ``x = R_o`` (``φ = 0``) and the sector
    edge ``x_min = r_e cos(β/2)``, where ``r_e = R_i`` while ``cos(β/2) ≥ 0`` (``β ≤ π``) and
    ``r_e = R_o`` beyond (the edge then lies on the far side of the axis, and the outer corner
    is farthest).  ``c = max(R_o - d, d - x_min)``.  The one home of the strain model's lever,
    used by :func:`catr_fab.physics.kinetostatics.spine_strain` and the slit optimiser.
    """
    beta = np.asarray(beta, dtype=float)
    d = neutral_offset(R_o, R_i, beta)
    half = np.cos(beta / 2.0)
    x_min = np.where(half >= 0.0, R_i, R_o) * half
    return np.maximum(R_o - d, d - x_min)


@dataclass(frozen=True, slots=True)
class SpineSection:
    """The docs/model.md §2 integrals of one tube's spine (mm, mm², mm⁴)."""

    area: float
    neutral_offset: float
    I_lateral: float
    I_bend: float
    I_axis_x: float
    I_annulus: float

    def as_dict(self) -> dict[str, float]:
        """The docs/model.md §8 ``analyse`` keys (and ``I_axis_x``)."""
        return {
            "area": self.area,
            "neutral_offset": self.neutral_offset,
            "I_lateral": self.I_lateral,
            "I_bend": self.I_bend,
            "I_annulus": self.I_annulus,
            "I_axis_x": self.I_axis_x,
        }


def spine_section(R_o: float, R_i: float, beta: float) -> SpineSection:
    """All docs/model.md §2 integrals of one spine sector as a :class:`SpineSection`."""
    return SpineSection(
        area=float(spine_area(R_o, R_i, beta)),
        neutral_offset=float(neutral_offset(R_o, R_i, beta)),
        I_lateral=float(lateral_moment(R_o, R_i, beta)),
        I_bend=float(bend_moment(R_o, R_i, beta)),
        I_axis_x=float(axis_moment_x(R_o, R_i, beta)),
        I_annulus=float(annulus_moment(R_o, R_i)),
    )


# -------------------------------------------------------- polygon moments (docs/model.md §4.5)


@dataclass(frozen=True, slots=True)
class PolygonMoments:
    """Area moments of a planar region up to second order (mm², mm, mm⁴).

    area : mm².  centroid : (2,) mm.  I_xx, I_yy, I_xy : second moments about the centroid,
    ``∫ (x - x̄)² dA``, ``∫ (y - ȳ)² dA``, ``∫ (x - x̄)(y - ȳ) dA``.
    """

    area: float
    centroid: tuple[float, float]
    I_xx: float
    I_yy: float
    I_xy: float

    def central_along(self, direction) -> float:
        """``∫ s² dA`` about the centroid, ``s`` the coordinate along the unit ``direction``."""
        c, s = float(direction[0]), float(direction[1])
        return c * c * self.I_xx + 2.0 * c * s * self.I_xy + s * s * self.I_yy


def polygon_moments(rings) -> PolygonMoments:
    """Area, centroid and central second moments of polygons by Green's theorem (docs/model.md §2, §4.5).

    Each ring contributes with the sign of its orientation (counter-clockwise adds,
    clockwise subtracts), so pass outer boundaries counter-clockwise and holes clockwise, as
    shapely's ``orient_polygons`` and manifold3d's ``CrossSection.to_polygons`` give them.
    For one edge ``(x_i, y_i) → (x_j, y_j)`` with ``c = x_i y_j - x_j y_i``:
    ``A = Σ c/2``, ``∫x dA = Σ (x_i + x_j) c / 6``,
    ``∫x² dA = Σ (x_i² + x_i x_j + x_j²) c / 12``,
    ``∫xy dA = Σ (x_i y_j + 2 x_i y_i + 2 x_j y_j + x_j y_i) c / 24``.
    The sums are taken about the vertex mean, which keeps the central moments free of the
    cancellation that moments about a far origin would suffer (``I_bend`` of a spine is ~700×
    smaller than its ``∫x² dA`` about the tube axis).

    Parameters
    ----------
    rings : iterable of (n, 2) float arrays, mm — closed implicitly (last vertex not repeated;
        a repeated closing vertex is harmless).

    Returns
    -------
    PolygonMoments

    Raises
    ------
    ValueError
        When the signed area is not positive (no ring, or all rings clockwise).

    Examples
    --------
    >>> m = polygon_moments([np.array([[0, 0], [2, 0], [2, 1], [0, 1]])])
    >>> float(m.area), m.centroid, float(m.I_xx), float(m.I_yy)    # b h³/12 with b = 2, h = 1
    (2.0, (1.0, 0.5), 0.6666666666666666, 0.16666666666666666)
    """
    arrays = [np.asarray(r, dtype=float).reshape(-1, 2) for r in rings]
    arrays = [r for r in arrays if len(r) >= 3]
    if not arrays:
        raise GeometryError("polygon_moments needs at least one ring of three or more vertices")
    ref = np.concatenate(arrays).mean(axis=0)
    A = Sx = Sy = Ixx = Iyy = Ixy = 0.0
    for r in arrays:
        x = r[:, 0] - ref[0]
        y = r[:, 1] - ref[1]
        xj = np.roll(x, -1)
        yj = np.roll(y, -1)
        c = x * yj - xj * y
        A += c.sum() / 2.0
        Sx += ((x + xj) * c).sum() / 6.0
        Sy += ((y + yj) * c).sum() / 6.0
        Ixx += ((x * x + x * xj + xj * xj) * c).sum() / 12.0
        Iyy += ((y * y + y * yj + yj * yj) * c).sum() / 12.0
        Ixy += ((x * yj + 2.0 * x * y + 2.0 * xj * yj + xj * y) * c).sum() / 24.0
    if not A > 0:
        raise GeometryError(f"signed area {A:.6g} mm² is not positive: orient outer rings counter-clockwise")
    cx, cy = Sx / A, Sy / A
    return PolygonMoments(
        area=float(A),
        centroid=(float(cx + ref[0]), float(cy + ref[1])),
        I_xx=float(Ixx - A * cx * cx),
        I_yy=float(Iyy - A * cy * cy),
        I_xy=float(Ixy - A * cx * cy),
    )
