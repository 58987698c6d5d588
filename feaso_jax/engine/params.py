"""Engine parameters: one frozen dataclass, SI units, each default with its source.

Sources are the figures collected in ``docs/engine-parameters.md`` §3 (NAO walk, fat-proxy
kicks, falls) and SimSpark's ``naosoccersim.rb`` (rules). "estimate" marks a value that the
reference itself flags as an estimate; change it freely, the tests do not depend on it.
"""

from __future__ import annotations

import dataclasses
import math

PHYSICS = ("ball", "mjx")
"""The ball's physics backends (``engine.physics``), the default first."""


@dataclasses.dataclass(frozen=True)
class EngineParams:
    # --- timing -------------------------------------------------------------------------------
    decision_steps: int = 5
    """Physics steps (0.02 s each) per decision step: 5 gives 0.1 s, rcssserver's cycle. Chosen by
    perf/throughput.py (see README): k=1 costs far more per physics step, k=5 keeps the
    policy and referee under the physics cost, k=10 makes players react late."""

    physics: str = "ball"
    """The ball's physics backend (``engine.physics``): "ball", MuJoCo's soft-contact model
    written out for the one free body (MuJoCo's trajectories to 1e-4 m in a fraction of the
    kernels), or "mjx", MJX's full pipeline on the pitch model (the reference; every result
    recorded before 2026-12-16). tests/test_physics.py holds them to the same match statistics."""

    scan_unroll: int = 1
    """Decision steps per iteration of the match's loop (``lax.scan(unroll=...)``): the same rules
    in fewer loop iterations, a latency knob for small batches on a GPU (perf/step_latency.py).
    XLA fuses across the unrolled steps, which changes the last bits of the floating-point
    results, so a match is not bit-identical to ``scan_unroll = 1``'s (the same statistics
    within noise on >= 1 000 matches must be shown before it becomes a default)."""
    physics_unroll: bool = False
    """Unroll the ``decision_steps`` physics steps inside a decision step into straight-line code
    (another latency knob; on the CPU it leaves every match bit-identical under both backends,
    tests/test_physics.py for ``ball``)."""

    # --- players (NAO, docs/engine-parameters.md §3.3) ----------------------------------------
    max_forward_speed: float = 0.7  # m/s, UT Austin Villa 2011 sprint 0.64 -> 0.71 m/s
    max_side_speed: float = 0.4  # m/s, estimate 0.3-0.5
    max_back_speed: float = 0.5  # m/s, estimate 0.4-0.5
    max_turn_rate: float = math.pi / 2  # rad/s (90 deg/s), estimate consistent with FCP cap
    max_accel: float = 1.5  # m/s^2: 0 -> 0.7 m/s in ~0.5 s (speed time constant 0.3-0.5 s)
    arrive_time: float = 0.6  # s: a player slows down when it is this close (in time) to its target
    body_radius: float = 0.2  # m, collision radius between players (docs/design.md §3)
    face_target_within: float = 1.0  # m: closer than this to its target a player turns to the ball

    # --- kicks (magmaFatProxy, docs/engine-parameters.md §3.4) --------------------------------
    kick_margin: float = 0.25  # m between the body's edge and the ball's edge to be kickable
    kick_cone: float = math.pi / 4  # rad, the ball must be within +-45 deg of the heading
    kick_speed_per_metre: float = 1.5  # fat proxy: initial speed = 1.5 x wanted distance
    kick_max_speed: float = 15.0  # m/s, fat proxy cap
    # rolling speed / kick speed (docs/engine-parameters.md §3.2, inference)
    kick_efficiency: float = 0.7
    # rad, sigma of the direction error (estimate 5-10 deg)
    kick_dir_noise: float = math.radians(6.0)
    kick_power_noise: float = 0.12  # relative sigma of the speed error (estimate 10-20 %)
    kick_angle_loss: float = 0.25  # fat proxy: -25 % power per 180 deg between heading and aim
    kick_distance_loss: float = 0.25  # fat proxy: -25 % power at the edge of the kickable margin
    # s of wind-up, counted down per decision step: the ball leaves on the step in which it runs
    # out, two 0.1 s steps after the start (FCP kick motion 0.34 s)
    kick_windup: float = 0.3
    touch_distance: float = 0.3  # m centre to centre: closer counts as touching (last-touch rule)

    # --- falls (docs/engine-parameters.md §3.5, estimates) ------------------------------------
    fall_rate_moving: float = 0.2 / 60  # 1/s while walking at full speed (0.1-0.3 per minute)
    fall_rate_contact: float = 0.5  # 1/s while an opponent is within contact_distance
    contact_distance: float = 0.45  # m centre to centre (bodies touching, 2 x 0.2 m + slack)
    get_up_min: float = 1.5  # s
    get_up_max: float = 3.0  # s

    # --- referee (naosoccersim.rb) -------------------------------------------------------------
    goal_pause: float = 3.0  # s, RuleGoalPauseTime
    set_piece_timeout: float = 15.0  # s, RuleDropBallTime: a restart nobody takes becomes PlayOn
    kickoff_left: bool = False  # docs/design.md §3: the opponent (right) kicks off by default

    def __post_init__(self) -> None:
        if self.physics not in PHYSICS:
            raise ValueError(f"physics must be 'mjx' or 'ball', got {self.physics!r}")
        if self.decision_steps < 1 or self.scan_unroll < 1:
            raise ValueError("decision_steps and scan_unroll must be >= 1")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{f.name} must be a finite non-negative number, got {v}")
        if self.get_up_max < self.get_up_min:
            raise ValueError("get_up_max must be >= get_up_min")


def with_overrides(params: EngineParams, spec: str) -> EngineParams:
    """``params`` with the fields named in ``spec`` replaced, e.g. ``"physics=mjx,scan_unroll=4"``
    (a bool as true/false; "" changes nothing): the engine variants of the perf scripts."""
    fields = {f.name for f in dataclasses.fields(EngineParams)}
    overrides = {}
    for item in filter(None, spec.split(",")):
        name, _, value = item.partition("=")
        if name not in fields:
            raise ValueError(f"unknown engine parameter {name!r}")
        default = getattr(params, name)
        if isinstance(default, bool):
            if value not in ("true", "false"):
                raise ValueError(f"engine parameter {name} must be true or false, got {value!r}")
            overrides[name] = value == "true"
        else:
            try:
                overrides[name] = type(default)(value)
            except ValueError:
                raise ValueError(
                    f"engine parameter {name} must be of type {type(default).__name__}, got "
                    f"{value!r}"
                ) from None
    return dataclasses.replace(params, **overrides)
