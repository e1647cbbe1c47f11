"""External loads: the extension point of the free-velocity phase (SPEC §2 step 2).

A load is any object with ``apply(sim, t, force, torque)`` that *adds* its contribution to the
per-disk force (n, 2) N and torque (n,) N·m arrays at time t (s). Loads never touch the solver:
buoyancy, seismic base acceleration and the like are new loads.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Protocol

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from slidesim.simulation import Simulation

GRAVITY_M_S2 = 9.81
"""|g|, m/s²: the gravity of every scene, estimate and check in slidesim (defined here only)."""
DOWNWARD_GRAVITY = (0.0, -GRAVITY_M_S2)
"""(2,) m/s², gravity pointing down −y: the default of :class:`Gravity` and ``Simulation``."""


class Load(Protocol):
    def apply(self, sim: "Simulation", t: float, force: np.ndarray, torque: np.ndarray) -> None:
        """Add this load's force (N) and torque (N·m) on every disk at time t (s)."""


class Gravity:
    """Weight m g of every disk; ``g`` in m/s² (default :data:`DOWNWARD_GRAVITY`).

    >>> from types import SimpleNamespace
    >>> sim = SimpleNamespace(disks=SimpleNamespace(mass=np.array([2.0, 0.5])))  # kg
    >>> force, torque = np.zeros((2, 2)), np.zeros(2)
    >>> Gravity().apply(sim, 0.0, force, torque)
    >>> force.tolist()  # N
    [[0.0, -19.62], [0.0, -4.905]]
    """

    def __init__(self, g=DOWNWARD_GRAVITY):
        self.g = np.asarray(g, float)

    def apply(self, sim, t, force, torque):
        force += sim.disks.mass[:, None] * self.g[None, :]


class DiskForces:
    """Constant force (N) and torque (N·m) on chosen disks.

    ``indices`` selects the disks (an index array or a boolean mask); ``force`` is (2,) or
    (k, 2); ``torque`` a scalar or (k,). Indices refer to the disks when the load is created;
    removing disks (erosion) remaps them through :meth:`remap`.

    >>> push = DiskForces([True, False, True], force=(10.0, 0.0), torque=2.0)
    >>> force, torque = np.zeros((3, 2)), np.zeros(3)
    >>> push.apply(None, 0.0, force, torque)
    >>> force[:, 0].tolist(), torque.tolist()
    ([10.0, 0.0, 10.0], [2.0, 0.0, 2.0])
    >>> push.remap(np.array([-1, 0, 1]))  # disk 0 removed: disk 2 is now disk 1
    >>> push.indices.tolist()
    [1]
    """

    def __init__(self, indices, force=(0.0, 0.0), torque=0.0):
        self.indices = np.asarray(indices)
        if self.indices.dtype == bool:
            self.indices = np.flatnonzero(self.indices)
        self.force = np.asarray(force, float)
        self.torque = np.asarray(torque, float)

    def apply(self, sim, t, force, torque):
        np.add.at(force, self.indices, np.broadcast_to(self.force, (len(self.indices), 2)))
        np.add.at(torque, self.indices, np.broadcast_to(self.torque, (len(self.indices),)))

    def remap(self, new_index: np.ndarray) -> None:
        """Follow a removal of disks: ``new_index[old]`` is the new index or −1."""
        mapped = new_index[self.indices]
        keep = mapped >= 0
        self.indices = mapped[keep]
        if self.force.ndim == 2:
            self.force = self.force[keep]
        if self.torque.ndim == 1:
            self.torque = self.torque[keep]


# -------------------------------------------------------------------------------------- triggers
@dataclass(frozen=True)
class OutputMask:
    """A per-disk flag a run records, declared by the trigger (or load) that gives it: the
    datasets ``frames/<name>`` (f, n), 1 where the flag is set, and ``series/n_<name>`` (s,),
    the count per step, with their descriptions (the output registry,
    :func:`slidesim.io.result_layout.fields`, builds both entries from this)."""

    name: str
    frames: str
    """Description of ``frames/<name>``: what a 1 means (a sentence, ending with a period)."""
    series: str
    """Description of ``series/n_<name>``: what is counted (a sentence, ending with a period)."""


@dataclass
class InstalledTriggers:
    """What installing a case's triggers gives the run (:func:`slidesim.loads.triggers.install`).

    ``water``: the load whose level the outputs record (a
    :class:`~slidesim.loads.water_table.WaterTable`), or None; ``hooks``: callables ``hook(sim)``
    the run loop calls before each step (e.g. the erosion window); ``objects``: trigger name →
    what its :meth:`Trigger.install` returned, in registry order; ``masks``: callables
    ``masks(sim)`` → {mask name: (n,) bool}, each installed trigger's
    :meth:`Trigger.output_masks`, in registry order.
    """

    water: Any = None
    hooks: list[Callable] = field(default_factory=list)
    objects: dict[str, Any] = field(default_factory=dict)
    masks: list[Callable] = field(default_factory=list)


class Trigger:
    """One kind of trigger: what starts the landslide after the relaxed state.

    A trigger owns everything the run needs of it: its spec in a case (:meth:`spec`, by default
    ``case.triggers.<name>``), its installation on the simulation (:meth:`install`: add a load,
    a hook, ...), the time it has finished (:meth:`end_time`: the stop criterion waits for it),
    the longest time step it allows an adaptive run (:meth:`longest_step`), the per-disk masks
    it declares (:attr:`masks`) and gives (:meth:`output_masks`) to the outputs and its spec's
    cross-checks against the rest
    of the case (:meth:`check`). The run iterates
    :data:`slidesim.loads.triggers.TRIGGERS`; a new trigger is its spec in the case schema
    (:mod:`slidesim.case.triggers`), one module in ``loads/`` and one line in the registry.
    """

    name: str = ""
    """Key of the trigger's spec under ``triggers:`` in a case file, and in the registry."""

    masks: tuple[OutputMask, ...] = ()
    """The per-disk masks the trigger declares; :meth:`output_masks` gives their values. The
    output registry takes them from here (:func:`slidesim.loads.triggers.output_masks`)."""

    def spec(self, case) -> Any:
        """The trigger's spec in ``case``; None when the case does not use it."""
        return getattr(case.triggers, self.name, None)

    def check(self, case, section, spec) -> list[tuple[str, str, str]]:
        """The cross-checks of the spec against the rest of a validated case (the lines it
        names, the files it reads, ...): (path, message, fix) of each problem, reported by the
        case loader with all the others (:mod:`slidesim.case.check_triggers`). The section's
        line names are known (``case.line_roles``); its geometry ``section`` (a
        :class:`~slidesim.scene.crosssection.CrossSection`, m) may be None (the section failed
        its own checks). None by default."""
        return []

    def install(self, case, section, spec, sim, start_time: float,
                installed: InstalledTriggers) -> Any:
        """Add the trigger to ``sim`` (time origin ``start_time``, s) and fill what it provides
        in ``installed`` (``water``, ``hooks``); ``section`` is the case's cross-section (m).
        Returns the installed object."""
        raise NotImplementedError

    def end_time(self, case, section, spec) -> float:
        """Time (s since the relaxed state) when the trigger has finished; ``section`` is the
        case's cross-section (m)."""
        raise NotImplementedError

    def longest_step(self, case, spec) -> float | None:
        """The longest time step (s) the trigger allows an adaptive run; None: no bound."""
        return None

    def output_masks(self, installed, sim) -> dict[str, np.ndarray]:
        """The per-disk masks the trigger adds to the run's outputs, for the current disks of
        ``sim``: mask name (one of :data:`masks`, or another registered mask) → (n,) bool;
        ``installed`` is what :meth:`install` returned. The run ORs the masks of every trigger
        by name; a mask no trigger gives is all False. None by default."""
        return {}
