"""Co-evolution (``evolution.adversary``): the adversary finds a fixed defence's hole, a co-evolving
run's state (defence, adversary, hall of fame) is checkpointed and resumed bit for bit, and
`feaso evolve` writes the adversary's check. Real matches throughout."""

import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
from conftest import ENV

from feaso_jax import config
from feaso_jax.engine import rollout
from feaso_jax.evaluation import batching, pfem
from feaso_jax.evolution import adversary
from feaso_jax.evolution.generation import Run, advance, state_shape
from feaso_jax.studies import checkpoints, run_dir, significance
from feaso_jax.teams.home import UPPER
from feaso_jax.teams.styles import SPACE, STYLES

TINY = {
    "ea": {"generations": 2, "population": 4, "parents": 2, "random_injections": 1, "reevaluate": True},
    "evaluation": {"opponents": ["direct"], "styles": 1, "replicas": 2, "match_seconds": 20.0, "common_keys": True},
    "adversary": {"population": 4, "defences": 2, "replicas": 1, "archive": 2, "report_matches": 2},
}


def _arena(cfg):
    return pfem.make_arena(pfem.engine_for(cfg.evaluation), cfg.evaluation, archive=cfg.adversary.archive)


def test_an_attack_evolved_against_a_weak_defence_finds_its_hole():
    """A defence with every defender as far from its goal as the box allows: ten generations of
    the adversary (8 attacks, 4 matches of 60 s each) against it alone find an attack that, on
    128 fresh matches, scores far more against it than the style space's seed (direct's style).
    (Five generations found one only on some seeds and machines: 0.25 goals against the seed's
    0.19 on one, 0.46 on another.)"""
    cfg = config.from_dict({"ea": {"generations": 1}, "evaluation": {"opponents": ["direct"], "match_seconds": 60.0},
                            "adversary": {"population": 8, "defences": 1, "replicas": 4, "archive": 1}})
    arena = _arena(cfg)
    weak = np.asarray(UPPER, np.float32)[None]
    state, best, goals = adversary.evolve_attacks(arena, cfg, 0, weak, 10)
    assert best.shape == (11, SPACE.dim) and goals.shape == (11,)
    found = SPACE.lo + np.clip(np.asarray(state.es_state.mean), 0.0, 1.0) * (SPACE.hi - SPACE.lo)  # CMA-ES's answer
    n = 128
    keys = rollout.match_keys(99, jnp.arange(n))

    def goals_against(style):
        stats = batching.play_batches(arena.engine, arena.home, STYLES, jnp.broadcast_to(jnp.asarray(weak[0]), (n, weak.shape[1])),
                                  jnp.broadcast_to(jnp.asarray(style, jnp.float32), (n, SPACE.dim)), keys, 60.0)[0]
        return np.asarray(stats.goals[:, 1], np.float64)

    seed, evolved = goals_against(SPACE.x_seed), goals_against(found)
    assert evolved.mean() > 2 * seed.mean() > 0
    assert significance.paired_t_test(evolved, seed)["p"] < 0.01


def test_a_coevolving_run_resumes_bit_for_bit(tmp_path):
    """Two generations played straight, and the same run checkpointed after generation 0,
    restored into the template ``state_shape`` traces and continued: the same defence, the same
    adversary and the same archive, bit for bit. The archive holds each generation's best attack
    in first-in first-out order, and the matches counted are the matches played."""
    cfg = config.from_dict(TINY)
    arena = _arena(cfg)
    whole = Run(cfg, 5)
    sizes = []
    for _ in range(2):
        sizes.append(whole.matches_next())
        advance([whole], arena)
    a = jax.device_get(whole.state)
    assert isinstance(a, adversary.Coevolution) and int(a.generation) == 1
    assert np.asarray(a.archive_generation).tolist() == [0, 1]
    assert np.all(np.isfinite(np.asarray(a.attack_goals)[:2])) and np.isnan(np.asarray(a.attack_goals)[2])
    assert np.asarray(a.history.matches)[:2].tolist() == [sizes[0] - 5 * 2, sizes[0] - 10 + sizes[1] - 8]

    first = Run(cfg, 5)
    advance([first], arena)
    run_dir.create(tmp_path / "run", cfg, 5).close()
    checkpoints.save(tmp_path / "run", jax.device_get(first.state))
    template = jax.tree.map(lambda x: np.zeros(x.shape, x.dtype), state_shape(Run(cfg, 5), arena))
    resumed = Run(cfg, 5, state=checkpoints.restore(tmp_path / "run", template))
    advance([resumed], arena)
    jax.tree.map(np.testing.assert_array_equal, jax.device_get(resumed.state), a)


def test_feaso_evolve_with_an_adversary_writes_its_check(tmp_path):
    cfg = tmp_path / "coevolve.toml"
    lines = []
    for table, values in TINY.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {json.dumps(v) if not isinstance(v, bool) else str(v).lower()}" for k, v in values.items()]
    cfg.write_text("\n".join(lines) + "\n[race]\ncandidates = 3\nmatches = 2\neta = 3\nconfirm_matches = 2\n")
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "feaso_jax", "evolve", "--config", str(cfg), "--out", str(out)],
                       capture_output=True, text=True, env=ENV, timeout=900)
    assert r.returncode == 0, r.stderr
    record = json.loads((out / "adversary.json").read_text())
    assert len(record["archive"]) == 2 and record["fresh_styles"] == 16
    assert record["kkbase_vs_archive"]["n"] == 4 and record["kkbase_vs_fresh"]["n"] == 32
    assert "The adversary's archive against KKBase" in (out / "adversary.md").read_text()
    assert (out / "plots" / "adversary.png").read_bytes()[:4] == b"\x89PNG"
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["generation"] for r in rows] == [0, 1, 2] and all(r["attack_goals"] >= 0 for r in rows)
    assert "attack " in r.stderr  # the progress line shows the adversary's best attack
    race = json.loads((out / "race.json").read_text())
    assert race["archive"] == 2 and race["styles"] == 1 and "goals_for" in race["confirmation"]
