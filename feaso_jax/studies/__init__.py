"""What is done with the engine, the teams and the EA: evolve runs and their directories, the
paper's benchmark protocol, sweeps, searches, landscapes, significance tests, reports and plots."""
