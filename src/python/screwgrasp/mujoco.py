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
* The load: gravity ``m g`` on the body at its centre of mass
  (``data.xipos``) plus ``data.xfrc_applied`` (a force and torque at the
  centre of mass). Only this body's own mass counts (pass the object's
  root body; children welded to it are not added).
"""

from __future__ import annotations

import warnings
from typing import Any, Union

import numpy as np

from . import Contact, Grasp

__all__ = ["active_contacts", "grasp_from_mujoco", "mujoco_contact_forces"]


def _body_id(model: Any, body: Union[int, str]) -> int:
    if isinstance(body, str):
        import mujoco

        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if i < 0:
            raise ValueError(f"body: no body named {body!r}")
        return int(i)
    return int(body)


def active_contacts(model: Any, data: Any, body: Union[int, str]) -> list[tuple[int, float]]:
    """The active contacts touching ``body``: ``(contact index, sign)`` with
    ``sign`` +1 when the body is ``geom2`` (the contact normal points into
    it) and -1 when it is ``geom1``. A contact of the body with itself is
    skipped."""
    b = _body_id(model, body)
    out = []
    for i in range(data.ncon):
        c = data.contact[i]
        if c.exclude != 0 or c.efc_address < 0:
            continue
        b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
        if b1 == b2:
            continue
        if b2 == b:
            out.append((i, 1.0))
        elif b1 == b:
            out.append((i, -1.0))
    return out


def grasp_from_mujoco(
    model: Any, data: Any, body: Union[int, str]
) -> tuple[Grasp, np.ndarray]:
    """The grasp of ``body`` in the current state and the wrench the world
    applies to it: ``(Grasp, wrench)``, the wrench six numbers ``(force ;
    torque about the world origin)`` in N and N·m.

    Every active contact touching the body becomes a contact with its
    normal turned into the body, its model from condim (see the module
    documentation). Raises ``ValueError`` when the body has no contacts or
    a contact has a condim screwgrasp does not model."""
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
        raise ValueError(f"body {b}: no active contacts")
    mass = float(model.body_mass[b])
    com = np.asarray(data.xipos[b], dtype=float)
    force = mass * np.asarray(model.opt.gravity, dtype=float)
    applied = np.asarray(data.xfrc_applied[b], dtype=float)
    force_total = force + applied[:3]
    torque = np.cross(com, force_total) + applied[3:]
    return Grasp(contacts), np.concatenate([force_total, torque])


def mujoco_contact_forces(model: Any, data: Any, body: Union[int, str]) -> dict[str, np.ndarray]:
    """MuJoCo's own contact forces on ``body`` (``mj_contactForce``), in the
    form of an allocation and in the order of :func:`grasp_from_mujoco`'s
    contacts: ``forces`` ``(k, 3)`` (N, world frame, applied to the body),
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
