"""Mass properties in qgv.xml are trimesh's integration of build_model.py's solids, and the checked-in
model is exactly what the generator writes."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

STL_LIMIT_BYTES = 50_000


def _full_inertia(model: mujoco.MjModel, body: int) -> np.ndarray:
    """Body inertia about its centre of mass in body axes, from MuJoCo's principal form."""
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body]) @ rot.T


def test_every_body_has_the_trimesh_mass_properties(qgv_model: mujoco.MjModel, build_model) -> None:
    parts = build_model.build_parts()
    assert set(parts) == {qgv_model.body(i).name for i in range(1, qgv_model.nbody)}
    for name, part in parts.items():
        fresh = build_model.mass_properties(part)
        body = qgv_model.body(name).id
        assert qgv_model.body_mass[body] == pytest.approx(fresh.mass_kg, abs=1e-6), name
        np.testing.assert_allclose(qgv_model.body_ipos[body], fresh.com_m, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(_full_inertia(qgv_model, body), fresh.inertia_kgm2, atol=1e-11, err_msg=name)


def test_wheel_inertia_is_that_of_a_solid_disc(qgv_model: mujoco.MjModel) -> None:
    """The 32-facet wheel solid spins like a disc: J = m r²/2 within 1 %."""
    body = qgv_model.body("left_wheel").id
    axial = _full_inertia(qgv_model, body)[1, 1]
    radius = qgv_model.geom("left_wheel_geom").size[0]
    assert axial == pytest.approx(0.5 * qgv_model.body_mass[body] * radius**2, rel=0.01)


def test_regenerating_gives_identical_files(tmp_path: Path, build_model) -> None:
    written = build_model.write_model(tmp_path)
    committed = build_model.HERE
    assert {p.relative_to(tmp_path) for p in written} == (
        {Path("qgv.xml")} | {p.relative_to(committed) for p in (committed / "assets").glob("*.stl")}
    )
    for path in written:
        assert path.read_bytes() == (committed / path.relative_to(tmp_path)).read_bytes(), path.name


def test_visual_meshes_are_small_and_closed(build_model) -> None:
    for name, part in build_model.build_parts().items():
        stl = build_model.HERE / "assets" / f"{name}.stl"
        assert stl.stat().st_size < STL_LIMIT_BYTES, name
        assert part.mesh.is_volume, name
