"""The generation loop: an optimizer of ``feaso_jax.ea`` (which knows nothing of football)
composed with the PFEM evaluation (``feaso_jax.evaluation``). ``step`` makes the optimizer's
settings from the experiment config and turns its candidates into matches and their statistics
into its fitness; ``generation`` plays one run's or many runs' generations as one batch;
``adversary`` co-evolves attacks on the style space beside the defence."""
