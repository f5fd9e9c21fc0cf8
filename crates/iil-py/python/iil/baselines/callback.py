"""The stable-baselines3 callback of the protocol: after each step in which a training episode
ended (the `EpisodeRecorder` on the training env says so, so the callback reads nothing of
the learner's loop), evaluate the policy and stop training once the threshold is reached."""

from __future__ import annotations

from collections.abc import Callable

from stable_baselines3.common.callbacks import BaseCallback

from iil.baselines.progress import Evaluation, Progress


class ProtocolCallback(BaseCallback):
    """Evaluates after every training episode; returns False (stop) once solved."""

    def __init__(self, progress: Progress, evaluation: Callable[[], list[float]],
                 on_evaluation: Callable[[Evaluation], None]) -> None:
        super().__init__(verbose=0)
        self.progress = progress
        self.evaluation = evaluation
        self.on_evaluation = on_evaluation

    def _on_step(self) -> bool:
        if self.progress.unevaluated == 0:
            return True
        e = self.progress.evaluated(self.evaluation())
        self.on_evaluation(e)
        return not e.solved
