"""iil: an interactive imitation learning workbench.

The envs, agents, teachers and daemon are written in Rust (``iil._iil``); this package is
their Python front.

>>> import iil
>>> env = iil.make("CartPole-v0")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.expert())
"""

from iil._iil import Env, __version__, ids, make

__all__ = ["Env", "__version__", "ids", "make"]
