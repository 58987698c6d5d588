"""Experiment configs: TOML files in ``experiments/`` with these tables, every value named,
with a unit and a default (the paper's Table 9 where it gives one).

    [ea]          the optimizer: the paper's GA ("feaso"), an evolution strategy ("es") or
                  CMA-ES ("cmaes"), and whether survivors are re-evaluated
    [evaluation]  how a candidate is scored: opponents, replicas p, match length (PFEM, Table 4),
                  common random numbers, the aggregate selection uses
    [es]          the evolution strategy's own settings (used when ea.algorithm = "es")
    [cmaes]       CMA-ES's own settings (used when ea.algorithm = "cmaes")
    [nsga2]       NSGA-II's objectives and settings (used when ea.algorithm = "nsga2")
    [race]        the final race of a run's best candidates on fresh matches (its answer)
    [adversary]   co-evolution: an attack population on the attack-style space that searches
                  for what beats the current defences, and its hall of fame
    [benchmark]   ``feaso benchmark``: the paper's section 5.3 protocol (opponents, matches)

An unknown table or key, a missing required key, a value of the wrong type or out of range is a
``ConfigError`` naming the file and the key (``feaso`` turns it into one line and exit code 2).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from feaso_jax import userfiles
from feaso_jax.ea import ALGORITHMS
from feaso_jax.engine.params import PHYSICS, EngineParams
from feaso_jax.errors import UserError
from feaso_jax.userfiles import FLOAT32_MAX


class ConfigError(UserError):
    """A config file that cannot be used; the message names the file and the key."""


@dataclasses.dataclass(frozen=True)
class EAConfig:
    algorithm: str = "feaso"
    """"feaso" (the paper's steady-state GA, Tables 2-3), "es" (OpenAI-ES with optax Adam),
    "cmaes" (CMA-ES from evosax) or "nsga2" (NSGA-II on several objectives: a front)."""
    generations: int = 25
    """n_gen: generations after the initial population (Table 9: 25)."""
    population: int = 10
    """n_size: individuals kept between generations (Table 9: 10)."""
    parents: int = 6
    """r: parents chosen by rank each generation, crossed in consecutive pairs (Table 9: 6)."""
    mutation_rate: float = 0.3
    """k: probability that each gene of an offspring gets Gaussian noise (Table 9: 0.3)."""
    random_injections: int = 2
    """n_rand: fresh mutations of the seed added each generation (Table 9: 2)."""
    sigma: float = 2.0
    """sigma, metres: standard deviation of every Gaussian mutation (Table 9: 2)."""
    reevaluate: bool = False
    """GA only: the survivors play the generation's matches too, and every individual's fitness
    pools all the matches it has played, so a lucky first estimate regresses instead of
    surviving forever (false: the paper's elitism on single estimates)."""


@dataclasses.dataclass(frozen=True)
class EvaluationConfig:
    home: str = "koalas"
    """The evolved home team: "koalas" (the FEASO defence, Table 1's nine distances) or a team
    file ``PATH.py:NAME`` whose team declares a strategy space (docs/teams.md)."""
    opponents: tuple[str, ...] = ("direct",)
    """Opponent team names (``feaso opponents``); the fitness is averaged over them."""
    replicas: int = 3
    """p: matches per candidate and opponent; their fitness is PFEM-aggregated (Table 9: 3)."""
    match_seconds: float = 300.0
    """Game time of each evaluation match, s (one SimSpark half is 300 s)."""
    penalty_fraction: float = 0.5
    """T_t / T_c of the fitness penalty (docs/design.md §6; the paper gives no value)."""
    batch_size: int = 0
    """Matches per device call, 0 for all of a generation at once (an initial population bigger
    than a generation: calls of a generation's size, one compile; split only to fit memory)."""
    common_keys: bool = False
    """Common random numbers: every candidate of a generation plays the same p matches per
    opponent (false: each candidate slot has keys of its own, as the paper's separate runs)."""
    styles: int = 0
    """Attack styles per generation: this many fresh draws from the attack-style space
    (``styles``, docs/teams.md), common to all candidates of the generation, each played on p
    matches beside the named opponents (0: the named opponents alone)."""
    aggregate: str = "pfem"
    """What selection ranks: "pfem" (mean - variance over the replicas, Table 4), "mean" (the
    mean fitness per match, what a fresh benchmark measures) or "tail" (the mean, blended with
    the mean of the worst of the named opponents: a risk-aware score)."""
    tail_fraction: float = 0.25
    """"tail": the share of the named opponents (the worst ones, at least one) whose mean
    fitness is the tail term."""
    tail_weight: float = 0.5
    """"tail": the tail term's weight against the mean over every opponent and style."""
    tail_reference: str = "none"
    """"tail": what each named opponent's fitness is counted from when the worst are chosen:
    "none" (zero: the opponents the candidate does worst against, in absolute terms) or "seed"
    (X_seed's fitness per match against it, measured when the run's arena is made: the
    opponents where the candidate gains least over KKBase, however many goals they score;
    measured worse than "none" on robust_general, docs/generalisation.md)."""
    reference_matches: int = 256
    """"seed" reference: X_seed's matches against each named opponent that measure it (keys of
    their own, the same for every run seed)."""
    physics: str = EngineParams.physics
    """The ball's physics (docs/engine.md): "ball", MuJoCo's soft-contact model for the one free
    body, or "mjx", MJX's full pipeline on the pitch model (the reference, and the engine of the
    results recorded before 2026-12-16; the same football, slower)."""


@dataclasses.dataclass(frozen=True)
class ESConfig:
    population: int = 16
    """Candidates per generation: population / 2 antithetic pairs around the mean (even)."""
    sigma: float = 1.0
    """Exploration noise around the mean, metres."""
    learning_rate: float = 0.5
    """Adam step size on the mean, metres per generation."""


@dataclasses.dataclass(frozen=True)
class CMAESConfig:
    population: int = 16
    """Candidates per generation (lambda)."""
    sigma: float = 0.25
    """Initial step size, as a fraction of each gene's range (the search runs in the box scaled
    to [0, 1]^d)."""


@dataclasses.dataclass(frozen=True)
class NSGA2Config:
    objectives: tuple[str, ...] = ("goals_against", "goals_for")
    """The per-match measures the front is made of, each mean per match: two or more of
    goals_against and possession_against (minimised), goals_for, goal_difference, points, fitness
    and out_of_danger (``engine.stats.OBJECTIVES``, the benchmark's measures)."""
    population: int = 16
    """Individuals kept between generations; as many offspring are made each generation (even)."""
    crossover_eta: float = 15.0
    """Distribution index of the simulated binary crossover (large: children near their parents)."""
    mutation_eta: float = 20.0
    """Distribution index of the polynomial mutation (large: small moves)."""
    mutation_rate: float = 0.0
    """Probability that each gene of an offspring mutates; 0 for 1 / the space's dimension."""
    sigma: float = 0.1
    """Spread of the first population around X_seed, as a fraction of each gene's range."""
    reevaluate: bool = True
    """The population plays the generation's matches too, and every estimate pools all the matches
    an individual has played (false: each keeps its first estimate)."""
    start: str = ""
    """A warm start: a strategy (a file, a run directory or a shipped name; for koalas-full also a
    koalas strategy, attacking as KKBase) that the first population is drawn around, beside X_seed
    itself in slot 0; "" for none (the draws are around X_seed)."""


@dataclasses.dataclass(frozen=True)
class AdversaryConfig:
    population: int = 0
    """Attack styles the adversary tries each generation: CMA-ES on the attack-style space
    (``styles``), each attack scored by the goals it scores against the current best defences;
    0: no adversary."""
    sigma: float = 0.3
    """The adversary's initial CMA-ES step, as a fraction of each style dimension's range."""
    defences: int = 4
    """The current defences every attack plays: the defence population's best by fitness."""
    replicas: int = 2
    """Matches per attack and defence."""
    archive: int = 4
    """The hall of fame: the best attack of each of the last this-many generations, a column that
    every defence candidate plays (at the start, fresh styles of the run's seed)."""
    report_matches: int = 32
    """At the end of the run: KKBase's matches against each archived attack and each of as many
    fresh styles (at least 16), to show whether the adversary found what beats it."""

    @property
    def columns(self) -> int:
        """The opponent columns the hall of fame adds to every defence candidate's matches."""
        return self.archive if self.population else 0


@dataclasses.dataclass(frozen=True)
class RaceConfig:
    candidates: int = 0
    """The run's top candidates (by their pooled estimates) that race on fresh matches at the
    end, KKBase among them; the winner is best.json. 0: no race, best.json is the best-so-far
    (the paper)."""
    matches: int = 16
    """Fresh matches per candidate and opponent in the race's first round."""
    eta: int = 3
    """Successive halving: each round keeps the best 1/eta and plays eta times the matches."""
    confirm_matches: int = 200
    """Fresh matches per opponent on which the winner and KKBase are compared at the end
    (matches the race did not select on)."""


@dataclasses.dataclass(frozen=True)
class BenchmarkConfig:
    opponents: tuple[str, ...] = ("direct", "swarm", "wings", "passing", "champion")
    """Teams that KKRandom, KKBase and KKEvolved each play (section 5.3: the training opponent,
    then teams A-C)."""
    training_opponent: str = "direct"
    """The team the strategy was evolved against: its table comes first (Tables 10-11)."""
    matches: int = 500
    """Matches per home team against each opponent (the paper: 10 against teams A-C)."""
    training_matches: int = 0
    """Matches per home team against the training opponent, 0 for ``matches`` (the paper: 40)."""
    seconds: float = 300.0
    """Game time of each benchmark match, s."""
    seed: int = 0
    """Seed of the benchmark's match keys (a stream of its own, never one the EA played)."""
    confidence: float = 0.95
    """Level of every confidence interval."""
    alpha: float = 0.05
    """Significance level of the "significant" column (Table 11)."""
    batch_size: int = 0
    """Matches per device call, 0 for each opponent's 3 x matches at once."""
    styles: int = 0
    """The generalisation benchmark: KKBase and the strategy against this many fresh styles of
    the attack-style space, drawn from the benchmark's seed in a stream no run trains on (0:
    none)."""
    style_matches: int = 32
    """Matches per home team against each fresh style."""


@dataclasses.dataclass(frozen=True)
class Config:
    ea: EAConfig = EAConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    es: ESConfig = ESConfig()
    cmaes: CMAESConfig = CMAESConfig()
    nsga2: NSGA2Config = NSGA2Config()
    race: RaceConfig = RaceConfig()
    adversary: AdversaryConfig = AdversaryConfig()
    benchmark: BenchmarkConfig = BenchmarkConfig()
    source: str = "<defaults>"

    def to_toml(self) -> str:
        """The resolved evolution config as TOML (written into each run directory; the
        [benchmark] table is not part of a run, ``feaso benchmark`` records it in its output)."""
        lines = [f"# resolved from {self.source}"]
        for table in ("ea", "evaluation", "es", "cmaes", "nsga2", "race", "adversary"):
            lines.append(f"\n[{table}]")
            for f in dataclasses.fields(getattr(self, table)):
                lines.append(f"{f.name} = {_toml_value(getattr(getattr(self, table), f.name))}")
        return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


TABLES = {"ea": EAConfig, "evaluation": EvaluationConfig, "es": ESConfig, "cmaes": CMAESConfig, "nsga2": NSGA2Config, "race": RaceConfig,
          "adversary": AdversaryConfig, "benchmark": BenchmarkConfig}


def _short(value) -> str:
    """``value`` for an error line: its repr, cut at 80 characters (a number of more than
    4 300 digits has none)."""
    try:
        text = repr(value)
    except ValueError:
        return "a value holding a number too long to print"
    return text if len(text) <= 80 else text[:77] + "..."


def _coerce(where: str, f: dataclasses.Field, value: Any):
    want = f.type
    if want == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {_short(value)}")
        return value
    if want == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_short(value)}")
        if abs(value) >= 2**63:
            raise ConfigError(f"{where}: expected an integer of at most 19 digits, got one of {len(str(abs(value)))}")
        return value
    if want == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{where}: expected a number, got {_short(value)}")
        if abs(value) > FLOAT32_MAX:
            raise ConfigError(f"{where}: {float(value):g} is more than float32 holds (±{FLOAT32_MAX:.4g})")
        return float(value)
    if want == "str":
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_short(value)}")
        return value
    if want == "tuple[int, ...]":
        if not isinstance(value, list) or not value or not all(isinstance(x, int) and not isinstance(x, bool) for x in value):
            raise ConfigError(f"{where}: expected a non-empty list of integers, got {_short(value)}")
        if any(abs(x) >= 2**63 for x in value):
            raise ConfigError(f"{where}: expected integers of at most 19 digits")
        return tuple(value)
    if want == "tuple[str, ...]":
        if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
            raise ConfigError(f"{where}: expected a non-empty list of strings, got {_short(value)}")
        return tuple(value)
    raise AssertionError(f"unhandled config type {want}")


def read_table(cls, table: str, value, source: str, nested: tuple[str, ...] = ()):
    """The TOML table ``[table]`` as the frozen dataclass ``cls``: every key one of its fields
    or one of the ``nested`` sub-tables (read by the caller, skipped here), every value of the
    field's type (the one reader of experiment configs and sweep files; ranges are checked by
    their owners)."""
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: {table}: expected a table [{table}]")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in value:
        if key not in fields and key not in nested:
            raise ConfigError(f"{source}: unknown key {table}.{key} (known: {', '.join([*fields, *nested])})")
    return cls(**{key: _coerce(f"{source}: {table}.{key}", fields[key], v) for key, v in value.items() if key in fields})


def _check(cfg: Config, src: str) -> None:
    from feaso_jax.teams import get_team, home_team

    def team_error(name, find=get_team):
        try:
            find(name)
        except UserError as e:
            return str(e)
        return None

    ea, ev, es, cm, rc, bm, ad = cfg.ea, cfg.evaluation, cfg.es, cfg.cmaes, cfg.race, cfg.benchmark, cfg.adversary

    def need(ok: bool, key: str, what: str):
        if not ok:
            raise ConfigError(f"{src}: {key}: {what}")

    need(ev.physics in PHYSICS, "evaluation.physics", f"must be one of {', '.join(map(repr, PHYSICS))}, got {ev.physics!r}")
    need(ea.algorithm in ALGORITHMS, "ea.algorithm",
         f"must be one of {', '.join(map(repr, ALGORITHMS))} (``feaso_jax.ea.ALGORITHMS``), got {ea.algorithm!r}")
    need(1 <= ea.generations <= 100_000, "ea.generations", f"must be in [1, 100000], got {ea.generations}")
    need(2 <= ea.population <= 100_000, "ea.population", f"must be in [2, 100000], got {ea.population}")
    need(2 <= ea.parents <= ea.population, "ea.parents", f"r must be in [2, population={ea.population}], got {ea.parents}")
    need(ea.parents % 2 == 0, "ea.parents", f"r must be even (parents are crossed in pairs), got {ea.parents}")
    need(0.0 <= ea.mutation_rate <= 1.0, "ea.mutation_rate", f"k must be in [0, 1], got {ea.mutation_rate}")
    need(
        0 <= ea.random_injections < ea.population,
        "ea.random_injections",
        f"n_rand must be in [0, population={ea.population}), got {ea.random_injections}",
    )
    need(ea.sigma > 0, "ea.sigma", f"must be > 0 metres, got {ea.sigma}")
    problem = team_error(ev.home, home_team)
    need(problem is None, "evaluation.home", problem)
    for key, names in (("evaluation.opponents", ev.opponents), ("benchmark.opponents", bm.opponents)):
        for name in names:
            problem = team_error(name)
            need(problem is None, key, problem)
        need(len(set(names)) == len(names), key, "lists a team twice")
    need(1 <= ev.replicas <= 10_000, "evaluation.replicas", f"p must be in [1, 10000], got {ev.replicas}")
    need(ev.aggregate in ("pfem", "mean", "tail"), "evaluation.aggregate", f'must be "pfem", "mean" or "tail", got {ev.aggregate!r}')
    need(0 <= ev.styles <= 10_000, "evaluation.styles", f"must be in [0, 10000], got {ev.styles}")
    need(0 < ev.tail_fraction <= 1, "evaluation.tail_fraction", f"must be in (0, 1], got {ev.tail_fraction}")
    need(0 <= ev.tail_weight <= 1, "evaluation.tail_weight", f"must be in [0, 1], got {ev.tail_weight}")
    need(ev.tail_reference in ("none", "seed"), "evaluation.tail_reference",
         f'must be "none" or "seed", got {ev.tail_reference!r}')
    need(ev.tail_reference == "none" or ev.aggregate == "tail", "evaluation.tail_reference",
         f'"seed" needs evaluation.aggregate = "tail", got {ev.aggregate!r}')
    need(1 <= ev.reference_matches <= 1_000_000, "evaluation.reference_matches",
         f"must be in [1, 1000000], got {ev.reference_matches}")
    need(0 < ev.match_seconds <= 3600, "evaluation.match_seconds", f"must be in (0, 3600] s, got {ev.match_seconds}")
    need(0 <= ev.penalty_fraction <= 1, "evaluation.penalty_fraction", f"must be in [0, 1], got {ev.penalty_fraction}")
    need(0 <= ev.batch_size <= 10_000_000, "evaluation.batch_size", f"must be in [0, 10000000], got {ev.batch_size}")
    need(2 <= es.population <= 100_000 and es.population % 2 == 0, "es.population", f"must be even and in [2, 100000], got {es.population}")
    need(es.sigma > 0, "es.sigma", f"must be > 0 metres, got {es.sigma}")
    need(es.learning_rate > 0, "es.learning_rate", f"must be > 0, got {es.learning_rate}")
    need(4 <= cm.population <= 100_000, "cmaes.population", f"must be in [4, 100000], got {cm.population}")
    need(0 < cm.sigma <= 1, "cmaes.sigma", f"must be in (0, 1] (a fraction of each gene's range), got {cm.sigma}")
    need(0 <= rc.candidates <= 10_000, "race.candidates", f"must be in [0, 10000], got {rc.candidates}")
    need(2 <= rc.matches <= 1_000_000, "race.matches", f"must be in [2, 1000000], got {rc.matches}")
    need(2 <= rc.eta <= 100, "race.eta", f"must be in [2, 100], got {rc.eta}")
    need(2 <= rc.confirm_matches <= 1_000_000, "race.confirm_matches", f"must be in [2, 1000000], got {rc.confirm_matches}")
    need(ad.population == 0 or 4 <= ad.population <= 100_000, "adversary.population",
         f"must be 0 (no adversary) or in [4, 100000], got {ad.population}")
    need(0 < ad.sigma <= 1, "adversary.sigma", f"must be in (0, 1] (a fraction of each style dimension's range), got {ad.sigma}")
    need(1 <= ad.replicas <= 10_000, "adversary.replicas", f"must be in [1, 10000], got {ad.replicas}")
    need(1 <= ad.archive <= 10_000, "adversary.archive", f"must be in [1, 10000], got {ad.archive}")
    need(2 <= ad.report_matches <= 1_000_000, "adversary.report_matches", f"must be in [2, 1000000], got {ad.report_matches}")
    from feaso_jax.engine.stats import OBJECTIVES

    ns = cfg.nsga2
    for name in ns.objectives:
        need(name in OBJECTIVES, "nsga2.objectives", f"unknown objective {name!r} (known: {', '.join(OBJECTIVES)})")
    need(len(ns.objectives) >= 2 and len(set(ns.objectives)) == len(ns.objectives), "nsga2.objectives",
         f"needs two or more distinct objectives, got {list(ns.objectives)}")
    need(4 <= ns.population <= 100_000 and ns.population % 2 == 0, "nsga2.population",
         f"must be even and in [4, 100000], got {ns.population}")
    for key, eta in (("nsga2.crossover_eta", ns.crossover_eta), ("nsga2.mutation_eta", ns.mutation_eta)):
        need(0 <= eta <= 1000, key, f"must be in [0, 1000], got {eta}")
    need(0 <= ns.mutation_rate <= 1, "nsga2.mutation_rate", f"must be in [0, 1] (0: 1 / dimension), got {ns.mutation_rate}")
    need(0 < ns.sigma <= 1, "nsga2.sigma", f"must be in (0, 1] (a fraction of each gene's range), got {ns.sigma}")
    if ns.start:
        from feaso_jax.teams.strategy import named_strategy, vector_for

        try:
            vector_for(named_strategy(ns.start)[1], home_team(ev.home), ns.start)
        except UserError as e:
            need(False, "nsga2.start", str(e))
    need(ea.algorithm != "nsga2" or not ad.population, "adversary.population",
         "the adversary co-evolves with a single-objective optimizer; set it to 0 with nsga2")
    survivors = getattr(cfg, ALGORITHMS[ea.algorithm].table).population
    need(not ad.population or 1 <= ad.defences <= survivors, "adversary.defences",
         f"must be in [1, {survivors}] (the defences of the population), got {ad.defences}")
    problem = team_error(bm.training_opponent)
    need(problem is None, "benchmark.training_opponent", problem)
    need(bm.matches >= 2, "benchmark.matches", f"must be >= 2 (a confidence interval needs two), got {bm.matches}")
    need(bm.training_matches == 0 or bm.training_matches >= 2, "benchmark.training_matches",
         f"must be 0 (same as matches) or >= 2, got {bm.training_matches}")
    need(0 < bm.seconds <= 3600, "benchmark.seconds", f"must be in (0, 3600] s, got {bm.seconds}")
    need(0 < bm.confidence < 1, "benchmark.confidence", f"must be in (0, 1), got {bm.confidence}")
    need(0 < bm.alpha < 1, "benchmark.alpha", f"must be in (0, 1), got {bm.alpha}")
    need(0 <= bm.batch_size <= 10_000_000, "benchmark.batch_size", f"must be in [0, 10000000], got {bm.batch_size}")
    need(bm.matches <= 1_000_000 and bm.training_matches <= 1_000_000, "benchmark.matches", "must be <= 1000000")
    need(-2**31 <= bm.seed < 2**31, "benchmark.seed", f"must be in [-2^31, 2^31), got {bm.seed}")
    need(0 <= bm.styles <= 100_000, "benchmark.styles", f"must be in [0, 100000], got {bm.styles}")
    need(2 <= bm.style_matches <= 1_000_000, "benchmark.style_matches", f"must be in [2, 1000000], got {bm.style_matches}")


def from_dict(data: dict, source: str = "<dict>", required=()) -> Config:
    """Build and validate a ``Config`` from parsed TOML: every table and key must be known, the
    ``required`` ones ("table.key") present, every value of its type and in range."""
    for table in data:
        if table not in TABLES:
            raise ConfigError(f"{source}: unknown table [{table}] (expected {', '.join(f'[{t}]' for t in TABLES)})")
    tables = {table: read_table(TABLES[table], table, value, source) for table, value in data.items()}
    for dotted in required:
        table, key = dotted.split(".")
        if key not in data.get(table, {}):
            raise ConfigError(f"{source}: missing key {dotted}")
    cfg = Config(**tables, source=source)
    _check(cfg, source)
    return cfg


REQUIRED = ("ea.generations", "evaluation.opponents")
"""Keys an experiment file must state (the others default to Table 9's values)."""


def replace(cfg: Config, table: str, source: str, **values) -> Config:
    """``cfg`` with some values of one table replaced (command-line flags), validated again;
    ``source`` names where the values came from in an error."""
    new = dataclasses.replace(cfg, **{table: dataclasses.replace(getattr(cfg, table), **values)})
    _check(new, source)
    return new


def read_text(path: str | Path, what: str = "config file", error=ConfigError) -> str:
    """The text of ``path`` (``userfiles.read_text``: a regular UTF-8 file of at most 1 MiB), or
    ``error`` with one line."""
    return userfiles.read_text(path, what, error)


def apply_overrides(data: dict, overrides, source: str = "--set") -> dict:
    """``data`` (parsed TOML) with each ``TABLE.KEY=VALUE`` of ``overrides`` set (``--set``): the
    value is read as TOML (``50``, ``0.3``, ``true``, ``"direct"``, ``["direct", "champion"]``), a
    bare word as a string. Validated afterwards like the file itself."""
    data = {t: dict(v) if isinstance(v, dict) else v for t, v in data.items()}
    for item in overrides:
        key, eq, value = item.partition("=")
        table, dot, name = key.strip().partition(".")
        if not eq or not dot or not table or not name or "." in name:
            raise ConfigError(f"{source} {item!r}: expected TABLE.KEY=VALUE, e.g. ea.population=50")
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            parsed = value.strip()
        except ValueError:  # a number of more than 4 300 digits
            raise ConfigError(f"{source} {key.strip()}: a number too long to read") from None
        if not isinstance(data.setdefault(table, {}), dict):
            raise ConfigError(f"{source} {item!r}: {table} is not a table")
        data[table][name] = parsed
    return data


def load(path: str | Path, required=REQUIRED, overrides=()) -> Config:
    """Read and validate an experiment TOML file that states the ``required`` keys, with the
    ``--set`` ``overrides`` applied (the config's ``source`` names them)."""
    path = Path(path)
    text = read_text(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a config") from None
    except ValueError:  # a number of more than 4 300 digits
        raise ConfigError(f"{path}: holds a number too long to read") from None
    source = str(path) + "".join(f" --set {o}" for o in overrides)
    return from_dict(apply_overrides(data, overrides), source, required)


def field_docs() -> dict[str, list[tuple[str, str, Any, str]]]:
    """Every table's fields as (name, type, default, docstring), read from this module's source
    (a field's docstring is the string literal under it): the source of docs/config.md."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(__import__(__name__, fromlist=["_"])))
    classes = {node.name: node for node in tree.body if isinstance(node, ast.ClassDef)}
    out = {}
    for table, cls in TABLES.items():
        body = classes[cls.__name__].body
        docs = {}
        for a, b in zip(body, body[1:]):
            if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant):
                docs[a.target.id] = " ".join(b.value.value.split())
        out[table] = [(f.name, f.type, f.default, docs.get(f.name, "")) for f in dataclasses.fields(cls)]
    return out


def reference_markdown() -> str:
    """The config reference table of docs/config.md, generated from the dataclasses."""
    lines = []
    for table, fields in field_docs().items():
        lines += [f"### [{table}]", "", "| key | type | default | meaning |", "| --- | --- | --- | --- |"]
        for name, typ, default, doc in fields:
            lines.append(f"| `{name}` | {typ} | `{_toml_value(default)}` | {doc.replace('|', '/')} |")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":  # python -m feaso_jax.config > the table of docs/config.md
    print(reference_markdown(), end="")
