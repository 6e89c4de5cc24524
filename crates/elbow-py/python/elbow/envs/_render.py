"""What the environments share for ``render_mode="rgb_array"``: the mode check and the
warning Gymnasium gives when ``render()`` is called without a mode.

The frames themselves are drawn in Rust (``elbow._elbow.render_arms``, the ``elbow-draw``
crate): a square view centred on the base, x right and y up, the links as thick lines, a
passive joint as a dashed ring. ``"human"`` is not a mode of these environments: it needs a
display. ``gymnasium.make(id, render_mode="human")`` still works where pygame and a display
are available, through Gymnasium's own ``HumanRendering`` wrapper around the ``rgb_array``
frames.
"""

from __future__ import annotations

from typing import Any

from gymnasium import logger

#: The render modes of every elbow environment.
RENDER_MODES = ["rgb_array"]

#: Frame width and height (px), as Gymnasium's Acrobot (``SCREEN_DIM``).
SCREEN_DIM = 500


def check_render_mode(render_mode: str | None) -> str | None:
    """``render_mode`` itself if it is None or a supported mode, else ValueError."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(
            f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r} "
            "(for a window, gymnasium.make(..., render_mode='human') wraps 'rgb_array' "
            "with Gymnasium's HumanRendering, which needs pygame and a display)"
        )
    return render_mode


def warn_no_render_mode(env: Any) -> None:
    """Gymnasium's warning for ``render()`` on an env made without a render mode."""
    name = env.spec.id if getattr(env, "spec", None) is not None else type(env).__name__
    logger.warn(
        "You are calling render method without specifying any render mode. "
        "You can specify the render_mode at initialization, "
        f'e.g. gym.make("{name}", render_mode="rgb_array")'
    )
