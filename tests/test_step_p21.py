"""The paper design's STEP files read by a reader that shares no code with OpenCASCADE (issue 14).

gmsh and OCP's reader (tests/test_step.py) both import through OpenCASCADE, like our writer's
kernel.  ``steputils`` (PyPI, pure Python) parses ISO 10303-21 on its own; from its entity
table alone these tests check the file's structure and topology:

* every ``#n`` reference resolves, and each part file holds one named ``MANIFOLD_SOLID_BREP``
  of one ``CLOSED_SHELL``, in millimetres;
* the shell is closed and consistently oriented: every ``EDGE_CURVE`` is used by exactly two
  ``ORIENTED_EDGE`` s of the loops, once in each direction;
* genus ``1 + N`` from the Euler characteristic ``V - E + Σ_f (2 - loops_f)`` of the entities;
* every vertex lies on the outer or the inner cylinder, the vertices reach ``z = 0`` and
  ``z = H``, and each slit vertex on the outer surface has its radial twin on the inner one (same
  angle, same ``z``: the cut is normal to the surface);
* the assembly names one solid per tube and places them as ``assembly.glb`` does (on a small
  design: the parser reads about 2 MB/s).
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from catr_fab.fabrication import pattern
from catr_fab.pipeline import step_files
from catr_fab.mesh.assembly import assembly_placement

p21 = pytest.importorskip("steputils.p21", reason="steputils (the test extra) parses the STEP text")


@pytest.fixture(scope="module")
def paper_step(paper_robot, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper-step-p21")
    step_files.write_step(paper_robot, out, workers=2)
    return out


def _table(path):
    """``{id: (entity name, params)}`` of the DATA section (simple instances; complex ones by their parts)."""
    data = p21.readfile(str(path)).data[0]
    out = {}
    for ref, inst in data.instances.items():
        if p21.is_simple_entity_instance(inst):
            out[ref] = (inst.entity.name, inst.entity.params)
        else:
            out[ref] = ("+".join(e.name for e in inst.entities), tuple(p for e in inst.entities for p in e.params))
    return out


def _refs(params):
    for p in params:
        if p21.is_reference(p):
            yield p
        elif isinstance(p, tuple | list):
            yield from _refs(p)


def _by_name(table, name):
    return {ref: params for ref, (n, params) in table.items() if n == name}


def _point(table, ref):
    name, params = table[ref]
    assert name == "CARTESIAN_POINT"
    return np.array(params[1], dtype=float)


def test_paper_part_files_parse_with_an_independent_reader(paper_robot, paper_step):
    for seg, which, tube in paper_robot.tubes():
        name = f"{seg.name}-{which}"
        table = _table(paper_step / f"{name}.step")
        # Every reference resolves.
        dangling = {r for _n, params in table.values() for r in _refs(params) if r not in table}
        assert dangling == set()
        # One named solid of one closed shell, in millimetres.
        solids = _by_name(table, "MANIFOLD_SOLID_BREP")
        assert [p[0] for p in solids.values()] == [name]
        assert len(_by_name(table, "CLOSED_SHELL")) == 1
        assert [p[0] for p in _by_name(table, "PRODUCT").values()] == [name]
        units = [n for n, _p in table.values() if "LENGTH_UNIT" in n]
        assert len(units) == 1 and ".MILLI." in str(table[next(r for r, (n, _p) in table.items() if n == units[0])][1])

        # Topology from the entities: each edge used twice, once each way; genus 1 + N.
        faces = _by_name(table, "ADVANCED_FACE")
        uses = Counter()
        loops_per_face = []
        for params in faces.values():
            bounds = params[1]
            loops_per_face.append(len(bounds))
            for b in bounds:
                loop = table[table[b][1][1]]
                assert loop[0] == "EDGE_LOOP"
                for oe in loop[1][1]:
                    n, (_label, _s, _e, edge, sense) = table[oe]
                    assert n == "ORIENTED_EDGE"
                    uses[(edge, str(sense))] += 1
        edges = _by_name(table, "EDGE_CURVE")
        assert all(uses[(e, ".T.")] == 1 and uses[(e, ".F.")] == 1 for e in edges)
        assert sum(uses.values()) == 2 * len(edges)
        vertices = _by_name(table, "VERTEX_POINT")
        chi = len(vertices) - len(edges) + sum(2 - w for w in loops_per_face)
        assert 1 - chi // 2 == 1 + tube.slits.N and chi % 2 == 0

        # Geometry of the vertices: on the two cylinders, from z = 0 to H, slit vertices in radial pairs.
        P = np.array([_point(table, params[1]) for params in vertices.values()])
        r = np.hypot(P[:, 0], P[:, 1])
        on_outer, on_inner = np.abs(r - tube.R_o) < 1e-9, np.abs(r - tube.R_i) < 1e-9
        assert np.all(on_outer | on_inner)
        H = pattern.tube_total_length(tube, seg.length)
        assert P[:, 2].min() == pytest.approx(0.0, abs=1e-12) and P[:, 2].max() == pytest.approx(H, abs=1e-9)
        key = lambda Q: {(round(math.atan2(y, x), 9), round(z, 9)) for x, y, z in Q}
        assert key(P[on_outer]) == key(P[on_inner])
        assert on_outer.sum() == on_inner.sum()


def test_assembly_parses_with_an_independent_reader(tmp_path):
    """The assembly's structure, on a design small enough to parse in a second (the paper
    design's assembly is read by gmsh and OCP in tests/test_step.py)."""
    from test_step import SMALL

    from catr_fab.io.design_toml import load_design

    path = tmp_path / "small.toml"
    path.write_text(SMALL, "utf-8")
    robot = load_design(path)
    step_files.write_step(robot, tmp_path, workers=1)
    table = _table(tmp_path / "assembly.step")
    assert {r for _n, params in table.values() for r in _refs(params) if r not in table} == set()
    names = [f"{seg.name}-{which}" for seg, which, _ in robot.tubes()]
    assert len(names) == 2
    assert sorted(p[0] for p in _by_name(table, "MANIFOLD_SOLID_BREP").values()) == sorted(names)
    assert len(_by_name(table, "NEXT_ASSEMBLY_USAGE_OCCURRENCE")) == len(names)
    # Each tube's placement: ITEM_DEFINED_TRANSFORMATION from the origin to a placement at z = dz.
    place = assembly_placement(robot)
    dz = sorted(_point(table, table[p[3]][1][1])[2] for p in _by_name(table, "ITEM_DEFINED_TRANSFORMATION").values())
    assert dz == pytest.approx(sorted(place[n] for n in names), abs=1e-9)
