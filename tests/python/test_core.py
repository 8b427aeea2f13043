"""The package against the crate's command line, and its errors."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

import screwgrasp as sg
from conftest import PROBLEMS, ROOT, untimed


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_solve_equals_the_command_line(cli, path):
    expected = json.loads(subprocess.run([cli, "solve", "--json", path], capture_output=True, text=True, cwd=ROOT).stdout)
    got = sg.solve(sg.read_problem(path))
    assert untimed(got) == untimed(expected)


@pytest.mark.parametrize("path", PROBLEMS, ids=lambda p: p.stem)
def test_allocate_equals_solve(path):
    p = sg.read_problem(path)
    disturbance = p.to_dict().get("disturbance")
    if disturbance is None:
        a = sg.allocate(p.grasp, p.wrench, objective=p.objective, friction_margin=p.friction_margin)
    else:
        # The worst case's allocation (and the load it holds) is what solve shows.
        if "wrenches" in disturbance:
            disturbance = {"wrenches": [w["force"] + w.get("torque", [0, 0, 0]) for w in disturbance["wrenches"]]}
        w = sg.worst_case(p.grasp, p.wrench, objective=p.objective, friction_margin=p.friction_margin, **disturbance)
        a = w["allocation"]
    s = sg.solve(p)
    assert a.status == s["status"]
    if a.status == "optimal":
        assert a.objective_value == s["objective_value"]
        forces = np.array([c["force"] for c in s["contacts"]])
        assert np.array_equal(a.forces, forces)
        assert np.array_equal(a.normal_forces, [c["normal_force"] for c in s["contacts"]])
        assert a.residual == s["residual"]
    if a.status == "infeasible":
        w, v = a.escape_twist
        assert list(w) == s["escape_twist"]["angular"] and list(v) == s["escape_twist"]["linear"]


def test_analyze_and_locate_equal_the_command_line(cli):
    for name, command in [("tripod_sphere", "analyze"), ("locate_third_finger", "locate")]:
        path = ROOT / "problems" / f"{name}.json"
        expected = json.loads(subprocess.run([cli, command, "--json", path], capture_output=True, text=True, cwd=ROOT).stdout)
        got = getattr(sg, command)(sg.read_problem(path))
        assert got == expected


def generated(cli, tmp_path, contacts: int, count: int) -> tuple[list[dict], list[str]]:
    out = tmp_path / f"g{contacts}.jsonl"
    subprocess.run([cli, "generate", "--count", str(count), "--contacts", str(contacts), "--seed", "11", out], check=True)
    lines = out.read_text().splitlines()
    return [json.loads(line) for line in lines], lines


@pytest.mark.parametrize("contacts", [3, 4, 8])
def test_batch_arrays_equal_the_command_line_batch(cli, tmp_path, contacts):
    problems, lines = generated(cli, tmp_path, contacts, 300)
    pos = np.array([[c["position"] for c in p["contacts"]] for p in problems])
    nor = np.array([[c["normal"] for c in p["contacts"]] for p in problems])
    mu = np.array([[c["friction"] for c in p["contacts"]] for p in problems])
    w = np.array([p["external_wrench"]["force"] + p["external_wrench"].get("torque", [0, 0, 0]) for p in problems])
    assert all(p.get("objective", "min_normal_sum") == "min_normal_sum" for p in problems)
    r = sg.allocate_batch(pos, nor, mu, w, threads=2)
    out = subprocess.run([cli, "batch", tmp_path / f"g{contacts}.jsonl"], capture_output=True, text=True).stdout
    expected = [json.loads(line) for line in out.splitlines()]
    assert len(expected) == len(problems)
    for b, e in enumerate(expected):
        assert r["status"][b] == e["status"]
        if e["status"] == "optimal":
            assert r["objective_value"][b] == e["objective_value"]
            assert np.array_equal(r["forces"][b], [c["force"] for c in e["contacts"]])
        else:
            assert math.isnan(r["objective_value"][b])
        if e["status"] == "infeasible":
            t = e["escape_twist"]
            assert list(r["escape_twist"][b]) == t["angular"] + t["linear"]
    # One at a time through allocate: the same numbers.
    for b in range(0, len(problems), 37):
        grasp = sg.Grasp([sg.Contact.point(pos[b, i], nor[b, i], mu[b, i]) for i in range(contacts)])
        a = sg.allocate(grasp, w[b])
        assert a.status == r["status"][b]
        if a.status == "optimal":
            assert a.objective_value == r["objective_value"][b]
    # And through solve_lines, the batch's own lines.
    solved = sg.solve_lines(lines, files=[str(tmp_path / f"g{contacts}.jsonl")] * len(lines), lines=list(range(1, len(lines) + 1)))
    assert [untimed(json.loads(s)) for s in solved] == [untimed(e) for e in expected]


def test_the_batch_broadcasts_friction_and_the_load():
    rng = np.random.default_rng(3)
    d = rng.normal(size=(50, 5, 3))
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    r = sg.allocate_batch(0.05 * d, -d, 0.7, [0, 0, -9.81, 0, 0, 0])
    full = sg.allocate_batch(0.05 * d, -d, np.full((50, 5), 0.7), np.tile([0, 0, -9.81, 0, 0, 0], (50, 1)))
    assert r["status"] == full["status"]
    assert np.array_equal(r["objective_value"], full["objective_value"], equal_nan=True)
    assert r["forces"].shape == (50, 5, 3) and r["escape_twist"].shape == (50, 6)


def test_soft_and_frictionless_batches_and_equilibrium():
    rng = np.random.default_rng(5)
    d = rng.normal(size=(40, 4, 3))
    d /= np.linalg.norm(d, axis=2, keepdims=True)
    p = 0.05 * d
    w = np.array([0, 0, -9.81, 0.01, 0, 0])
    for model, gamma in [("soft", np.full((40, 4), 0.005)), ("frictionless", None)]:
        r = sg.allocate_batch(p, -d, 0.6, w, model=model, torsional_friction=gamma)
        for b in range(40):
            if r["status"][b] != "optimal":
                continue
            f = r["forces"][b]
            total = f.sum(axis=0) + w[:3]
            torque = np.cross(p[b], f).sum(axis=0) + (r["torsions"][b][:, None] * -d[b]).sum(axis=0) + w[3:]
            assert np.abs(total).max() < 1e-9 * 10 and np.abs(torque).max() < 1e-9 * 10


def test_reusable_allocator_matches_allocate():
    p = sg.read_problem(ROOT / "problems" / "hand_cylinder_five.json")
    r = sg.ReusableAllocator(p.grasp, objective=p.objective)
    for k in range(5):
        w = p.wrench + np.array([0.3 * math.cos(k), 0.3 * math.sin(k), 0, 0, 0, 0])
        a, b = r.solve(w), sg.allocate(p.grasp, w, objective=p.objective)
        assert a.status == b.status == "optimal"
        assert abs(a.objective_value - b.objective_value) <= 1e-8 * b.objective_value


def test_agents_reach_python():
    p = sg.read_problem(ROOT / "problems" / "two_link_pinch.json")
    a = sg.allocate(p.grasp, p.wrench)
    assert [x["name"] for x in a.agents] == ["left finger", "right finger"]
    assert a.agents[0]["active_limits"] == ["joint[1]"]
    t = sg.read_problem(ROOT / "problems" / "tripod_joint_limits.json")
    c = sg.allocate(t.grasp, t.wrench).certificate
    assert ("finger 1", "joint[0]") in c["blocking"]
    # An agent built here: a payload limit below the contacts' lower bounds.
    cs = [sg.Contact.point([x, 0, 0], [-x, 0, 0], 0.5, min_normal_force=3.0) for x in (-0.05, 0.05)]
    g = sg.Grasp(cs, agents=[sg.Agent("hand", [0, 1], max_total_normal_force=5.0)])
    a = sg.allocate(g, [0, 0, -1, 0, 0, 0])
    assert a.status == "infeasible" and a.certificate["blocking"] == [("hand", "max_total_normal_force")]
    j = np.array([[0.0, 0.1], [0.0, 0.0], [0.05, 0.0]])
    g = sg.Grasp(cs, agents=[sg.Agent("left", [0], contact_jacobian=j, max_joint_torque=[1.0, 1.0])])
    assert sg.allocate(g, [0, 0, -1, 0, 0, 0]).agents[0]["joint_torques"] is not None


def test_closure_and_the_grasp_matrix():
    p = sg.read_problem(ROOT / "problems" / "form_closure_frictionless.json")
    closed, margin = sg.force_closure(p.grasp)
    m, sv, rank = sg.grasp_matrix(p.grasp)
    an = sg.analyze(p)
    assert closed == an["force_closure"]["is_force_closure"] and margin == an["force_closure"]["margin"]
    assert rank == an["grasp_matrix"]["rank"] == 6 and list(sv) == an["grasp_matrix"]["singular_values"]
    assert m.shape == (6, len(p.grasp))
    assert sg.min_friction_for_closure(p.grasp) == an["min_friction_for_closure"]


def test_problems_round_trip_through_dicts_and_files(tmp_path):
    for path in PROBLEMS:
        p = sg.read_problem(path)
        q = sg.read_problem(p.to_dict())
        assert q.to_dict() == p.to_dict()
        sg.write_problem(p, tmp_path / "p.json")
        assert sg.read_problem(tmp_path / "p.json").to_json() == p.to_json()
        sg.write_solution(sg.solve(p), tmp_path / "s.json")
        assert json.loads((tmp_path / "s.json").read_text())["status"] in ("optimal", "infeasible")


def field_of(call) -> str:
    with pytest.raises(sg.InputError) as e:
        call()
    assert isinstance(e.value, ValueError)
    return e.value.field


def test_bad_inputs_raise_input_errors_naming_the_field():
    ok = [0.05, 0, 0]
    assert field_of(lambda: sg.Contact.point(ok, [0, 0, float("nan")], 0.5)) == "normal[2]"
    assert field_of(lambda: sg.Contact.point(ok, [0, 0], 0.5)) == "normal"
    assert field_of(lambda: sg.Contact.point(ok, [-1, 0, 0], -0.5)) == "friction"
    assert field_of(lambda: sg.Contact.point([float("inf"), 0, 0], [-1, 0, 0], 0.5)).startswith("position")
    c = sg.Contact.point(ok, [-1, 0, 0], 0.5)
    g = sg.Grasp([c])
    assert field_of(lambda: sg.allocate(g, [0, 0, 1])) == "external_wrench"
    assert field_of(lambda: sg.allocate(g, [0, 0, float("nan"), 0, 0, 0])).startswith("external_wrench")
    assert field_of(lambda: sg.allocate(g, [1, 0, 0, 0, 0, 0], objective="least")) == "objective"
    assert field_of(lambda: sg.allocate(g, [1, 0, 0, 0, 0, 0], friction_margin=1.5)) == "friction_margin"
    assert field_of(lambda: sg.allocate(g, [1, 0, 0, 0, 0, 0], path="screw")) == "path"
    assert field_of(lambda: sg.Grasp([])) == "contacts"
    assert field_of(lambda: sg.Grasp([c], agents=[sg.Agent("a", [3])])) == "agents[0].contacts[0]"
    # Shapes of the vectorised call.
    d = np.ones((4, 3, 3))
    assert field_of(lambda: sg.allocate_batch(np.ones((4, 3, 2)), d, 0.5, np.zeros(6))) == "positions"
    assert field_of(lambda: sg.allocate_batch(d, np.ones((4, 2, 3)), 0.5, np.zeros(6))) == "normals"
    assert field_of(lambda: sg.allocate_batch(d, d, np.ones((4, 2)), np.zeros(6))) == "friction"
    bad = d.copy()
    bad[2, 1, 0] = np.nan
    assert field_of(lambda: sg.allocate_batch(d, bad, 0.5, np.zeros(6))) == "[2].contacts[1].normal[0]"
    assert field_of(lambda: sg.allocate_batch(d, -d, -0.5, np.zeros(6))) == "[0].contacts[0].friction"
    # What numpy would read as numbers but no other entry point takes: a
    # string, a bool, a complex number, None.
    for args, field in [
        ((d, -d, "0.5", np.zeros(6)), "friction"),
        ((d, -d, True, np.zeros(6)), "friction"),
        ((d, -d, 0.5, np.zeros(6) + 1j), "wrenches"),
        ((d, -d, [[0.5, None, 0.5]] * 4, np.zeros(6)), "friction"),
        ((d.astype(bool), -d, 0.5, np.zeros(6)), "positions"),
    ]:
        with pytest.raises(sg.InputError) as e:
            sg.allocate_batch(*args)
        assert (e.value.field, e.value.kind) == (field, "WrongType")
    # Integers of any width still read.
    assert sg.allocate_batch(d.astype(np.int32), -d, 1, np.zeros(6, dtype=np.int8))["status"] == ["optimal"] * 4
    # A problem with a rotation that is not one.
    text = json.loads((ROOT / "problems" / "box_four_fingers.json").read_text())
    text["object"] = {"shape": "box", "center": [0, 0, 0], "half_extents": [0.03, 0.05, 0.04], "rotation": [[1, 0, 0], [0, 2, 0], [0, 0, 1]]}
    assert field_of(lambda: sg.read_problem(text)) == "object.rotation"
    text["object"]["rotation"] = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]
    assert field_of(lambda: sg.read_problem(text)) == "object.rotation"
    assert field_of(lambda: sg.read_problem("{\"contacts\": 3}")) == "contacts"
    # A key given twice, and JSON broken inside a contact: the path too.
    dup = '{"contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1], "friction": 0.5, "friction": 0.9}], "external_wrench": {"force": [0, 0, -1]}}'
    assert field_of(lambda: sg.read_problem(dup)) == "contacts[0]"
    assert field_of(lambda: sg.read_problem('{"contacts": [ }')) == "contacts[0]"


def test_a_solver_failure_is_a_status_not_an_exception():
    p = sg.read_problem(ROOT / "problems" / "hand_cylinder_five.json")
    a = sg.allocate(p.grasp, p.wrench, engine="structured", max_iterations=2)
    assert a.status == "solver_failure" and a.solver["trouble"]


def test_a_thread_count_past_the_commands_limit_is_an_input_error():
    # threads=2**40 once started threads without end (50 a second); past
    # 1024, the command line's --jobs limit, it is refused, naming the field.
    pos = np.array([[[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0]]])
    nor = -pos / np.linalg.norm(pos, axis=2, keepdims=True)
    mu = np.full((1, 3), 0.5)
    w = np.array([[0, 0, -9.81, 0, 0, 0]])
    for threads in [1025, 2**40]:
        with pytest.raises(sg.InputError) as e:
            sg.allocate_batch(pos, nor, mu, w, threads=threads)
        assert e.value.field == "threads"
    assert sg.allocate_batch(pos, nor, mu, w, threads=1)["status"][0] in ("optimal", "infeasible")


def test_batch_refusals_raise_as_allocate_does():
    # The screw path asked of four contacts once came back as a status
    # "invalid_input" with no message (allocate raises); a torsional
    # coefficient beside point contacts was silently ignored (the file format
    # refuses it).
    pos = np.array([[[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0], [0, -0.05, 0]]])
    nor = -pos / np.linalg.norm(pos, axis=2, keepdims=True)
    mu = np.full((1, 4), 0.5)
    w = np.array([[0, 0, -9.81, 0, 0, 0]])
    with pytest.raises(sg.InputError) as e:
        sg.allocate_batch(pos, nor, mu, w, path="screw")
    assert e.value.field == "[0].path"
    with pytest.raises(sg.InputError) as e:
        sg.allocate_batch(pos, nor, mu, w, model="point", torsional_friction=np.full((1, 4), 0.01))
    assert e.value.field == "torsional_friction"
    assert sg.allocate_batch(pos, nor, mu, w)["status"][0] == "optimal"


def test_numpy_values_and_bad_arguments_get_input_errors_naming_the_field():
    # Each of these once raised TypeError or OverflowError without a field,
    # or named the wrong one, or pointed at JSON text the caller never wrote.
    base = json.loads(open(ROOT / "problems" / "tripod_sphere.json").read())
    P = np.array([[0.05, 0, 0], [-0.025, 0.0433, 0], [-0.025, -0.0433, 0.01]])
    grasp = sg.Grasp([sg.Contact.point(p, -p, 0.5) for p in P])
    W = [0, 0, -9.81, 0, 0, 0]

    def field_of(f):
        with pytest.raises(sg.InputError) as e:
            f()
        return e.value.field

    d = json.loads(json.dumps(base))
    d["contacts"][0]["friction"] = float("nan")
    assert field_of(lambda: sg.Problem.from_dict(d)) == "contacts[0].friction"
    assert field_of(lambda: sg.worst_case(grasp, W, force_half_widths=[np.nan, 1, 1])) == (
        "disturbance.force_half_widths[0]"
    )
    assert field_of(lambda: sg.allocate(grasp, np.zeros((1, 6)))) == "external_wrench"
    assert field_of(lambda: sg.Contact.point(np.zeros((1, 3)), [0, 0, 1], 0.5)) == "position"
    assert field_of(lambda: sg.allocate(grasp, W, max_iterations=-1)) == "max_iterations"
    assert field_of(lambda: sg.quality_metrics(grasp, W, cone_edges=-1)) == "cone_edges"
    assert field_of(lambda: sg.Agent("a", [-1])) == "contacts[0]"
    assert field_of(lambda: sg.Agent("a", [0], joint_torque_bias=[0.1])) == "joint_torque_bias"
    assert field_of(lambda: sg.read_problem(None)) == "source"
    # numpy scalars, arrays and integer Jacobians are numbers like any other.
    d = json.loads(json.dumps(base))
    d["contacts"][0]["friction"] = np.float32(0.5)
    d["contacts"][1]["position"] = np.array(d["contacts"][1]["position"])
    assert sg.Problem.from_dict(d).to_dict() == sg.Problem.from_dict(base).to_dict()
    assert sg.read_problem(json.dumps(base).encode()).to_dict() == sg.Problem.from_dict(base).to_dict()
    ints = sg.Agent("a", [0], contact_jacobian=np.ones((3, 2), dtype=int), max_joint_torque=[5, 5])
    floats = sg.Agent("a", [0], contact_jacobian=np.ones((3, 2)), max_joint_torque=[5, 5])
    a = sg.allocate(sg.Grasp(grasp.contacts, [ints]), W)
    b = sg.allocate(sg.Grasp(grasp.contacts, [floats]), W)
    assert a.status == b.status and a.objective_value == b.objective_value


def test_counts_of_every_type_get_input_errors_naming_the_field():
    # A count too large for 32 or 64 bits, a float, a bool, 0 threads and a
    # one-dimensional or ragged Jacobian raised OverflowError, TypeError, a
    # plain numpy ValueError, a serde message about `settings`, or were
    # accepted (threads=0).
    P = np.array([[0.05, 0, 0], [-0.025, 0.0433, 0], [-0.025, -0.0433, 0.01]])
    grasp = sg.Grasp([sg.Contact.point(p, -p, 0.5) for p in P])
    W = [0, 0, -9.81, 0, 0, 0]
    problem = sg.read_problem(ROOT / "problems" / "tripod_sphere.json")
    pos, nor = P[None], -P[None]

    def error_of(f):
        with pytest.raises(sg.InputError) as e:
            f()
        return e.value.field, e.value.kind

    cases = [
        (lambda: sg.allocate(grasp, W, max_iterations=2**40), ("max_iterations", "OutOfRange")),
        (lambda: sg.allocate(grasp, W, max_iterations=2**64), ("max_iterations", "IntegerTooLarge")),
        (lambda: sg.allocate(grasp, W, max_iterations=0), ("max_iterations", "OutOfRange")),
        (lambda: sg.ReusableAllocator(grasp, max_iterations=2.5), ("max_iterations", "WrongType")),
        (lambda: sg.allocate_batch(pos, nor, 0.5, W, threads=2**64), ("threads", "IntegerTooLarge")),
        (lambda: sg.allocate_batch(pos, nor, 0.5, W, threads=0), ("threads", "OutOfRange")),
        (lambda: sg.allocate_batch(pos, nor, 0.5, W, threads=2.0), ("threads", "WrongType")),
        (lambda: sg.analyze(problem, linf_points=2**64), ("linf_points", "IntegerTooLarge")),
        (lambda: sg.allocate_batch(pos, nor, 0.5, W, threads=2**63), ("threads", "OutOfRange")),
        (
            lambda: sg.Grasp(grasp.contacts, [sg.Agent("a", [0], contact_jacobian=np.zeros((0, 2)))]),
            ("agents[0].contact_jacobian", "Empty"),
        ),
        (lambda: sg.analyze(problem, cone_edges=True), ("cone_edges", "WrongType")),
        (lambda: sg.quality_metrics(grasp, W, linf_points=-(2**70)), ("linf_points", "Negative")),
        (lambda: sg.Agent("a", [2**64]), ("contacts[0]", "IntegerTooLarge")),
        (lambda: sg.Agent("a", [0, "1"]), ("contacts[1]", "WrongType")),
        (lambda: sg.Agent("a", [0], contact_jacobian=np.zeros(3)), ("contact_jacobian", "WrongType")),
        (lambda: sg.Agent("a", [0], contact_jacobian=[[1, 0], [0], [0, 0]]), ("contact_jacobian", "WrongType")),
        (lambda: sg.allocate_batch([[[0, 0, 0], [0, 0]]], nor, 0.5, W), ("positions", "MatrixShape")),
        (lambda: sg.allocate_batch("abc", nor, 0.5, W), ("positions", "WrongType")),
        (lambda: sg.solve_lines(["{}"], lines=[1.5]), ("lines[0]", "WrongType")),
    ]
    for f, expected in cases:
        assert error_of(f) == expected
    # numpy integers are integers, and the defaults read as they are.
    assert sg.allocate(grasp, W, max_iterations=np.int64(50)).status == "optimal"
    assert sg.allocate_batch(pos, nor, 0.5, W, threads=np.int32(1))["status"] == ["optimal"]
    import inspect

    assert inspect.signature(sg.analyze).parameters["linf_points"].default == 1000
    assert inspect.signature(sg.quality_metrics).parameters["linf_points"].default == 1000


def test_input_errors_pickle_as_themselves():
    # The class was `_core.InputError`, which pickle cannot import: a Ray
    # worker's error reached the driver as another class.
    import pickle

    with pytest.raises(sg.InputError) as e:
        sg.Contact.point([0, 0, 0], [0, 0, 0], 0.5)
    back = pickle.loads(pickle.dumps(e.value))
    assert type(back) is sg.InputError and isinstance(back, ValueError)
    assert (back.field, back.kind, str(back)) == (e.value.field, e.value.kind, str(e.value))


def test_threads_may_share_a_reusable_allocator():
    # Solves release the GIL; two threads in one allocator raised PyO3's
    # "Already borrowed". They now take turns, each answer its own load's.
    import threading

    p = sg.read_problem(ROOT / "problems" / "hand_cylinder_five.json")
    shared = sg.ReusableAllocator(p.grasp, objective=p.objective)
    loads = [p.wrench + np.array([0.3 * math.cos(k), 0.3 * math.sin(k), 0, 0, 0, 0]) for k in range(40)]
    expected = [sg.allocate(p.grasp, w, objective=p.objective).objective_value for w in loads]
    got = [None] * len(loads)
    errors = []

    def run(start):
        try:
            for k in range(start, len(loads), 4):
                got[k] = shared.solve(loads[k]).objective_value
        except Exception as e:  # noqa: BLE001 - recorded and asserted below
            errors.append(e)

    threads = [threading.Thread(target=run, args=(s,)) for s in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    for g, e in zip(got, expected):
        assert abs(g - e) <= 1e-8 * e


def test_grasps_and_problems_pickle_and_solve_the_same():
    # Ray and multiprocessing pickle a task's arguments: a Grasp was
    # "cannot pickle 'builtins.Grasp' object". Each class now pickles as the
    # arguments of its constructor, validated again on loading.
    import pickle

    contacts = [
        sg.Contact.point([0.1, 0, 0], [-1, 0, 0], 0.5, min_normal_force=0.25, max_normal_force=40.0),
        sg.Contact.soft([-0.1, 0, 0], [1, 0, 0], 0.6, 0.004),
        sg.Contact.frictionless([0, 0, -0.1], [0, 0, 1], max_normal_force=30.0),
    ]
    for c in contacts:
        back = pickle.loads(pickle.dumps(c))
        assert (back.model, back.mu, back.gamma, back.min_normal_force, back.max_normal_force) == (
            c.model,
            c.mu,
            c.gamma,
            c.min_normal_force,
            c.max_normal_force,
        )
        assert np.array_equal(back.position, c.position) and np.array_equal(back.normal, c.normal)
    p = sg.read_problem(ROOT / "problems" / "two_link_pinch.json")
    q = pickle.loads(pickle.dumps(p))
    assert q.to_dict() == p.to_dict()
    g = pickle.loads(pickle.dumps(p.grasp))
    assert g.agent_names == p.grasp.agent_names and len(g) == len(p.grasp)
    for a, b in zip(g.agents, p.grasp.agents):
        assert (a.name, a.contacts, a.max_total_normal_force) == (b.name, b.contacts, b.max_total_normal_force)
        assert np.array_equal(a.contact_jacobian, b.contact_jacobian)
        assert (a.max_joint_torque, a.joint_torque_bias) == (b.max_joint_torque, b.joint_torque_bias)
    # The agents' joint limits came through: the file's joint limit is
    # active, so without the agents the optimum would be lower.
    one = sg.allocate(p.grasp, p.wrench, objective=p.objective)
    two = sg.allocate(g, p.wrench, objective=p.objective)
    bare = sg.allocate(sg.Grasp(p.grasp.contacts), p.wrench, objective=p.objective)
    assert one.status == two.status == "optimal"
    assert two.objective_value == one.objective_value > bare.objective_value * (1 + 1e-6)
    assert np.array_equal(two.forces, one.forces)
    assert untimed(sg.solve(q)) == untimed(sg.solve(p))


def test_numbers_of_the_wrong_type_are_input_errors_naming_the_field():
    # PyO3's conversion raised TypeError (no field) for a string and took
    # True for 1; numbers of every Python and numpy kind still read.
    p = [0, 0, 0]
    grasp = sg.Grasp([sg.Contact.point([0.05, 0, 0], [-1, 0, 0], 0.5), sg.Contact.point([-0.05, 0, 0], [1, 0, 0], 0.5)])
    W = [0, 0, -1, 0, 0, 0]
    cases = [
        (lambda: sg.Contact.point(p, [1, 0, 0], "0.5"), ("friction", "WrongType")),
        (lambda: sg.Contact.point(p, [1, 0, 0], True), ("friction", "WrongType")),
        (lambda: sg.Contact.point(p, [1, 0, 0], np.True_), ("friction", "WrongType")),
        (lambda: sg.Contact.soft(p, [1, 0, 0], 0.5, "1mm"), ("torsional_friction", "WrongType")),
        (lambda: sg.Contact.point(p, [1, 0, 0], 0.5, min_normal_force=[1]), ("min_normal_force", "WrongType")),
        (lambda: sg.Contact.frictionless(p, [1, 0, 0], max_normal_force="big"), ("max_normal_force", "WrongType")),
        (lambda: sg.allocate(grasp, W, friction_margin="0.1"), ("friction_margin", "WrongType")),
        (lambda: sg.Agent("a", [0], max_total_normal_force=False), ("max_total_normal_force", "WrongType")),
        (
            lambda: sg.Agent("a", [0], contact_jacobian=np.ones((3, 1)), max_joint_torque="1"),
            ("max_joint_torque", "WrongType"),
        ),
        (lambda: sg.quality_metrics(grasp, W, torque_scale="1 m"), ("torque_scale", "WrongType")),
        (lambda: sg.worst_case(grasp, W, force_half_widths=[1, 0, 0], friction_margin={}), ("friction_margin", "WrongType")),
        (lambda: sg.worst_case(grasp, W, force_half_widths="abc"), ("disturbance.force_half_widths", "WrongType")),
        (lambda: sg.worst_case(grasp, W, torque_half_widths=[[1], [2]]), ("disturbance.torque_half_widths", "WrongType")),
        (lambda: sg.quality_metrics(grasp, "abc"), ("external_wrench", "WrongType")),
        # A bool inside a list or array is not a number either (PyO3 and
        # numpy.asarray read [0, True, 0] as [0, 1, 0]).
        (lambda: sg.Contact.point([0, True, 0], [1, 0, 0], 0.5), ("position", "WrongType")),
        (lambda: sg.Contact.point(p, (np.True_, 0, 0), 0.5), ("normal", "WrongType")),
        (lambda: sg.Contact.point(p, np.array([1, 0, 0], dtype=object) == 1, 0.5), ("normal", "WrongType")),
        (lambda: sg.Contact.point(p, np.array([1, 0, False], dtype=object), 0.5), ("normal", "WrongType")),
        (lambda: sg.allocate(grasp, [0, 0, -1, 0, 0, False]), ("external_wrench", "WrongType")),
        (
            lambda: sg.Agent("a", [0], contact_jacobian=[[1.0], [0.0], [True]], max_joint_torque=[1]),
            ("contact_jacobian", "WrongType"),
        ),
        (
            lambda: sg.Agent("a", [0], contact_jacobian=np.ones((3, 1)), max_joint_torque=[True]),
            ("max_joint_torque", "WrongType"),
        ),
    ]
    for f, expected in cases:
        with pytest.raises(sg.InputError) as e:
            f()
        assert (e.value.field, e.value.kind) == expected
    c = sg.Contact.soft(p, [1, 0, 0], np.float32(0.5), np.int64(1), max_normal_force=np.float64(3))
    assert (c.mu, c.gamma, c.max_normal_force) == (0.5, 1.0, 3.0)
    a = sg.Agent("a", [0], contact_jacobian=np.ones((3, 1)), max_joint_torque=np.array([2.0]), joint_torque_bias=(0.5,))
    assert (a.max_joint_torque, a.joint_torque_bias) == ([2.0], [0.5])
    assert sg.allocate(grasp, W, friction_margin=np.float64(0.1)).status == "optimal"
    assert sg.allocate(grasp, W, friction_margin=0).status == "optimal"
    assert sg.worst_case(grasp, W, force_half_widths=np.array([0.1, 0, 0]), wrenches=None)["status"] == "optimal"


def test_check_forces_judges_forces_from_anywhere():
    # The allocator's own answer passes; the same forces scaled, turned out
    # of their cones or given for the wrong contacts do not; bad arrays are
    # input errors naming the field.
    p = sg.read_problem(str(ROOT / "problems" / "tripod_sphere.json"))
    a = sg.allocate(p.grasp, p.wrench)
    ok = sg.check_forces(p.grasp, p.wrench, a.forces, a.torsions)
    assert ok["passes"] and ok["residual"] <= 1e-12 and ok["cone"] <= 1e-12
    short = sg.check_forces(p.grasp, p.wrench, 0.9 * a.forces)
    # Independent: 10 % of the forces is missing from the balance.
    assert not short["passes"]
    assert short["residual"] == pytest.approx(np.abs(0.1 * a.forces.sum(axis=0)).max(), rel=1e-9)
    # Every contact uses all its friction at the optimum: more tangential
    # force (the same normal force) leaves the cone.
    n = np.array([c.normal for c in p.grasp.contacts])
    t = a.forces - a.normal_forces[:, None] * n
    slip = sg.check_forces(p.grasp, p.wrench, a.normal_forces[:, None] * n + 1.5 * t)
    assert not slip["passes"] and slip["cone"] > 0.1
    cases = [
        (lambda: sg.check_forces(p.grasp, p.wrench, a.forces[:2]), ("forces", "WrongLength")),
        (lambda: sg.check_forces(p.grasp, p.wrench, a.forces[:, :2]), ("forces[0]", "WrongLength")),
        (lambda: sg.check_forces(p.grasp, p.wrench, np.where(np.eye(3, dtype=bool), np.nan, a.forces)), ("forces[0][0]", "NotFinite")),
        (lambda: sg.check_forces(p.grasp, p.wrench, a.forces, tolerance=-1), ("tolerance", "Negative")),
        (lambda: sg.check_forces(p.grasp, p.wrench, a.forces * 1e160), ("forces[0][0]", "AboveOther")),
        (lambda: sg.check_forces(p.grasp, p.wrench, a.forces, [0, 0]), ("torsions", "WrongLength")),
        (lambda: sg.check_forces(p.grasp, p.wrench, "abc"), ("forces", "WrongType")),
    ]
    for f, expected in cases:
        with pytest.raises(sg.InputError) as e:
            f()
        assert (e.value.field, e.value.kind) == expected
    # A force of 1e-120 N is a force (a simulator's noise), not bad input;
    # a looser tolerance passes what the allocator's own would not.
    tiny = a.forces.copy()
    tiny[0, 0] += 1e-120
    assert sg.check_forces(p.grasp, p.wrench, tiny)["passes"]
    off = sg.check_forces(p.grasp, p.wrench, a.forces * (1 - 1e-7))
    assert not off["passes"] and sg.check_forces(p.grasp, p.wrench, a.forces * (1 - 1e-7), tolerance=1e-6)["passes"]
    assert off["load_scale"] == pytest.approx(9.81)


def test_a_reusable_allocator_takes_a_new_grasp():
    # Contacts moved, then one added: each answer equals a fresh allocation
    # of the grasp it was given, checked independently by check_forces.
    def ring(k, z, mu=0.6):
        a = 2 * np.pi * np.arange(k) / k
        pts = 0.05 * np.stack([np.cos(a) * np.sqrt(1 - z * z), np.sin(a) * np.sqrt(1 - z * z), z * np.ones(k)], axis=1)
        return sg.Grasp([sg.Contact.point(q, -q, mu) for q in pts])

    W = [0.3, -0.2, -9.81, 0.01, 0.0, 0.02]
    r = sg.ReusableAllocator(ring(3, -0.5))
    first = r.solve(W)
    for g in [ring(3, -0.6, 0.7), ring(4, -0.4)]:
        assert isinstance(r.update_grasp(g), bool)
        a, fresh = r.solve(W), sg.allocate(g, W)
        assert a.status == fresh.status == "optimal"
        assert a.objective_value == pytest.approx(fresh.objective_value, rel=1e-7)
        assert a.forces.shape == (len(g), 3)
        assert sg.check_forces(g, W, a.forces)["passes"]
    assert first.objective_value != pytest.approx(a.objective_value, rel=1e-3)
    with pytest.raises(TypeError):
        r.update_grasp("not a grasp")


def test_solve_overrides_the_problems_objective_and_margin():
    p = sg.read_problem(str(ROOT / "problems" / "tripod_sphere.json"))
    for objective in ["min_max_normal", "min_force_norm"]:
        s = sg.solve(p, objective=objective, friction_margin=0.2, max_iterations=200)
        a = sg.allocate(p.grasp, p.wrench, objective=objective, friction_margin=0.2)
        assert s["objective"] == objective
        assert s["objective_value"] == pytest.approx(a.objective_value, rel=1e-9)
    assert sg.solve(p)["objective_value"] == pytest.approx(sg.allocate(p.grasp, p.wrench).objective_value)
    for kwargs, field in [({"objective": "least"}, "objective"), ({"friction_margin": 1.5}, "friction_margin"), ({"friction_margin": "x"}, "friction_margin")]:
        with pytest.raises(sg.InputError) as e:
            sg.solve(p, **kwargs)
        assert e.value.field == field


def test_a_contacts_repr_makes_it_again():
    # Every coefficient and bound is in it (a soft contact's γ and bounds
    # were left out), and it evaluates to the same contact.
    contacts = [
        sg.Contact.soft([0.1, 1e-5, -0.3], [0, 0, 2], 0.5, 0.01, min_normal_force=2, max_normal_force=20.5),
        sg.Contact.point([1 / 3, 0, 0], [-1, 0.1, 0], 0.7),
        sg.Contact.frictionless([0, 0, 0.05], [0, 0, -1], max_normal_force=3),
    ]
    for c in contacts:
        again = eval(repr(c), {"Contact": sg.Contact})
        assert repr(again) == repr(c)
        for attr in ["model", "position", "normal", "mu", "gamma", "min_normal_force", "max_normal_force"]:
            assert np.array_equal(getattr(again, attr), getattr(c, attr)), attr
    assert "gamma=0.01" in repr(contacts[0]) and "max_normal_force=20.5" in repr(contacts[0])
    assert "mu" not in repr(contacts[2])


def test_locate_and_solve_lines_take_the_engine():
    p = sg.read_problem(str(ROOT / "problems" / "locate_third_finger.json"))
    ours, theirs = sg.locate(p), sg.locate(p, engine="clarabel")
    assert [c["position"] for c in ours["candidates"]] == [c["position"] for c in theirs["candidates"]]
    text = (ROOT / "problems" / "tripod_sphere.json").read_text()
    a, b = (json.loads(sg.solve_lines([text], engine=e)[0]) for e in ("structured", "clarabel"))
    assert (a["solver"]["engine"], b["solver"]["engine"]) == ("structured", "clarabel")
    assert a["objective_value"] == pytest.approx(b["objective_value"], rel=1e-7)
    with pytest.raises(sg.InputError) as e:
        sg.locate(p, engine="fast")
    assert e.value.field == "engine"
