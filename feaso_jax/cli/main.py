"""The `feaso` command."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import sys
import textwrap
import time
from pathlib import Path

from feaso_jax.errors import UserError
from feaso_jax.studies.progress import Rate, warnings_to


class _Help(argparse.RawDescriptionHelpFormatter):
    """Help text with each option's default (where it has one worth telling) and the
    description and examples laid out as written."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if "%(default)" in text or default is None or default is False or default == [] or default == argparse.SUPPRESS \
                or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """argparse with bad input reported as one line and exit code 2 (docs/design.md §11)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Help)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


COMMANDS = {
    "match": ("Play N matches of the home team against one opponent in one batch and print their mean statistics "
              "(goals, possession, time in each region, the fitness of Eq. 4).",
              ["feaso match --home robust-direct --opponent champion --matches 64 --seconds 120",
               "feaso match --home examples/wall_team.py:WALL --opponent direct --json"]),
    "opponents": ("List the built-in opponents; with --profile, play each against statue, KKBase and KKRandom and tabulate "
                  "how it attacks (kicks, passes, scoring distance, goals).",
                  ["feaso opponents", "feaso opponents --profile --matches 128 --seconds 300 --opponent swarm"]),
    "evolve": ("Evolve the home team's strategy (the paper's GA, an ES or CMA-ES) into a run directory: checkpoints every "
               "generation, history.csv, metrics.jsonl, best.json, plots, and for robust configs the final race on fresh "
               "matches. --resume continues a run from its last good checkpoint.",
               ["feaso evolve --config paper --out runs/paper", "feaso evolve --config robust --seed 1 --out runs/robust-s1",
                "feaso evolve --config quick --set ea.generations=10 --set evaluation.opponents='[\"direct\", \"champion\"]'",
                "feaso evolve --resume runs/robust-s1"]),
    "sweep": ("Run a grid (or one-at-a-time design) of EA settings x seeds as one batch of matches (paper section 5.1), "
              "re-evaluate each cell's best against KKBase on fresh matches, and summarise.",
              ["feaso sweep --config sweep_quick --out runs/sweep", "feaso sweep --config sweep_paper --set sweep.seeds='[0, 1]'",
               "feaso sweep --resume runs/sweep"]),
    "benchmark": ("The paper's section 5.3 protocol: KKRandom, KKBase and a strategy play the same fresh matches against each "
                  "opponent; means with 95 % intervals, paired t-tests with Holm's correction, and the matches a test would "
                  "need to see each difference (Tables 10-14).",
                  ["feaso benchmark --strategy robust-direct --config robust_benchmark",
                   "feaso benchmark --strategy runs/paper --config paper_benchmark",
                   "feaso benchmark --strategy best.json --opponents direct,champion --matches 1000"]),
    "search": ("The map of the strategy box: scrambled Sobol points and the seed (KKBase) raced by successive halving on fresh "
               "common matches against each opponent, the winner confirmed against KKBase on new matches. --resume "
               "continues a stopped search from its races' last finished rounds.",
               ["feaso search --points 1023 --matches 16 --eta 4 --confirm 2000 --opponents direct",
                "feaso search --home examples/wall_team.py:WALL --points 64 --seconds 120",
                "feaso search --resume runs/search-20261217-013000"]),
    "score": ("Score real matches with the engine's statistics and fitness: SimSpark monitor logs and rcssserver 2D .rcg "
              "logs, plain or compressed, single files, archives or directories.",
              ["feaso score match.log.gz --home right", "feaso score competition.tar.bz2 --json"]),
    "replay": ("Play one match (match --match of `feaso match --seed K`) and write it as a SimSpark monitor log for RoboViz, "
               "or as a GIF.",
               ["feaso replay --home robust-direct --opponent champion --out match.log.gz",
                "feaso replay --seconds 60 --out match.gif"]),
    "formation": ("Plot where the home team's eleven roles stand for some ball positions (paper Fig. 3).",
                  ["feaso formation --home robust-direct --out robust.png", "feaso formation --ball -10,5 --ball 6,0"]),
}
"""Each subcommand's description and examples for its --help."""


def _engine(physics: str):
    """The pitch with the ``physics`` backend (``--physics``)."""
    from feaso_jax.engine.model import load_engine
    from feaso_jax.engine.params import EngineParams

    return load_engine(EngineParams(physics=physics))


def _add_physics(p, with_default: bool = True) -> None:
    from feaso_jax.engine.params import PHYSICS

    p.add_argument("--physics", choices=PHYSICS, default=PHYSICS[0] if with_default else None,
                   help="the ball's physics: ball (MuJoCo's contact model for the one free body) or mjx (MJX's full pipeline, "
                        "the engine of the runs before issue 21); the same football")


def _command(sub, name: str, help: str):
    """A subcommand with its one-line ``help``, and the description and examples of ``COMMANDS``."""
    description, examples = COMMANDS[name]
    return sub.add_parser(name, help=help, description=textwrap.fill(description, 100),
                          epilog="examples:\n" + "\n".join(f"  {e}" for e in examples))


MAX_COUNT = 10_000_000
"""The most of anything countable a flag may ask for (matches, points): more cannot be held."""
MAX_SECONDS = 3600.0
"""The longest match a flag may ask for, s (as the configs' match_seconds)."""


def _bounded(convert, ok, wrong: str, out_of_range: str):
    """An argparse type: ``convert(text)`` (``wrong`` when it fails) that ``ok`` must accept
    (``out_of_range`` otherwise, formatted with the value)."""

    def parse(text):
        try:
            v = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{wrong}, got {text!r}") from None
        if not ok(v):
            raise argparse.ArgumentTypeError(out_of_range.format(v=text))
        return v

    return parse


_positive_int = _bounded(int, lambda v: 1 <= v <= MAX_COUNT, "expected a positive integer",
                         f"expected a positive integer up to {MAX_COUNT}, got {{v}}")
_index = _bounded(int, lambda v: 0 <= v < 2**31, "expected a match index", "match index must be in [0, 2^31), got {v}")
"""A match index: 0 .. 2^31 - 1 (the jitted keys take an int32)."""
_positive_float = _bounded(float, lambda v: 0 < v <= MAX_SECONDS, "expected a positive number",
                           f"expected a positive number of seconds up to {MAX_SECONDS:g}, got {{v}}")
_seed = _bounded(int, lambda v: -2**31 <= v < 2**31, "expected an integer seed", "seed must be in [-2^31, 2^31), got {v}")
"""A run seed: an integer that fits the int32 the jitted match keys take."""


def _checked_by(find):
    """An argparse type that accepts a team name ``find`` (a ``teams`` lookup) accepts, loading and
    tracing a team file now; its one-line error otherwise."""

    def check(text):
        try:
            find(text)
        except UserError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return text

    return check


def _team_name(text):
    """A built-in team or PATH.py:NAME, a team from a file (loaded and traced now)."""
    from feaso_jax.teams import get_team

    return _checked_by(get_team)(text)


def _evolvable_team(text):
    """A team that declares a strategy space (``teams.home_team``), loaded and traced now."""
    from feaso_jax.teams import home_team

    return _checked_by(home_team)(text)


class _HomeSpec(str):
    """A ``--home`` value; ``strategy`` holds the loaded ``Strategy`` when it names a strategy file."""

    strategy = None

    def home_side(self, keys):
        """The home team and its per-match parameters (``teams.home_side``) for ``keys``."""
        from feaso_jax.teams import home_side

        if self.strategy is not None:
            return home_side("file", keys, self.strategy.x, self.strategy.team)
        return home_side(str(self), keys)

    @property
    def display_name(self) -> str:
        """KKEvolved (a strategy file), KKBase, KKRandom, or the scripted team's name."""
        if self.strategy is not None:
            return "KKEvolved"
        return {"base": "KKBase", "random": "KKRandom"}.get(str(self), str(self))


def _home_spec(text):
    """base | random | PATH.json (a strategy file, loaded and validated now) | a shipped
    strategy's name | a built-in team | PATH.py:NAME (a team from a file, loaded and traced now)."""
    from feaso_jax import shipped
    from feaso_jax.teams import TEAMS, is_file_spec
    from feaso_jax.teams.strategy import StrategyFileError, load_strategy

    spec = _HomeSpec(text)
    if text in ("base", "random") or text in TEAMS:
        return spec
    if is_file_spec(text):
        _team_name(text)
        return spec
    path = shipped.resolve(text, "strategy")
    if text.endswith(".json") or path.exists():
        try:
            spec.strategy = load_strategy(path)
        except StrategyFileError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return spec
    raise argparse.ArgumentTypeError(
        f"unknown home {text!r} (base, random, a strategy .json file, a shipped strategy ({', '.join(shipped.names('strategy'))}), "
        f"PATH.py:NAME for a team file, or one of {', '.join(sorted(TEAMS))})"
    )


@contextlib.contextmanager
def _warnings_as_lines(prog: str):
    """Warnings raised inside (a damaged checkpoint set aside) as ``prog: warning: ...`` lines."""
    with warnings_to(lambda message: print(f"{prog}: warning: {message}", file=sys.stderr)):
        yield


class _MatchProgress:
    """``done/total matches, matches/s, ETA`` on stderr: one line rewritten in place on a
    terminal; elsewhere (a log file, nohup) a plain line at most every ``PLAIN_EVERY_S`` seconds
    and at the end, so a long benchmark in a log is not silent.

    Several ``play_batches`` calls can share one display (``batches(label)`` gives each its
    callback). The rate is timed from the end of the first device call, which includes a compile.
    """

    PLAIN_EVERY_S = 60.0

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.done, self.stream = total, 0, stream
        self._rate = Rate()
        self._plain_at = time.monotonic()

    def skip(self, matches: int) -> None:
        """Count ``matches`` as done without playing them (taken from an interrupted run)."""
        self.done += matches
        self._rate = Rate()  # the rate is of matches played here

    def batches(self, label: str = ""):
        base = self.done

        def on_batch(done, _total):
            self.done = base + done
            self._show(label)

        return on_batch

    def _show(self, label: str) -> None:
        line = f"{label + ': ' if label else ''}{self.done}/{self.total} matches"
        rate_eta = self._rate.update(self.done, self.total - self.done)
        if rate_eta:
            line += f", {rate_eta[0]:.1f} matches/s, ETA {_fmt_seconds(rate_eta[1])}"
        if self.stream.isatty():
            self.stream.write("\r" + line + "\033[K" + ("\n" if self.done == self.total else ""))
        elif self.done == self.total or time.monotonic() - self._plain_at >= self.PLAIN_EVERY_S:
            self._plain_at = time.monotonic()
            self.stream.write(line + "\n")
        self.stream.flush()


def cmd_match(args) -> int:
    import jax
    import jax.numpy as jnp
    import numpy as np

    from feaso_jax.engine import rollout
    from feaso_jax.engine.stats import summaries
    from feaso_jax.evaluation.pfem import play_batches
    from feaso_jax.teams import get_team

    engine = _engine(args.physics)
    keys = rollout.match_keys(args.seed, jnp.arange(args.matches))
    home, hp = args.home.home_side(keys)
    if args.logs:
        from feaso_jax.studies import match_logs
        from feaso_jax.studies.run_dir import writable_output

        writable_output(Path(args.logs), "--logs")
        t0 = time.perf_counter()
        stats = match_logs.record(engine, home, get_team(args.opponent), hp, (), keys, args.seconds, args.logs,
                                  (args.home.display_name, args.opponent), on_batch=_MatchProgress(args.matches).batches())
        compile_s, wall = 0.0, time.perf_counter() - t0
        print(f"wrote {args.matches} logs into {args.logs}", file=sys.stderr)
    else:
        stats, compile_s, wall = play_batches(
            engine, home, get_team(args.opponent), hp, (), keys, args.seconds, args.batch_size or 0,
            on_batch=_MatchProgress(args.matches).batches(),
        )
    rows = summaries(stats, engine.decision_dt)
    steps = engine.steps_for(args.seconds) * engine.params.decision_steps
    mean = {
        key: float(np.mean([r[key] for r in rows]))
        for key in ("goals_for", "goals_against", "possession_home", "counted_seconds", "fitness")
    }
    firsts = [r["first_goal_against_s"] for r in rows if r["first_goal_against_s"] is not None]
    mean["first_goal_against_s"] = float(np.mean(firsts)) if firsts else None
    mean["matches_with_goal_against"] = len(firsts)
    mean["ball_seconds_per_region"] = {
        k: float(np.mean([r["ball_seconds_per_region"][k] for r in rows])) for k in rows[0]["ball_seconds_per_region"]
    }
    out = {
        "home": args.home,
        "opponent": args.opponent,
        "matches": args.matches,
        "seconds": args.seconds,
        "seed": args.seed,
        "physics": args.physics,
        "device": jax.devices()[0].device_kind,
        "compile_seconds": round(compile_s, 3),
        "wall_seconds": round(wall, 3),
        "env_steps_per_second": round(args.matches * steps / wall, 1),
        "mean": mean,
        "per_match": rows,
    }
    if args.json:
        json.dump(out, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(f"{args.home} vs {args.opponent}: {args.matches} matches of {args.seconds:g} s on {out['device']}")
        print(f"  goals for {mean['goals_for']:.2f}, against {mean['goals_against']:.2f} per match")
        print(f"  home possession {100 * mean['possession_home']:.1f} %, fitness f(x) {mean['fitness']:.3f}")
        fg = mean["first_goal_against_s"]
        print(f"  first goal against at {fg:.1f} s (mean of {len(firsts)})" if fg is not None else "  no goal against")
        print("  ball seconds per region: " + ", ".join(f"{k} {v:.1f}" for k, v in mean["ball_seconds_per_region"].items()))
        print(f"  compile {compile_s:.1f} s, play {wall:.1f} s ({out['env_steps_per_second']:.0f} env-steps/s)")
    return 0


def cmd_opponents(args) -> int:
    from feaso_jax.teams import TEAMS, get_team
    from feaso_jax.teams.opponents import OPPONENTS, TRAINING_OPPONENT

    if args.profile:
        return _profile_opponents(args, [get_team(n) for n in args.opponent] if args.opponent else OPPONENTS)

    from feaso_jax.teams.home import HOME
    from feaso_jax.teams.styles import STYLES

    def role(t):
        if t is TRAINING_OPPONENT:
            return "training"
        return "opponent" if t in OPPONENTS else "home team" if t is HOME else "style space" if t is STYLES else "test team"

    rows = []
    for t in TEAMS.values():
        speed, kick_noise = t.skill(t.default_params)
        rows.append({"name": t.name, "role": role(t), "speed": float(speed), "kick_noise": float(kick_noise),
                     "description": t.description})
    if args.json:
        json.dump(rows, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        tag = {"training": " (training)", "test team": " (test team)", "home team": " (the home team)"}.get(r["role"], "")
        skill = f"speed x{r['speed']:g}, kick noise x{r['kick_noise']:g}" + (" at its seed" if r["role"] == "style space" else "")
        print(f"{r['name']:<{width}}  {r['description']}{tag}; {skill}")
    return 0


def _profile_opponents(args, opponents) -> int:
    import jax

    from feaso_jax.teams import profile

    rows = profile.profile(_engine(args.physics), list(opponents), matches=args.matches, seconds=args.seconds, seed=args.seed)
    if args.json:
        json.dump({"device": jax.devices()[0].device_kind, "rows": rows}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(f"{args.matches} matches of {args.seconds:g} s per row on {jax.devices()[0].device_kind}; means per match")
        print(profile.markdown(rows))
    return 0


def _on_terminal(msg: str) -> None:
    """A status line on stderr only when it is a terminal (compiling..., the run's header)."""
    if sys.stderr.isatty():
        print(msg, file=sys.stderr)


def _progress(msg: str) -> None:
    """A progress line on stderr, on a terminal or not (a generation's line, a race's round)."""
    print(msg, file=sys.stderr, flush=True)


class _StopAtGeneration:
    """Ctrl-C during a run: the first asks it to stop once the generation in progress is
    checkpointed (nothing is lost, and no exception lands inside JAX's own callbacks, where
    Python would only print it and carry on); a second stops at once."""

    def __init__(self, prog: str):
        self.prog, self.asked = prog, False

    def __enter__(self):
        self._before = signal.signal(signal.SIGINT, self._on_sigint)
        return self

    def _on_sigint(self, signum, frame):
        if self.asked:
            raise KeyboardInterrupt
        self.asked = True
        print(f"{self.prog}: stopping after this generation (Ctrl-C again to stop now)", file=sys.stderr, flush=True)

    def check(self) -> None:
        """Called between generations: stop here if asked."""
        if self.asked:
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        signal.signal(signal.SIGINT, self._before)
        return False


def _fmt_seconds(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def _config_path(text):
    """--config: a TOML file, or the name of a shipped config (``feaso_jax.shipped``: paper,
    robust, quick, ...)."""
    from feaso_jax import shipped

    return str(shipped.resolve(text, "config"))


def cmd_evolve(args) -> int:
    from feaso_jax.evaluation import distributed

    if args.resume and (args.config or args.out or args.seed is not None or args.set):
        raise UserError("--resume DIR continues that run with its own config, seed and directory; drop --config/--out/--seed/--set")
    # before anything touches a device (importing the teams does)
    distributed.initialize(args.coordinator, args.num_processes, args.process_id)
    import jax

    from feaso_jax import config as config_mod
    from feaso_jax.studies import run_dir as run_mod

    primary = distributed.is_primary()
    if jax.process_count() > 1 and not (args.out or args.resume):
        raise UserError("several processes need the same --out DIR (or --resume DIR) on a shared filesystem")
    error = None
    try:
        if args.resume:
            out = args.resume
            cfg, seed = run_mod.open_existing(out)
            if primary:
                args.lock = run_mod.lock(out)
                changed = run_mod.check_setup(out)
                if changed:
                    print("feaso evolve: warning: resuming on another setup than the run began on ("
                          + "; ".join(changed) + "): the rest of the run plays other matches than an uninterrupted run would",
                          file=sys.stderr)
        else:
            cfg = config_mod.load(args.config or _config_path("quick"), overrides=args.set)
            seed = 0 if args.seed is None else args.seed
            out = args.out or os.path.join("runs", time.strftime("%Y%m%d-%H%M%S"))
            if primary:
                args.lock = run_mod.create(out, cfg, seed)  # the lock, held until the process ends
        args.run_dir = out
    except (config_mod.ConfigError, run_mod.RunError) as e:
        error = e
    if not distributed.agree(error is None):  # every process stops if any refuses
        raise UserError(error or "another process refused the run (see its message)")

    from feaso_jax.studies import evolve

    def on_generation(row):
        if args.log_json:
            print(json.dumps({k: v for k, v in row.items() if k != "time"}), flush=True)
        speed = f"  {row['matches_per_s']:.1f} matches/s  ETA {_fmt_seconds(row['eta_s'])}" if "eta_s" in row else ""
        attack = f"  attack {row['attack_goals']:.2f} goals" if "attack_goals" in row else ""
        _progress(f"gen {row['generation']:>3}/{cfg.ea.generations}  matches {row['matches']:>6}"
                  f"  BSF {row['bsf']:.3f}  ASF {row['asf']:.3f}  KKBase {row['kkbase']:.3f}{attack}{speed}")

    with _StopAtGeneration("feaso evolve") as stop:
        hooks = evolve.Hooks(
            say=_on_terminal if primary else (lambda msg: None),
            warn=lambda msg: print(f"feaso evolve: warning: {msg}", file=sys.stderr),
            generation=on_generation,
            race_round=lambda r, n, m: _progress(f"race round {r}: {n} contestants" + (f" x {m} matches per opponent" if n > 1 else "")),
            between=stop.check,
        )
        result = evolve.play(cfg, seed, out, bool(args.resume), hooks)
    if not primary:
        return 0
    race = result["race"]
    summary = run_mod.state_summary(result["state"])
    if args.log_json:  # stdout holds JSON lines only; the sentences below go to stderr
        if race is not None:
            print(json.dumps({"race": evolve.race_line(race)}), flush=True)
        print(json.dumps({"done": {"run_dir": str(out), **summary, "best": str(Path(out) / "best.json"),
                                   "plots": [str(p) for p in result["plots"]]}}), flush=True)
    say = sys.stderr if args.log_json else sys.stdout
    print(f"done: {out}  BSF {summary['bsf']:.3f} (KKBase {summary['kkbase']:.3f}) after {summary['matches']} matches; "
          f"best strategy {out}/best.json; plots in {out}/plots ({len(result['plots'])} files)", file=say)
    if race is not None:
        line = evolve.race_line(race)
        print(f"race: winner {line['winner']}; on {line['matches']} fresh matches fitness {line['fitness']:.3f} vs KKBase "
              f"{line['kkbase_fitness']:.3f}, difference {line['difference']:+.3f} [{line['low']:+.3f}, {line['high']:+.3f}], "
              f"paired p = {line['p']:.3g}; goals against {line['goals_against']:.3f} vs {line['kkbase_goals_against']:.3f} "
              f"(race.md)", file=say)
    return 0


def cmd_sweep(args) -> int:
    from feaso_jax.studies import run_dir
    from feaso_jax.studies import sweep as sweep_mod

    if args.resume and (args.config or args.out or args.set):
        raise UserError("--resume DIR continues that sweep with its own sweep file and settings; drop --config/--out/--set")
    if not (args.resume or args.config):
        raise UserError("give --config FILE (a sweep file, e.g. experiments/sweep_quick.toml) or --resume DIR")
    if args.resume:
        root = Path(args.resume)
        sw = sweep_mod.open_existing(root)
        args.lock = run_dir.lock(root, "sweep", sweep_mod.SweepError)  # one process per sweep
    else:
        sw = sweep_mod.load(args.config, args.set)
        root = Path(args.out or os.path.join("runs", "sweep-" + time.strftime("%Y%m%d-%H%M%S")))
        args.lock = sweep_mod.create(root, sw)
    args.run_dir = root

    import jax

    from feaso_jax.evaluation.pfem import match_mesh
    from feaso_jax.studies import sweep_report

    mesh = match_mesh()
    with _warnings_as_lines("feaso sweep"):
        cells, arenas = sweep_mod.open_cells(root, sw, mesh)
    device = f"{jax.devices()[0].device_kind} x {len(jax.devices())}"
    total = sum(sweep_mod.matches_total(c) for c in cells)
    generations = max(c.run.cfg.ea.generations for c in cells)
    _on_terminal(f"sweep of {len(sw.settings)} settings x {len(sw.seeds)} seeds = {len(cells)} runs on {device}: "
        f"{total} matches, dir {root}")
    rate, t0 = Rate(), time.perf_counter()  # timed from the end of the first batch (its compile)
    with _StopAtGeneration("feaso sweep") as stop:
        while not all(c.run.done for c in cells):
            stop.check()
            g, played = sweep_mod.play_generation(root, sw, cells, arenas)
            done = sum(sweep_mod.matches_done(c) for c in cells)
            rate_eta = rate.update(done, total - done)
            best = max(float(c.run.state.history.best_fitness) for c in played)
            row = {"generation": g, "runs": len(played), "runs_done": sum(c.run.done for c in cells), "matches": done,
                   "total_matches": total, "best_bsf": best}
            if rate_eta:
                row["matches_per_s"], row["eta_s"] = round(rate_eta[0], 3), round(rate_eta[1], 1)
            if args.log_json:
                print(json.dumps(row), flush=True)
            speed = f"  {rate_eta[0]:.1f} matches/s  ETA {_fmt_seconds(rate_eta[1])}" if rate_eta else ""
            _progress(f"gen {g:>3}/{generations}  runs played {len(played)}, finished {row['runs_done']}/{len(cells)}"
                f"  matches {done}/{total}  best BSF {best:.3f}{speed}")
    if sw.reevaluate_matches:
        _on_terminal(f"re-evaluating {len(cells)} best strategies and KKBase on {sw.reevaluate_matches} fresh matches per opponent ...")
    fresh = sweep_mod.reevaluate(sw, cells, arenas)
    sweep_report.write(root, sw, cells, fresh, time.perf_counter() - t0, device)
    if args.log_json:
        print(json.dumps({"done": True, "summary": str(root / "summary.json")}), flush=True)
    else:
        print((root / "summary.md").read_text(), end="")
    print(f"wrote {root}: summary.md, summary.csv, summary.json, plots/ ({len(sw.axes)} files); each run in {root}/cells/", file=sys.stderr)
    return 0


def _strategy_source(text):
    """--strategy: a strategy .json file, a run directory (its best.json), or a shipped strategy
    by name (``feaso_jax.shipped``), loaded and validated while the arguments are parsed, before
    any match is played."""
    from feaso_jax import shipped
    from feaso_jax.teams.strategy import StrategyFileError, load_strategy

    path = shipped.resolve(text, "strategy")
    run_dir = path if path.is_dir() else None
    file = path / "best.json" if run_dir else path
    try:
        return str(file), load_strategy(file), run_dir
    except StrategyFileError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _opponent_list(text):
    """--opponents: "all" (the five opponents) or a comma-separated list of team names."""
    from feaso_jax.teams.opponents import OPPONENTS

    if text == "all":
        return tuple(t.name for t in OPPONENTS)
    names = tuple(n.strip() for n in text.split(","))
    for n in names:
        _team_name(n)
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"lists a team twice: {text!r}")
    return names


def cmd_benchmark(args) -> int:
    from feaso_jax import config as config_mod

    strategy_path, strategy, run_dir = args.strategy
    flags = {k: v for k, v in (("opponents", args.opponents), ("matches", args.matches), ("seconds", args.seconds),
                               ("seed", args.seed), ("batch_size", args.batch_size), ("styles", args.styles),
                               ("style_matches", args.style_matches)) if v is not None}
    if args.matches is not None:
        flags["training_matches"] = 0  # --matches N: N against every opponent
    cfg = (config_mod.load(args.config, required=(), overrides=args.set) if args.config
           else config_mod.from_dict(config_mod.apply_overrides({}, args.set), "--set" if args.set else "<defaults>"))
    cfg = config_mod.replace(cfg, "benchmark", "command line", **flags)
    bm = cfg.benchmark
    out = Path(args.out or (run_dir / "benchmark" if run_dir else os.path.join("runs", "benchmark-" + time.strftime("%Y%m%d-%H%M%S"))))
    from feaso_jax.studies.run_dir import lock, writable_output

    writable_output(out)
    partial = out.with_name(f".{out.name}.partial")  # the opponents played so far, until out is written
    args.lock = lock(partial, "benchmark")
    args.interrupted_hint = f"the same command with --out {out} goes on from the opponents it finished"

    import dataclasses

    import jax

    from feaso_jax.engine.stats import FitnessParams
    from feaso_jax.studies import benchmark, benchmark_report, provenance
    from feaso_jax.teams.strategy import strategy_dict

    plan = benchmark.opponent_plan(bm)
    device = jax.devices()[0].device_kind
    styles = [(f"{bm.styles} styles", 2 * bm.styles * bm.style_matches)] if bm.styles else []
    _on_terminal(f"benchmark of {strategy_path} on {device}: " + ", ".join(f"{o} x {n}" for o, n in plan)
                 + f" matches of {bm.seconds:g} s per home team"
                 + (f", then {bm.styles} fresh styles x {bm.style_matches} for KKBase and the strategy" if bm.styles else ""))
    progress = _MatchProgress(len(benchmark.HOME_TEAMS) * sum(n for _, n in plan) + sum(n for _, n in styles))
    t0 = time.perf_counter()
    from feaso_jax.evaluation.pfem import engine_for

    def kept(opponent):
        progress.skip(dict(styles)[opponent] if opponent in dict(styles) else dict(plan)[opponent] * len(benchmark.HOME_TEAMS))
        _progress(f"{opponent}: taken from the interrupted run of this benchmark ({partial})")

    result = benchmark.run(engine_for(cfg.evaluation), strategy, bm, FitnessParams(cfg.evaluation.penalty_fraction), progress.batches,
                           progress_dir=partial, on_kept=kept)
    result = {
        "strategy_path": strategy_path,
        "strategy": strategy_dict(strategy.x, strategy.team),
        "config": {**dataclasses.asdict(bm), "penalty_fraction": cfg.evaluation.penalty_fraction, "physics": cfg.evaluation.physics, "source": cfg.source},
        "device": device,
        "wall_seconds": round(time.perf_counter() - t0, 3),
        "provenance": provenance.record(),
        **result,
    }
    benchmark_report.write(out, result)
    shutil.rmtree(partial, ignore_errors=True)
    if args.json:
        print((out / "benchmark.json").read_text(), end="")
    else:
        print(benchmark_report.markdown(result), end="")
    print(f"wrote {out}: benchmark.md, benchmark.json, benchmark.csv, matches.csv, benchmark.png"
          + (", styles.csv, styles.png" if bm.styles else ""), file=sys.stderr)
    return 0


SEARCH_DEFAULTS = {"points": 64, "home": "koalas", "opponents": ("direct",), "matches": 8, "eta": 4, "confirm": 200,
                   "seconds": 300.0, "seed": 0, "batch_size": 0, "physics": "ball"}
"""The settings of ``feaso search`` when a flag is not given (a resume takes its own)."""


def cmd_search(args) -> int:
    from feaso_jax import config as config_mod
    from feaso_jax.studies import run_dir, search

    given = [k for k in SEARCH_DEFAULTS if getattr(args, k) is not None]
    if args.resume:
        if given or args.out:
            flags = "/".join("--" + k.replace("_", "-") for k in given + (["out"] if args.out else []))
            raise UserError(f"--resume DIR continues that search with its own settings; drop {flags}")
        out = Path(args.resume)
        setup = search.open_existing(out)
    else:
        setup = {k: getattr(args, k) if getattr(args, k) is not None else v for k, v in SEARCH_DEFAULTS.items()}
        out = Path(args.out or os.path.join("runs", "search-" + time.strftime("%Y%m%d-%H%M%S")))
    rc = config_mod.RaceConfig(matches=setup["matches"], eta=setup["eta"], confirm_matches=setup["confirm"])
    config_mod.replace(config_mod.Config(race=rc), "race", str(out / search.SETUP) if args.resume else "command line")
    args.lock = run_dir.lock(out, "search") if args.resume else search.create(out, setup)
    args.run_dir = out

    import jax

    from feaso_jax.evaluation.pfem import match_mesh
    from feaso_jax.studies import provenance
    from feaso_jax.studies.benchmark import finite
    from feaso_jax.studies.plots import search_figure
    from feaso_jax.teams import home_team

    device = jax.devices()[0].device_kind
    _on_terminal(f"search of {setup['points']} Sobol points and KKBase against {', '.join(setup['opponents'])} on {device}, dir {out}")
    t0 = time.perf_counter()
    result = search.search(_engine(setup["physics"]), setup["opponents"], setup["points"], rc, setup["seconds"], setup["seed"],
                           batch_size=setup["batch_size"], mesh=match_mesh(), home=setup["home"], progress_dir=out,
                           on_round=lambda o, r, n, m: _progress(f"  {o}: round {r}, {n} contestants" + (f" x {m} matches" if n > 1 else "")))
    result["device"], result["wall_seconds"] = device, round(time.perf_counter() - t0, 1)
    result["provenance"] = provenance.record()
    run_dir.atomic_write(out / "search.json", json.dumps(finite(result), indent=1) + "\n")
    md = search.markdown(result)
    run_dir.atomic_write(out / "search.md", md)
    search_figure(result["races"], home_team(setup["home"]).space, out / "search.png")
    print(md.split("\n## ")[0], end="")
    print(f"wrote {out}: search.md, search.json, search.png ({result['wall_seconds']:.0f} s on {device})", file=sys.stderr)
    return 0


def cmd_score(args) -> int:
    from feaso_jax import logs
    from feaso_jax.logs import score, sources
    from feaso_jax.studies.benchmark import finite
    from feaso_jax.studies.significance import mean_ci

    def warn(message):
        print(f"feaso score: warning: {message}", file=sys.stderr)

    explicit = {os.fspath(p) for p in args.paths}  # a bad log named on the command line is an error
    single = None  # one log named alone: the full report, as before archives
    matches, found = [], 0
    for name, rows in sources.match_logs(args.paths, warn):
        found += 1
        try:
            info, frames = logs.read(name, rows)
            stats, dt = score.score_frames(frames, info, args.home, name)
        except logs.LogFormatError as e:
            if name in explicit:
                raise
            warn(f"{e}; skipped")
            continue
        h = 0 if args.home == "left" else 1
        out = {
            "file": name,
            "format": info.format,
            "home_side": args.home,
            "teams": {"home": info.teams[h], "opponent": info.teams[1 - h]},
            "players": {"home": len(info.players[h]), "opponent": len(info.players[1 - h])},
            "score": {"home": info.score[h], "opponent": info.score[1 - h]},
            "play_modes": info.play_modes,
            "frames": info.frames,
            "seconds_per_frame": round(dt, 6),
            **score.summary(stats, dt),
        }
        matches.append(out)
        if single is None:
            single = len(args.paths) == 1 and name == os.fspath(args.paths[0])
        t = out["teams"]
        if not single and not args.json:
            print(f"{name}: {t['home'] or '?'} {out['goals_for']} : {out['goals_against']} {t['opponent'] or '?'}, "
                  f"goals against {out['goals_against']}, fitness {out['fitness']:.3f}", flush=True)
    if not matches:
        raise logs.LogFormatError(", ".join(map(os.fspath, args.paths)), None,
                                  f"none of the {found} match logs could be read (see the warnings)" if found
                                  else "no match logs (.log or .rcg: plain, .gz or .bz2; or archives of them)")
    if single:
        out, t = matches[0], matches[0]["teams"]
        if args.json:
            json.dump(out, sys.stdout, indent=1)
            sys.stdout.write("\n")
            return 0
        print(f"{out['file']} ({out['format']}, {out['frames']} frames): {t['home'] or '?'} (home, {args.home}) {out['score']['home']} : {out['score']['opponent']} {t['opponent'] or '?'}")
        print(f"  players: {out['players']['home']} home, {out['players']['opponent']} opponent")
        print(f"  play modes: {' -> '.join(out['play_modes'])}")
        fg = out["first_goal_against_s"]
        print(f"  home possession {100 * out['possession_home']:.1f} %, first goal against {'at %.1f s' % fg if fg is not None else 'none'}")
        print("  ball seconds per region: " + ", ".join(f"{k} {v:.1f}" for k, v in out["ball_seconds_per_region"].items()))
        print(f"  fitness f(x) {out['fitness']:.3f} = " + " ".join(f"{k} {v:.3f}" for k, v in out["fitness_terms"].items()))
        return 0
    keys = ("goals_for", "goals_against", "fitness")
    summary = {"matches": len(matches), "home_side": args.home, "confidence": 0.95}
    for k in keys:  # nan (no interval from one match) is null in JSON
        summary[k] = finite(mean_ci([float(m[k]) for m in matches], 0.95))
    if args.json:
        json.dump({"matches": matches, "summary": summary}, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    print(f"{len(matches)} match{'es' if len(matches) > 1 else ''}, home {args.home}: mean per match [95 % confidence interval]")
    for k in keys:
        s = summary[k]
        ci = f"[{s['low']:.3f}, {s['high']:.3f}]" if s["low"] is not None else "[no interval from one match]"
        print(f"  {k.replace('_', ' '):13s} {s['mean']:.3f} {ci}")
    return 0


def cmd_replay(args) -> int:
    import jax
    import jax.numpy as jnp

    from feaso_jax.engine import rollout
    from feaso_jax.logs import simspark_writer
    from feaso_jax.studies.plots import replay_gif
    from feaso_jax.teams import get_team

    out = Path(args.out)
    kind = "gif" if out.suffix == ".gif" else "log" if out.suffix == ".log" or out.name.endswith(".log.gz") else None
    if kind is None:
        raise UserError(f"--out {out}: expected a .log, .log.gz or .gif file")
    from feaso_jax.studies.run_dir import writable_output

    writable_output(out, empty_dir=False)
    engine = _engine(args.physics)
    # match i of `feaso match --seed K`, played in a whole SIMD vector of copies (rollout.LANES) as
    # every match of `feaso match` is, so that it is the very same match on the CPU too
    keys = jnp.repeat(rollout.match_keys(args.seed, jnp.arange(args.match, args.match + 1)), rollout.LANES, axis=0)
    home, hp = args.home.home_side(keys)
    stats, frames = jax.device_get(rollout.play_matches(engine, home, get_team(args.opponent), hp, (), keys, args.seconds, record=True))
    frames = jax.tree.map(lambda a: a[0], frames)
    names = (args.home.display_name, args.opponent)
    if kind == "gif":
        replay_gif(frames, out, title=f"{names[0]} vs {names[1]}")
    else:
        simspark_writer.write(out, frames, names)
    g = stats.goals[0]
    print(f"wrote {out}: {names[0]} {int(g[0])} : {int(g[1])} {names[1]}, {args.seconds:g} s (seed {args.seed}, match {args.match})")
    return 0


def _ball_point(text):
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a ball position X,Y in metres, got {text!r}") from None
    from feaso_jax.engine.field import FIELD

    if abs(x) > FIELD.half_length or abs(y) > FIELD.half_width:
        raise argparse.ArgumentTypeError(f"ball position {text!r} is off the 30 x 20 m field")
    return (x, y)


def cmd_formation(args) -> int:
    from feaso_jax.studies.plots import formation_figure
    from feaso_jax.teams import get_team
    from feaso_jax.teams.home import HOME

    if args.home.strategy is not None:
        team, x, title = args.home.strategy.team, args.home.strategy.x, os.path.basename(args.home)
    elif args.home == "base":
        team, x, title = HOME, HOME.space.x_seed, "KKBase"
    elif args.home != "random" and get_team(args.home).space is not None:
        team = get_team(args.home)
        team, x, title = team, team.default_params, f"{team.name} (its seed)"
    else:
        raise UserError(f"--home must be base, a strategy .json file or a team with a strategy space, got {args.home!r}")
    from feaso_jax.studies.run_dir import writable_output

    writable_output(Path(args.out), empty_dir=False)
    formation_figure(team, x, args.ball or [(-10.0, 5.0), (-3.0, -4.0), (6.0, 0.0)], args.out, title=title)
    print(f"wrote {args.out}")
    return 0


def _export_strategy(text):
    """feaso export's STRATEGY: base (KKBase), a strategy .json file, a run directory (its
    best.json), a shipped strategy's name, or a team with a strategy space (its seed); loaded and
    validated now. Gives (where it came from, the Strategy)."""
    import numpy as np

    from feaso_jax import shipped
    from feaso_jax.teams import TEAMS, get_team, is_file_spec
    from feaso_jax.teams.home import HOME
    from feaso_jax.teams.strategy import Strategy

    if text == "base":
        return "KKBase (the seed of team koalas)", Strategy(HOME, np.asarray(HOME.space.x_seed))
    if is_file_spec(text) or text in TEAMS:
        team = get_team(_team_name(text))
        if team.space is None:
            raise argparse.ArgumentTypeError(f"team {text!r} declares no strategy space: nothing to export")
        return f"the seed of team {text}", Strategy(team, np.asarray(team.space.x_seed))
    path = shipped.resolve(text, "strategy")
    if text.endswith(".json") or path.exists():
        source, strategy, _ = _strategy_source(text)
        return source, strategy
    raise argparse.ArgumentTypeError(
        f"unknown strategy {text!r} (base, a strategy .json file, a run directory, a shipped strategy "
        f"({', '.join(shipped.names('strategy'))}), or a team with a strategy space)"
    )


def _export_step(text):
    """--step of feaso export: a grid step within ``studies.export``'s bounds, m."""
    from feaso_jax.studies.export import MAX_STEP, MIN_STEP

    return _bounded(float, lambda v: MIN_STEP <= v <= MAX_STEP, "expected a grid step in metres",
                    f"the grid step must be in [{MIN_STEP:g}, {MAX_STEP:g}] m, got {{v}}")(text)


def cmd_export(args) -> int:
    from feaso_jax.studies import export
    from feaso_jax.studies.run_dir import atomic_write, writable_output

    if args.step is not None and args.format != "formation":
        raise UserError("--step applies only to --format formation")
    source, strategy = args.strategy
    text = export.export(strategy, args.format, 1.0 if args.step is None else args.step, source)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    out = writable_output(Path(args.out), empty_dir=False)
    try:
        atomic_write(out, text)
    except OSError as e:
        raise UserError(f"--out {out}: cannot write there: {e.strerror or e}") from None
    print(f"wrote {out}: {args.format} of {source}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="feaso", description="FEASO on a batched MuJoCo MJX soccer engine")
    from feaso_jax.studies.provenance import version

    parser.add_argument("--version", action="version", version=f"feaso {version() or 'unknown'}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    m = _command(sub, "match", "play N matches in one batch and report their statistics")
    m.add_argument(
        "--home", type=_home_spec, default="base", help="home (left) team: base (KKBase), random (KKRandom), a strategy .json, a shipped strategy (robust-direct), or any team"
    )
    m.add_argument("--opponent", type=_team_name, default="direct", help="opponent (right) team (see feaso opponents)")
    m.add_argument("--matches", type=_positive_int, default=8, help="number of matches")
    m.add_argument("--seconds", type=_positive_float, default=300.0, help="game time per match, s")
    m.add_argument("--seed", type=_seed, default=0, help="run seed; match i uses key fold_in(seed, i)")
    m.add_argument("--batch-size", type=_positive_int, default=None, help="matches per device call (default: all)")
    m.add_argument("--json", action="store_true", help="print the statistics as JSON (format in docs/cli.md)")
    m.add_argument("--logs", metavar="DIR", default=None,
                   help="also write every match as a SimSpark monitor log DIR/match-<i>.log.gz (a new or empty directory)")
    _add_physics(m)
    m.set_defaults(func=cmd_match)

    o = _command(sub, "opponents", "list the opponent teams, one line each")
    o.add_argument("--json", action="store_true", help="print the list (or the profile) as JSON")
    o.add_argument("--profile", action="store_true", help="play each opponent against statue, KKBase and KKRandom and tabulate how it attacks")
    o.add_argument("--matches", type=_positive_int, default=64, help="matches per row of the profile")
    o.add_argument("--seconds", type=_positive_float, default=120.0, help="game time per profile match, s")
    o.add_argument("--seed", type=_seed, default=0, help="seed of the profile's matches")
    o.add_argument("--opponent", type=_team_name, action="append", help="profile only this team (repeat; default: the five opponents)")
    _add_physics(o)
    o.set_defaults(func=cmd_opponents)

    e = _command(sub, "evolve", "evolve the defensive strategy (the paper's GA, ES or CMA-ES) into a run directory")
    e.add_argument("--config", type=_config_path, default=None,
                   help="experiment TOML, or a shipped config by name: quick (the default), paper, robust, robust_cpu, ...")
    e.add_argument("--out", default=None, help="run directory (default runs/<timestamp>)")
    e.add_argument("--seed", type=_seed, default=None, help="run seed (population, operators and every match key; default 0)")
    e.add_argument("--resume", metavar="DIR", default=None, help="continue the run in DIR from its last good checkpoint")
    e.add_argument("--log-json", action="store_true", help="print one JSON line per generation on stdout")
    e.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override one config value, e.g. --set ea.population=50 (repeatable; recorded in config.toml)")
    e.add_argument("--coordinator", default=None, help="HOST:PORT of process 0 to run as one of several processes (jax.distributed), or slurm; also $FEASO_COORDINATOR")
    e.add_argument("--num-processes", type=_positive_int, default=None, help="how many processes take part (also $FEASO_NUM_PROCESSES)")
    e.add_argument("--process-id", type=int, default=None, help="this process, 0 .. N-1 (also $FEASO_PROCESS_ID); 0 writes the run directory")
    e.set_defaults(func=cmd_evolve)

    w = _command(sub, "sweep", "run a grid of EA settings x seeds as one batch (paper section 5.1) and summarise it")
    w.add_argument("--config", type=_config_path, default=None,
                   help="sweep file: an experiment config plus a [sweep] table, or a shipped one by name (sweep_quick, sweep_paper)")
    w.add_argument("--out", default=None, help="sweep directory (default runs/sweep-<timestamp>)")
    w.add_argument("--resume", metavar="DIR", default=None, help="continue the sweep in DIR from its cells' last good checkpoints")
    w.add_argument("--log-json", action="store_true", help="print one JSON line per generation on stdout")
    w.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override one value of the sweep file, e.g. --set sweep.seeds=[0,1] or --set ea.generations=5 "
                        "(repeatable; kept in sweep.json, a resume applies it again)")
    w.set_defaults(func=cmd_sweep)

    b = _command(sub, "benchmark", "KKRandom, KKBase and an evolved strategy on the same fresh matches, with t-tests (paper Tables 10-14)")
    b.add_argument("--strategy", type=_strategy_source, required=True, help="strategy .json file, or a run directory (its best.json)")
    b.add_argument("--config", type=_config_path, default=None,
                   help="TOML with a [benchmark] table, or a shipped one by name (paper_benchmark, robust_benchmark); default 500 matches vs each opponent")
    b.add_argument("--opponents", type=_opponent_list, default=None, help="comma-separated teams, or all (the five opponents)")
    b.add_argument("--matches", type=_positive_int, default=None, help="matches per home team against every opponent")
    b.add_argument("--seconds", type=_positive_float, default=None, help="game time per match, s")
    b.add_argument("--seed", type=_seed, default=None, help="seed of the benchmark's match keys")
    b.add_argument("--styles", type=_positive_int, default=None,
                   help="also the generalisation benchmark: KKBase and the strategy against N fresh styles of the attack-style space")
    b.add_argument("--style-matches", type=_positive_int, default=None, help="matches per home team against each fresh style (default 32)")
    b.add_argument("--batch-size", type=_positive_int, default=None, help="matches per device call (default: an opponent's all)")
    b.add_argument("--out", default=None, help="output directory (default RUN/benchmark for a run directory, else runs/benchmark-<time>)")
    b.add_argument("--json", action="store_true", help="print benchmark.json instead of the tables")
    b.add_argument("--set", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override one config value, e.g. --set benchmark.matches=1000 (repeatable)")
    b.set_defaults(func=cmd_benchmark)

    se = _command(sub, "search", "race Sobol points of the strategy box and KKBase on fresh matches: is there a better defence?")
    se.add_argument("--points", type=_positive_int, default=None, help="Sobol points in the home team's strategy box (its seed, KKBase, is added; default 64)")
    se.add_argument("--home", type=_evolvable_team, default=None,
                    help="the team whose strategy space is searched: koalas (the nine distances, the default) or PATH.py:NAME")
    se.add_argument("--opponents", type=_opponent_list, default=None, help="comma-separated teams, or all; each gets its own race (default direct)")
    se.add_argument("--matches", type=_positive_int, default=None, help="matches per point and opponent in the first round (default 8)")
    se.add_argument("--eta", type=_positive_int, default=None, help="each round keeps the best 1/eta and plays eta times the matches (default 4)")
    se.add_argument("--confirm", type=_positive_int, default=None, help="fresh matches for the winner and KKBase at the end (default 200)")
    se.add_argument("--seconds", type=_positive_float, default=None, help="game time per match, s (default 300)")
    se.add_argument("--seed", type=_seed, default=None, help="seed of the Sobol scramble and of every match key (default 0)")
    se.add_argument("--batch-size", type=_positive_int, default=None, help="matches per device call (default: a round at once)")
    se.add_argument("--out", default=None, help="output directory (default runs/search-<time>)")
    se.add_argument("--resume", metavar="DIR", default=None, help="continue the search in DIR from its races' last finished rounds")
    _add_physics(se, with_default=False)  # a resume takes the search's own
    se.set_defaults(func=cmd_search)

    sc = _command(sub, "score", "statistics and fitness of real SimSpark (.log) or rcssserver 2D (.rcg) match logs, "
                                      "one or many (archives, directories)")
    sc.add_argument("paths", nargs="+", metavar="PATH",
                    help="a SimSpark monitor log or an .rcg game log (plain, .gz or .bz2), a directory of logs (recursively), "
                         "or an archive of them (.zip, .tar, .tar.gz/.tgz, .tar.bz2); several logs: one line per match "
                         "and the mean with a 95 %% confidence interval")
    sc.add_argument("--home", choices=("left", "right"), default="left", help="which team the fitness is for")
    sc.add_argument("--json", action="store_true", help="print the statistics as JSON")
    sc.set_defaults(func=cmd_score)

    r = _command(sub, "replay", "play one match and write it as a SimSpark log (RoboViz) or a GIF")
    r.add_argument("--home", type=_home_spec, default="base", help="base (KKBase), random (KKRandom), a strategy .json file or a scripted team")
    r.add_argument("--opponent", type=_team_name, default="direct", help="opponent (right) team")
    r.add_argument("--seed", type=_seed, default=0, help="the match is match --match of `feaso match --seed K`")
    r.add_argument("--match", type=_index, default=0, help="index of the match under that seed")
    r.add_argument("--seconds", type=_positive_float, default=300.0, help="game time, s")
    r.add_argument("--out", required=True, help="FILE.log or FILE.log.gz (SimSpark monitor log) or FILE.gif")
    _add_physics(r)
    r.set_defaults(func=cmd_replay)

    f = _command(sub, "formation", "plot the home team's role targets for some ball positions (paper Fig. 3)")
    f.add_argument("--home", type=_home_spec, default="base",
                   help="base (KKBase), a strategy .json file, or a team with a strategy space (PATH.py:NAME)")
    f.add_argument("--ball", type=_ball_point, action="append", help="ball position X,Y in m (repeat; default 3 positions)")
    f.add_argument("--out", default="formation.png", help="PNG file to write")
    f.set_defaults(func=cmd_formation)

    x = sub.add_parser(
        "export", help="write a strategy for RoboCup agents: a parameter file, a formation table or a NumPy module",
        description="Export a strategy in a form a RoboCup 3D agent can use:\n"
                    "  paramfile  key<TAB>value lines, as UT Austin Villa's agents load (any team with a strategy space)\n"
                    "  formation  CSV of the eleven role targets on a grid of ball positions, in the spirit of\n"
                    "             HELIOS' formation files (any team with a strategy space)\n"
                    "  python     a NumPy-only module with the strategy and role_targets(ball) (the koalas team only)\n"
                    "Coordinates are metres in the team's own frame (own goal at x = -15).",
        epilog="examples:\n"
               "  feaso export robust-direct --format paramfile --out robust-direct.txt\n"
               "  feaso export runs/20250101-120000 --format formation --step 0.5 --out formation.csv",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    x.add_argument("strategy", metavar="STRATEGY", type=_export_strategy,
                   help="a strategy .json file, a run directory (its best.json), base (KKBase), a shipped strategy "
                        "(robust-direct), or a team with a strategy space (its seed)")
    x.add_argument("--format", required=True, choices=("paramfile", "formation", "python"),
                   help="paramfile, formation or python")
    x.add_argument("--out", default=None, metavar="PATH", help="file to write (atomically; default: stdout)")
    x.add_argument("--step", type=_export_step, default=None, help="grid step of --format formation, m (default 1)")
    x.set_defaults(func=cmd_export)
    return parser


def main(argv=None) -> int:
    """Run one subcommand. A user's mistake (``errors.UserError``) is one line and exit code 2;
    Ctrl-C ends with a line saying how to continue (exit 130); a closed stdout (``| head``)
    ends quietly."""
    from feaso_jax import xla_cpu

    xla_cpu.configure()  # XLA's CPU flags, before any JAX backend starts (feaso_jax.configure_cpu)
    args = build_parser().parse_args(argv)
    xla_cpu.unroll_threefry()  # and the threefry lowering, before anything is lowered
    from feaso_jax import compile_cache

    prog = f"feaso {args.command}"
    try:
        with _warnings_as_lines(prog):
            compile_cache.enable()
        code = args.func(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at the interpreter's exit
        return code
    except UserError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        where = getattr(args, "run_dir", None)
        hint = getattr(args, "interrupted_hint", None) or (f"continue with feaso {args.command} --resume {where}" if where else None)
        print(f"{prog}: interrupted" + (f"; {hint}" if hint else ""), file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away: point stdout at nothing so the interpreter's final flush is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
