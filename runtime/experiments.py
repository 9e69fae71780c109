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
    default_duration: float | None   # None: the runner sweeps its own durations
    summary: str


def _cts(name):
    def run(controller, duration, out, progress=True, **options):
        from .cts_experiment import run as cts_run, run_durations

        if duration is None:   # all three durations of Table 2.6, with box plots
            return run_durations(name, controller, out=out, progress=progress, **options)
        return cts_run(name, controller, duration, out=out, progress=progress, **options)
    return run


def _finger_ik(controller, duration, out, **_):
    from .hand_experiments import finger_ik

    return finger_ik(out, duration=duration)


def _thumb_index(controller, duration, out, position_only=False, **_):
    from .hand_experiments import thumb_index

    # the 6-D task on a target turned 20° out of the 4-dof image shows the residual;
    # --position-only removes it (thesis §3.3)
    return thumb_index(out, duration=duration, position_only=position_only,
                       rot_offset_deg=20.0 if position_only else 0.0)


def _rac(controller, duration, out, mismatch=False, progress=True, **_):
    from .rac_experiment import run as rac_run

    return rac_run(controller, duration, out=out, mismatch=mismatch, progress=progress)


EXPERIMENTS: dict[str, Experiment] = {
    "rac-screw": Experiment("rac-screw", _rac, ("dq", "conventional"), 18.0,
                            "§4.4: one arm turns π/2 about a base-frame line, torque control at 200 Hz"),
    "finger-ik": Experiment("finger-ik", _finger_ik, ("dq",), 20.0,
                            "§3.3: index fingertip IK, λ = 0.1, 0.5, 1 (Table 3.1)"),
    "thumb-index": Experiment("thumb-index", _thumb_index, ("dq",), 20.0,
                              "§3.3: index–thumb relative pose, λ = 0.5, 0.6, 0.8 at 2 and 10 Hz (Table 3.2)"),
    "cts-abs-translation": Experiment("cts-abs-translation", _cts("cts-abs-translation"),
                                      ("dq", "conventional"), None,
                                      "Table 2.6: absolute frame 0.20 m along its z, relative pose held"),
    "cts-rel-rotation": Experiment("cts-rel-rotation", _cts("cts-rel-rotation"), ("dq", "conventional"), None,
                                   "Table 2.6: relative pose 40° about x of the right VS tip, absolute held"),
}


def _register_planner():
    from .planner_experiments import EXPERIMENTS as PLANNER, SUMMARIES, experiment_runner

    for name in PLANNER:
        EXPERIMENTS[name] = Experiment(name, experiment_runner(name), ("dq",), 8.0, SUMMARIES[name])


_register_planner()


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
    if duration is not None and not duration > 0:
        raise InputError(f"--duration must be positive, got {duration}")
    return exp.run(controller, duration, out, **options)
