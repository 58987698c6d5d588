"""The ranges of an experiment config's values, checked once it is read (``check``): each
wrong value is a ``ConfigError`` naming the source and the key."""

from __future__ import annotations

import importlib.util

from feaso_jax.config.tables import Config
from feaso_jax.ea import ALGORITHMS
from feaso_jax.engine.measures import FRONT_MEASURES
from feaso_jax.engine.params import PHYSICS
from feaso_jax.errors import UserError


class ConfigError(UserError):
    """A config file that cannot be used; the message names the file and the key."""


def check(cfg: Config, src: str) -> None:
    """Every range and cross-table rule of ``cfg`` (read from ``src``)."""
    from feaso_jax.teams import get_team, home_team

    def team_error(name, find=get_team):
        try:
            find(name)
        except UserError as e:
            return str(e)
        return None

    ea, ev, es, cm, rc, bm, ad = (
        cfg.ea,
        cfg.evaluation,
        cfg.es,
        cfg.cmaes,
        cfg.race,
        cfg.benchmark,
        cfg.adversary,
    )

    def need(ok: bool, key: str, what: str):
        if not ok:
            raise ConfigError(f"{src}: {key}: {what}")

    need(
        ev.physics in PHYSICS,
        "evaluation.physics",
        f"must be one of {', '.join(map(repr, PHYSICS))}, got {ev.physics!r}",
    )
    need(
        ea.algorithm in ALGORITHMS,
        "ea.algorithm",
        f"must be one of {', '.join(map(repr, ALGORITHMS))} (feaso_jax.ea.ALGORITHMS), got "
        f"{ea.algorithm!r}",
    )
    need(
        1 <= ea.generations <= 100_000,
        "ea.generations",
        f"must be in [1, 100000], got {ea.generations}",
    )
    need(
        2 <= ea.population <= 100_000,
        "ea.population",
        f"must be in [2, 100000], got {ea.population}",
    )
    need(
        2 <= ea.parents <= ea.population,
        "ea.parents",
        f"r must be in [2, population={ea.population}], got {ea.parents}",
    )
    need(
        ea.parents % 2 == 0,
        "ea.parents",
        f"r must be even (parents are crossed in pairs), got {ea.parents}",
    )
    need(
        0.0 <= ea.mutation_rate <= 1.0,
        "ea.mutation_rate",
        f"k must be in [0, 1], got {ea.mutation_rate}",
    )
    need(
        0 <= ea.random_injections < ea.population,
        "ea.random_injections",
        f"n_rand must be in [0, population={ea.population}), got {ea.random_injections}",
    )
    need(ea.sigma > 0, "ea.sigma", f"must be > 0 metres, got {ea.sigma}")
    problem = team_error(ev.home, home_team)
    need(problem is None, "evaluation.home", problem)
    for key, names in (
        ("evaluation.opponents", ev.opponents),
        ("benchmark.opponents", bm.opponents),
    ):
        for name in names:
            problem = team_error(name)
            need(problem is None, key, problem)
        need(len(set(names)) == len(names), key, "lists a team twice")
    need(
        1 <= ev.replicas <= 10_000,
        "evaluation.replicas",
        f"p must be in [1, 10000], got {ev.replicas}",
    )
    need(
        ev.aggregate in ("pfem", "mean", "tail"),
        "evaluation.aggregate",
        f'must be "pfem", "mean" or "tail", got {ev.aggregate!r}',
    )
    need(0 <= ev.styles <= 10_000, "evaluation.styles", f"must be in [0, 10000], got {ev.styles}")
    need(
        0 < ev.tail_fraction <= 1,
        "evaluation.tail_fraction",
        f"must be in (0, 1], got {ev.tail_fraction}",
    )
    need(
        0 <= ev.tail_weight <= 1,
        "evaluation.tail_weight",
        f"must be in [0, 1], got {ev.tail_weight}",
    )
    need(
        ev.tail_reference in ("none", "seed"),
        "evaluation.tail_reference",
        f'must be "none" or "seed", got {ev.tail_reference!r}',
    )
    need(
        ev.tail_reference == "none" or ev.aggregate == "tail",
        "evaluation.tail_reference",
        f'"seed" needs evaluation.aggregate = "tail", got {ev.aggregate!r}',
    )
    need(
        1 <= ev.reference_matches <= 1_000_000,
        "evaluation.reference_matches",
        f"must be in [1, 1000000], got {ev.reference_matches}",
    )
    need(
        0 < ev.match_seconds <= 3600,
        "evaluation.match_seconds",
        f"must be in (0, 3600] s, got {ev.match_seconds}",
    )
    need(
        0 <= ev.penalty_fraction <= 1,
        "evaluation.penalty_fraction",
        f"must be in [0, 1], got {ev.penalty_fraction}",
    )
    need(
        0 <= ev.batch_size <= 10_000_000,
        "evaluation.batch_size",
        f"must be in [0, 10000000], got {ev.batch_size}",
    )
    need(
        2 <= es.population <= 100_000 and es.population % 2 == 0,
        "es.population",
        f"must be even and in [2, 100000], got {es.population}",
    )
    need(es.sigma > 0, "es.sigma", f"must be > 0 metres, got {es.sigma}")
    need(es.learning_rate > 0, "es.learning_rate", f"must be > 0, got {es.learning_rate}")
    need(
        4 <= cm.population <= 100_000,
        "cmaes.population",
        f"must be in [4, 100000], got {cm.population}",
    )
    need(
        0 < cm.sigma <= 1,
        "cmaes.sigma",
        f"must be in (0, 1] (a fraction of each gene's range), got {cm.sigma}",
    )
    need(
        0 <= rc.candidates <= 10_000,
        "race.candidates",
        f"must be in [0, 10000], got {rc.candidates}",
    )
    need(2 <= rc.matches <= 1_000_000, "race.matches", f"must be in [2, 1000000], got {rc.matches}")
    need(2 <= rc.eta <= 100, "race.eta", f"must be in [2, 100], got {rc.eta}")
    need(
        2 <= rc.confirm_matches <= 1_000_000,
        "race.confirm_matches",
        f"must be in [2, 1000000], got {rc.confirm_matches}",
    )
    need(
        rc.front_aim in FRONT_MEASURES,
        "race.front_aim",
        f"must be one of {', '.join(FRONT_MEASURES)}, got {rc.front_aim!r}",
    )
    need(
        0.0 < rc.replace_start_p <= 1.0,
        "race.replace_start_p",
        f"must be in (0, 1], got {rc.replace_start_p}",
    )
    need(
        ad.population == 0 or 4 <= ad.population <= 100_000,
        "adversary.population",
        f"must be 0 (no adversary) or in [4, 100000], got {ad.population}",
    )
    need(
        0 < ad.sigma <= 1,
        "adversary.sigma",
        f"must be in (0, 1] (a fraction of each style dimension's range), got {ad.sigma}",
    )
    need(
        1 <= ad.replicas <= 10_000,
        "adversary.replicas",
        f"must be in [1, 10000], got {ad.replicas}",
    )
    need(1 <= ad.archive <= 10_000, "adversary.archive", f"must be in [1, 10000], got {ad.archive}")
    need(
        2 <= ad.report_matches <= 1_000_000,
        "adversary.report_matches",
        f"must be in [2, 1000000], got {ad.report_matches}",
    )
    from feaso_jax.engine.measures import OBJECTIVES, split_objective

    ns = cfg.nsga2
    for name in ns.objectives:
        measure, opponent = split_objective(name)
        need(
            measure in OBJECTIVES,
            "nsga2.objectives",
            f"unknown objective {name!r} (known: {', '.join(OBJECTIVES)}, each also as "
            "MEASURE@OPPONENT for one of evaluation.opponents)",
        )
        need(
            not opponent or opponent in cfg.evaluation.opponents,
            "nsga2.objectives",
            f"{name!r} names {opponent!r}, which is not one of evaluation.opponents "
            f"({', '.join(cfg.evaluation.opponents)})",
        )
    need(
        len(ns.objectives) >= 2 and len(set(ns.objectives)) == len(ns.objectives),
        "nsga2.objectives",
        f"needs two or more distinct objectives, got {list(ns.objectives)}",
    )
    need(
        4 <= ns.population <= 100_000 and ns.population % 2 == 0,
        "nsga2.population",
        f"must be even and in [4, 100000], got {ns.population}",
    )
    for key, eta in (
        ("nsga2.crossover_eta", ns.crossover_eta),
        ("nsga2.mutation_eta", ns.mutation_eta),
    ):
        need(0 <= eta <= 1000, key, f"must be in [0, 1000], got {eta}")
    need(
        0 <= ns.mutation_rate <= 1,
        "nsga2.mutation_rate",
        f"must be in [0, 1] (0: 1 / dimension), got {ns.mutation_rate}",
    )
    need(
        0 < ns.sigma <= 1,
        "nsga2.sigma",
        f"must be in (0, 1] (a fraction of each gene's range), got {ns.sigma}",
    )
    if ns.start:
        from feaso_jax.teams.strategy import named_strategy, vector_for

        try:
            vector_for(named_strategy(ns.start)[1], home_team(ev.home), ns.start)
        except UserError as e:
            need(False, "nsga2.start", str(e))
    if ea.algorithm == "cmaes" or ad.population:
        missing = importlib.util.find_spec("evosax") is None
        need(
            not missing,
            "ea.algorithm" if ea.algorithm == "cmaes" else "adversary.population",
            "CMA-ES (the cmaes optimizer and the adversary) needs evosax, which is not installed: "
            "pip install 'feaso_jax[cmaes]'",
        )
    need(
        ea.algorithm != "nsga2" or not ad.population,
        "adversary.population",
        "the adversary co-evolves with a single-objective optimizer; set it to 0 with nsga2",
    )
    survivors = getattr(cfg, ALGORITHMS[ea.algorithm].table).population
    need(
        1 <= ad.defences <= (survivors if ad.population else 100_000),
        "adversary.defences",
        f"must be in [1, {survivors if ad.population else 100_000}] (the defences of the "
        f"population), got {ad.defences}",
    )
    problem = team_error(bm.training_opponent)
    need(problem is None, "benchmark.training_opponent", problem)
    need(
        bm.matches >= 2,
        "benchmark.matches",
        f"must be >= 2 (a confidence interval needs two), got {bm.matches}",
    )
    need(
        bm.training_matches == 0 or bm.training_matches >= 2,
        "benchmark.training_matches",
        f"must be 0 (same as matches) or >= 2, got {bm.training_matches}",
    )
    need(0 < bm.seconds <= 3600, "benchmark.seconds", f"must be in (0, 3600] s, got {bm.seconds}")
    need(0 < bm.confidence < 1, "benchmark.confidence", f"must be in (0, 1), got {bm.confidence}")
    need(0 < bm.alpha < 1, "benchmark.alpha", f"must be in (0, 1), got {bm.alpha}")
    need(
        0 <= bm.batch_size <= 10_000_000,
        "benchmark.batch_size",
        f"must be in [0, 10000000], got {bm.batch_size}",
    )
    need(
        bm.matches <= 1_000_000 and bm.training_matches <= 1_000_000,
        "benchmark.matches",
        "must be <= 1000000",
    )
    need(-(2**31) <= bm.seed < 2**31, "benchmark.seed", f"must be in [-2^31, 2^31), got {bm.seed}")
    need(0 <= bm.styles <= 100_000, "benchmark.styles", f"must be in [0, 100000], got {bm.styles}")
    need(
        2 <= bm.style_matches <= 1_000_000,
        "benchmark.style_matches",
        f"must be in [2, 1000000], got {bm.style_matches}",
    )
