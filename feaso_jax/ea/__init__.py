"""Optimizers over the nine-distance strategy vector: the paper's GA (``feaso``) and an
optax evolution strategy (``es``), sharing one PFEM evaluation (``feaso_jax.evaluate``).

Both are ask/tell pairs of functions jitted with the config static (evosax's shape):

    ask_initial(cfg, key) -> candidates          generation 0: X_seed, then the first candidates
    tell_initial(cfg, mesh, key, candidates, stats) -> state
    ask(cfg, state) -> candidates                the next generation's candidates
    tell(cfg, mesh, state, candidates, stats) -> state

``stats`` are the candidates' matches as laid out by ``evaluate.match_inputs``; a state is a
pytree (checkpointed by orbax). ``feaso_jax.ea.generation`` plays the matches in between."""

from feaso_jax.ea import es, feaso

ALGORITHMS = {"feaso": feaso, "es": es}


def get(name: str):
    return ALGORITHMS[name]
