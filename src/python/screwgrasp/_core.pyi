"""Type stubs of the native module. SI units throughout (m, N, N·m); one
object frame; wrenches are six numbers (force ; torque about the origin);
normals point into the object; the world's wrench is balanced by the
contacts, Σ w_i + w_ext = 0."""

from os import PathLike
from typing import Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

Vec = Union[Sequence[float], npt.NDArray[np.float64]]

class InputError(ValueError):
    """Invalid input. ``field``: the JSON path of the offending value
    (``contacts[2].normal``); ``kind``: what is wrong (``NotFinite``,
    ``Negative``, ``WrongLength``, ...)."""

    field: str
    kind: str

class Contact:
    """One contact: ``position`` (m), ``normal`` into the object (any
    length, normalised), normal-force bounds (N)."""

    @staticmethod
    def point(
        position: Vec, normal: Vec, mu: float, min_normal_force: float = 0.0, max_normal_force: Optional[float] = None
    ) -> Contact:
        """Coulomb friction ``‖t‖ ≤ μ n``."""
    @staticmethod
    def soft(
        position: Vec,
        normal: Vec,
        mu: float,
        gamma: float,
        min_normal_force: float = 0.0,
        max_normal_force: Optional[float] = None,
    ) -> Contact:
        """Soft finger, elliptic: ``sqrt(‖t‖²/μ² + τ²/γ²) ≤ n``, γ in m."""
    @staticmethod
    def frictionless(
        position: Vec, normal: Vec, min_normal_force: float = 0.0, max_normal_force: Optional[float] = None
    ) -> Contact: ...
    @property
    def position(self) -> npt.NDArray[np.float64]: ...
    @property
    def normal(self) -> npt.NDArray[np.float64]: ...
    @property
    def model(self) -> str: ...
    @property
    def mu(self) -> float: ...
    @property
    def gamma(self) -> float: ...
    @property
    def min_normal_force(self) -> float: ...
    @property
    def max_normal_force(self) -> Optional[float]: ...

class Agent:
    """A finger or robot owning ``contacts`` (indices into the grasp), with
    an optional payload limit (Σ n ≤ max_total_normal_force, N) and joints:
    ``contact_jacobian`` (3k × m: contact point velocities per joint
    velocity, object frame), ``|Jᵀ f_a + joint_torque_bias| ≤
    max_joint_torque`` (N·m, or N for prismatic joints), with ``f_a`` the
    forces (N) its contacts apply to the object, stacked in its order. Its own errors name
    fields relative to the agent (``contacts[1]``, ``contact_jacobian``); a
    :class:`Grasp` of agents names ``agents[a].field``."""

    def __init__(
        self,
        name: str,
        contacts: Sequence[int],
        max_total_normal_force: Optional[float] = None,
        contact_jacobian: Optional[npt.NDArray[np.float64]] = None,
        max_joint_torque: Optional[Sequence[float]] = None,
        joint_torque_bias: Optional[Sequence[float]] = None,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def contacts(self) -> list[int]: ...
    @property
    def max_total_normal_force(self) -> Optional[float]: ...
    @property
    def contact_jacobian(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def max_joint_torque(self) -> Optional[list[float]]: ...
    @property
    def joint_torque_bias(self) -> Optional[list[float]]: ...

class Grasp:
    """A validated grasp; errors name ``contacts[i].field``, ``agents[a].field``.
    Contacts, agents, grasps and problems pickle (Ray, multiprocessing);
    allocations do not: send their arrays or ``solve``'s dict."""

    def __init__(self, contacts: Sequence[Contact], agents: Optional[Sequence[Agent]] = None) -> None: ...
    @property
    def contacts(self) -> list[Contact]: ...
    @property
    def agent_names(self) -> list[str]: ...
    @property
    def agents(self) -> list[Agent]: ...
    def __len__(self) -> int: ...

class Allocation:
    """How an allocation ended and what it found (arrays empty unless optimal)."""

    @property
    def status(self) -> str:
        """``optimal``, ``infeasible`` or ``solver_failure``."""
    @property
    def objective(self) -> str: ...
    @property
    def objective_value(self) -> Optional[float]:
        """N, or N² for ``min_force_norm``."""
    @property
    def residual(self) -> Optional[float]:
        """Largest component of Σ w_i + w_ext (N, N·m)."""
    @property
    def forces(self) -> npt.NDArray[np.float64]:
        """(k, 3) N, applied by the fingers to the object."""
    @property
    def normal_forces(self) -> npt.NDArray[np.float64]:
        """(k,) N, each contact's push along its inward normal."""
    @property
    def tangential_forces(self) -> npt.NDArray[np.float64]:
        """(k, 3) N, object frame, perpendicular to each normal."""
    @property
    def torsions(self) -> npt.NDArray[np.float64]:
        """N·m about the inward normal."""
    @property
    def friction_usage(self) -> npt.NDArray[np.float64]:
        """(k,) the fraction of each friction limit in use, 0 to 1, the limit
        reduced by the friction margin ((1 - s) μ n)."""
    @property
    def escape_twist(self) -> Optional[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
        """(ω rad/s, v m/s of the body point at the origin): the verified
        certificate of infeasibility. Moving so, the load would put in more
        power than the admissible contact forces can take out: a proof, not a
        predicted motion; normalised to |v(c)|² + |ω L|² = 1 at the contacts'
        centroid c with the problem's length scale L."""
    @property
    def certificate(self) -> Optional[dict[str, Any]]:
        """The certificate's agent terms and the agent limits it leans on."""
    @property
    def agents(self) -> list[dict[str, Any]]:
        """Per agent: total_normal_force, joint_torques, joint_torque_usage, active_limits."""
    @property
    def solver(self) -> dict[str, Any]:
        """path, fallback, engine, iterations, attempts, solve_time_s, trouble."""

def allocate(
    grasp: Grasp,
    wrench: Vec,
    objective: str = "min_normal_sum",
    friction_margin: float = 0.0,
    path: str = "auto",
    engine: str = "auto",
    max_iterations: Optional[int] = None,
) -> Allocation:
    """Contact forces holding the object against ``wrench`` (what the world
    applies), minimising ``objective`` (min_normal_sum, min_max_normal,
    min_force_norm). ``path``: auto, screw, general; ``engine``: auto,
    structured, clarabel."""

class ReusableAllocator:
    """A control loop's allocator: kept solvers and warm starts. Threads may
    share one: their solves take turns (the GIL released while waiting)."""

    def __init__(
        self,
        grasp: Grasp,
        objective: str = "min_normal_sum",
        friction_margin: float = 0.0,
        path: str = "auto",
        engine: str = "auto",
        max_iterations: Optional[int] = None,
    ) -> None: ...
    def solve(self, wrench: Vec) -> Allocation: ...
    def update_grasp(self, grasp: Grasp) -> bool:
        """Replaces the grasp (contacts moved, coefficients or bounds changed,
        contacts added or gone): True when a kept clarabel solver takes the
        new program as it is, False when there is none (our interior-point
        method keeps only its warm start) or it is rebuilt at the next solve;
        the warm start is kept either way."""

def check_forces(
    grasp: Grasp,
    wrench: Vec,
    forces: npt.ArrayLike,
    torsions: Optional[npt.ArrayLike] = None,
    friction_margin: float = 0.0,
    tolerance: float = 1e-09,
) -> dict[str, Any]:
    """Checks contact forces from anywhere (MuJoCo's, another solver's) as
    every answer of :func:`allocate` is checked. ``forces`` is (k, 3) N,
    object frame, applied by each finger to the object; ``torsions`` (k,)
    N·m about each inward normal; ``wrench`` the world's (force N ; torque
    N·m about the origin). Returns ``passes`` (every relative violation at
    most ``tolerance``: the allocator's own 1e-9 by default; a simulator's
    forces may balance only to 1e-6), ``balance_to_rounding`` (the forces
    dwarf the load, so their balance is judged only to their rounding),
    ``residual`` (largest component of
    Σ w_i + w_ext, N or N·m), the relative ``equilibrium``, ``cone``
    (cones, bounds, tangency) and ``agents`` violations, and the
    ``force_scale`` (N: the load's ``load_scale``, or the largest contact
    force if larger) and ``length_scale`` (m) they are relative to."""
def force_closure(grasp: Grasp) -> tuple[bool, Optional[float]]:
    """(whether the grasp resists every wrench, the internal-force margin: in
    (0, 1] for a closure grasp, in units of the mean normal force; None when
    no internal force exists). Bounds and margins play no part."""
def min_friction_for_closure(grasp: Grasp) -> Optional[float]:
    """The least common μ above which the grasp is force closure (0 without
    friction, None if no μ up to 1e4 closes it)."""
def grasp_matrix(grasp: Grasp) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], int]:
    """(6 × columns normalised matrix, singular values, rank)."""

class Problem:
    """A format-1 problem."""

    @staticmethod
    def from_json(text: str) -> Problem: ...
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> Problem: ...
    @staticmethod
    def from_dict(d: dict[str, Any]) -> Problem: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    @property
    def name(self) -> Optional[str]: ...
    @property
    def grasp(self) -> Grasp: ...
    @property
    def wrench(self) -> npt.NDArray[np.float64]:
        """(6,) the external wrench the world applies: force N ; torque N·m
        about the object frame's origin."""
    @property
    def objective(self) -> str: ...
    @property
    def friction_margin(self) -> float: ...

def solve(
    problem: Problem,
    path: str = "auto",
    engine: str = "auto",
    objective: Optional[str] = None,
    friction_margin: Optional[float] = None,
    max_iterations: Optional[int] = None,
) -> dict[str, Any]:
    """The format's solution object, as ``screwgrasp solve --json``; with a
    ``disturbance``, the worst case over its loads (``worst_case``).
    ``objective`` and ``friction_margin`` override the problem's;
    ``max_iterations`` bounds each solver run."""

def analyze(
    problem: Problem,
    cone_edges: int = 8,
    torque_scale: Optional[float] = None,
    linf_points: int = 1000,
) -> dict[str, Any]:
    """As ``screwgrasp analyze --json``, with the ``metrics`` object."""

def worst_case(
    grasp: Grasp,
    wrench: Vec,
    force_half_widths: Optional[Vec] = None,
    torque_half_widths: Optional[Vec] = None,
    wrenches: Optional[Sequence[Vec]] = None,
    objective: str = "min_normal_sum",
    friction_margin: float = 0.0,
    path: str = "auto",
    engine: str = "auto",
) -> dict[str, Any]:
    """The worst case over loads ``wrench + d`` (N, N·m about the origin):
    ``d`` in the box of half widths (N; N·m), or the listed offsets (rows of
    six). Keys: status, objective_value (None unless every load holds),
    load (the whole load, six numbers), load_index, loads_solved,
    loads_skipped, auxiliary_programs, allocation (an Allocation)."""

def quality_metrics(
    grasp: Grasp,
    wrench: Optional[Vec] = None,
    cone_edges: int = 8,
    torque_scale: Optional[float] = None,
    friction_margin: float = 0.0,
    linf_points: int = 1000,
) -> dict[str, Any]:
    """epsilon_l1, epsilon_linf, volume, cone_edges, torque_scale (m),
    min_singular_value, isotropy, wrench_resistance (of ``wrench``)."""

def rank(
    problems: Sequence[Problem],
    labels: Optional[Sequence[str]] = None,
    path: str = "auto",
    engine: str = "auto",
) -> dict[str, Any]:
    """As ``screwgrasp rank --json``: candidates best first."""

def locate(problem: Problem, path: str = "auto", engine: str = "auto") -> dict[str, Any]:
    """As ``screwgrasp locate --json``: the third-contact candidates on the
    axis of the Lie bracket of the first two contacts' normal lines (§3),
    where it meets the problem's ``object``, with positions in m (object
    frame) and, given a load, each candidate's allocation and the best."""

def allocate_batch(
    positions: npt.NDArray[np.float64],
    normals: npt.NDArray[np.float64],
    friction: npt.NDArray[np.float64],
    wrenches: npt.NDArray[np.float64],
    model: str = "point",
    torsional_friction: Optional[npt.NDArray[np.float64]] = None,
    objective: str = "min_normal_sum",
    friction_margin: float = 0.0,
    path: str = "auto",
    engine: str = "auto",
    threads: Optional[int] = None,
) -> dict[str, Any]:
    """Exact shapes only; :func:`screwgrasp.allocate_batch` broadcasts."""

def solve_lines(
    texts: Sequence[str],
    files: Optional[Sequence[str]] = None,
    lines: Optional[Sequence[int]] = None,
    threads: Optional[int] = None,
    errors: Optional[Sequence[Optional[str]]] = None,
    path: str = "auto",
    engine: str = "auto",
) -> list[str]:
    """``screwgrasp batch`` output lines of JSON problem texts (solved with
    ``path`` and ``engine``, as ``batch --path/--engine``); where
    ``errors[i]`` is not None, line i could not be read (``invalid_input``)."""

def jsonl_lines(path: Union[str, PathLike[str]]) -> tuple[list[int], list[str], list[Optional[str]]]:
    """A ``.jsonl`` file's problem lines as ``screwgrasp batch`` reads them:
    line numbers (blank lines skipped, counted), texts, and per line the
    reason it cannot be a problem (not UTF-8, over 64 MiB) or None."""
