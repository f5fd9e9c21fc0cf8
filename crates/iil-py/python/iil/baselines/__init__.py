"""RL baselines on our envs (docs/experiments.md, scenario 7): stable-baselines3 PPO, A2C, DQN and
SAC through the Gymnasium registration, under the teaching runs' protocol — after every
training episode 9 evaluation episodes with the deterministic policy; the run ends at the
first evaluation whose mean reaches the env's threshold, and reports the env steps and
episodes it took.

    pip install "./crates/iil-py[baselines]"
    python -m iil.baselines --algo ppo --env CartPole-v0 --seeds 6 --max-steps 200000

The bookkeeping (`iil.baselines.progress`) needs no stable-baselines3.
"""

from iil.baselines.progress import EpisodeRecorder, Evaluation, Progress, evaluate

__all__ = ["EpisodeRecorder", "Evaluation", "Progress", "evaluate"]
