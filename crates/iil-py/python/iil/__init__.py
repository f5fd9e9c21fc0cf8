"""iil: an interactive imitation learning workbench.

The envs, agents, teachers and daemon are written in Rust (``iil._iil``); this package is
their Python front. Importing it registers every env with Gymnasium as ``iil/<id>``.

>>> import gymnasium, iil
>>> env = gymnasium.make("iil/CartPole-v0")
>>> obs, info = env.reset(seed=0)
>>> envs = gymnasium.make_vec("iil/CartPole-v1", num_envs=8)   # stepped in Rust
>>> iil.spec("CartPole-v0")["max_episode_steps"]               # without building the env
200
>>> raw = iil.make("CartPole-v0")                              # the Rust env itself
>>> obs, info = raw.reset(seed=0)
>>> obs, reward, terminated, truncated, info = raw.step(raw.expert())
>>> summary = iil.teach.run(episodes=10, test_episodes=0, log=False)
"""

from iil import envs, teach, vector
from iil._iil import Env, Intervention, VecEnv, __version__, ids, make, make_vec, spec

envs.register()

__all__ = [
    "Env",
    "Intervention",
    "VecEnv",
    "__version__",
    "envs",
    "ids",
    "make",
    "make_vec",
    "spec",
    "teach",
    "vector",
]
