"""The tables of feaso_jax's configuration, each a frozen dataclass whose fields are named, typed,
with a unit and a default (the paper's Table 9 where it gives one) and a docstring (the source
of docs/config.md): the experiment config's tables (``Config``, ``TABLES``), a sweep file's
``[sweep]`` (``SweepTable``) and ``feaso search``'s settings (``SearchTable``). Reading and
checking them is ``feaso_jax.config``'s."""

from __future__ import annotations

import dataclasses

from feaso_jax.engine.params import EngineParams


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
    and out_of_danger (``engine.measures.OBJECTIVES``, the benchmark's measures), each the mean over
    every opponent and style, or as MEASURE@OPPONENT over the matches against one of
    evaluation.opponents alone ("goals_against@wings": a front between the general and one
    threat)."""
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
    itself in slot 0, and that races beside the final front; "" for none (the draws are around
    X_seed)."""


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
    front_aim: str = "goal_difference"
    """What a multi-objective run's pick makes best among its raced front, of the contestants that
    concede no more than KKBase (overall and in each goals_against@TEAM objective):
    goal_difference, goals_against (the fewest), goals_for, points or fitness."""
    replace_start_p: float = 1.0
    """A warm-started multi-objective run's guard on its start (nsga2.start): where the start
    concedes no more than KKBase on the race, another contestant is picked only if it beats the
    start on front_aim with a paired t-test p, Holm-adjusted over all other contestants, below
    this level (1.0: any better mean replaces it)."""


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
                lines.append(f"{f.name} = {toml_value(getattr(getattr(self, table), f.name))}")
        return "\n".join(lines) + "\n"


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(v)


TABLES = {
    "ea": EAConfig,
    "evaluation": EvaluationConfig,
    "es": ESConfig,
    "cmaes": CMAESConfig,
    "nsga2": NSGA2Config,
    "race": RaceConfig,
    "adversary": AdversaryConfig,
    "benchmark": BenchmarkConfig,
}
"""The experiment config's tables, by name."""


@dataclasses.dataclass(frozen=True)
class SweepTable:
    """The ``[sweep]`` table of a sweep file (its ``axes`` sub-tables are read by ``_axes``)."""

    seeds: tuple[int, ...] = (0,)
    """Every setting runs once per seed (distinct integers)."""
    design: str = "grid"
    """"grid" (every combination of the axes) or "one_at_a_time" (each axis alone around the
    base)."""
    reevaluate_matches: int = 50
    """Fresh matches per opponent that re-score each run's best strategy (0: none)."""
    reevaluate_seed: int = 0
    """Seed of the re-evaluation's match keys (the benchmark's stream)."""
    batch_size: int = 0
    """Matches per device call, 0 for a whole generation of every cell at once."""
    checkpoint_every: int = 1
    """Generations between a cell's checkpoints (the last is always kept); a crash replays at most
    this many."""


@dataclasses.dataclass(frozen=True)
class SearchTable:
    """``feaso search``'s settings (its flags; a search directory keeps them in
    ``search-setup.json``)."""

    points: int = 64
    """Sobol points of the home team's strategy box."""
    home: str = "koalas"
    """The team whose strategy box is searched."""
    opponents: tuple[str, ...] = ("direct",)
    """The opponents; each gets a race of its own."""
    matches: int = 8
    """Matches per point and opponent in the first round of each race."""
    eta: int = 4
    """Successive halving: each round keeps the best 1/eta and plays eta times the matches."""
    confirm: int = 200
    """Fresh matches on which each race's winner and KKBase are compared."""
    seconds: float = 300.0
    """Game time of each match, s."""
    seed: int = 0
    """Seed of the Sobol scramble and of every match key."""
    batch_size: int = 0
    """Matches per device call, 0 for a round at once."""
    physics: str = EngineParams.physics
    """The ball's physics ("ball" or "mjx")."""


DOCUMENTED = {**TABLES, "sweep": SweepTable, "search": SearchTable}
"""Every table docs/config.md lists."""
