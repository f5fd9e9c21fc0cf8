//! `KukaReach-v0` / `KukaReachContinuous-v0`: the env itself (documented on [`KukaReach`]).

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::camera::Camera;
use super::chain::{DOF, Joints};
use super::convert::{point_from_na, point_to_na};
use super::feedback::KukaFeedback;
use super::ik::IkSolver;
use super::model::{self, ArmModel};
use super::options::{KukaExpert, KukaObservation, KukaReachOptions};
use super::render::Renderer;
use super::scene::{PHYSICS_DT, Scene, TARGET_POSITIONS};
use crate::feedback::FeedbackMap;
use crate::registry::Family;
use crate::{Action, Env, EnvError, EnvSpec, Observation, Options, Space, Step, episode_options};

/// Physics steps per env step: control period 12/240 = 0.05 s.
pub const CONTROL_SUBSTEPS: usize = 12;
/// Success: the end effector is closer than this to the target centre (m).
pub const SUCCESS_DISTANCE: f64 = 0.03;
/// Extra reward (negative) when the end effector leaves the workspace box.
pub const OUT_OF_BOX_PENALTY: f64 = 10.0;
/// The workspace box the end effector must stay in: [min, max] per axis (m).
pub const WORKSPACE: [[f64; 2]; 3] = [[0.25, 0.85], [-0.4, 0.4], [0.02, 0.65]];
/// The end effector's home position; episodes start near it.
pub const HOME: [f64; 3] = [0.55, 0.0, 0.35];
/// The posture IK starts from to find the home posture (elbow up, tool down).
const HOME_SEED: [f64; DOF] = [0.0, 0.6, 0.0, -1.3, 0.0, 1.2, 0.0];
/// Episode length limit.
pub const MAX_EPISODE_STEPS: usize = 100;

/// The default camera position (option `camera_eye`): behind and above the far edge of the
/// table on the +y side, looking back at the arm.
pub const CAMERA_EYE: [f32; 3] = [1.6, 0.6, 1.05];
/// The point the camera looks at.
pub const CAMERA_LOOK_AT: [f32; 3] = [0.38, 0.0, 0.28];
/// The camera's vertical field of view (degrees).
const CAMERA_FOV_Y: f32 = 44.0;

/// The side of the square picture a person watches through (`Env::scene`).
pub const VIEWER_SIZE: usize = 256;

/// The length of a full tip move's arrow in the viewer, m.
const MOVE_ARROW: f32 = 0.15;

/// The viewer's picture on the left, the agent's camera image at the right's top, in a view
/// box measured in viewer pixels; the action axes start at the tool tip in the viewer's
/// picture and point along the tip's moves (`KukaReach-v0`: −x, +x, −y, +y, −z, +z;
/// `KukaReachContinuous-v0`: +x, +y, +z).
fn viewer_scene(
    viewer: &Renderer,
    picture: crate::Image,
    observed: crate::Image,
    tip: Point3<f64>,
    continuous: bool,
) -> crate::scene::Scene {
    use crate::scene::{ActionAxis, Rgba, Scene as View, ViewBox};
    let side = VIEWER_SIZE as f32;
    let view = ViewBox {
        x0: 0.0,
        y0: 0.0,
        x1: 1.5 * side,
        y1: side,
    };
    let mut scene = View::new(view, Rgba::rgb(40, 40, 40));
    scene.picture(0, [0.0, 0.0], [side, side], picture);
    scene.picture(0, [side, side / 2.0], [side / 2.0, side / 2.0], observed);
    // A pixel's (column, row) in the picture, as a point of the view box (y up).
    let camera = viewer.camera();
    let seen = |p: Point3<f64>| {
        camera
            .project(point_from_na(&p))
            .map(|[col, row]| [col + 0.5, side - (row + 0.5)])
    };
    let axis = |axis: usize, sign: f32| {
        let mut to = tip;
        to[axis] += f64::from(sign * MOVE_ARROW);
        let (origin, direction) = match (seen(tip), seen(to)) {
            (Some(a), Some(b)) => (a, [b[0] - a[0], b[1] - a[1]]),
            (origin, _) => (origin.unwrap_or_default(), [0.0; 2]),
        };
        ActionAxis { origin, direction }
    };
    scene.actions = if continuous {
        (0..3).map(|i| axis(i, 1.0)).collect()
    } else {
        (0..6)
            .map(|a| axis(a / 2, if a % 2 == 0 { -1.0 } else { 1.0 }))
            .collect()
    };
    scene
}

/// The camera at `eye` looking at [`CAMERA_LOOK_AT`].
pub(super) fn camera(eye: [f32; 3], width: usize, height: usize) -> Camera {
    use rapier3d::math::Vector;
    Camera::new(
        Vector::from(eye),
        Vector::from(CAMERA_LOOK_AT),
        CAMERA_FOV_Y,
        width,
        height,
    )
}

/// The tool pointing straight down (its z axis along −z).
fn tool_down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI)
}

#[derive(Clone, Debug)]
struct Episode {
    options: KukaReachOptions,
    target: usize,
    steps: usize,
    done: bool,
}

/// A 7-DoF KUKA LBR iiwa 14 on a table must bring its tool tip to a green ball that sits at
/// one of four places (thesis 5.6, after kuka-reach-drl on PyBullet). The arm comes from
/// `data/kuka_iiwa/kuka_iiwa.urdf` through rapier3d-urdf as a rapier3d multibody; each joint
/// has a position motor; actions move the tool tip and inverse kinematics turns the move into
/// joint targets.
///
/// | | `KukaReach-v0` | `KukaReachContinuous-v0` |
/// |---|---|---|
/// | Action space | `Discrete(6)`: 0 −x, 1 +x, 2 −y, 3 +y, 4 −z, 5 +z, each `step` m | `Box(-1, 1, (3,))`: Cartesian velocity, tip move `a·step` per step (clipped to [−1, 1]) |
/// | Observation (default) | `Box(0, 255, (64, 64, 3), uint8)` camera image | same |
/// | Observation (`"observation": "vector"`) | `Box(13,)`: q1..q7 (rad), tip x, y, z, target x, y, z (m) | same |
///
/// - **Control**: each step, damped-least-squares IK (tool kept pointing down, joint limits
///   enforced, null-space pull to the home posture) maps "tip + move" to joint targets; the
///   motors (critically damped, acceleration based) track them for 12 physics steps of 1/240 s
///   (control period 0.05 s). The controller compensates gravity (links have gravity scale 0).
/// - **Camera**: 64×64 RGB (options `width`, `height`) from a fixed pose behind the table's far
///   edge that sees the table, the arm and all four target places; one ray per pixel against
///   the rapier colliders, flat colour per body, Lambert shading with one light, no noise.
/// - **Reward**: −‖tip − target‖ each step; leaving the workspace box adds −10.
/// - **Episode end**: terminated when ‖tip − target‖ < 0.03 m (success) or when the tip leaves
///   the workspace box x ∈ [0.25, 0.85], y ∈ [−0.4, 0.4], z ∈ [0.02, 0.65]; truncated after
///   100 steps. `Step::info`: `distance` and `target` (index 0..4) every step; `final_distance`
///   and `success` (0/1) on the last step — the thesis reports final distance per target —
///   and on every step under `max_episode_steps: null`, where the env cannot know its last.
/// - **Reset**: the target at one of the four places (x ∈ {0.45, 0.65}, y = ±0.2, on the
///   table) uniformly, or fixed by option `target`; the tip at home (0.55, 0, 0.35) plus
///   U(−0.05, 0.05) per axis (option `start_noise`), posture by IK, at rest.
/// - **State** (`state()`): q (7), q̇ (7), tip (3), target (3), target index.
/// - **Expert**: moves along the axis of largest remaining tip–target error (discrete: that
///   axis' action; continuous: that axis only, magnitude min(1, error/step)); with option
///   `expert: "descend_last"`, along the larger horizontal error while either exceeds half a
///   step, then down.
/// - **Feedback**: one key per direction — Left/Right −x/+x, Back/Forward −y/+y, Down/Up
///   −z/+z; the label is that direction's action (one-hot), or for the continuous variant a
///   Shift of that axis by ±e; Hold stops (continuous only). Table in [`super::feedback`].
/// - **Options**: `step` (0.02), `observation` ("image" | "vector"), `width`, `height` (64),
///   `target` (none), `start_noise` (0.05), `urdf` (path to another arm description),
///   `camera_eye`, `expert` ("largest_error" | "descend_last").
/// - **Solved**: mean return ≥ −7 (expert −5.6, random −41).
/// - **Versions**: v0, this port.
/// - **Difference from the reference (PyBullet)**: PyBullet renders triangle meshes with its
///   TinyRenderer; we render the URDF's primitive shapes by ray casting (same camera pose in
///   `benchmarks/kuka_render.py`). The bundled arm has the real kinematic chain (forward
///   kinematics equal to the DH parameters to 1e-9, tested; PyBullet's FK of its
///   `kuka_iiwa/model.urdf` agrees to 1e-7 m over 200 random postures) but primitive shapes. Motor
///   tracking: every discrete step, from rest or mid-motion, moves the tip within 2 mm of the
///   commanded 2 cm (measured worst ≈ 1 mm, tested).
#[derive(Clone)]
pub struct KukaReach {
    spec: EnvSpec,
    options: KukaReachOptions,
    model: Arc<ArmModel>,
    /// The scene as built; each reset starts from a copy of it.
    pristine: Arc<Scene>,
    scene: Scene,
    renderer: Option<Renderer>,
    /// The camera a person watches through ([`VIEWER_SIZE`]), made at the first picture.
    viewer: Option<Renderer>,
    ik: IkSolver,
    home: Joints,
    feedback: KukaFeedback,
    rng: Pcg64,
    episode: Option<Episode>,
}

/// The arm model of `options`: the bundled URDF or the file of option `urdf`.
fn load_model(options: &KukaReachOptions) -> Result<ArmModel, EnvError> {
    match &options.urdf {
        None => model::load(model::BUNDLED_URDF_NAME, model::BUNDLED_URDF),
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| EnvError::Model {
                file: path.clone(),
                message: format!("cannot read: {e}"),
            })?;
            model::load(path, &text)
        }
    }
}

impl Family for KukaReach {
    type Options = KukaReachOptions;

    fn spec(id: &'static str, options: &KukaReachOptions) -> Result<EnvSpec, EnvError> {
        let action_space = match id {
            "KukaReach-v0" => Space::Discrete { n: 6 },
            "KukaReachContinuous-v0" => Space::uniform_box(3, -1.0, 1.0),
            _ => return Err(EnvError::unknown_id(id)),
        };
        options.validate(id)?;
        // The vector observation is bounded by the arm's joint limits. Another URDF is read
        // here in either mode, so a file the env cannot use is refused with the options.
        let vector_obs = options.observation == KukaObservation::Vector;
        let model = (vector_obs || options.urdf.is_some())
            .then(|| load_model(options))
            .transpose()?;
        let observation_space = match model.filter(|_| vector_obs) {
            Some(model) => {
                let (lo, hi) = (model.chain.lower(), model.chain.upper());
                let mut low: Vec<f32> = lo.iter().map(|&v| v as f32).collect();
                let mut high: Vec<f32> = hi.iter().map(|&v| v as f32).collect();
                low.extend([-2.0; 6]);
                high.extend([2.0; 6]);
                Space::Box { low, high }
            }
            None => Space::Image {
                height: options.height,
                width: options.width,
            },
        };
        let mut state_names: Vec<&'static str> = vec![
            "q1", "q2", "q3", "q4", "q5", "q6", "q7", "dq1", "dq2", "dq3", "dq4", "dq5", "dq6",
            "dq7",
        ];
        state_names.extend([
            "tip_x",
            "tip_y",
            "tip_z",
            "target_x",
            "target_y",
            "target_z",
            "target_index",
        ]);
        Ok(EnvSpec {
            id,
            observation_space,
            action_space,
            max_episode_steps: Some(MAX_EPISODE_STEPS),
            solved_threshold: SOLVED_THRESHOLD,
            control_dt: CONTROL_SUBSTEPS as f64 * PHYSICS_DT,
            state_names,
            render_modes: &["rgb_array"],
        })
    }

    fn make(spec: EnvSpec, options: KukaReachOptions) -> Result<Box<dyn Env>, EnvError> {
        Ok(Box::new(Self::build(spec, options)?))
    }
}

impl KukaReach {
    /// The discrete (`continuous = false`) or continuous variant with `options`.
    pub fn new(continuous: bool, options: KukaReachOptions) -> Result<Self, EnvError> {
        let id = if continuous {
            "KukaReachContinuous-v0"
        } else {
            "KukaReach-v0"
        };
        Self::build(<Self as Family>::spec(id, &options)?, options)
    }

    /// The env of `spec` with the checked `options`: the arm, the scene, the home posture.
    fn build(spec: EnvSpec, options: KukaReachOptions) -> Result<Self, EnvError> {
        let model = load_model(&options)?;
        let file = options.urdf.as_deref().unwrap_or(model::BUNDLED_URDF_NAME);
        let scene = Scene::build(&model, file)?;
        let ik = IkSolver::default();
        let home_goal = Isometry3::from_parts(Translation3::from(Vector3::from(HOME)), tool_down());
        let seed = Joints::from(HOME_SEED);
        let home = ik.solve(&model.chain, &seed, &home_goal, &seed);
        let vector_obs = options.observation == KukaObservation::Vector;
        Ok(KukaReach {
            feedback: KukaFeedback {
                continuous: matches!(spec.action_space, Space::Box { .. }),
                has_features: vector_obs,
            },
            spec,
            renderer: (!vector_obs)
                .then(|| Renderer::new(camera(options.camera_eye, options.width, options.height))),
            viewer: None,
            options,
            model: Arc::new(model),
            pristine: Arc::new(scene.clone()),
            scene,
            ik,
            home,
            rng: Pcg64::seed_from_u64(0),
            episode: None,
        })
    }

    /// The tool tip position (m).
    pub fn tip(&self) -> Point3<f64> {
        point_to_na(self.scene.tip().translation)
    }

    /// The target centre (m).
    pub fn target(&self) -> Point3<f64> {
        let index = self.episode.as_ref().map_or(0, |e| e.target);
        Point3::from(TARGET_POSITIONS[index].map(f64::from))
    }

    /// The joint angles (rad).
    pub fn joints(&self) -> Joints {
        self.scene.joints()
    }

    /// The joint limits (lower, upper) of the arm (rad).
    pub fn joint_limits(&self) -> (Joints, Joints) {
        (*self.model.chain.lower(), *self.model.chain.upper())
    }

    /// The camera image of the current state, whatever the observation mode.
    pub fn render(&mut self) -> crate::Image {
        let renderer = self.renderer.get_or_insert_with(|| {
            Renderer::new(camera(
                self.options.camera_eye,
                self.options.width,
                self.options.height,
            ))
        });
        renderer.render(&self.scene)
    }

    /// The same image as [`KukaReach::render`], drawn without the cached background of fixed
    /// bodies (every collider cast every frame), for speed comparisons.
    pub fn render_one_pass(&mut self) -> crate::Image {
        self.render();
        self.renderer
            .as_ref()
            .expect("created by render")
            .render_all(&self.scene)
    }

    fn observe(&mut self) -> Observation {
        if self.options.observation == KukaObservation::Image {
            return Observation::Image(self.render());
        }
        let mut obs: Vec<f32> = self.scene.joints().iter().map(|&q| q as f32).collect();
        obs.extend(self.tip().iter().map(|&v| v as f32));
        obs.extend(self.target().iter().map(|&v| v as f32));
        Observation::Vector(obs)
    }

    /// The tip move (m) that `action` asks for.
    fn delta(&self, action: &Action, step: f64) -> Vector3<f64> {
        match action {
            Action::Discrete(a) => {
                let mut d = Vector3::zeros();
                d[a / 2] = if a % 2 == 0 { -step } else { step };
                d
            }
            Action::Continuous(a) => {
                Vector3::from_iterator(a.iter().map(|&v| v.clamp(-1.0, 1.0) as f64 * step))
            }
        }
    }
}

/// The solved threshold on the mean return: the expert averages −5.6 (29 steps, final
/// distance 0.025 m over 200 seeds), a uniform random policy −41.
pub const SOLVED_THRESHOLD: f64 = -7.0;

impl Env for KukaReach {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(
        &mut self,
        seed: Option<u64>,
        options: Option<&Options>,
    ) -> Result<Observation, EnvError> {
        let id = self.spec.id;
        let episode = episode_options(id, &self.options, options)?;
        self.options.check_episode(id, &episode)?;
        if let Some(seed) = seed {
            self.rng = Pcg64::seed_from_u64(seed);
        }
        let target = match episode.target {
            Some(t) => t,
            None => self.rng.random_range(0..TARGET_POSITIONS.len()),
        };
        let noise = episode.start_noise;
        let start = Vector3::from_fn(|i, _| {
            HOME[i]
                + if noise > 0.0 {
                    self.rng.random_range(-noise..=noise)
                } else {
                    0.0
                }
        });
        let goal = Isometry3::from_parts(Translation3::from(start), tool_down());
        let q = self
            .ik
            .solve(&self.model.chain, &self.home, &goal, &self.home);
        self.scene = (*self.pristine).clone();
        self.scene.set_target(point_from_na(&Point3::from(
            TARGET_POSITIONS[target].map(f64::from),
        )));
        self.scene.set_joints(&q);
        self.episode = Some(Episode {
            options: episode,
            target,
            steps: 0,
            done: false,
        });
        Ok(self.observe())
    }

    fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        self.spec.action_space.check_action(self.spec.id, action)?;
        let Some(episode) = self.episode.as_ref().filter(|e| !e.done) else {
            return Err(EnvError::needs_reset(self.spec.id));
        };
        let delta = self.delta(action, episode.options.step);
        let q = self.scene.joints();
        let tip = self.model.chain.forward(&q).translation.vector;
        let goal = Isometry3::from_parts(Translation3::from(tip + delta), tool_down());
        let q_target = self.ik.solve(&self.model.chain, &q, &goal, &self.home);
        self.scene.track(&q_target, CONTROL_SUBSTEPS);

        let tip = self.tip();
        let distance = (tip - self.target()).norm();
        let outside = (0..3).any(|i| tip[i] < WORKSPACE[i][0] || tip[i] > WORKSPACE[i][1]);
        let success = distance < SUCCESS_DISTANCE;
        let episode = self.episode.as_mut().expect("checked above");
        episode.steps += 1;
        let terminated = success || outside;
        let truncated = !terminated && self.spec.truncates_at(episode.steps);
        episode.done = terminated || truncated;
        let mut info = vec![("distance", distance), ("target", episode.target as f64)];
        // Without a limit of its own, any step may be the last one (a wrapper's limit ends the
        // episode), so the end figures come with every step.
        if episode.done || self.spec.max_episode_steps.is_none() {
            info.extend([
                ("final_distance", distance),
                ("success", f64::from(u8::from(success))),
            ]);
        }
        let reward = -distance - if outside { OUT_OF_BOX_PENALTY } else { 0.0 };
        Ok(Step {
            obs: self.observe(),
            reward,
            terminated,
            truncated,
            info,
        })
    }

    fn state(&self) -> Vec<f32> {
        let mut state: Vec<f32> = self.scene.joints().iter().map(|&v| v as f32).collect();
        state.extend(self.scene.joint_velocities().iter().map(|&v| v as f32));
        state.extend(self.tip().iter().map(|&v| v as f32));
        state.extend(self.target().iter().map(|&v| v as f32));
        state.push(self.episode.as_ref().map_or(0.0, |e| e.target as f32));
        state
    }

    fn expert(&self) -> Action {
        let error = self.target() - self.tip();
        let options = self.episode.as_ref().map_or(&self.options, |e| &e.options);
        let step = options.step;
        let axis = match options.expert {
            KukaExpert::LargestError => error.iamax(),
            KukaExpert::DescendLast => {
                let across = usize::from(error[1].abs() > error[0].abs());
                if error[across].abs() > step / 2.0 {
                    across
                } else {
                    2
                }
            }
        };
        if self.feedback.continuous {
            let mut a = vec![0.0f32; 3];
            a[axis] = (error[axis] / step).clamp(-1.0, 1.0) as f32;
            Action::Continuous(a)
        } else {
            Action::Discrete(2 * axis + usize::from(error[axis] > 0.0))
        }
    }

    fn feedback(&self) -> &dyn FeedbackMap {
        &self.feedback
    }

    fn boxed_clone(&self) -> Box<dyn Env> {
        Box::new(self.clone())
    }

    /// The viewer's picture, with the agent's camera image beside it at twice its size.
    fn scene(&mut self) -> Option<crate::scene::Scene> {
        let eye = self.options.camera_eye;
        let observed = KukaReach::render(self);
        let (tip, continuous) = (self.tip(), self.feedback.continuous);
        let viewer = self
            .viewer
            .get_or_insert_with(|| Renderer::new(camera(eye, VIEWER_SIZE, VIEWER_SIZE)));
        let picture = viewer.render(&self.scene);
        Some(viewer_scene(viewer, picture, observed, tip, continuous))
    }

    fn frame_size(&self) -> (usize, usize) {
        (VIEWER_SIZE + VIEWER_SIZE / 2, VIEWER_SIZE)
    }
}
