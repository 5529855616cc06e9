"""compliant: learn compliant manipulation skills from demonstrations and reproduce them with
online adaptation of stiffness, damping and feedforward force (Python bindings of the
``compliant`` Rust workspace).

Everything here is computed by the Rust crates the ``compliant`` command line uses, so the
numbers and the error messages are the CLI's. NumPy arrays go in and come out; long calls run
without the GIL.

- :class:`Model`: a robot model from URDF (or ``"panda"``, ``"sawyer"``): ``rnea``,
  ``mass_matrix``, ``gravity``, ``jacobian``, ``frame_pose`` (pinocchio's conventions).
- :class:`Demonstration`: a demonstration from a CSV file or from arrays.
- :func:`fit` -> :class:`Skill`: phase 1 (DMP and desired force), as ``compliant fit``;
  ``Skill.rollout``, ``Skill.save`` / ``Skill.load``, ``to_json`` / ``from_json``.
- :class:`Law`: an adaptation law (``[law]`` config, any registered ``type``), ``step`` one
  tick or ``run`` over a whole recorded trajectory (NumPy ``(T, M)`` in, a dict of arrays out).
- :class:`SkillDB`: the skill database (list, load, add, trials).
- :func:`run` -> :class:`Results`: an experiment config, as ``compliant run``, with the
  summary and every trial's per-tick series as arrays.
- :class:`CompliantError` and its subclasses :class:`ConfigError` (with ``file``, ``line``,
  ``key``), :class:`DataError`, :class:`ModelError`, :class:`DatabaseError`: ``str(e)`` is the
  CLI's message.
"""

from ._compliant import (  # noqa: F401
    CompliantError,
    ConfigError,
    DatabaseError,
    DataError,
    Demonstration,
    Law,
    Model,
    ModelError,
    Skill,
    SkillDB,
    __version__,
    fit,
)
from ._results import Results, TrialResult, run  # noqa: F401

__all__ = [
    "CompliantError",
    "ConfigError",
    "DatabaseError",
    "DataError",
    "Demonstration",
    "Law",
    "Model",
    "ModelError",
    "Results",
    "Skill",
    "SkillDB",
    "TrialResult",
    "__version__",
    "fit",
    "run",
]
