//! What a replayed frame adds to the env's scene: the step's actions as arrows along the
//! scene's action axes (`iil_envs::scene::ActionAxis`) on the overlay layer — the executed
//! action wide on the axis, the agent's proposal thinner on one side of it, the teacher's
//! correction on the other, an arrow per corrected component — and the phase, episode, step
//! and actions as text.

use iil_envs::scene::{OVERLAY_LAYER, Rgba, Scene};
use iil_envs::{Action, Image};

use super::text::Painter;
use crate::records::{AppliedFeedback, EpisodeSummary, Phase, Transition};

/// The colour of the agent's proposed action (arrows and text).
pub const PROPOSED: Rgba = Rgba::rgb(60, 140, 255);
/// The colour of the executed action.
pub const EXECUTED: Rgba = Rgba::rgb(0, 190, 90);
/// The colour of the teacher's correction (or intervention) arrows: a colour no env draws.
pub const CORRECTION: Rgba = Rgba::rgb(255, 0, 255);

/// The text colour of the correction, lighter than its arrows so the two are told apart.
const CORRECTION_TEXT: [u8; 3] = [255, 120, 255];
const HEADLINE: [u8; 3] = [255, 255, 255];

/// Arrow widths in heights of the scene's view.
const WIDTH: f32 = 1.0 / 120.0;

/// What one frame of an episode shows.
pub(super) enum Note<'a> {
    /// The state before a step, with what was done at it, and the episode's steps.
    Step(&'a Transition, u64),
    /// The state after the episode's last step.
    End(&'a EpisodeSummary),
}

/// The frame of `scene` with `note`'s overlays, `size` pixels.
pub(super) fn frame(
    mut scene: Scene,
    note: &Note<'_>,
    size: (usize, usize),
    painter: &mut Painter,
) -> Image {
    if let Note::Step(t, _) = note {
        arrows(&mut scene, t);
    }
    let mut image = scene.raster(size.0, size.1);
    painter.panel(&mut image, &lines(note));
    image
}

/// The arrows of transition `t` on `scene`: the executed action's on its axes, the proposed
/// one's to their right and the correction's to their left (facing along each arrow), so that
/// arrows that agree still show apart.
fn arrows(scene: &mut Scene, t: &Transition) {
    let width = WIDTH * (scene.view.y1 - scene.view.y0);
    let executed = scene.action_arrows(&t.executed);
    let proposed = scene.action_arrows(&t.proposed);
    let corrected = correction_arrows(scene, t);
    let mut draw = |arrows: Vec<[[f32; 2]; 2]>, side: f32, color: Rgba, w: f32| {
        for [tail, head] in arrows {
            let (dx, dy) = (head[0] - tail[0], head[1] - tail[1]);
            let n = dx.hypot(dy);
            let off = side * 3.0 * width / n;
            let moved = |p: [f32; 2]| [p[0] - dy * off, p[1] + dx * off];
            scene.arrow(OVERLAY_LAYER, moved(tail), moved(head), color, w);
        }
    };
    let of = |arrows: Vec<(usize, [[f32; 2]; 2])>| arrows.into_iter().map(|(_, a)| a).collect();
    draw(of(executed), 0.0, EXECUTED, 1.6 * width);
    draw(of(proposed), -1.0, PROPOSED, width);
    draw(corrected, 1.0, CORRECTION, 1.6 * width);
}

/// The teacher's correction at `t` as arrows: for an action correction one per corrected
/// component (h of a box; a discrete space's chosen action), for an intervention the
/// teacher's action; none for a state correction (in feature space, shown as text).
fn correction_arrows(scene: &Scene, t: &Transition) -> Vec<[[f32; 2]; 2]> {
    let as_action = match &t.feedback {
        Some(AppliedFeedback::ActionCorrection { h, .. }) => match t.proposed {
            Action::Discrete(_) => h
                .first()
                .copied()
                .flatten()
                .filter(|k| *k >= 0.0)
                .map(|k| Action::Discrete(k as usize)),
            Action::Continuous(_) => Some(Action::Continuous(
                h.iter().map(|v| v.unwrap_or(0.0)).collect(),
            )),
        },
        Some(AppliedFeedback::Intervention { action, .. }) => Some(action.clone()),
        Some(AppliedFeedback::StateCorrection { .. }) | None => None,
    };
    as_action.map_or_else(Vec::new, |a| {
        scene
            .action_arrows(&a)
            .into_iter()
            .map(|(_, arrow)| arrow)
            .collect()
    })
}

/// The text of `note`: where in the run, then the actions and the feedback.
fn lines(note: &Note<'_>) -> Vec<(String, [u8; 3])> {
    let rgb = |c: Rgba| [c.0, c.1, c.2];
    match note {
        Note::Step(t, length) => {
            let mut lines = vec![
                (
                    format!("{}, step {}/{length}", place(t.phase, t.episode), t.step),
                    HEADLINE,
                ),
                (format!("proposed   {}", action(&t.proposed)), rgb(PROPOSED)),
                (format!("executed   {}", action(&t.executed)), rgb(EXECUTED)),
            ];
            if let Some(f) = &t.feedback {
                lines.push((feedback(f, &t.proposed), CORRECTION_TEXT));
            }
            lines
        }
        Note::End(s) => {
            let how = match (s.terminated, s.truncated) {
                (true, _) => "terminated",
                (false, true) => "truncated",
                (false, false) => "stopped",
            };
            vec![
                (
                    format!(
                        "{}, end: {how} after {} steps",
                        place(s.phase, s.episode),
                        s.length
                    ),
                    HEADLINE,
                ),
                (format!("return     {:.2}", s.episode_return), HEADLINE),
            ]
        }
    }
}

fn place(phase: Phase, episode: u64) -> String {
    format!("{} episode {episode}", phase.name())
}

/// An action as text: a discrete one's index, a box's values.
fn action(a: &Action) -> String {
    match a {
        Action::Discrete(k) => k.to_string(),
        Action::Continuous(v) => values(v.iter().map(|&x| Some(x))),
    }
}

/// `[+0.12, -1.00, -]`: `-` for a component without a value.
fn values(v: impl Iterator<Item = Option<f32>>) -> String {
    let parts: Vec<String> = v
        .map(|x| x.map_or("-".into(), |x| format!("{x:+.2}")))
        .collect();
    format!("[{}]", parts.join(", "))
}

fn feedback(f: &AppliedFeedback, proposed: &Action) -> String {
    match f {
        AppliedFeedback::ActionCorrection { h, .. } => match proposed {
            Action::Discrete(_) => {
                let k = h.first().copied().flatten();
                format!("correction {}", k.map_or("-".into(), |k| format!("{k:.0}")))
            }
            Action::Continuous(_) => format!("correction h {}", values(h.iter().copied())),
        },
        AppliedFeedback::StateCorrection { h, .. } => {
            format!("state correction h {}", values(h.iter().copied()))
        }
        AppliedFeedback::Intervention { action: a, .. } => format!("intervention {}", action(a)),
    }
}
