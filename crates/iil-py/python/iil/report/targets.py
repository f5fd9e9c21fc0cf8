"""The thesis' numbers and our goals beside which the table puts each group, by env and
algorithm (docs/experiments.md, "Goals"; the same goals as the tables of docs/results.md)."""

from __future__ import annotations

#: (env, algorithm) → what the thesis and its sources report; our goal.
TARGETS: dict[tuple[str, str], str] = {
    ("CartPole-v0", "tips"): "thesis: solved in ~10 episodes, human trials median 6 (2–9); "
                             "goal: oracle ≤ 5, person ≤ 10; 3000-episode test 6 of 6 perfect",
    ("CartPole-v0", "d-coach"): "thesis: human trials median 9 (4–11); goal: oracle ≤ 3, "
                                "person ≤ 10; 3000-episode test 6 of 6 perfect",
    ("ReacherFixedGoal-v5", "d-coach"): "thesis: no progress (−34.5 at episode 50)",
    ("ReacherFixedGoal-v5", "tips"): "thesis: −20, −15 with two levels + stop; goal: ≥ 2× "
                                     "D-COACH, within 10% of the expert",
    ("LunarLanderContinuous-v3", "tips"): "thesis: > 200 from ~70 episodes; goal: oracle ≤ 5, "
                                          "person ≤ 20; ≥ 90% of tests > 200",
    ("LunarLanderContinuous-v3", "d-coach"): "thesis: > 200 from ~65 episodes; goal: oracle ≤ 5, "
                                             "person ≤ 20; ≥ 90% of tests > 200",
    ("KukaReach-v0", "d-coach"): "thesis: 3 of 4 targets almost perfect in 50 tests; goal: 4 of "
                                 "4 ≥ 90% success in every seed, the person ≥ 3 of 4 in the "
                                 "median seed",
}


def target(env: str, algorithm: str) -> str:
    """The thesis' number and our goal for `algorithm` on `env`, `-` where none is stated."""
    return TARGETS.get((env, algorithm), "-")
