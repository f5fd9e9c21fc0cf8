use super::*;

/// Four standard deviations of a binomial proportion over `n` trials.
fn tolerance(p: f64, n: usize) -> f64 {
    4.0 * (p * (1.0 - p) / n as f64).sqrt()
}

fn person(model: PersonModel, seed: u64) -> Person {
    Person::new(model, seed).unwrap()
}

#[test]
fn measured_feedback_frequency_matches_constant_p() {
    for p0 in [0.1, 0.6, 0.95] {
        let mut p = person(
            PersonModel {
                p0,
                ..PersonModel::default()
            },
            1,
        );
        let n = 40_000;
        let given = (0..n)
            .filter(|&t| {
                p.decide(t as u64, View::Difference(vec![1.0, -1.0]))
                    .is_some()
            })
            .count();
        let rate = given as f64 / n as f64;
        assert!(
            (rate - p0).abs() < tolerance(p0, n),
            "p0 {p0}: measured {rate}"
        );
    }
}

#[test]
fn measured_feedback_frequency_follows_the_decay() {
    let model = PersonModel {
        p0: 0.6,
        decay: 3e-4,
        ..PersonModel::default()
    };
    let mut p = person(model.clone(), 2);
    let window = 2000u64;
    let mut counts = vec![0usize; 5];
    for t in 0..5 * window {
        if p.decide(t, View::Difference(vec![0.5])).is_some() {
            counts[(t / window) as usize] += 1;
        }
    }
    for (w, &count) in counts.iter().enumerate() {
        let expected: f64 = (w as u64 * window..(w as u64 + 1) * window)
            .map(|t| model.feedback_probability(t))
            .sum::<f64>()
            / window as f64;
        let rate = count as f64 / window as f64;
        assert!(
            (rate - expected).abs() < tolerance(expected, window as usize),
            "window {w}: measured {rate}, p(t) mean {expected}"
        );
    }
    assert!(counts[0] > 2 * counts[4], "{counts:?}");
}

#[test]
fn dead_zone_silences_small_differences_per_component() {
    let model = PersonModel {
        dead_zone: 0.1,
        ..PersonModel::default()
    };
    let mut p = person(model, 3);
    assert_eq!(p.decide(0, View::Difference(vec![0.05, -0.1])), None);
    assert_eq!(
        p.decide(1, View::Difference(vec![0.05, -0.3])),
        Some(Signal::Signs(vec![0.0, -1.0]))
    );
    assert_eq!(
        p.decide(2, View::Difference(vec![2.0, 0.11])),
        Some(Signal::Signs(vec![1.0, 1.0]))
    );
    let agree = View::Discrete {
        desired: 1,
        proposed: 1,
        n: 2,
    };
    assert_eq!(p.decide(3, agree), None);
}

#[test]
fn error_rate_flips_each_component_with_probability_epsilon() {
    let e = 0.2;
    let mut p = person(
        PersonModel {
            error_rate: e,
            ..PersonModel::default()
        },
        4,
    );
    let n = 20_000;
    let mut flipped = [0usize; 3];
    for t in 0..n {
        let Some(Signal::Signs(h)) = p.decide(t as u64, View::Difference(vec![1.0, -1.0, 0.0]))
        else {
            panic!("p = 1 always answers");
        };
        flipped[0] += (h[0] == -1.0) as usize;
        flipped[1] += (h[1] == 1.0) as usize;
        flipped[2] += (h[2] != 0.0) as usize;
    }
    for (i, &f) in flipped[..2].iter().enumerate() {
        let rate = f as f64 / n as f64;
        assert!((rate - e).abs() < tolerance(e, n), "component {i}: {rate}");
    }
    assert_eq!(flipped[2], 0, "a component inside the dead zone stays 0");
    // Independent components: both flipped about e² of the time, not e.
}

#[test]
fn discrete_errors_pick_a_wrong_action_uniformly() {
    let e = 0.3;
    let mut p = person(
        PersonModel {
            error_rate: e,
            ..PersonModel::default()
        },
        5,
    );
    let n = 30_000;
    let mut counts = [0usize; 4];
    for t in 0..n {
        let view = View::Discrete {
            desired: 2,
            proposed: 0,
            n: 4,
        };
        let Some(Signal::Discrete(a)) = p.decide(t as u64, view) else {
            panic!("p = 1 and a disagreement always answer");
        };
        counts[a] += 1;
    }
    let wrong = (n - counts[2]) as f64 / n as f64;
    assert!((wrong - e).abs() < tolerance(e, n), "wrong rate {wrong}");
    for a in [0, 1, 3] {
        let share = counts[a] as f64 / n as f64;
        assert!(
            (share - e / 3.0).abs() < tolerance(e / 3.0, n),
            "action {a}: {share}"
        );
    }
}

#[test]
fn delay_shifts_the_signal_by_exactly_d_steps() {
    for d in [0usize, 1, 10] {
        let mut p = person(
            PersonModel {
                delay: d,
                ..PersonModel::default()
            },
            6,
        );
        // A pseudo-random sign pattern so a shift by any other amount would not match.
        let view = |t: usize| View::Difference(vec![if (t * 7919 % 13) < 6 { 1.0 } else { -1.0 }]);
        for episode in 0..2 {
            p.new_episode();
            for t in 0..100 {
                let got = p.decide((episode * 100 + t) as u64, view(t));
                let want = (t >= d).then(|| ideal_signal(&view(t - d), 0.0).unwrap());
                assert_eq!(got, want, "delay {d}, episode {episode}, step {t}");
            }
        }
    }
}

#[test]
fn presses_last_exactly_m_steps() {
    let m = 4;
    let mut p = person(
        PersonModel {
            press_steps: m,
            ..PersonModel::default()
        },
        7,
    );
    // The view changes every step; a press keeps its first signal for m steps.
    let view = |t: usize| View::Difference(vec![if t.is_multiple_of(3) { 1.0 } else { -1.0 }]);
    for t in 0..40 {
        let press_start = t - t % m;
        let want = ideal_signal(&view(press_start), 0.0);
        assert_eq!(p.decide(t as u64, view(t)), want, "step {t}");
    }
    // With p < 1 every press still lasts m steps: runs of feedback are multiples of m.
    let model = PersonModel {
        p0: 0.2,
        press_steps: m,
        ..PersonModel::default()
    };
    let mut p = person(model, 8);
    let given: Vec<bool> = (0..5000)
        .map(|t| p.decide(t, View::Difference(vec![1.0])).is_some())
        .collect();
    let runs: Vec<usize> = given
        .split(|&g| !g)
        .map(<[bool]>::len)
        .filter(|&len| len > 0)
        .collect();
    assert!(runs.len() > 100);
    let last_run_cut = given.last() == Some(&true);
    let complete = &runs[..runs.len() - last_run_cut as usize];
    assert!(complete.iter().all(|len| len % m == 0), "{runs:?}");
}

#[test]
fn a_new_episode_releases_the_held_key() {
    let mut p = person(
        PersonModel {
            press_steps: 10,
            delay: 2,
            ..PersonModel::default()
        },
        9,
    );
    for t in 0..3 {
        p.decide(t, View::Difference(vec![1.0]));
    }
    p.new_episode();
    assert_eq!(p.decide(3, View::Difference(vec![1.0])), None);
}

#[test]
fn same_seed_same_decisions() {
    let run = |seed| {
        let mut p = person(PersonModel::person(), seed);
        (0..500)
            .map(|t| p.decide(t, View::Difference(vec![0.3, -0.4])))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(11), run(11));
    assert_ne!(run(11), run(12));
}

#[test]
fn invalid_models_are_refused() {
    let model = PersonModel {
        error_rate: 2.0,
        ..PersonModel::default()
    };
    assert_eq!(Person::new(model, 0).unwrap_err().key, "error_rate");
}

#[test]
fn a_late_person_still_reacts_to_the_last_steps_after_the_episode_ended() {
    let model = PersonModel {
        delay: 2,
        ..PersonModel::default()
    };
    let mut p = person(model.clone(), 4);
    assert_eq!(p.decide(0, View::Difference(vec![1.0])), None);
    assert_eq!(p.decide(1, View::Difference(vec![-1.0])), None);
    // The episode ended after step 1; the next two ticks answer about steps 0 and 1.
    assert_eq!(p.decide_after_end(2), Some(Signal::Signs(vec![1.0])));
    assert_eq!(p.decide_after_end(3), Some(Signal::Signs(vec![-1.0])));
    assert_eq!(p.decide_after_end(4), None);
    // A person without delay has nothing left to say.
    let mut now = person(PersonModel::default(), 4);
    assert!(now.decide(0, View::Difference(vec![1.0])).is_some());
    assert_eq!(now.decide_after_end(1), None);
}
