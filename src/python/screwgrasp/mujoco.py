"""Grasps from MuJoCo: the contacts on one body and the load on it.

MuJoCo's conventions, and how they map onto screwgrasp's:

* Frames. Everything here is in MuJoCo's world frame, which serves as
  screwgrasp's object frame: positions (m) are ``contact.pos`` (the middle of
  the penetration), wrenches are ``(force ; torque about the world origin)``.
* The contact frame. ``contact.frame`` holds three axes as rows; the first
  is the contact normal and points from ``geom1`` to ``geom2``, and the force
  ``mj_contactForce`` returns (in that frame: normal, two tangents, then the
  torsional and rolling torques) is the one ``geom1`` applies to ``geom2``.
  So when the object is ``geom2`` its inward normal is ``+frame[0]`` and the
  force on it is ``+F``; when it is ``geom1``, ``-frame[0]`` and ``-F``.
* Friction. ``contact.friction`` is ``(tangent1, tangent2, spin, roll1,
  roll2)``, already combined from the two geoms. condim 1 is frictionless;
  3 a point contact with μ = min(tangent1, tangent2); 4 a soft contact with
  γ = spin (MuJoCo's torsional coefficient is a length, m, as screwgrasp's
  γ is); 6 soft as 4, with the rolling friction ignored (screwgrasp has no
  rolling resistance; a warning says so).
* Cones. screwgrasp's cones are exact (elliptic for soft contacts). With
  ``<option cone="elliptic"/>`` MuJoCo's are the same; its default pyramidal
  cone has its edges on the exact cone, so its forces lie inside
  screwgrasp's cones either way, and MuJoCo's forces are one feasible
  allocation: screwgrasp's optimum squeezes no more than they do.
* Active contacts: those MuJoCo put in its constraint solver
  (``efc_address >= 0``) and did not exclude.
* The object: the body given and the bodies welded below it (no joint
  between them, as MuJoCo's ``body_weldid`` groups them), one rigid body;
  see :func:`object_bodies`. Pass the object's root body. Contacts between
  two of its bodies are internal and skipped.
* The load: on each of the object's bodies, gravity ``(1 - gravcomp) m g``
  at its centre of mass (``data.xipos``; ``body_gravcomp`` is MuJoCo's
  gravity compensation, here taken as the passive force it is by default)
  plus ``data.xfrc_applied`` (a force and torque at that centre of mass).
  Nothing else: joint forces, fluid forces and the inertial forces of an
  accelerating body are not part of it, so it is the load of static
  equilibrium.
* Body ids are checked: a name that no body has, an id outside
  ``0 .. model.nbody - 1`` or a value that is not an integer raises
  :class:`screwgrasp.InputError` with field ``body``.
"""

from __future__ import annotations

import warnings
from typing import Any, Union

import numpy as np

from . import Contact, Grasp, _input_error

__all__ = ["active_contacts", "grasp_from_mujoco", "mujoco_contact_forces", "object_bodies"]


def _body_id(model: Any, body: Union[int, str]) -> int:
    if isinstance(body, str):
        import mujoco

        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if i < 0:
            raise _input_error("body", "UnknownName", f"body: no body named {body!r}")
        return int(i)
    if isinstance(body, (bool, np.bool_)) or not isinstance(body, (int, np.integer)):
        raise _input_error(
            "body", "WrongType", f"body: must be a body's name or integer id, got {type(body).__name__}"
        )
    if not 0 <= body < model.nbody:
        raise _input_error(
            "body",
            "IndexOutOfRange",
            f"body: no body {int(body)} (the model's ids are 0 to {model.nbody - 1})",
        )
    return int(body)


def object_bodies(model: Any, body: Union[int, str]) -> list[int]:
    """The bodies of the rigid object whose root is ``body``: it and every
    body below it welded to it (``body_weldid`` equal to its own: no joint
    between them), in MuJoCo's order (parents first)."""
    b = _body_id(model, body)
    weld = model.body_weldid[b]
    inside = {b}
    # MuJoCo numbers a body after its parent, so one pass finds the subtree.
    for c in range(b + 1, model.nbody):
        if model.body_parentid[c] in inside and model.body_weldid[c] == weld:
            inside.add(c)
    return sorted(inside)


def active_contacts(model: Any, data: Any, body: Union[int, str]) -> list[tuple[int, float]]:
    """The active contacts touching the object rooted at ``body`` (see
    :func:`object_bodies`): ``(contact index, sign)`` with ``sign`` +1 when
    the object is ``geom2``'s side (the contact normal points into it) and
    -1 when it is ``geom1``'s. A contact between two of the object's bodies
    is skipped."""
    inside = set(object_bodies(model, body))
    out = []
    for i in range(data.ncon):
        c = data.contact[i]
        if c.exclude != 0 or c.efc_address < 0:
            continue
        in1 = int(model.geom_bodyid[c.geom1]) in inside
        in2 = int(model.geom_bodyid[c.geom2]) in inside
        if in2 and not in1:
            out.append((i, 1.0))
        elif in1 and not in2:
            out.append((i, -1.0))
    return out


def grasp_from_mujoco(
    model: Any, data: Any, body: Union[int, str]
) -> tuple[Grasp, np.ndarray]:
    """The grasp of the object rooted at ``body`` (see :func:`object_bodies`)
    in the current state and the wrench the world applies to it: ``(Grasp, wrench)``, the wrench six numbers ``(force ;
    torque about the world origin)`` in N and N·m.

    Every active contact touching the object becomes a contact with its
    normal turned into the object, its model from condim (see the module
    documentation). Raises ``ValueError`` when the object has no contacts
    or a contact has a condim screwgrasp does not model, and
    :class:`screwgrasp.InputError` (a ``ValueError``) for a body that does
    not exist."""
    b = _body_id(model, body)
    contacts = []
    rolling = False
    for i, sign in active_contacts(model, data, b):
        c = data.contact[i]
        normal = sign * np.asarray(c.frame[:3], dtype=float)
        mu = float(min(c.friction[0], c.friction[1]))
        if c.dim == 1:
            contacts.append(Contact.frictionless(c.pos, normal))
        elif c.dim == 3:
            contacts.append(Contact.point(c.pos, normal, mu))
        elif c.dim in (4, 6):
            rolling |= c.dim == 6
            contacts.append(Contact.soft(c.pos, normal, mu, float(c.friction[2])))
        else:
            raise ValueError(f"contact {i}: condim {c.dim} is not 1, 3, 4 or 6")
    if rolling:
        warnings.warn("condim 6: the rolling friction is ignored (screwgrasp models none)")
    if not contacts:
        raise ValueError(f"body {b}: no active contacts on the object")
    gravity = np.asarray(model.opt.gravity, dtype=float)
    force_total, torque = np.zeros(3), np.zeros(3)
    for c in object_bodies(model, b):
        weight = (1.0 - float(model.body_gravcomp[c])) * float(model.body_mass[c]) * gravity
        applied = np.asarray(data.xfrc_applied[c], dtype=float)
        f = weight + applied[:3]
        force_total += f
        torque += np.cross(np.asarray(data.xipos[c], dtype=float), f) + applied[3:]
    return Grasp(contacts), np.concatenate([force_total, torque])


def mujoco_contact_forces(model: Any, data: Any, body: Union[int, str]) -> dict[str, np.ndarray]:
    """MuJoCo's own contact forces on the object rooted at ``body``
    (``mj_contactForce``), in the form of an allocation and in the order of
    :func:`grasp_from_mujoco`'s contacts: ``forces`` ``(k, 3)`` (N, world frame, applied to the body),
    ``normal_forces``, ``tangential_forces`` ``(k, 3)`` and ``torsions``
    (N·m about the inward normal)."""
    import mujoco

    b = _body_id(model, body)
    forces, normals, tangential, torsions = [], [], [], []
    r = np.zeros(6)
    for i, sign in active_contacts(model, data, b):
        c = data.contact[i]
        mujoco.mj_contactForce(model, data, i, r)
        frame = np.asarray(c.frame, dtype=float).reshape(3, 3)
        f = sign * (frame.T @ r[:3])
        nu = sign * frame[0]
        n = float(f @ nu)
        forces.append(f)
        normals.append(n)
        tangential.append(f - n * nu)
        # The torsional torque about frame[0] applied to geom2; about the
        # inward normal it is the same number for either geom.
        torsions.append(float(r[3]) if c.dim >= 4 else 0.0)
    return {
        "forces": np.array(forces).reshape(-1, 3),
        "normal_forces": np.array(normals),
        "tangential_forces": np.array(tangential).reshape(-1, 3),
        "torsions": np.array(torsions),
    }
