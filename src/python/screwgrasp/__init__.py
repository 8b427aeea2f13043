"""screwgrasp: grasp force allocation from Python.

Given the contacts between fingers (or feet, or robots) and a rigid object,
and the wrench the world applies to the object, find contact forces that
hold it in equilibrium inside every friction cone with the least squeeze.
Everything is computed by the Rust crate (``screwgrasp._core``); this
package adds array conveniences, MuJoCo (``screwgrasp.mujoco``) and Ray
(``screwgrasp.ray``).

Conventions (as in the crate): SI units (m, N, N·m); one object frame;
wrenches are ``(force ; torque about the frame origin)``, six numbers;
contact normals point INTO the object; the external wrench is what the world
applies and the contacts balance it, ``Σ w_i + w_ext = 0``.

Input errors raise :class:`InputError` (a ``ValueError``) whose ``field`` is
the JSON path of the offending value (``contacts[2].normal``). How a solve
ended -- ``optimal``, ``infeasible`` (with a verified certificate) or
``solver_failure`` -- is a status, never an exception.
"""

from __future__ import annotations

import json
import os
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import (
    Agent,
    Allocation,
    Contact,
    Grasp,
    InputError,
    Problem,
    ReusableAllocator,
    allocate,
    analyze,
    check_forces,
    force_closure,
    grasp_matrix,
    locate,
    min_friction_for_closure,
    quality_metrics,
    rank,
    solve,
    solve_lines,
    worst_case,
)

__version__ = _core.__version__

__all__ = [
    "Agent",
    "Allocation",
    "Contact",
    "Grasp",
    "InputError",
    "Problem",
    "ReusableAllocator",
    "allocate",
    "allocate_batch",
    "analyze",
    "check_forces",
    "force_closure",
    "grasp_matrix",
    "locate",
    "min_friction_for_closure",
    "quality_metrics",
    "rank",
    "worst_case",
    "read_problem",
    "solve",
    "solve_lines",
    "write_problem",
    "write_solution",
]

ArrayLike = Union[np.ndarray, Sequence[Any], float]


def _input_error(field: str, kind: str, message: str) -> InputError:
    """An :class:`InputError` raised from Python, with its field and kind."""
    err = InputError(message)
    err.field = field
    err.kind = kind
    return err


_NOT_REAL = {"b": "bools", "c": "complex numbers", "U": "strings", "S": "bytes", "O": "None or mixed objects"}


def _real(name: str, value: ArrayLike, shape: str) -> np.ndarray:
    """``value`` as a float64 array of real numbers (floats or integers of
    any width), or an :class:`InputError` naming ``name``: numpy would read
    ``True`` as 1, ``"0.5"`` as 0.5 and drop an imaginary part, which every
    other entry point refuses."""
    try:
        a = np.asarray(value)
    except (ValueError, TypeError) as e:
        raise _input_error(name, "MatrixShape", f"{name}: must be numbers of shape {shape}: {e}") from None
    if a.dtype.kind not in "fiu":
        found = _NOT_REAL.get(a.dtype.kind, a.dtype.name)
        raise _input_error(name, "WrongType", f"{name}: must be real numbers, found {found}")
    return a.astype(np.float64, copy=False)


def _floats(name: str, value: ArrayLike, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of ``shape`` (broadcast
    where numpy broadcasts), or an :class:`InputError` naming ``name``."""
    a = _real(name, value, str(shape))
    try:
        a = np.ascontiguousarray(np.broadcast_to(a, shape))
    except (ValueError, TypeError) as e:
        raise _input_error(name, "MatrixShape", f"{name}: must be numbers of shape {shape}: {e}") from None
    return a


def allocate_batch(
    positions: ArrayLike,
    normals: ArrayLike,
    friction: ArrayLike,
    wrenches: ArrayLike,
    *,
    model: str = "point",
    torsional_friction: Optional[ArrayLike] = None,
    objective: str = "min_normal_sum",
    friction_margin: float = 0.0,
    path: str = "auto",
    engine: str = "auto",
    threads: Optional[int] = None,
) -> dict[str, Any]:
    """Allocate forces for ``B`` grasps of ``k`` contacts each, in parallel
    (rayon threads, the GIL released).

    ``positions`` and ``normals`` are ``(B, k, 3)`` (m; normals into the
    object, any length), ``friction`` μ broadcast to ``(B, k)`` (a scalar,
    ``(k,)`` or ``(B, k)``), ``wrenches`` ``(B, 6)`` (the world's force, N,
    and its torque about the origin, N·m; ``(6,)`` is broadcast). Every
    contact is of ``model`` (``point``, ``soft`` with ``torsional_friction``
    γ in m, or ``frictionless``). ``threads=None`` uses one per core.

    Returns a dict of stacked arrays: ``forces`` and ``tangential_forces``
    ``(B, k, 3)``, ``normal_forces``, ``torsions``, ``friction_usage``
    ``(B, k)``, ``objective_value`` and ``residual`` ``(B,)``,
    ``escape_twist`` ``(B, 6)`` (ω rad/s, then v m/s of the body point at
    the origin; the certificate of an infeasible grasp, as
    :attr:`Allocation.escape_twist`), ``iterations`` ``(B,)``, and ``status``, a list of
    ``B`` strings. Arrays are NaN where a grasp is not optimal (or, for the
    twist, not infeasible). An invalid grasp raises :class:`InputError`
    naming ``[b].contacts[i].field``.
    """
    p = _real("positions", positions, "(B, k, 3)")
    if p.ndim != 3 or p.shape[2] != 3:
        raise _input_error("positions", "MatrixShape", f"positions: must have shape (B, k, 3), got {p.shape}")
    b, k = p.shape[0], p.shape[1]
    args = dict(
        positions=_floats("positions", p, (b, k, 3)),
        normals=_floats("normals", normals, (b, k, 3)),
        friction=_floats("friction", friction, (b, k)),
        wrenches=_floats("wrenches", wrenches, (b, 6)),
    )
    gamma = None
    if torsional_friction is not None:
        gamma = _floats("torsional_friction", torsional_friction, (b, k))
    return _core.allocate_batch(
        args["positions"],
        args["normals"],
        args["friction"],
        args["wrenches"],
        model=model,
        torsional_friction=gamma,
        objective=objective,
        friction_margin=friction_margin,
        path=path,
        engine=engine,
        threads=threads,
    )


def read_problem(source: Union[str, bytes, dict, "os.PathLike[str]"]) -> Problem:
    """A format-1 problem from a dict, a JSON string (or UTF-8 bytes), or a
    file path. Anything else raises :class:`InputError` (field ``source``)."""
    if isinstance(source, dict):
        return Problem.from_dict(source)
    if isinstance(source, (bytes, bytearray)):
        try:
            source = bytes(source).decode("utf-8")
        except UnicodeDecodeError as e:
            raise _input_error("source", "NotUtf8", f"source: bytes that are not UTF-8 ({e.reason})") from e
    if not isinstance(source, (str, os.PathLike)):
        raise _input_error(
            "source",
            "WrongType",
            f"source: expected a dict, JSON text or a file path, found {type(source).__name__}",
        )
    text = str(source)
    if text.lstrip("\ufeff \t\r\n").startswith("{"):
        return Problem.from_json(text)
    return Problem.from_file(text)


def write_problem(problem: Problem, path: Union[str, "os.PathLike[str]"]) -> None:
    """Writes ``problem`` as format-1 JSON to ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        f.write(problem.to_json())
        f.write("\n")



def write_solution(solution: dict, path: Union[str, "os.PathLike[str]"]) -> None:
    """Writes a solution dict (as :func:`solve` returns) as JSON to ``path``."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump(solution, f)
        f.write("\n")
