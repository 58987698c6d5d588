"""feaso_jax: FEASO (Larik & Haider, Soft Computing 2018) on batched MuJoCo matches in JAX."""

from feaso_jax import xla_cpu as _xla_cpu

_xla_cpu.configure()  # before any JAX backend starts: XLA reads its flags once
