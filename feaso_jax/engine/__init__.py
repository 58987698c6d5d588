"""The MJX match engine: pitch model, players, kicks, referee and the batched rollout."""

import contextlib
import io

with contextlib.redirect_stdout(io.StringIO()):  # mjx prints a notice on stdout when warp is absent
    from mujoco import mjx  # noqa: F401
