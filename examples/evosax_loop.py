"""An outside optimizer on feaso's batch fitness: evosax's CMA-ES searching the koalas'
nine distances (Table 1) against ``direct``. Every candidate of a generation and KKBase play
the same fresh matches, so each line compares them on equal terms.

    python examples/evosax_loop.py [GENERATIONS] [POPULATION] [MATCHES] [SECONDS]

A real search wants more matches and generations, and a test on fresh matches before its
answer is trusted (``feaso benchmark``; ``feaso evolve`` races its best for this reason).
"""

import sys

import feaso_jax


def main(generations: int = 5, population: int = 8, matches: int = 4, seconds: float = 60.0) -> None:
    feaso_jax.configure_cpu()  # the feaso command's CPU set-up (its matches, its speed): before JAX starts
    import jax
    import jax.numpy as jnp
    from evosax.algorithms import CMA_ES

    space = feaso_jax.home_space("koalas")
    fitness = feaso_jax.fitness_function(opponents=["direct"], matches=matches, seconds=seconds)
    lo, hi = jnp.asarray(space.lower), jnp.asarray(space.upper)
    # CMA-ES in the box scaled to [0, 1]^9, started at KKBase, minimising minus the fitness
    es = CMA_ES(population_size=population, solution=jnp.zeros(space.dim))
    params = es.default_params.replace(std_init=0.2)
    key = jax.random.key(0)
    state = es.init(key, (space.x_seed - lo) / (hi - lo), params)
    best = (-jnp.inf, space.x_seed)  # (margin over KKBase on the same matches, strategy)
    for g in range(generations):
        key, k_ask, k_tell, k_matches = jax.random.split(key, 4)
        u, state = es.ask(k_ask, state, params)
        x = lo + jnp.clip(u, 0.0, 1.0) * (hi - lo)
        f = fitness(jnp.concatenate([x, space.x_seed[None]]), k_matches)  # (population + 1,), higher is better
        f, kkbase = f[:-1], f[-1]
        state, _ = es.tell(k_tell, u, -jnp.asarray(f), state, params)
        i = int(f.argmax())
        best = max(best, (float(f[i] - kkbase), x[i]), key=lambda b: b[0])
        print(f"generation {g}: best {f[i]:.3f}, mean {f.mean():.3f}, KKBase {kkbase:.3f} on the same {matches} matches")
    print(f"best margin over KKBase {best[0]:+.3f}:", {n: round(float(v), 2) for n, v in zip(space.names, best[1])})


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]), *(float(a) for a in sys.argv[4:5]))
