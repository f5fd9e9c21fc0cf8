"""Type stubs of the Rust extension module iil._iil (kept honest by mypy.stubtest)."""

from collections.abc import Sequence
from os import PathLike
from typing import Any, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "__version__",
    "Env",
    "Intervention",
    "NotReplayableError",
    "RunConfig",
    "Session",
    "UndecodableLogError",
    "VecEnv",
    "configs",
    "experiment",
    "ids",
    "make",
    "make_vec",
    "read_log",
    "replay_frames",
    "scan_log",
    "spec",
]

_Obs = npt.NDArray[np.float32] | npt.NDArray[np.uint8]
_Action = int | npt.NDArray[np.float32]

@final
class Env:
    """An iil environment with Gymnasium's calling conventions."""

    @property
    def id(self) -> str: ...
    @property
    def observation_space(self) -> dict[str, Any]: ...
    @property
    def action_space(self) -> dict[str, Any]: ...
    @property
    def max_episode_steps(self) -> int | None: ...
    @property
    def solved_threshold(self) -> float: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def render_modes(self) -> list[str]: ...
    @property
    def frame_size(self) -> tuple[int, int]: ...
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[_Obs, dict[str, Any]]: ...
    def step(self, action: int | Any) -> tuple[_Obs, float, bool, bool, dict[str, float]]: ...
    def render(self) -> npt.NDArray[np.uint8] | None: ...
    def state(self) -> npt.NDArray[np.float32]: ...
    def expert(self) -> _Action: ...
    def clone(self) -> Env: ...

@final
class VecEnv:
    """num_envs envs of one id stepped in one call, with next-step autoreset (the cart-poles
    all in one rapier world, each bit for bit as a single env)."""

    @property
    def id(self) -> str: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def observation_space(self) -> dict[str, Any]: ...
    @property
    def action_space(self) -> dict[str, Any]: ...
    @property
    def max_episode_steps(self) -> int | None: ...
    def reset(
        self,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[_Obs, dict[str, Any]]: ...
    def step(
        self, actions: Any
    ) -> tuple[
        _Obs,
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        dict[str, npt.NDArray[Any]],
    ]: ...
    def render(self) -> list[npt.NDArray[np.uint8]] | None: ...

@final
class Intervention:
    """The teacher takes over with `action` (HG-DAgger, BC)."""

    def __new__(cls, action: Any) -> Intervention: ...
    @property
    def action(self) -> Any: ...

@final
class RunConfig:
    """A run's configuration: a TOML file or a shipped config's name (or the defaults) with
    top-level overrides."""

    def __new__(
        cls, path: str | PathLike[str] | None = None, overrides: dict[str, Any] | None = None
    ) -> RunConfig: ...
    def to_dict(self) -> dict[str, Any]: ...
    def resolve(self) -> dict[str, Any]: ...
    def seeds(self, n: int) -> list[RunConfig]: ...

@final
class Session:
    """One teaching run in progress; results as JSON text of the Rust records."""

    def __new__(cls, config: RunConfig, teacher: Any | None = None, log: bool = True) -> Session: ...
    def run_config(self) -> dict[str, Any]: ...
    def pretrain(self) -> None: ...
    def train_episode(self) -> str: ...
    def test_episode(self) -> str: ...
    def run(self) -> str: ...
    def finish(self) -> str: ...

def make(id: str, options: dict[str, Any] | None = None) -> Env: ...
def make_vec(id: str, num_envs: int, options: dict[str, Any] | None = None) -> VecEnv: ...
def ids() -> list[str]: ...
def spec(id: str, options: dict[str, Any] | None = None) -> dict[str, Any]: ...
def configs() -> list[str]: ...
def experiment(configs: Sequence[RunConfig], jobs: int | None = None, log: bool = True) -> list[str]: ...
def scan_log(path: str | PathLike[str]) -> dict[str, Any]: ...
def read_log(
    path: str | PathLike[str], topics: list[str], episode_starts: bool = False
) -> dict[str, Any]: ...
def replay_frames(
    path: str | PathLike[str],
    phase: str = "train",
    episode: int | None = None,
    solved: bool = False,
    size: tuple[int, int] | None = None,
) -> npt.NDArray[np.uint8]: ...

class NotReplayableError(ValueError):
    """A log its env does not reproduce exactly (a mismatch, a resumed session, no config)."""

class UndecodableLogError(ValueError):
    """A log message that does not decode into its channel's table."""
