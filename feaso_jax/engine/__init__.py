"""The match engine: pitch model, players, kicks, referee, the ball's physics and the batched rollout."""

from feaso_jax import xla_cpu as _xla_cpu

_xla_cpu.unroll_threefry()  # before anything is lowered: random draws as straight-line code on the CPU
