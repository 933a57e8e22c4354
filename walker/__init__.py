"""walker: a fast, tested redirected-walking (RDW) simulator.

The front door:

>>> import walker
>>> world = walker.load_world(walker.bundled_world("exp1"))
>>> [r] = walker.simulate(world, "none", paths=1, seed=1)
>>> r.status, r.resets > 0
('ok', True)

* :func:`load_world` reads a world file or a mapping, :func:`bundled_world` finds the worlds that
  ship with walker;
* :func:`simulate` walks paths of one world with one controller; :func:`run_study` runs whole
  studies (worlds × controllers × paths) in parallel, crash-safely and resumably;
* :class:`BatchSimulation` runs hand-made trials too (:meth:`BatchSimulation.run_trials` of
  :class:`TrialPath`); :mod:`walker.testing` builds them for collision tests
  (docs/tutorials/collision-tests.md);
* :func:`register_controller` and :func:`register_reset_policy` add plugins (also through the
  entry-point groups ``walker.controllers`` and ``walker.resets``, docs/plugins.md).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from walker.controllers import CONTROLLERS, BaseController, make_controller, register_controller
from walker.errors import ConfigError, SamplingError, WalkerError, WorldError
from walker.files.worldfile import bundled_world, bundled_worlds, load_world, loads_world
from walker.paths.base import TrialPath
from walker.resets import RESET_POLICIES, ResetPolicy, make_reset_policy, register_reset_policy
from walker.simulation.experiment import ControllerSpec, Study, read_trials, run_study
from walker.simulation.sim import BatchSimulation, SimOptions, TrialResult
from walker.types import Pose, SimulationRules, UserSpec
from walker.world import Environment, World

__all__ = [
    "__version__",
    "simulate",
    "load_world",
    "loads_world",
    "bundled_world",
    "bundled_worlds",
    "run_study",
    "read_trials",
    "Study",
    "ControllerSpec",
    "register_controller",
    "register_reset_policy",
    "make_controller",
    "make_reset_policy",
    "CONTROLLERS",
    "RESET_POLICIES",
    "BaseController",
    "ResetPolicy",
    "World",
    "Environment",
    "Pose",
    "UserSpec",
    "SimulationRules",
    "BatchSimulation",
    "SimOptions",
    "TrialResult",
    "TrialPath",
    "WalkerError",
    "WorldError",
    "ConfigError",
    "SamplingError",
]

__version__ = "0.3.0"
"""The one version string (pyproject.toml reads it from here)."""


def simulate(
    world: World | str | os.PathLike | Mapping,
    controller: str | type[BaseController] = "vispoly",
    *,
    paths: int | Sequence[int] = 1,
    seed: int = 0,
    params: Mapping[str, Any] | None = None,
    reset: str | type[ResetPolicy] | None = None,
    reset_params: Mapping[str, Any] | None = None,
    slots: int = 16,
    options: SimOptions | None = None,
    **switches: Any,
) -> list[TrialResult]:
    """Walk paths of one world with one controller; the results in path order.

    Parameters
    ----------
    world : World, path or mapping
        A loaded world, a world file, or its content as a mapping (see :func:`load_world`).
    controller : str or class
        A registered name (``"vispoly"``), an import path (``"mypkg.mod:MyController"``) or a
        controller class.
    paths : int or sequence of int
        How many paths (``0 .. paths-1``, at least one) or which path indices (non-negative, at
        least one); path *k* is the same for every controller with the same ``seed`` (paired
        design).
    seed : int
        The run seed.
    params, reset, reset_params
        Controller parameters, the reset policy (default: the world's setting, else the
        controller's own) and its parameters; they override the world file's settings.
    slots : int
        Trials simulated in lockstep (results do not depend on it).
    options : SimOptions, optional
        The switches of the loop as one value (default: :class:`SimOptions`' defaults); a switch
        also given by name replaces its field.
    **switches
        The fields of :class:`SimOptions` by name (below, under Other Parameters):
        ``simulate(world, hull_check=True, trace=True)``. Any other name is a ``TypeError``
        that names the closest valid one.

    Other Parameters
    ----------------
    users : int, optional
        Users sharing the physical room (default: the world's ``user.count``); each walks their
        own path, and the results have one row per user per path.
    hull_check : bool
        Force the whole-body rules also in a world that chooses the authors' (docs/model.md).
    antiparallel_fix : bool
        Treat a reset target exactly behind the user as a half turn (the default);
        ``False`` reproduces the authors' zero-gain reset (docs/differences.md#antiparallel).
    trace : bool
        Record a per-frame trace of every trial (``TrialResult.trace``).
    fused : bool
        Run frames in the fused compiled loop where the controller offers it (the default);
        ``False`` steps frame by frame. The results are the same either way.
    rng, arithmetic : str, optional
        Force ``path.rng`` (``"c_rand"``: the authors' C ``rand()`` stream, seeded with ``seed``)
        and ``simulation.arithmetic`` (``"authors"``: their float32); docs/model.md#c-rand and
        docs/model.md#arithmetic.

    Returns
    -------
    list of TrialResult
        One per path (and user), with ``status`` ``"ok"`` or why the trial did not finish; the
        controller is labelled as in ``trials.csv``: its name, then the parameters and reset
        policy set here (``vispoly[bisector=angular]``).

    Raises
    ------
    TypeError
        For a keyword that is neither a parameter above nor a field of :class:`SimOptions`.
    """
    _check_switches(options, switches)  # before any work, as Python checks its own keywords
    if not isinstance(world, World):
        world = load_world(world)
    indices = _path_indices(paths)
    world.path.start_of(max(indices))  # a per-path list of fixed starts must cover the paths
    name = controller if isinstance(controller, str) else f"{controller.__module__}:" \
        f"{controller.__qualname__}"
    policy = reset if reset is None or isinstance(reset, str) else \
        f"{reset.__module__}:{reset.__qualname__}"
    spec = ControllerSpec(name=name, params=tuple((params or {}).items()), reset=policy,
                          reset_params=tuple((reset_params or {}).items()))
    ctrl, pol = spec.build(world)
    options = dataclasses.replace(SimOptions() if options is None else options, **switches)
    sim = BatchSimulation(world, ctrl, pol, seed=seed, n_slots=max(1, min(slots, len(indices))),
                          options=options)
    results = sorted(sim.run(indices), key=lambda r: (indices.index(r.path), r.user))
    # labelled as in trials.csv (e.g. vispoly[bisector=angular]): the same rows on every route
    return [r if r.controller == spec.label else dataclasses.replace(r, controller=spec.label)
            for r in results]


def _check_switches(options: SimOptions | None, switches: Mapping[str, Any]) -> None:
    """TypeError unless ``options`` is None or a :class:`SimOptions` and every name of
    ``switches`` is a field of SimOptions; the message names the closest keyword
    :func:`simulate` takes, as Python's does for a function's own keywords."""
    import difflib
    import inspect

    if options is not None and not isinstance(options, SimOptions):
        raise TypeError(f"simulate() options: expected a SimOptions, got {type(options).__name__}")
    fields = [f.name for f in dataclasses.fields(SimOptions)]
    for name in switches:
        if name not in fields:
            own = [p.name for p in inspect.signature(simulate).parameters.values()
                   if p.kind is not inspect.Parameter.VAR_KEYWORD]
            close = difflib.get_close_matches(name, [*fields, *own], n=1)
            hint = (f". Did you mean {close[0]!r}?" if close
                    else f" (the switches are SimOptions' fields: {', '.join(fields)})")
            raise TypeError(f"simulate() got an unexpected keyword argument {name!r}{hint}")


def _path_indices(paths) -> list[int]:
    """The path indices :func:`simulate` runs: ``0 .. paths-1``, or those listed (at least one);
    ConfigError for a count outside 1..MAX_PATHS or an index that is not a non-negative integer."""
    import numbers

    from walker.defaults import MAX_PATHS

    def integer(v) -> bool:
        return isinstance(v, numbers.Integral) and not isinstance(v, bool)

    if integer(paths):
        if not 1 <= paths <= MAX_PATHS:
            raise ConfigError(f"paths: expected 1 to {MAX_PATHS:,} paths, got {paths}")
        return list(range(paths))
    if isinstance(paths, (str, bytes)) or not isinstance(paths, Iterable):
        raise ConfigError(f"paths: expected a number of paths or a list of path indices, "
                          f"got {paths!r}")
    indices = list(paths)
    if not indices:
        raise ConfigError("paths: an empty list of path indices (expected at least one)")
    bad = [p for p in indices if not integer(p) or p < 0]
    if bad:
        raise ConfigError(f"paths: expected path indices (non-negative integers), got "
                          f"{bad[0]!r} in the list")
    return [int(p) for p in indices]
