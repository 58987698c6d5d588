"""Optimizers over the nine-distance strategy vector: the paper's GA (``feaso``) and an
optax evolution strategy (``es``), sharing one PFEM evaluation (``feaso_jax.evaluate``).

Both expose ``init(cfg, evaluator, key) -> state`` and ``step(cfg, evaluator, state) -> state``,
jitted with the config and evaluator static; a state is a pytree (checkpointed by orbax)."""

from feaso_jax.ea import es, feaso

ALGORITHMS = {"feaso": feaso, "es": es}


def get(name: str):
    return ALGORITHMS[name]
