"""A MuJoCo scene settles; its contact forces are one feasible allocation,
so screwgrasp's optimum squeezes no more, and a scene tilted past its
friction limit is infeasible."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import screwgrasp as sg  # noqa: E402
from screwgrasp.mujoco import active_contacts, grasp_from_mujoco, mujoco_contact_forces  # noqa: E402


def scene(fingers: int, condim: int, cone: str = "elliptic", ball: str = "", child: str = "") -> str:
    """A 0.2 kg ball (radius 4 cm) resting on `fingers` fixed fingertips
    (spheres of 1 cm) spread around it 40° below its equator; `ball` adds
    attributes to its body, `child` bodies inside it."""
    tips = []
    for k in range(fingers):
        a = 2 * math.pi * k / fingers
        r, z = 0.05 * math.cos(math.radians(40)), -0.05 * math.sin(math.radians(40))
        tips.append(
            f'<geom type="sphere" size="0.01" pos="{r * math.cos(a):.6f} {r * math.sin(a):.6f} {z:.6f}" '
            f'condim="{condim}" friction="0.6 0.004 0.0001"/>'
        )
    return f"""<mujoco>
  <option timestep="0.001" cone="{cone}" gravity="0 0 -9.81"/>
  <worldbody>
    {''.join(tips)}
    <body name="ball" pos="0 0 0.001" {ball}>
      <freejoint/>
      <geom type="sphere" size="0.04" mass="0.2" condim="{condim}" friction="0.6 0.004 0.0001"/>
      {child}
    </body>
  </worldbody>
</mujoco>"""


def settled(fingers: int, condim: int, cone: str = "elliptic", ball: str = "", child: str = ""):
    m = mujoco.MjModel.from_xml_string(scene(fingers, condim, cone, ball, child))
    d = mujoco.MjData(m)
    for _ in range(3000):
        mujoco.mj_step(m, d)
    assert np.abs(d.qvel).max() < 1e-4, "the ball came to rest"
    return m, d


@pytest.mark.parametrize("fingers", [3, 4, 5])
@pytest.mark.parametrize("condim", [3, 4])
def test_mujoco_forces_bound_the_optimum(fingers, condim):
    m, d = settled(fingers, condim)
    grasp, load = grasp_from_mujoco(m, d, "ball")
    assert len(grasp) == fingers == len(active_contacts(m, d, "ball"))
    assert all(c.model == ("point" if condim == 3 else "soft") for c in grasp.contacts)
    # Every normal points into the ball (towards its centre, up).
    centre = d.xipos[m.body("ball").id]
    for c in grasp.contacts:
        assert np.dot(c.normal, centre - c.position) > 0 and c.normal[2] > 0
    assert np.allclose(load[:3], [0, 0, -0.2 * 9.81])
    mj = mujoco_contact_forces(m, d, "ball")
    # MuJoCo's forces balance the load (the ball is at rest).
    total = mj["forces"].sum(axis=0) + load[:3]
    pos = np.array([c.position for c in grasp.contacts])
    nus = np.array([c.normal for c in grasp.contacts])
    torque = np.cross(pos, mj["forces"]).sum(axis=0) + (mj["torsions"][:, None] * nus).sum(axis=0) + load[3:]
    weight = 0.2 * 9.81
    assert np.abs(total).max() < 1e-3 * weight
    assert np.abs(torque).max() < 1e-3 * weight * 0.04
    # They lie in the cones MuJoCo was given (elliptic, as screwgrasp's).
    for c, n, t, tau in zip(grasp.contacts, mj["normal_forces"], mj["tangential_forces"], mj["torsions"]):
        demand = math.hypot(np.linalg.norm(t) / c.mu, tau / c.gamma if c.gamma > 0 else 0.0)
        assert n > 0 and demand <= n * (1 + 1e-6)
    # The allocator's own check agrees with the one above, at MuJoCo's
    # balance (1e-9 to 2e-9 of the load here; the allocator holds its own
    # answers to 1e-9, so `passes` at the default can fail).
    check = sg.check_forces(grasp, load, mj["forces"], mj["torsions"], tolerance=1e-6)
    assert check["passes"] and check["cone"] < 1e-9, check
    a = sg.allocate(grasp, load)
    assert a.status == "optimal"
    assert a.objective_value <= mj["normal_forces"].sum() * (1 + 1e-9)
    # The optimum balances the same load.
    f = a.forces.sum(axis=0) + load[:3]
    assert np.abs(f).max() < 1e-9 * weight


def test_a_pyramidal_scene_is_also_bounded():
    m, d = settled(3, 3, cone="pyramidal")
    grasp, load = grasp_from_mujoco(m, d, "ball")
    mj = mujoco_contact_forces(m, d, "ball")
    a = sg.allocate(grasp, load)
    assert a.status == "optimal" and a.objective_value <= mj["normal_forces"].sum() * (1 + 1e-9)


def test_tilted_past_the_friction_limit_is_infeasible():
    m, d = settled(3, 3)
    # Gravity 85° from the vertical: holding the ball then needs a total
    # contact force 5° above the horizontal, but the fingertips' cones
    # (normals 40° above it, μ = 0.6: half-angle 31°) reach no lower than 9°.
    tilt = math.radians(85)
    m.opt.gravity[:] = [9.81 * math.sin(tilt), 0.0, -9.81 * math.cos(tilt)]
    grasp, load = grasp_from_mujoco(m, d, "ball")
    a = sg.allocate(grasp, load)
    assert a.status == "infeasible" and a.escape_twist is not None
    # And upright it holds.
    m.opt.gravity[:] = [0.0, 0.0, -9.81]
    grasp, load = grasp_from_mujoco(m, d, "ball")
    assert sg.allocate(grasp, load).status == "optimal"


def test_condim_6_warns_that_rolling_is_ignored():
    m, d = settled(3, 6)
    with pytest.warns(UserWarning, match="rolling"):
        grasp, _ = grasp_from_mujoco(m, d, "ball")
    assert all(c.model == "soft" for c in grasp.contacts)


def test_applied_forces_join_the_load():
    m, d = settled(3, 3)
    b = m.body("ball").id
    d.xfrc_applied[b] = [0.1, 0.0, 0.0, 0.0, 0.0, 0.002]
    _, load = grasp_from_mujoco(m, d, "ball")
    com = d.xipos[b]
    assert np.allclose(load[:3], [0.1, 0, -0.2 * 9.81])
    assert np.allclose(load[3:], np.cross(com, load[:3]) + [0, 0, 0.002])


def balance(m, d, body: str, load: np.ndarray) -> np.ndarray:
    """MuJoCo's contact forces on the object plus the load: the wrench
    (force ; torque about the origin) left over, zero at rest."""
    grasp, _ = grasp_from_mujoco(m, d, body)
    mj = mujoco_contact_forces(m, d, body)
    pos = np.array([c.position for c in grasp.contacts])
    nus = np.array([c.normal for c in grasp.contacts])
    force = mj["forces"].sum(axis=0) + load[:3]
    torque = np.cross(pos, mj["forces"]).sum(axis=0) + (mj["torsions"][:, None] * nus).sum(axis=0) + load[3:]
    return np.concatenate([force, torque])


@pytest.mark.parametrize(
    "ball, child, weight",
    [
        # Half the ball's weight compensated.
        ('gravcomp="0.5"', "", 0.5 * 0.2 * 9.81),
        # A 0.1 kg block welded above the ball: its weight joins the load
        # (off the axis the ball creeps on its point contacts).
        ("", '<body pos="0 0 0.05"><geom type="box" size="0.01 0.01 0.01" mass="0.1" contype="0" conaffinity="0"/></body>', 0.3 * 9.81),
    ],
)
def test_the_load_is_the_whole_rigid_object_with_gravity_compensation(ball, child, weight):
    m, d = settled(3, 3, ball=ball, child=child)
    grasp, load = grasp_from_mujoco(m, d, "ball")
    assert np.allclose(load[:3], [0, 0, -weight])
    # MuJoCo's own forces hold exactly this load, force and torque.
    left = balance(m, d, "ball", load)
    assert np.abs(left[:3]).max() < 1e-3 * weight and np.abs(left[3:]).max() < 1e-3 * weight * 0.04
    a = sg.allocate(grasp, load)
    assert a.status == "optimal"
    assert a.objective_value <= mujoco_contact_forces(m, d, "ball")["normal_forces"].sum() * (1 + 1e-9)


def test_contacts_on_a_welded_child_belong_to_the_object():
    # The ball's surface is a welded child body (a 0.05 kg shell where the
    # ball is), whose contacts are the only ones: the root's own geom does
    # not collide.
    shell = '<body><geom type="sphere" size="0.04" mass="0.05" friction="0.6 0.004 0.0001"/></body>'
    m = mujoco.MjModel.from_xml_string(
        scene(3, 3, child=shell).replace('<geom type="sphere" size="0.04" mass="0.2"', '<geom type="sphere" size="0.04" mass="0.2" contype="0" conaffinity="0"')
    )
    d = mujoco.MjData(m)
    for _ in range(3000):
        mujoco.mj_step(m, d)
    child = m.body_parentid.tolist().index(m.body("ball").id)
    assert sg.mujoco.object_bodies(m, "ball") == [m.body("ball").id, child]
    grasp, load = grasp_from_mujoco(m, d, "ball")
    assert len(grasp) > 0 and np.allclose(load[:3], [0, 0, -0.25 * 9.81])
    assert all(int(m.geom_bodyid[d.contact[i].geom2]) == child for i, _ in active_contacts(m, d, "ball"))
    left = balance(m, d, "ball", load)
    assert np.abs(left[:3]).max() < 1e-3 * 0.25 * 9.81


@pytest.mark.parametrize("body, kind", [(99, "IndexOutOfRange"), (-1, "IndexOutOfRange"), (1.7, "WrongType"), (True, "WrongType"), ("nothing", "UnknownName")])
def test_a_body_that_does_not_exist_is_an_input_error(body, kind):
    m, d = settled(3, 3)
    for call in (grasp_from_mujoco, mujoco_contact_forces, active_contacts):
        with pytest.raises(sg.InputError) as e:
            call(m, d, body)
        assert e.value.field == "body" and e.value.kind == kind
    # A numpy integer id is an id.
    assert len(active_contacts(m, d, np.int64(m.body("ball").id))) == 3


def free_joint_wrench(m, d, body: int, generalized: np.ndarray) -> np.ndarray:
    """A generalized force on `body`'s free joint as a world wrench (force ;
    torque about the origin): MuJoCo's translational dofs are a world force
    at the joint's anchor, its rotational ones a torque in the body frame."""
    j = m.body_jntadr[body]
    q = generalized[m.jnt_dofadr[j] : m.jnt_dofadr[j] + 6]
    rotation = d.xmat[body].reshape(3, 3)
    return np.concatenate([q[:3], rotation @ q[3:] + np.cross(d.xanchor[j], q[:3])])


@pytest.mark.parametrize(
    "flags, body",
    [
        ("", 'gravcomp="0.5"'),
        # MuJoCo applies no gravity, and no compensation of it.
        ('<flag gravity="disable"/>', 'gravcomp="0.5"'),
        # The compensation is a passive force: none without springs and dampers.
        ('<flag spring="disable" damper="disable"/>', 'gravcomp="0.5"'),
        # Through the actuators instead: none without actuation.
        ('<flag actuation="disable"/>', 'gravcomp="1" actuatorgravcomp="true"'),
        ("", 'gravcomp="1" actuatorgravcomp="true"'),
        # Worked out with the passive forces: none on either path then.
        ('<flag spring="disable" damper="disable"/>', 'gravcomp="1" actuatorgravcomp="true"'),
    ],
)
def test_the_load_follows_mujocos_flags(flags, body):
    # The load was (1 - gravcomp) m g whatever the flags said: in a zero-g
    # scene a box pinched at rest was "infeasible".
    joint = "actuatorgravcomp" in body
    xml = f"""<mujoco><option timestep="0.002">{flags}</option>
    <worldbody><geom type="plane" size="1 1 0.1"/>
    <body name="box" pos="0.1 0.2 0.02" {body.replace(' actuatorgravcomp="true"', '')}>
      <joint type="free" {'actuatorgravcomp="true"' if joint else ''}/>
      <geom type="box" size="0.05 0.03 0.02" mass="0.7" pos="0.01 0 0"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.xfrc_applied[1] = [0, 0, -10.0, 0, 0.01, 0]  # pressed down, so it rests on its contacts
    for _ in range(3000):
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    assert np.abs(d.qvel).max() < 1e-6
    grasp, load = grasp_from_mujoco(m, d, "box")
    # MuJoCo's own account of every force on the box but its contacts.
    expected = free_joint_wrench(m, d, 1, d.qfrc_smooth)
    assert np.abs(load - expected).max() < 1e-9 * np.abs(expected).max()
    a = sg.allocate(grasp, load)
    assert a.status == "optimal"
    assert a.objective_value <= mujoco_contact_forces(m, d, "box")["normal_forces"].sum() * (1 + 1e-9)


def test_flex_contacts_touch_the_object_through_their_geom():
    # A flex's side of a contact is geom -1, and `geom_bodyid[-1]` read the
    # last geom's body: a cloth beside the box (the last geom) gave the box
    # 25 contacts more.
    xml = """<mujoco><option timestep="0.001"/><worldbody>
      <geom name="table" type="plane" size="1 1 0.1"/>
      <flexcomp name="cloth" type="grid" count="5 5 1" spacing="0.03 0.03 0.03" pos="0.4 0 0.02" radius="0.003" dim="2" mass="0.2">
        <contact condim="3" selfcollide="none"/><edge equality="true"/>
      </flexcomp>
      <body name="box" pos="0 0 0.02"><freejoint/><geom type="box" size="0.05 0.05 0.02" mass="0.5"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(2000):
        mujoco.mj_step(m, d)
    assert any(d.contact[i].geom1 < 0 or d.contact[i].geom2 < 0 for i in range(d.ncon)), "the cloth touches the table"
    grasp, load = grasp_from_mujoco(m, d, "box")
    assert len(grasp) == 4 and all(abs(c.position[0]) <= 0.05 + 1e-6 for c in grasp.contacts)
    assert mujoco_contact_forces(m, d, "box")["normal_forces"].sum() == pytest.approx(0.5 * 9.81, rel=1e-4)


def test_what_the_helpers_cannot_model_is_said():
    # A welded child passed for its object (its load missed the rest),
    # an object on a hinge (the hinge holds it too), anisotropic friction
    # (MuJoCo's cone is larger) and no contacts at all (a plain ValueError).
    m, d = settled(3, 3, child='<body name="shell"><geom type="sphere" size="0.01" mass="0.01" contype="0" conaffinity="0"/></body>')
    with pytest.raises(sg.InputError, match="'ball'") as e:
        grasp_from_mujoco(m, d, "shell")
    assert (e.value.field, e.value.kind) == ("body", "NotObjectRoot")
    lever = """<mujoco><worldbody><geom type="box" size="0.01 0.01 0.01" pos="0.2 0 -0.011"/>
      <body name="lever"><joint type="hinge" axis="0 1 0"/><geom type="box" size="0.25 0.01 0.01" pos="0.1 0 0" mass="1"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(lever)
    d = mujoco.MjData(m)
    for _ in range(500):
        mujoco.mj_step(m, d)
    with pytest.warns(UserWarning, match="not free"):
        grasp_from_mujoco(m, d, "lever")
    aniso = """<mujoco><worldbody><geom name="floor" type="plane" size="1 1 0.1"/>
      <body name="box" pos="0 0 0.02"><freejoint/><geom name="b" type="box" size="0.05 0.03 0.02" mass="0.7"/></body>
    </worldbody><contact><pair geom1="floor" geom2="b" condim="3" friction="0.3 0.9 0.005 0.0001 0.0001"/></contact></mujoco>"""
    m = mujoco.MjModel.from_xml_string(aniso)
    d = mujoco.MjData(m)
    for _ in range(200):
        mujoco.mj_step(m, d)
    with pytest.warns(UserWarning, match="anisotropic"):
        grasp, _ = grasp_from_mujoco(m, d, "box")
    assert all(c.mu == 0.3 for c in grasp.contacts)
    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body name="b"><freejoint/><geom size="0.1"/></body></worldbody></mujoco>')
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with pytest.raises(sg.InputError) as e:
        grasp_from_mujoco(m, d, "b")
    assert (e.value.field, e.value.kind) == ("body", "NoContacts")
