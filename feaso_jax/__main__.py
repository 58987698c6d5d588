"""``python -m feaso_jax``: the ``feaso`` command."""

import sys

from feaso_jax.cli import main

sys.exit(main())
