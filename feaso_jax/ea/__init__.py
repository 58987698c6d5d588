"""Optimizers over the home team's strategy vector: the paper's GA (``ga``, config name
"feaso"), an optax evolution strategy (``es``), CMA-ES from evosax (``cmaes``) and NSGA-II
(``nsga2``, several objectives: a front), sharing one PFEM evaluation (``feaso_jax.evaluation``).

Each is an ask/tell pair of functions jitted with the config static (evosax's shape):

    ask_initial(cfg, key) -> candidates          generation 0: X_seed, then the first candidates
    tell_initial(cfg, key, candidates, match_fitness) -> state
    ask(cfg, state) -> candidates                the next generation's candidates
    tell(cfg, state, candidates, match_fitness) -> state

``match_fitness`` is the fitness of every match of the candidates (candidates x opponents x
replicas, ``evaluation.pfem.match_fitness``; for an optimizer with ``objectives(cfg)``, the
names of the measures it optimises, each match's values of them, ``match_objectives``): an
optimizer never sees match statistics, devices
or meshes. A state is a pytree (checkpointed by orbax). The ES and CMA-ES also give
``centre(cfg, state)``, the mean of their search distribution, which races at the end of a run
(``studies.race``). ``feaso_jax.ea.generation`` plays the matches in between."""

from feaso_jax.ea import cmaes, es, ga, nsga2

ALGORITHMS = {"feaso": ga, "es": es, "cmaes": cmaes, "nsga2": nsga2}


def get(name: str):
    return ALGORITHMS[name]


def objectives_of(cfg) -> tuple[str, ...]:
    """The measures ``cfg``'s optimizer is told per match when it optimises several (its
    ``objectives(cfg)``), or () for one told Eq. 4's fitness."""
    alg = get(cfg.ea.algorithm)
    return alg.objectives(cfg) if hasattr(alg, "objectives") else ()
