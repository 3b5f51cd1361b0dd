"""Named numerical tolerances, each with the reason for its value (STYLE: named tolerances).

They are passed explicitly to the functions that use them; nothing mutates them globally.
"""

from __future__ import annotations

__all__ = [
    "COUPLING_REL",
    "PITCH_REL",
    "CLOSURE_REL",
    "RADIAL_GAP_MIN",
    "GAP_SLACK",
    "MIN_FEATURE",
    "GEOMETRY_ABS",
    "ARC_CHORD",
    "KERF_MATCH",
    "MARK_HALF",
    "IK_POSITION",
    "IK_DIRECTION",
    "UNIT_VECTOR",
    "RETRACT_EPS",
    "MESH_ANGULAR_STEP",
    "MESH_SNAP",
    "MESH_CHECK_REL",
    "FACET_CORNER_TURN",
    "SHIP_CHORD",
    "OPTIMISE_MARGIN",
    "PAPER_BETA_MARGIN",
    "OPTIMISE_BETA",
    "STEP_VOLUME_REL",
    "STEP_BBOX_ABS",
    "VIEW_DP_STEP",
    "VIEW_ANGLE_STEP",
    "VIEW_FACET_STEP",
]

#: Relative mismatch of the slit coupling equation ``(2 l_s - 2 d_h/tan θ_s) n = (2π-β) R_o``
#: tolerated before a warning: 1e-3 of the cut arc is ≈ 5 µm on the paper's tubes, the order of
#: a fibre laser's kerf tolerance.  The paper's proximal outer tube needs +0.175 µm more arc than it has (3.6e-5).
COUPLING_REL = 1e-3

#: Relative mismatch of ``N (d_s + d_g) = L`` tolerated before a warning (docs/model.md §1: Table III
#: satisfies it to better than 0.1 %).
PITCH_REL = 1e-3

#: Relative mismatch of the closure ``N_o d_s^o / cos θ_s^o = N_i d_s^i`` tolerated before a
#: warning; with N rounded to an integer (docs/model.md §4) the paper's pairs miss it by ≈ 1 %, so the
#: threshold is set at 2 % to flag designs whose tubes lock at visibly different angles.
CLOSURE_REL = 2e-2

#: Minimum radial gap between nested tubes (mm): the paper's Assumption 2 and Section V (≥ 0.05).
RADIAL_GAP_MIN = 0.05

#: A radial gap this far (mm) below the minimum still passes: round-off of ``(id - od) / 2`` on
#: diameters typed to the µm (the paper's pairs sit exactly on 0.05 mm), not a tolerance.
GAP_SLACK = 1e-12

#: Smallest web, neck or spine a tube-laser shop will hold on 0.1 mm wall stainless (mm);
#: about twice a fibre laser's kerf on thin wall.
MIN_FEATURE = 0.02

#: Absolute tolerance for geometric identities in mm (1 nm): far below any manufacturing
#: tolerance, far above double-precision round-off on millimetre coordinates.
GEOMETRY_ABS = 1e-6

#: Default maximum chord error (sagitta, mm) when slit arcs are flattened to polygons (1 nm):
#: on a d_s/2 ≈ 0.016 mm arc it gives ≈ 45 chords per radian and a slit-area error ≈ 2e-6
#: relative, below the 1e-5 the mesh sections need; DXF/SVG keep exact arcs regardless.
ARC_CHORD = 1e-6

#: Largest |kerf - d_s| accepted for a centreline (single-pass) cut, and the smallest
#: d_s - kerf left for an outline cut (mm): 2 µm is the repeatability of a fibre laser's kerf on
#: 0.1 mm stainless; a larger mismatch changes the slit width, and θ_U ∝ d_s, by > 6 % at
#: d_s = 0.0317 mm.
KERF_MATCH = 0.002

#: Half-length of the engraved fiducial tick across the spine centreline (mm): 0.2 mm is
#: visible under an assembly loupe and stays inside the spine of the paper's tubes.
MARK_HALF = 0.2

#: IK success: tip position within 0.1 µm (mm) of the target — ten times tighter than the 1 µm
#: acceptance bar (benchmarks/README.md "Inverse kinematics"), far below any tube or tracker
#: accuracy; the LM iterates to a thousandth of it because Newton steps converge quadratically
#: (one extra step).
IK_POSITION = 1e-4

#: IK success: pointing direction within 1e-6 rad (5.7e-5°) of the target — 170× tighter than
#: the acceptance bar (0.01°); same reasoning as IK_POSITION.
IK_DIRECTION = 1e-6

#: A target direction (nx, ny, nz) must have unit length to this tolerance: CSV files written
#: with 6 significant digits give |n| - 1 ≈ 1e-6; a larger error is a wrong column, not rounding.
UNIT_VECTOR = 1e-3

#: Upper bound of ``q_j`` on the retracted IK branch (mm): ``q_j < 0`` is retracted and
#: ``q_j = 0`` is not (docs/model.md §6), so the branch stops 1 pm short of 0, a position error far
#: below IK_POSITION.
RETRACT_EPS = 1e-9

#: Default mesh resolution: the angular step of a tube's facets, rad (1°; docs/model.md §4.5).  The chord
#: (sagitta) follows per tube, ``R_o (1 - cos(Δφ/2))``: 32 nm on R_o = 0.85 mm, 15 nm on 0.4 mm.
#: A faceted arc of angular step Δφ loses ≈ Δφ²/6 of area and ≈ Δφ²/3 of its second moments,
#: whatever its radius, so this gives ≈ 1.0e-4 relative error in the annulus I and ≈ 5e-5 in the
#: volume on every tube — half the 2e-4 the inspection check allows.  (It was one chord of 15 nm
#: for all tubes, set by the smallest: the largest was then 1.5× finer than it needed.)  Far finer
#: than fabrication needs, on purpose: the check must mean something.
MESH_ANGULAR_STEP = 0.017453292519943295

#: Slit-outline vertices closer than this to a mesh column line are moved onto it (mm; 20 nm):
#: it keeps distinct mesh vertices ≥ 20 nm apart, above float32's spacing at 100 mm
#: (7.6 nm) so a binary STL keeps every vertex, and moves the outline by less than the chord.
MESH_SNAP = 2e-5

#: Relative tolerance of the mesh-vs-analytic inspection (docs/model.md §4.5).
MESH_CHECK_REL = 2e-4

#: A point of a mesh slice is a facet corner when the ring turns there by more than this (rad).
#: A true corner turns by its facet's angular step (≥ 1e-3 rad unless a mesh has over 6,000
#: segments per turn); a point where a diagonal edge crosses the plane lies on the chord and
#: turns by rounding only (≈ 1e-12 rad at our coordinates).  1e-7 sits far from both.
FACET_CORNER_TURN = 1e-7

#: The slit optimiser keeps every physical inequality this far inside its limit (mm for
#: features, relative for the stroke and strain caps): 1 pm, far below any tolerance that
#: matters, far above the round-off of writing a design with ``repr`` floats and reading it
#: back, so a written optimum never fails a check by one ulp.
OPTIMISE_MARGIN = 1e-9

#: The paper formulation's β ≤ 2π is closed at 2π minus this (rad), because a tube with
#: β = 2π has no cut and d = 0 (θ_U infinite).  1 mrad leaves 0.85 µm of cut arc on the
#: proximal outer tube: the point is to show where the printed problem runs, not to cut it.
PAPER_BETA_MARGIN = 1e-3

#: Resolution to which the optimiser's zoom locates the spine angles (rad): 1e-8 rad moves
#: f1 and f2 by ≈ 1e-8 relative, far inside the 1e-3 / 0.5 % acceptance bars.
OPTIMISE_BETA = 1e-8

#: Chord error (sagitta, mm) when slit arcs must be flattened for a rotary-degree file (arcs do
#: not survive the anisotropic Y scaling; docs/files.md "Laser files"): 0.1 µm is a tenth of the
#: 1 µm drawing tolerance of the laser files (README.md "What to send to a shop, per tube") and
#: keeps a 74-slit file at ≈ 25k vertices instead of ≈ 300k at the 1 nm default.
ROTARY_CHORD = 1e-4

#: Chord error (sagitta, mm) of the meshes the build ships (STL, 3MF, GLB): 1 µm, five times
#: finer than the ±5 µm a fibre laser holds on a slit and ten times finer than a 0.01 mm CAD
#: tolerance, so a shop or a CAD program sees the part as cut.  Their facets (4.8°–8.1° per
#: column on the paper's tubes) are far from the smooth integrals (1e-3 to 5e-3); the inspection
#: compares them with the design faceted the same way (docs/model.md §4.5), and keeps the smooth
#: comparison for an in-memory mesh at MESH_ANGULAR_STEP (its convergence check).
SHIP_CHORD = 1e-3

#: Relative difference allowed between a STEP solid's volume (BRepGProp on the exact B-rep) and
#: the closed form (docs/step.md "Checks"): 1e-9; its curves are fitted to 1e-9 mm and the measured
#: differences on the paper's tubes are 5e-14 to 8e-13, so a failure means wrong geometry.
STEP_VOLUME_REL = 1e-9

#: Largest difference (mm) between a STEP solid's bounding box and OD × OD × length: 1 nm, ten
#: times the 1e-7 mm tolerance a kernel adds to every face's box.
STEP_BBOX_ABS = 1e-6

#: Step (mm) of the report's 3D-view ``D_p`` sliders (docs/files.md "The 3D view"): the page shows
#: the pose of a grid value only, 0.01 mm is 0.2 % of the paper's ±2.5 mm stroke (about 0.6° of
#: bending on the paper's proximal segment), and the ±2.5 mm stroke takes 501 values (≈ 0.1 MB of
#: transforms per segment in the page).
VIEW_DP_STEP = 0.01

#: Step (rad) of the 3D view's ``theta_M`` sliders: 1°, 361 values over a full turn.
VIEW_ANGLE_STEP = 0.017453292519943295

#: Angular step (rad) of the facets of the slit cell the 3D view instances along the backbone:
#: 6°, 62 columns per turn and ≈ 1,500 triangles per cell (≈ 400k for the paper's 268 cells), a
#: picture, not a measurement (the shipped meshes are the measured ones).
VIEW_FACET_STEP = 0.10471975511965978
