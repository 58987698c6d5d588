"""The ball's physics: two interchangeable backends behind one small interface.

The ball is the only free body of the pitch (``assets/soccer_field.xml``); the players are
kinematic (mocap) capsules moved by the engine. A backend holds the ball's state and advances
it one 0.02 s physics step with the players' bodies at given spots:

``mjx``
    MuJoCo MJX's full pipeline on the whole model (kinematics of all 24 bodies and 48 geoms,
    collision of the ball with the 35 geoms it can touch, the Newton solver, Euler
    integration). The reference: every result in ``docs/results/`` before 2026-12-16 was played
    with it.
``ball``
    MuJoCo's own soft-contact model written out for the one free body, read from the same
    model file: a sphere of mass m with linear damping gamma under gravity, its contacts with
    the ground plane, the capsules (posts, crossbars, players) and the boxes (net walls); each
    penetrating contact i pulls the constrained acceleration toward MuJoCo's reference
    acceleration ``aref = -B (n.v) - K imp r`` with the regulariser ``R = (1 - imp)/imp / m``
    (solref, solimp of the model; MuJoCo's "Solver parameters"), the resulting convex
    problem ``min 1/2 m |a - a0|^2 + sum_i 1/2 (1/R_i) min(0, n_i.a - aref_i)^2`` is solved
    by Newton's method, and the velocity is integrated with MuJoCo's Euler step, damping
    implicit. A handful of fused element-wise kernels per step instead of MJX's pipeline.

Both give a ball that rolls with v' = -gamma v, stops against a player's body or a post with
MuJoCo's soft, nearly inelastic contact, and can be pushed by a walking player (the capsule
moves into it). ``tests/test_physics.py`` holds the ``ball`` backend to MuJoCo's trajectories
and to the same match statistics as ``mjx`` on 1 000 matches.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
from typing import Protocol

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from feaso_jax.engine.params import PHYSICS
from feaso_jax.engine.vectors import dot


class BallState(Protocol):
    """A backend's ball: a pytree whose position and velocity (m, m/s) the engine reads."""

    @property
    def pos(self) -> jax.Array: ...

    @property
    def vel(self) -> jax.Array: ...


class Physics(Protocol):
    """The interface the engine plays through (``Engine.physics``): a ball state that the engine
    starts, places (a kick-off, a throw-in), kicks (a new velocity), stops where ``stop`` is true,
    and advances one physics step with the 22 players' bodies at ``mocap_xy`` (22, 2) m. Every
    method is a pure function of its arguments, vmapped over matches."""

    def init(self, ball_xy, z, ball_vel_xy, mocap_xy) -> BallState: ...

    def place(self, b: BallState, xy, z) -> BallState: ...

    def set_velocity(self, b: BallState, vel) -> BallState: ...

    def halt(self, b: BallState, stop) -> BallState: ...

    def step(self, b: BallState, mocap_xy) -> BallState: ...


# exact for a fixed set of active contacts; 3 settle the set for the ground + 2 obstacles
NEWTON_ITERATIONS = 3


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class MjxBall:
    """The ``mjx`` backend's state: MJX's whole ``Data`` (the ball is qpos[0:7], qvel[0:6])."""

    data: object  # mjx.Data

    @property
    def pos(self) -> jax.Array:
        return self.data.qpos[0:3]

    @property
    def vel(self) -> jax.Array:
        return self.data.qvel[0:3]


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class Ball:
    """The ``ball`` backend's state: the centre (3,) m and velocity (3,) m/s, world frame. The
    ball's spin is not kept: frictionless contacts through its centre never turn it."""

    pos: jax.Array
    vel: jax.Array


@functools.cache
def _mjx():
    """MuJoCo MJX, imported on first use: the ``ball`` backend never needs it, and importing it
    costs every process about a second (and a notice on stdout when warp is absent)."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            from mujoco import mjx
    except ImportError as e:
        from feaso_jax.errors import UserError

        raise UserError(
            f"--physics mjx needs MuJoCo MJX, which is not installed ({e}): pip install "
            "'feaso_jax[mjx]'"
        ) from None
    return mjx


def _on_mocap(xy) -> jax.Array:
    return jnp.concatenate([xy, jnp.zeros((xy.shape[0], 1), xy.dtype)], axis=1)


class MjxPhysics:
    """MJX's full pipeline on the pitch model (the reference backend), put on this process's
    first device (under jax.distributed, ``jax.devices()[0]`` may belong to another process)."""

    def __init__(self, mj_model: mujoco.MjModel):
        self.model = _mjx().put_model(mj_model, device=jax.local_devices()[0])

    def init(self, ball_xy, z, ball_vel_xy, mocap_xy) -> MjxBall:
        data = _mjx().make_data(self.model)
        b = self.place(MjxBall(data), ball_xy, z)
        data = b.data.replace(
            qvel=b.data.qvel.at[0:2].set(ball_vel_xy), mocap_pos=_on_mocap(mocap_xy)
        )
        return MjxBall(data)

    def place(self, b: MjxBall, xy, z) -> MjxBall:
        """The ball at rest on the spot ``xy``, its centre at height ``z``."""
        qpos = b.data.qpos.at[0:2].set(xy).at[2].set(z).at[3:7].set(jnp.array([1.0, 0, 0, 0]))
        return MjxBall(b.data.replace(qpos=qpos, qvel=jnp.zeros_like(b.data.qvel)))

    def set_velocity(self, b: MjxBall, vel) -> MjxBall:
        """The ball's linear velocity set to ``vel`` (3,); its spin kept."""
        return MjxBall(b.data.replace(qvel=b.data.qvel.at[0:3].set(vel)))

    def halt(self, b: MjxBall, stop) -> MjxBall:
        """Where ``stop``, the ball dead: every velocity zero."""
        return MjxBall(b.data.replace(qvel=jnp.where(stop, 0.0, b.data.qvel)))

    def step(self, b: MjxBall, mocap_xy) -> MjxBall:
        """One physics step with the 22 players' bodies standing at ``mocap_xy`` (22, 2)."""
        return MjxBall(_mjx().step(self.model, b.data.replace(mocap_pos=_on_mocap(mocap_xy))))


def _impedance(r, solimp):
    """MuJoCo's constraint impedance imp(|r|) in [dmin, dmax] (solimp = dmin, dmax, width, mid,
    power)."""
    dmin, dmax, width, mid, power = solimp
    x = jnp.abs(r) / width
    y = jnp.where(
        x < mid,
        x**power / mid ** (power - 1),
        1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1),
    )
    return jnp.where(x > 1.0, dmax, jnp.clip(dmin + y * (dmax - dmin), dmin, dmax))


def _solve3(h, g):
    """h^-1 g for a batch of symmetric 3x3 matrices (cofactors: element-wise, fuses on a GPU)."""
    a, b, c = h[..., 0, 0], h[..., 0, 1], h[..., 0, 2]
    d, e, f = h[..., 1, 1], h[..., 1, 2], h[..., 2, 2]
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * A + b * B + c * C
    g0, g1, g2 = g[..., 0], g[..., 1], g[..., 2]
    return (
        jnp.stack(
            [A * g0 + B * g1 + C * g2, B * g0 + D * g1 + E * g2, C * g0 + E * g1 + F * g2], -1
        )
        / det[..., None]
    )


def _frame(m: mujoco.MjModel, g: int):
    """Geom ``g``'s position and rotation matrix in its body's frame (the world's, for the
    world's geoms; a mocap player's body frame is its spot, unrotated)."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(m.geom_quat[g], np.float64))
    return np.asarray(m.geom_pos[g], np.float64), rot.reshape(3, 3)


def _ball_contact_geoms(m: mujoco.MjModel) -> tuple[int, dict[int, list[int]]]:
    """The ball's geom and, by geom type, the geoms its contact type meets; refuses a model with
    an obstacle the backend has no distance for, or contacts of different softness."""
    ball = int(np.flatnonzero(m.geom_bodyid == 1)[0])
    touch = [
        g
        for g in range(m.ngeom)
        if m.geom_bodyid[g] != 1 and (m.geom_conaffinity[g] & m.geom_contype[ball])
    ]
    kinds = {
        t: [g for g in touch if m.geom_type[g] == t]
        for t in (
            mujoco.mjtGeom.mjGEOM_PLANE,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            mujoco.mjtGeom.mjGEOM_BOX,
        )
    }
    unsupported = sorted({int(m.geom_type[g]) for g in touch} - set(kinds))
    if unsupported:
        raise ValueError(
            "the ball backend handles planes, capsules and boxes; the model's ball touches geom "
            f"types {unsupported}"
        )
    if not (
        np.allclose(m.geom_solref[[ball, *touch]], m.geom_solref[ball])
        and np.allclose(m.geom_solimp[[ball, *touch]], m.geom_solimp[ball])
    ):
        raise ValueError(
            "the ball backend needs one solref and one solimp for all of the ball's contacts"
        )
    for g in kinds[mujoco.mjtGeom.mjGEOM_PLANE] + kinds[mujoco.mjtGeom.mjGEOM_BOX]:
        if m.geom_bodyid[g] != 0 or (
            m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
            and not np.allclose(_frame(m, g)[1], np.eye(3), atol=1e-6)
        ):
            raise ValueError(
                f"geom {g}: the ball backend's planes and (axis-aligned) boxes belong to the world"
            )
    for g in kinds[mujoco.mjtGeom.mjGEOM_CAPSULE]:
        if m.geom_bodyid[g] != 0 and m.body_mocapid[m.geom_bodyid[g]] < 0:
            raise ValueError(
                f"geom {g}: the ball backend's capsules belong to the world or to mocap bodies"
            )
    return ball, kinds


def _segments(m: mujoco.MjModel, geoms) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Capsules as (end a (n, 3), end b (n, 3), radius (n,)) in their bodies' frames."""
    ends = [
        (pos - rot[:, 2] * m.geom_size[g, 1], pos + rot[:, 2] * m.geom_size[g, 1])
        for g in geoms
        for pos, rot in [_frame(m, g)]
    ]
    a = np.array([e[0] for e in ends], np.float32).reshape(-1, 3)
    b = np.array([e[1] for e in ends], np.float32).reshape(-1, 3)
    return a, b, np.array([m.geom_size[g, 0] for g in geoms], np.float32)


class BallPhysics:
    """MuJoCo's soft-contact model for the one free body (see the module's docstring), every
    figure read from the pitch model: the ball's radius, mass, damping, gravity, timestep,
    solref/solimp, and the planes, capsules and boxes it can touch."""

    def __init__(self, mj_model: mujoco.MjModel):
        m = mj_model
        ball, kinds = _ball_contact_geoms(m)
        self.radius, self.mass = float(m.geom_size[ball, 0]), float(m.body_mass[1])
        self.gamma = float(m.dof_damping[0]) / self.mass  # 1/s
        self.dt, self.gravity = float(m.opt.timestep), np.asarray(m.opt.gravity, np.float32)
        self.invweight = float(m.body_invweight0[1, 0])
        # MuJoCo's K, B (solref with its 2 dt floor) and the impedance's solimp
        timeconst, dampratio = (
            max(float(m.geom_solref[ball, 0]), 2 * self.dt),
            float(m.geom_solref[ball, 1]),
        )
        dmin, dmax, width, mid, power = (float(v) for v in m.geom_solimp[ball])
        # an integral power as products
        self.solimp = (dmin, dmax, width, mid, int(power) if power.is_integer() else power)
        self.k = 1.0 / (dmax * dmax * timeconst * timeconst * dampratio * dampratio)
        self.b = 2.0 / (dmax * timeconst)
        planes = kinds[mujoco.mjtGeom.mjGEOM_PLANE]
        # normals
        self.planes = np.array([_frame(m, g)[1][:, 2] for g in planes], np.float32).reshape(-1, 3)
        self.plane_offsets = np.array(
            [_frame(m, g)[1][:, 2] @ _frame(m, g)[0] for g in planes], np.float32
        )
        capsules = kinds[mujoco.mjtGeom.mjGEOM_CAPSULE]
        players = sorted(
            (g for g in capsules if m.geom_bodyid[g] != 0),
            key=lambda g: m.body_mocapid[m.geom_bodyid[g]],
        )
        if [int(m.body_mocapid[m.geom_bodyid[g]]) for g in players] != list(range(m.nmocap)):
            raise ValueError("the ball backend needs one capsule per mocap body")
        self.cap_a, self.cap_b, self.cap_r = _segments(
            m, [g for g in capsules if m.geom_bodyid[g] == 0]
        )
        # in the players' frames
        self.player_a, self.player_b, self.player_r = _segments(m, players)
        boxes = kinds[mujoco.mjtGeom.mjGEOM_BOX]
        self.box_centre = np.array([_frame(m, g)[0] for g in boxes], np.float32).reshape(-1, 3)
        self.box_half = np.array([m.geom_size[g] for g in boxes], np.float32).reshape(-1, 3)

    # --- the interface ---------------------------------------------------------------------

    def init(self, ball_xy, z, ball_vel_xy, mocap_xy) -> Ball:
        b = self.place(Ball(jnp.zeros(3), jnp.zeros(3)), ball_xy, z)
        return Ball(b.pos, b.vel.at[0:2].set(ball_vel_xy))

    def place(self, b: Ball, xy, z) -> Ball:
        return Ball(
            jnp.append(jnp.asarray(xy, b.pos.dtype), jnp.asarray(z, b.pos.dtype)),
            jnp.zeros_like(b.vel),
        )

    def set_velocity(self, b: Ball, vel) -> Ball:
        return Ball(b.pos, jnp.asarray(vel, b.vel.dtype))

    def halt(self, b: Ball, stop) -> Ball:
        return Ball(b.pos, jnp.where(stop, 0.0, b.vel))

    def contacts(self, c, mocap_xy):
        """Signed distances r (K,) (negative: penetrating) and normals n (K, 3), pointing from the
        geom to the ball, of the ball centred at ``c`` against every geom it can touch."""
        R = self.radius
        r_plane = dot(self.planes, c) - self.plane_offsets - R
        n_plane = jnp.asarray(self.planes)
        # capsules: the world's, then the players' at their spots
        shift = _on_mocap(mocap_xy)
        a = jnp.concatenate([jnp.asarray(self.cap_a), self.player_a + shift])
        b = jnp.concatenate([jnp.asarray(self.cap_b), self.player_b + shift])
        rad = np.concatenate([self.cap_r, self.player_r])
        ab = b - a
        t = jnp.clip(dot(c - a, ab) / jnp.maximum(dot(ab, ab), 1e-12), 0.0, 1.0)
        d = c - (a + t[:, None] * ab)
        dist = jnp.sqrt(jnp.maximum(dot(d, d), 1e-12))
        r_cap = dist - rad - R
        n_cap = d / dist[:, None]
        # axis-aligned boxes: outside, from the nearest point; inside, through the nearest face
        local = c - self.box_centre
        q = jnp.clip(local, -self.box_half, self.box_half)
        out = local - q
        out_d = jnp.sqrt(jnp.maximum(dot(out, out), 1e-12))
        depth = self.box_half - jnp.abs(local)  # (B, 3) distance to each face pair, inside
        # the nearest face pair (the first of equals, as argmin would), axis by axis (vectors.py)
        d0, d1, d2 = depth[:, 0], depth[:, 1], depth[:, 2]
        axis = jnp.where((d0 <= d1) & (d0 <= d2), 0, jnp.where(d1 <= d2, 1, 2))
        inside = (d0 > 0) & (d1 > 0) & (d2 > 0)
        toward = jnp.sign(
            jnp.where(axis == 0, local[:, 0], jnp.where(axis == 1, local[:, 1], local[:, 2]))
        )
        face_n = jnp.stack([(axis == i) * toward for i in range(3)], -1)
        r_box = jnp.where(inside, -jnp.minimum(jnp.minimum(d0, d1), d2), out_d) - R
        n_box = jnp.where(inside[:, None], face_n, out / out_d[:, None])
        return jnp.concatenate([r_plane, r_cap, r_box]), jnp.concatenate([n_plane, n_cap, n_box])

    def step(self, b: Ball, mocap_xy) -> Ball:
        """One physics step: MuJoCo's constrained acceleration for the penetrating contacts, then
        Euler with implicit damping (v' = v + dt a / (1 + dt gamma), x' = x + dt v')."""
        r, n = self.contacts(b.pos, mocap_xy)
        touching = r < 0
        imp = _impedance(r, self.solimp)
        aref = -self.b * dot(n, b.vel) - self.k * imp * r
        weight = jnp.where(touching, imp / ((1.0 - imp) * self.invweight), 0.0)  # 1/R_i
        a0 = self.gravity - self.gamma * b.vel
        m = self.mass
        nn = n[:, :, None] * n[:, None, :]

        def newton(a, _):
            na = dot(n, a)
            active = weight * (na < aref)
            # sums over the contacts as contractions: the same sums, bit for bit on the CPU, where
            # XLA:CPU's reduction of a (K, 3, 3) product over K took half the match's time
            hess = m * jnp.eye(3) + jnp.einsum("k,kij->ij", active, nn)
            grad = m * (a - a0) + jnp.einsum("k,ki->i", active * (na - aref), n)
            return a - _solve3(hess, grad), None

        a, _ = jax.lax.scan(newton, a0, None, length=NEWTON_ITERATIONS, unroll=True)
        vel = b.vel + self.dt * a / (1.0 + self.dt * self.gamma)
        return Ball(b.pos + self.dt * vel, vel)


def make_physics(name: str, mj_model: mujoco.MjModel):
    """The backend called ``name`` (``params.PHYSICS``) for the loaded pitch."""
    if name == "mjx":
        return MjxPhysics(mj_model)
    if name == "ball":
        return BallPhysics(mj_model)
    raise ValueError(f"unknown physics {name!r}: one of {', '.join(PHYSICS)}")
