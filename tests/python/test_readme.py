"""The README's Python examples run as written, with the few names they take
as given (arrays of grasps, a MuJoCo scene, a file of problems) defined
first, and what their comments claim is checked afterwards."""

from __future__ import annotations

import json
import re
import subprocess

import numpy as np
import pytest

from conftest import ROOT

BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def block(marker: str) -> str:
    """The one README Python block that contains `marker`."""
    found = [b for b in BLOCKS if marker in b]
    assert len(found) == 1, f"{len(found)} README Python blocks contain {marker!r}"
    return found[0]


def test_every_python_block_is_run_here():
    markers = ["sg.allocate_batch(positions", "grasp_from_mujoco(model, data", "sgray.solve_jsonl("]
    assert len(BLOCKS) == len(markers), "a new README Python block needs a test here"
    for m in markers:
        block(m)


def test_the_allocator_block(monkeypatch):
    monkeypatch.chdir(ROOT)
    # Four tripods on a 5 cm ball, 40° below its equator, under 10 N.
    a = 2 * np.pi * np.arange(3) / 3
    d = np.stack([np.cos(a) * np.cos(0.7), np.sin(a) * np.cos(0.7), -np.sin(0.7) * np.ones(3)], axis=1)
    positions = np.broadcast_to(0.05 * d, (4, 3, 3)).copy()
    normals = -positions / 0.05
    wrenches = np.tile([0.0, 0.0, -10.0, 0.0, 0.0, 0.0], (4, 1))
    ns = {"positions": positions, "normals": normals, "wrenches": wrenches}
    exec(block("sg.allocate_batch(positions"), ns)
    sg, a, r = ns["sg"], ns["a"], ns["r"]
    assert (a.status, round(a.objective_value, 2), a.forces.shape) == ("optimal", 11.49, (3, 3))
    assert sg.allocate(sg.Grasp(ns["fingers"]), [0, 0, -9.81, 0, 0, 0]).status == "infeasible"
    assert list(r["status"]) == ["optimal"] * 4 and r["forces"].shape == (4, 3, 3)
    # Independent: the batch's forces balance the load.
    assert np.allclose(r["forces"].sum(axis=1), -wrenches[:, :3], atol=1e-9)


def test_the_mujoco_block():
    pytest.importorskip("mujoco")
    from test_mujoco import settled

    import screwgrasp as sg
    from screwgrasp.mujoco import mujoco_contact_forces

    model, data = settled(3, 3)
    ns = {"model": model, "data": data, "sg": sg}
    exec(block("grasp_from_mujoco(model, data"), ns)
    mujoco_sum = mujoco_contact_forces(model, data, "ball")["normal_forces"].sum()
    assert 0 < ns["best"] <= mujoco_sum * (1 + 1e-6)


def test_the_ray_block(cli, tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    monkeypatch.chdir(tmp_path)
    subprocess.run([cli, "generate", "--count", "50", "--contacts", "4", "--seed", "5", "grasps.jsonl"], check=True)
    # The block starts its own local Ray (`ray.init()`), on this machine's CPUs.
    ray.shutdown()
    ns: dict = {}
    try:
        exec(block("sgray.solve_jsonl("), ns)
        written = [json.loads(line) for line in (tmp_path / "solutions.jsonl").read_text().splitlines()]
        assert [(w["file"], w["line"]) for w in written] == [("grasps.jsonl", k + 1) for k in range(50)]
        assert ns["ds"].count() == 50
    finally:
        ray.shutdown()
