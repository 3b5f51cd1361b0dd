"""Cross-section integrals of a patterned tube (SPEC §2; paper Eq. 2 and the ``I_o`` integral).

The spine is the annular sector ``R_i <= r <= R_o``, ``|phi| <= beta/2`` (symmetric about the
+x axis).  With ``a = R_o² - R_i²``, ``c = R_o³ - R_i³``, ``q = R_o⁴ - R_i⁴``:

* area ``A = beta a / 2``
* neutral-layer offset (centroid distance from the tube axis; Eq. 2 with the erratum of
  SPEC §2 fixed) ``d = 4 sin(beta/2) c / (3 beta a)``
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
]

_SERIES_BELOW = 0.1


def _check_radii(R_o, R_i):
    R_o = np.asarray(R_o, dtype=float)
    R_i = np.asarray(R_i, dtype=float)
    if np.any(R_i < 0) or np.any(R_o <= R_i):
        raise ValueError(f"need 0 <= R_i < R_o, got R_o={R_o}, R_i={R_i}")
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
    """Spine area ``A = beta (R_o² - R_i²) / 2`` (mm²; SPEC §2).

    Examples
    --------
    >>> round(float(spine_area(1.0, 0.0, 2 * np.pi)), 12) == round(np.pi, 12)
    True
    """
    R_o, R_i = _check_radii(R_o, R_i)
    return np.asarray(beta, dtype=float) * (R_o**2 - R_i**2) / 2.0


def neutral_offset(R_o, R_i, beta):
    """Neutral-layer offset ``d = 4 sin(beta/2) c / (3 beta a)`` (mm; paper Eq. 2, SPEC §2 erratum).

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
    """Lateral second moment ``I_lat = ∫ y² dA = q (beta - sin beta) / 8`` (mm⁴; SPEC §2)."""
    R_o, R_i = _check_radii(R_o, R_i)
    return (R_o**4 - R_i**4) / 8.0 * _beta_minus_sin(beta)


def axis_moment_x(R_o, R_i, beta):
    """``∫ x² dA = q (beta + sin beta) / 8`` about the tube axis (mm⁴; SPEC §2)."""
    R_o, R_i = _check_radii(R_o, R_i)
    beta = np.asarray(beta, dtype=float)
    return (R_o**4 - R_i**4) / 8.0 * (beta + np.sin(beta))


def bend_moment(R_o, R_i, beta):
    """In-plane second moment about the spine's own centroid ``q(beta + sin beta)/8 - A d²`` (mm⁴).

    SPEC §2: the bending stiffness of the spine in the deformation plane.  ``A d²`` is written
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


@dataclass(frozen=True, slots=True)
class SpineSection:
    """The SPEC §2 integrals of one tube's spine (mm, mm², mm⁴)."""

    area: float
    neutral_offset: float
    I_lateral: float
    I_bend: float
    I_axis_x: float
    I_annulus: float

    def as_dict(self) -> dict[str, float]:
        """The SPEC §8 ``analyse`` keys (and ``I_axis_x``)."""
        return {
            "area": self.area,
            "neutral_offset": self.neutral_offset,
            "I_lateral": self.I_lateral,
            "I_bend": self.I_bend,
            "I_annulus": self.I_annulus,
            "I_axis_x": self.I_axis_x,
        }


def spine_section(R_o: float, R_i: float, beta: float) -> SpineSection:
    """All SPEC §2 integrals of one spine sector as a :class:`SpineSection`."""
    return SpineSection(
        area=float(spine_area(R_o, R_i, beta)),
        neutral_offset=float(neutral_offset(R_o, R_i, beta)),
        I_lateral=float(lateral_moment(R_o, R_i, beta)),
        I_bend=float(bend_moment(R_o, R_i, beta)),
        I_axis_x=float(axis_moment_x(R_o, R_i, beta)),
        I_annulus=float(annulus_moment(R_o, R_i)),
    )
