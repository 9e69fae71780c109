"""The registry behind ``screwdq run EXPERIMENT``: name → runner, default duration, controllers."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from screwdq.errors import InputError


@dataclass(frozen=True)
class Experiment:
    name: str
    run: Callable            # run(controller, duration, out, **options) -> metrics dict
    controllers: tuple[str, ...]
    default_duration: float
    summary: str


def _cts(name):
    def run(controller, duration, out, **_):
        from .cts_experiment import run as cts_run

        return cts_run(name, controller, duration, out=out)
    return run


EXPERIMENTS: dict[str, Experiment] = {
    "cts-abs-translation": Experiment("cts-abs-translation", _cts("cts-abs-translation"),
                                      ("dq", "conventional"), 8.0,
                                      "Table 2.6: absolute frame 0.20 m along its z, relative pose held"),
    "cts-rel-rotation": Experiment("cts-rel-rotation", _cts("cts-rel-rotation"), ("dq", "conventional"), 8.0,
                                   "Table 2.6: relative pose 40° about x of the right VS tip, absolute held"),
}


def register(exp: Experiment) -> None:
    """Add an experiment (later chapters plug in here)."""
    EXPERIMENTS[exp.name] = exp


def get(name: str) -> Experiment:
    if name not in EXPERIMENTS:
        raise InputError(f"unknown experiment {name!r} (known: {', '.join(sorted(EXPERIMENTS))})")
    return EXPERIMENTS[name]


def run(name: str, controller: str | None, duration: float | None, out: str, **options) -> dict:
    """Run one experiment into ``out`` (metrics.json + PNGs); bad arguments are InputErrors."""
    exp = get(name)
    controller = controller or exp.controllers[0]
    if controller not in exp.controllers:
        raise InputError(f"{name}: unknown controller {controller!r} (expected one of {', '.join(exp.controllers)})")
    duration = exp.default_duration if duration is None else float(duration)
    if not duration > 0:
        raise InputError(f"--duration must be positive, got {duration}")
    return exp.run(controller, duration, out, **options)
