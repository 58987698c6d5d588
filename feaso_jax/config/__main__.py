"""``python -m feaso_jax.config``: the reference table of docs/config.md."""

from feaso_jax.config import reference_markdown

print(reference_markdown(), end="")
