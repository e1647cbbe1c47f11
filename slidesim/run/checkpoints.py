"""A run's checkpoint state: the simulation, every load's and contact modifier's state, the
recorder and the schedule's progress (written and read by :mod:`slidesim.io.checkpoint`)."""

from __future__ import annotations

import copy
from dataclasses import asdict
from pathlib import Path

import numpy as np

from slidesim.errors import InputError
from slidesim.io import checkpoint
from slidesim.run.scene import RunScene
from slidesim.run.recorder import Recorder

CHECKPOINT_NAME = checkpoint.NAME


_STATE_TYPES = (np.ndarray, int, float, bool, np.generic, np.random.Generator)
"""Attributes of a load, contact modifier or hook that a checkpoint keeps (numbers, arrays,
random generators); the rest is rebuilt from the case."""


def _object_state(obj) -> dict:
    """State of a load / contact modifier / hook (its own ``state_dict()`` when it has one)."""
    if hasattr(obj, "state_dict") and callable(obj.state_dict):
        return {"state_dict": copy.deepcopy(obj.state_dict())}
    attrs = getattr(obj, "__dict__", {})
    return {"attributes": {k: copy.deepcopy(v) for k, v in attrs.items()
                           if isinstance(v, _STATE_TYPES)}}


def _restore_object_state(obj, state: dict) -> None:
    if "state_dict" in state:
        obj.load_state_dict(copy.deepcopy(state["state_dict"]))
        return
    for k, v in state["attributes"].items():
        setattr(obj, k, copy.deepcopy(v))


def _stateful_objects(scene: RunScene) -> list:
    """Loads and contact modifiers, whose state a checkpoint keeps. Hooks (erosion) hold none
    that the dynamics depend on: they act by the clock."""
    return list(scene.sim.loads) + list(scene.sim.contact_modifiers)


def _read_checkpoint(scene: RunScene, out: Path, state: dict | None = None) -> dict:
    """The checkpoint in ``out`` (or its ``state`` read already), checked against ``scene``
    (InputError otherwise)."""
    path = out / CHECKPOINT_NAME
    if state is None:
        state = checkpoint.read(path, scene.identity())
    sim = scene.sim
    fix = "resume with the case that wrote it, or " + checkpoint.FRESH_START
    try:
        saved_sim, objects = state["sim"], state["objects"]
        mine = sim.state_dict()
        ok = set(saved_sim) == set(mine) and all(
            np.asarray(saved_sim[k]).dtype == v.dtype for k, v in mine.items())
        ok &= len(objects) == len(_stateful_objects(scene))
        ok &= all(key in state for key in ("recorder", "t0", "wall_s", "next_frame",
                                           "steps_done", "nonconverged_steps", "stats"))
    except (KeyError, TypeError, AttributeError):
        ok = False
    if not ok:
        raise InputError(f"checkpoint {path} does not fit this scene (other state arrays, loads "
                         f"or triggers); {fix}")
    return state


def _checkpoint_state(scene: RunScene, recorder: "Recorder", t0: float, wall_s: float,
                      next_frame: int, steps_done: int) -> dict:
    sim = scene.sim
    return {"sim": sim.state_dict(),
            "objects": [_object_state(o) for o in _stateful_objects(scene)],
            "recorder": recorder.state(), "t0": t0, "wall_s": wall_s,
            "next_frame": next_frame, "steps_done": steps_done,
            "nonconverged_steps": sim.nonconverged_steps,
            "stats": None if sim.stats is None else asdict(sim.stats)}


def _restore_checkpoint(scene: RunScene, state: dict) -> "Recorder":
    from slidesim.simulation import StepStats

    sim = scene.sim
    sim.load_state_dict(state["sim"])
    for obj, st in zip(_stateful_objects(scene), state["objects"]):
        _restore_object_state(obj, st)
    sim.nonconverged_steps = state["nonconverged_steps"]
    sim.stats = None if state["stats"] is None else StepStats(**state["stats"])
    return Recorder.from_state(state["recorder"])
