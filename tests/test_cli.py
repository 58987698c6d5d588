"""`feaso match` as a user runs it: a real process, JSON on stdout, one-line errors."""

import json
import subprocess
import sys

import pytest
from conftest import ENV


def feaso(*args):
    return subprocess.run([sys.executable, "-m", "feaso_jax", *args], capture_output=True, text=True, env=ENV, timeout=600)


def test_match_json_output():
    r = feaso("match", "--home", "statue", "--opponent", "chaser", "--matches", "3", "--seconds", "20", "--seed", "5", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["matches"] == 3 and len(out["per_match"]) == 3
    assert {"compile_seconds", "wall_seconds", "env_steps_per_second", "device", "mean"} <= out.keys()
    row = out["per_match"][0]
    assert set(row["ball_seconds_per_region"]) == {"LeftRegion1", "LeftRegion2", "RightRegion2", "RightRegion1"}
    assert sum(row["ball_seconds_per_region"].values()) == pytest.approx(row["counted_seconds"], abs=1e-6)
    assert out["mean"]["goals_for"] == 0.0  # a statue never scores
    t = row["fitness_terms"]
    assert row["fitness"] == pytest.approx(t["goal_scored"] + t["possession"] + t["out_of_danger"] - t["penalty"])
    # the same seed gives the same matches, in chunks too
    again = json.loads(feaso("match", "--home", "statue", "--opponent", "chaser", "--matches", "3", "--seconds", "20", "--seed", "5", "--batch-size", "2", "--json").stdout)
    assert again["per_match"] == out["per_match"]


@pytest.mark.parametrize(
    "args, message",
    [
        (["--home", "nobody"], "unknown home 'nobody'"),
        (["--opponent", "x"], "unknown team 'x'"),
        (["--matches", "-3"], "expected a positive integer"),
        (["--matches", "many"], "expected a positive integer"),
        (["--seconds", "0"], "expected a positive number"),
        (["--home", "nothing.json"], "nothing.json: no such strategy file"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(args, message):
    r = feaso("match", *args)
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], r.stderr


def test_home_strategy_file_is_validated_before_any_match(tmp_path):
    bad = tmp_path / "far.json"
    bad.write_text(json.dumps({"lm_x": 9, "rm_x": 9, "ld_x": 4, "rd_x": 4, "ld_dy": 3, "rd_dy": 3, "cd_ball": 30, "ls_ball": 3, "rs_ball": 3}))
    r = feaso("match", "--home", str(bad), "--matches", "2", "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip() == f"feaso match: error: argument --home: {bad}: field 'cd_ball': 30 is outside the bounds [0.5, 10] m"


def test_base_random_and_file_homes_play(tmp_path):
    from feaso_jax.teams.home import KKBASE
    from feaso_jax.teams.strategy import save_strategy

    path = tmp_path / "seed.json"
    save_strategy(path, KKBASE)
    runs = {}
    for home in ("base", "random", str(path)):
        r = feaso("match", "--home", home, "--opponent", "chaser", "--matches", "2", "--seconds", "10", "--json")
        assert r.returncode == 0, r.stderr
        runs[home] = json.loads(r.stdout)["per_match"]
    assert runs["base"] == runs[str(path)]  # the seed file is KKBase
    assert runs["random"] != runs["base"]


def test_opponents_lists_each_team_with_a_description():
    from feaso_jax.teams.opponents import OPPONENTS

    r = feaso("opponents")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    for team in OPPONENTS:
        (line,) = [l for l in lines if l.split()[0] == team.name]
        assert team.description in line
    assert "(training)" in [l for l in lines if l.startswith("direct")][0]
    rows = json.loads(feaso("opponents", "--json").stdout)
    assert {r["name"] for r in rows} >= {t.name for t in OPPONENTS}


def test_opponent_profile_plays_real_matches():
    r = feaso("opponents", "--profile", "--opponent", "swarm", "--matches", "2", "--seconds", "20", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert [(row["opponent"], row["home"]) for row in rows] == [("swarm", h) for h in ("statue", "KKBase", "KKRandom")]
    assert all(row["matches"] == 2 for row in rows)
    assert rows[0]["opponent_kicks"] > 0 and rows[0]["goals_for"] == 0  # the statue never kicks


def test_formation_plot_is_written(tmp_path):
    out = tmp_path / "f.png"
    r = feaso("formation", "--ball=-10,5", "--ball=6,0", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    bad = feaso("formation", "--ball=40,0")
    assert bad.returncode == 2 and "off the 30 x 20 m field" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    notstrategy = feaso("formation", "--home", "random")
    assert notstrategy.returncode == 2 and "--home must be base, a strategy .json file or a team with a strategy space" in notstrategy.stderr


def test_every_subcommand_explains_itself():
    """Each subcommand's --help has a description, its defaults and runnable-looking examples."""
    from feaso_jax.cli.main import SUBCOMMANDS, build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        text = p.format_help()
        assert p.description and "examples:\n  feaso " + name in text, name
    assert [m.__name__.rsplit(".", 1)[1] for m in SUBCOMMANDS] == list(sub.choices)
    match = " ".join(sub.choices["match"].format_help().split())
    assert "number of matches (default: 8)" in match and "fold_in(seed, i) (default: 0)" in match


def _flags():
    """{flag: {subcommand: its argparse action}} over every subcommand, hidden spellings apart."""
    import argparse

    from feaso_jax.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    flags: dict[str, dict] = {}
    for name, parser in sub.choices.items():
        for action in parser._actions:
            for flag in action.option_strings:
                if flag.startswith("--") and flag != "--help" and action.help is not argparse.SUPPRESS:
                    flags.setdefault(flag, {})[name] = action
    return flags


def test_every_subcommand_uses_one_word_for_one_thing():
    """docs/cli.md's vocabulary: --opponent one team, --opponents several, --home a team, --side a
    side, and the shared flags described in the same words on every subcommand."""
    from feaso_jax.cli import arguments as arg

    flags = _flags()
    for name, a in flags["--opponents"].items():
        assert a.type is arg.opponent_list, f"{name} --opponents is not a comma-separated list"
    for name, a in flags["--opponent"].items():
        assert a.nargs is None and not a.__class__.__name__.startswith("_Append"), f"{name} --opponent takes more than one team"
    for name, a in flags["--home"].items():
        assert not a.choices, f"{name} --home is a side ({a.choices}), not a team: call it --side"
    assert {n for n, a in flags.get("--side", {}).items()} >= {"score", "scout"}
    words = {"--seconds": "game time", "--batch-size": "matches per device call", "--json": "print", "--set": "override one",
             "--physics": "the ball's physics"}
    for flag, phrase in words.items():
        for name, a in flags[flag].items():
            assert phrase in a.help, f"{name} {flag}: {a.help!r} does not say {phrase!r}"
    for name, a in flags["--seed"].items():
        assert "seed" in a.help or "key" in a.help, f"{name} --seed: {a.help!r}"
    plays = {"match", "opponents", "evolve", "benchmark", "search", "scout", "replay"}
    assert plays <= set(flags["--physics"]), f"no --physics on {sorted(plays - set(flags['--physics']))}"
    assert len({tuple(a.choices) for a in flags["--physics"].values()}) == 1


def test_the_old_spellings_still_work(tmp_path):
    """``score --home`` (now --side) and ``opponents --opponent`` (now --opponents) are accepted, hidden."""
    from feaso_jax.cli.main import build_parser

    parser = build_parser()
    assert parser.parse_args(["score", "x.log", "--home", "right"]).side == "right"
    assert parser.parse_args(["score", "x.log"]).side == "left"
    old = parser.parse_args(["opponents", "--opponent", "swarm", "--opponent", "wings"])
    assert old.one_by_one == ["swarm", "wings"] and old.opponents is None
    assert parser.parse_args(["opponents", "--opponents", "swarm,wings"]).opponents == ("swarm", "wings")
    assert "--home" not in parser._subparsers._group_actions[0].choices["score"].format_help()
