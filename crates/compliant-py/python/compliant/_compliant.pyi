"""Type stubs of the native module compliant._compliant (re-exported by ``compliant``)."""

from os import PathLike
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
StrPath = Union[str, "PathLike[str]"]

__version__: str

class CompliantError(Exception):
    """Base class of every error raised by compliant; ``str(e)`` is the CLI's message."""

class ConfigError(CompliantError):
    """A config (TOML file, string or dict) is invalid: the message names the file, line, key."""

    file: Optional[str]
    """The config file (``"config"`` for TOML text or a dict), or None."""
    line: Optional[int]
    """1-based line of the offending value, where known."""
    key: str
    """Key path of the offending value (``law.q_s``; ``""`` for the whole document)."""

class DataError(CompliantError):
    """A data file or array is unusable: the message names the file, line and column."""

class ModelError(CompliantError):
    """A robot model (URDF) cannot be built or evaluated."""

class DatabaseError(CompliantError):
    """The skill database cannot be opened, read or written, or refuses a change."""

class Model:
    """A robot model (URDF) with preallocated buffers.

    Every state argument has shape ``(nv,)`` or ``(T, nv)``; with ``(T, nv)`` the results gain a
    leading axis ``T`` and the loop runs in Rust without the GIL. Conventions are pinocchio's.
    """

    @staticmethod
    def from_urdf(
        path_or_name: StrPath,
        frame: Optional[str] = None,
        keep_all: bool = False,
        lock: Optional[Mapping[str, float]] = None,
    ) -> "Model":
        """Load a URDF file or a built-in robot (``panda``, ``panda_hand``, ``panda_hand_sc``,
        ``sawyer``) as ``compliant model`` does."""
    @property
    def name(self) -> str: ...
    @property
    def nv(self) -> int:
        """Number of joints."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def frame_names(self) -> list[str]: ...
    @property
    def frame(self) -> str:
        """Default frame of ``frame_pose``, ``jacobian`` and ``jdot_qd``."""
    @property
    def total_mass(self) -> float: ...
    def summary(self) -> dict[str, Any]:
        """The ``"model"`` object of ``compliant model --json``."""
    def state_dict(
        self,
        q: ArrayLike,
        qd: Optional[ArrayLike] = None,
        qdd: Optional[ArrayLike] = None,
        frame: Optional[str] = None,
    ) -> dict[str, Any]:
        """Everything ``compliant model --q ... --json`` prints, same keys, arrays as NumPy."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """``M(q) qdd + C(q, qd) qd + g(q)``: ``(nv,)`` or ``(T, nv)``."""
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """``M(q)``: ``(nv, nv)`` or ``(T, nv, nv)``."""
    def gravity(self, q: ArrayLike) -> FloatArray:
        """``g(q)``, the torque that holds the arm: ``(nv,)`` or ``(T, nv)``."""
    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """``C(q, qd) qd + g(q)``: ``(nv,)`` or ``(T, nv)``."""
    def jacobian(self, q: ArrayLike, frame: Optional[str] = None) -> FloatArray:
        """World-aligned Jacobian, linear rows first: ``(6, nv)`` or ``(T, 6, nv)``."""
    def jdot_qd(self, q: ArrayLike, qd: ArrayLike, frame: Optional[str] = None) -> FloatArray:
        """Classical ``Jdot qd`` (linear, angular): ``(6,)`` or ``(T, 6)``."""
    def frame_pose(self, q: ArrayLike, frame: Optional[str] = None) -> FloatArray:
        """Homogeneous pose ``[[R, p], [0, 1]]`` in the root frame: ``(4, 4)`` or ``(T, 4, 4)``."""

class Demonstration:
    """One demonstration: times ``t`` ``(T,)``, positions ``(T, M)``, optional force ``(T, M)``."""

    def __init__(
        self,
        t: ArrayLike,
        position: ArrayLike,
        force: Optional[ArrayLike] = None,
        dofs: Optional[Sequence[str]] = None,
        source: Optional[str] = None,
    ) -> None: ...
    @staticmethod
    def from_csv(path: StrPath, columns: Optional[Sequence[str]] = None) -> "Demonstration":
        """Load a demonstration CSV (``t,x,y,z,fx,fy,fz``); ``columns`` keeps these DOFs."""
    def to_csv(self, path: StrPath) -> None:
        """Write the demonstration as CSV, losslessly and atomically."""
    @property
    def t(self) -> FloatArray: ...
    @property
    def position(self) -> FloatArray: ...
    @property
    def force(self) -> Optional[FloatArray]: ...
    @property
    def dofs(self) -> list[str]: ...
    @property
    def source(self) -> str: ...
    @property
    def duration(self) -> float: ...
    def __len__(self) -> int: ...

class Skill:
    """A learned skill (``compliant fit --out``'s JSON): motion weights ``theta_p`` with the
    demonstrated start, goal and duration, desired-force weights ``theta_Fd``, component configs
    and the fit's accuracy."""

    @staticmethod
    def load(path: StrPath) -> "Skill":
        """Read a skill JSON file."""
    @staticmethod
    def from_json(text: str) -> "Skill":
        """Parse a skill from JSON text."""
    def to_json(self) -> str:
        """The JSON ``compliant fit --out`` writes."""
    def save(self, path: StrPath) -> None:
        """Write the skill JSON atomically."""
    @property
    def name(self) -> str: ...
    @property
    def task(self) -> str: ...
    @property
    def robot(self) -> str: ...
    @property
    def space(self) -> str:
        """``"task"`` or ``"joint"``."""
    @property
    def dofs(self) -> list[str]: ...
    @property
    def n_basis(self) -> int: ...
    @property
    def weights(self) -> FloatArray:
        """``theta_p``, ``(M, N)``."""
    @property
    def force_weights(self) -> FloatArray:
        """``theta_Fd``, ``(M, N)``."""
    @property
    def start(self) -> FloatArray: ...
    @property
    def goal(self) -> FloatArray: ...
    @property
    def duration(self) -> float: ...
    @property
    def alpha_s(self) -> float: ...
    @property
    def fit_rmse(self) -> FloatArray: ...
    @property
    def force_rmse(self) -> Optional[FloatArray]: ...
    @property
    def basis(self) -> dict[str, Any]: ...
    @property
    def encoder(self) -> dict[str, Any]: ...
    @property
    def force_encoder(self) -> dict[str, Any]: ...
    @property
    def created(self) -> str: ...
    @property
    def source_hash(self) -> str: ...
    def rollout(
        self,
        start: Optional[ArrayLike] = None,
        goal: Optional[ArrayLike] = None,
        duration: Optional[float] = None,
        dt: float = 0.001,
        t_end: Optional[float] = None,
    ) -> dict[str, FloatArray]:
        """Roll out (defaults: the demonstrated start, goal, duration; ``t_end`` = duration):
        ``t``, ``phase`` ``(K,)``; ``x``, ``xd``, ``xdd``, ``force`` ``(K, M)``; ``g`` ``(K, N)``."""

def fit(
    demos: Union[Demonstration, Sequence[Demonstration]],
    config: Union[None, str, "PathLike[str]", Mapping[str, Any]] = None,
    name: Optional[str] = None,
) -> Skill:
    """Phase 1 (DMP and desired force), exactly as ``compliant fit``."""

class SkillDB:
    """The skill database (SQLite), shared with the ``compliant`` command line."""

    def __init__(self, path: StrPath, create: bool = False) -> None: ...
    @property
    def path(self) -> str: ...
    def list(
        self, task: Optional[str] = None, robot: Optional[str] = None, tag: Optional[str] = None
    ) -> list[dict[str, Any]]:
        """``compliant skills list --json``."""
    def names(self) -> list[str]: ...
    def load(self, name: str) -> Skill: ...
    def add(self, skill: Skill, tags: Optional[Sequence[str]] = None) -> bool:
        """Store; False if the same skill is already there."""
    def tags(self, name: str) -> list[str]: ...
    def trials(
        self,
        skill: Optional[str] = None,
        sweep: Optional[str] = None,
        condition: Optional[str] = None,
        limit: Optional[int] = None,
    ) -> list[dict[str, Any]]:
        """``compliant skills trials --json``."""
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int: ...

class Law:
    """An adaptation law built by name from its ``[law]`` config (``type = "biomimetic"``,
    ``"fixed_impedance"``, any linked law plugin), in the context ``compliant run`` gives it;
    stepped one tick at a time or run over a whole recorded trajectory (the law offline on
    logged data). ``config``: a dict, TOML text (the table, or under ``[law]``) or a path."""

    def __init__(
        self,
        config: Union[str, "PathLike[str]", Mapping[str, Any]],
        dofs: Union[None, int, Sequence[str]] = None,
        *,
        space: Optional[str] = None,
        dt: float = 0.001,
        basis: Optional[Mapping[str, Any]] = None,
        alpha_track: Optional[float] = None,
        start: Optional[ArrayLike] = None,
        skill: Optional[Skill] = None,
    ) -> None: ...
    @property
    def name(self) -> str:
        """The law's name (``"biomimetic"``, ``"fixed_impedance"``, ...)."""
    @property
    def dofs(self) -> list[str]: ...
    @property
    def n_basis(self) -> int:
        """``N``, the basis size of ``g(s)``."""
    @property
    def dt(self) -> float:
        """The control period the law was built for."""
    @property
    def alpha_track(self) -> float: ...
    @property
    def config(self) -> dict[str, Any]:
        """The config with every default filled in."""
    def reset(self) -> None:
        """Back to the initial values (a new trial)."""
    def learned(self) -> Optional[dict[str, FloatArray]]:
        """``theta_ks``, ``theta_kd``, ``theta_f`` ``(M, N)`` (eq 34), or None."""
    def step(
        self,
        x: ArrayLike,
        xd: ArrayLike,
        x_r: ArrayLike,
        xd_r: ArrayLike,
        f_d: Optional[ArrayLike] = None,
        f_ext: Optional[ArrayLike] = None,
        phase: float = 1.0,
        t: Optional[float] = None,
        full: bool = False,
    ) -> dict[str, Any]:
        """One tick on ``(M,)`` inputs: ``k_s``, ``k_d`` (``(M,)`` diagonals, ``(M, M)`` with
        ``full``), ``f``, ``x_r``, ``xd_r`` (adapted), ``w`` (eq 6), ``e``, ``ed``, ``t``."""
    def run(
        self,
        x: ArrayLike,
        xd: ArrayLike,
        x_r: ArrayLike,
        xd_r: ArrayLike,
        f_d: Optional[ArrayLike] = None,
        f_ext: Optional[ArrayLike] = None,
        phase: Optional[ArrayLike] = None,
        dt: Optional[float] = None,
        *,
        t: Optional[ArrayLike] = None,
        reset: bool = True,
        full: bool = False,
    ) -> dict[str, FloatArray]:
        """The law over ``(T, M)`` inputs (``phase`` ``(T,)`` or a scalar), without the GIL:
        ``t`` ``(T,)``; ``k_s``, ``k_d``, ``f``, ``x_r``, ``xd_r``, ``w``, ``e``, ``ed``
        ``(T, M)`` (gains ``(T, M, M)`` with ``full``); equals ``T`` calls of :meth:`step`."""
    def __repr__(self) -> str: ...

def _run(
    config: str,
    out: Optional[str] = None,
    only: Optional[list[str]] = None,
    jobs: Optional[int] = None,
    db: Optional[str] = None,
    figures: bool = False,
    force: bool = False,
    set: Optional[Union[Mapping[str, Any], Sequence[str]]] = None,
) -> tuple[Optional[str], dict[str, Any], float, list[Optional[tuple[list[str], FloatArray]]]]: ...
