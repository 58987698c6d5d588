"""An outside optimizer on feaso's batch fitness: pymoo's genetic algorithm, driven by its
ask-and-tell interface, searching the koalas' nine distances (Table 1) against ``direct``.
Each generation's offspring and KKBase play the same fresh matches, so each line compares them
on equal terms.

    python examples/pymoo_loop.py [GENERATIONS] [POPULATION] [MATCHES] [SECONDS]

pymoo keeps its survivors' first estimates (it knows no noise): with few matches the best of
them is mostly the luckiest. A real search wants more matches, and a test on fresh matches
before its answer is trusted (``feaso benchmark``; ``feaso evolve`` re-evaluates its population
and races its best for this reason).
"""

import sys

import feaso_jax


def main(generations: int = 5, population: int = 8, matches: int = 4, seconds: float = 60.0) -> None:
    feaso_jax.configure_cpu()  # the feaso command's CPU set-up (its matches, its speed): before JAX starts
    import jax
    import numpy as np
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.problem import Problem
    from pymoo.problems.static import StaticProblem

    space = feaso_jax.home_space("koalas")
    fitness = feaso_jax.fitness_function(opponents=["direct"], matches=matches, seconds=seconds)
    problem = Problem(n_var=space.dim, n_obj=1, xl=np.asarray(space.lower), xu=np.asarray(space.upper))
    algorithm = GA(pop_size=population, eliminate_duplicates=True)
    algorithm.setup(problem, termination=("n_gen", generations), seed=0)
    key, seed = jax.random.key(0), np.asarray(space.x_seed)
    for g in range(generations):
        key, k_matches = jax.random.split(key)
        offspring = algorithm.ask()
        x = offspring.get("X")
        f = np.asarray(fitness(np.concatenate([x, seed[None]]), k_matches))  # (n + 1,), higher is better
        f, kkbase = f[:-1], f[-1]
        Evaluator().eval(StaticProblem(problem, F=-f[:, None]), offspring)  # pymoo minimises
        algorithm.tell(infills=offspring)
        print(f"generation {g}: best {f.max():.3f}, mean {f.mean():.3f}, KKBase {kkbase:.3f} on the same {matches} matches")
    best = algorithm.result()
    print(f"best fitness {-float(best.F[0]):.3f} (its own matches):", {n: round(float(v), 2) for n, v in zip(space.names, best.X)})


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]), *(float(a) for a in sys.argv[4:5]))
