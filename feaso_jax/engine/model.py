"""The MJCF model of the pitch (``assets/soccer_field.xml``, shipped in the package).

``load_engine`` is the only place that reads the asset; everything else gets an ``Engine``.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from pathlib import Path

import mujoco

from feaso_jax import shipped
from feaso_jax.engine.field import FIELD, Field
from feaso_jax.engine.params import EngineParams
from feaso_jax.engine.physics import Physics, make_physics

ASSET_PATH = Path(os.environ.get("FEASO_ASSET", shipped.MODEL))
N_PER_TEAM = 11
N_PLAYERS = 2 * N_PER_TEAM


@dataclasses.dataclass(frozen=True, eq=False)
class Engine:
    """A loaded pitch: the MuJoCo model, the engine parameters and the ball's physics backend.

    Players ``0..10`` are the left (home) team, ``11..21`` the right team; player ``i`` is
    mocap body ``i`` (``left_1``..``left_11``, ``right_1``..``right_11`` in the asset).
    """

    mj_model: mujoco.MjModel
    params: EngineParams
    field: Field
    physics: Physics  # the ball's physics backend (engine.physics, chosen by EngineParams.physics)

    @property
    def physics_dt(self) -> float:
        return float(self.mj_model.opt.timestep)

    @property
    def decision_dt(self) -> float:
        return self.physics_dt * self.params.decision_steps

    def steps_for(self, seconds: float) -> int:
        """Decision steps in a match of ``seconds`` (rounded to the nearest step, at least 1)."""
        return max(1, round(seconds / self.decision_dt))


def _check_model(m: mujoco.MjModel, path: Path) -> None:
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i) for i in range(m.nbody)]
    expected = [f"{side}_{i}" for side in ("left", "right") for i in range(1, N_PER_TEAM + 1)]
    mocap = [names[b] for b in range(m.nbody) if m.body_mocapid[b] >= 0]
    if mocap != expected:
        raise ValueError(f"{path}: mocap bodies must be {expected}, found {mocap}")
    if m.nq != 7 or names[1] != "ball":
        raise ValueError(f"{path}: the ball must be the first body and the only free joint")
    if abs(m.opt.timestep - 0.02) > 1e-9:
        raise ValueError(f"{path}: timestep must be SimSpark's 0.02 s, found {m.opt.timestep}")


@functools.lru_cache(maxsize=8)
def load_engine(
    params: EngineParams = EngineParams(), path: str | os.PathLike = ASSET_PATH
) -> Engine:
    """Read and check the pitch model and build the physics backend ``params.physics`` on it."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: pitch model not found (set FEASO_ASSET to its path)")
    m = mujoco.MjModel.from_xml_path(str(path))
    _check_model(m, path)
    return Engine(mj_model=m, params=params, field=FIELD, physics=make_physics(params.physics, m))
