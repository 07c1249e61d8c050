//! Rollout logging to MCAP (Foxglove well-known schemas and ROS 2 messages, JSON encoding).
//!
//! [`McapRolloutWriter`] writes episodes of a [`ReachEnv`] to an MCAP file that Foxglove
//! opens as is: every channel has `message_encoding = "json"` and a hand-written JSON
//! Schema (schema encoding `"jsonschema"`). The channels are listed in [`CHANNELS`]:
//!
//! | topic                | schema                       | when                               |
//! |----------------------|------------------------------|------------------------------------|
//! | `/robot_description` | `std_msgs/msg/String`        | once, with the first `/scene`      |
//! | `/scene`             | `foxglove.SceneUpdate`       | once per episode, at its start     |
//! | `/arm`               | `foxglove.SceneUpdate`       | once per step                      |
//! | `/tf`                | `foxglove.FrameTransforms`   | once per step                      |
//! | `/ee`                | `foxglove.PoseInFrame`       | once per step                      |
//! | `/joint_states`      | `sensor_msgs/msg/JointState` | once per step                      |
//! | `/step`              | `silp.Step`                  | once per step                      |
//! | `/episode`           | `silp.Episode`               | once per episode, at its end       |
//!
//! The arm can be drawn two ways. `/robot_description` carries the robot's URDF in standard
//! geometry ([`silp_kin::RobotModel::display_urdf`]); Foxglove's 3D panel loads a
//! `std_msgs/String` topic of that name as a URDF layer, and `/tf` places each of its links:
//! one transform per link from its parent link (the URDF joint's origin turned by the joint
//! angle), and `base` → the URDF's root link (identity). `/joint_states` has the layout of
//! ROS 2's `sensor_msgs/msg/JointState` (the six angles, URDF names). `/arm` draws the same
//! shapes as scene primitives, red on a step that collided.
//!
//! All geometry is in the robot base frame, frame id `"base"`. Per-step messages show the
//! state after the step: `/arm` draws the shapes of [`crate::ArmCollision::placed_shapes`]
//! (capsules as a cylinder and two spheres), red on a step that collided (the arm drawn
//! is where the env put it back or recovered to); `/ee` is the TCP position with the TCP
//! frame's orientation from forward kinematics (gripper down, tool z ↦ −z, turned by
//! the shoulder pan).
//!
//! Time is synthetic: a clock of [`TICK_NS`] (0.1 s) ticks starting at 0. An episode's
//! `/scene` is logged one tick after the previous episode's last step (tick 0 for the
//! first), step `k` (1-based) of that episode `k` ticks after its `/scene`, and its
//! `/episode` at the tick of its last step. Log time, publish time and the `timestamp`
//! fields all carry this clock.
//!
//! ```no_run
//! use silp_env::{mcap_log::McapRolloutWriter, EnvConfig, ReachEnv};
//! let mut env = ReachEnv::new(EnvConfig::default(), 0)?;
//! let mut log = McapRolloutWriter::create("rollout.mcap")?;
//! env.reset(None)?;
//! log.begin_episode(&env)?;
//! while !env.is_done() {
//!     let a = [0.1, 0.0, -0.1];
//!     let info = env.step(&a)?;
//!     log.log_step(&env, &info)?; // writes /episode when the step ends it
//! }
//! let stats = log.finish()?;
//! assert_eq!(stats.episodes, 1);
//! # Ok::<(), silp_env::EnvError>(())
//! ```

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::Serialize;
use serde_json::Value;
use silp_kin::full_joints;

use crate::collision::PlacedShape;
use crate::env::{ReachEnv, StepInfo};
use crate::error::{EnvError, Result};
use crate::workspace::Aabb;

/// Length of one tick of the synthetic log clock (0.1 s), in nanoseconds.
pub const TICK_NS: u64 = 100_000_000;
/// Frame id of every pose and entity: the robot base frame.
pub const FRAME_ID: &str = "base";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Margin (m) by which the drawn table extends past the workspace footprint.
pub const TABLE_MARGIN: f64 = 0.2;
/// Thickness (m) of the drawn table slab; its top face is the plane z = 0.
pub const TABLE_THICKNESS: f64 = 0.02;

/// Topic of the robot's URDF (once per file).
pub const TOPIC_ROBOT_DESCRIPTION: &str = "/robot_description";
/// Topic of the per-step link frames.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the per-episode scene (table, obstacle, goal, start, workspace).
pub const TOPIC_SCENE: &str = "/scene";
/// Topic of the per-step arm collision shapes.
pub const TOPIC_ARM: &str = "/arm";
/// Topic of the per-step TCP pose.
pub const TOPIC_EE: &str = "/ee";
/// Topic of the per-step six joint angles.
pub const TOPIC_JOINT_STATES: &str = "/joint_states";
/// Topic of the per-step transition record.
pub const TOPIC_STEP: &str = "/step";
/// Topic of the per-episode summary.
pub const TOPIC_EPISODE: &str = "/episode";

/// Every channel written, as `(topic, schema name)`, in channel-id order.
pub const CHANNELS: [(&str, &str); 8] = [
    (TOPIC_ROBOT_DESCRIPTION, "std_msgs/msg/String"),
    (TOPIC_SCENE, "foxglove.SceneUpdate"),
    (TOPIC_ARM, "foxglove.SceneUpdate"),
    (TOPIC_TF, "foxglove.FrameTransforms"),
    (TOPIC_EE, "foxglove.PoseInFrame"),
    (TOPIC_JOINT_STATES, "sensor_msgs/msg/JointState"),
    (TOPIC_STEP, "silp.Step"),
    (TOPIC_EPISODE, "silp.Episode"),
];

/// The most episodes one recording holds (the paper's test set is 1000).
pub const MAX_ROLLOUT_EPISODES: u64 = 1_000_000;

/// Checks a requested episode count against [`MAX_ROLLOUT_EPISODES`], before any file is made.
pub fn check_rollout_episodes(episodes: u64) -> Result<()> {
    if episodes > MAX_ROLLOUT_EPISODES {
        return Err(EnvError::InvalidConfig {
            field: "episodes",
            value: episodes.to_string(),
            reason: "must be at most MAX_ROLLOUT_EPISODES (1 000 000)",
        });
    }
    Ok(())
}

/// What a [`McapRolloutWriter`] has written so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RolloutStats {
    /// Episodes closed (one `/scene` and one `/episode` message each).
    pub episodes: u64,
    /// Steps logged (one message each on `/arm`, `/tf`, `/ee`, `/joint_states`, `/step`).
    pub steps: u64,
    /// Closed episodes whose last step reached the goal.
    pub successes: u64,
    /// Steps that collided.
    pub collisions: u64,
    /// Messages written, all channels together.
    pub messages: u64,
}

/// Running totals of the open episode.
#[derive(Clone, Copy, Debug)]
struct OpenEpisode {
    index: u64,
    steps: u64,
    collisions: u64,
    ret: f64,
    success: bool,
    goal: [f64; 3],
}

/// Channel ids, indexed like [`CHANNELS`].
#[derive(Clone, Copy, Debug)]
struct Ids {
    description: u16,
    scene: u16,
    arm: u16,
    tf: u16,
    ee: u16,
    joints: u16,
    step: u16,
    episode: u16,
}

/// Removes a temporary file when dropped, unless kept.
struct TmpFile(Option<PathBuf>);

impl TmpFile {
    fn keep(mut self) {
        self.0 = None;
    }
}

impl Drop for TmpFile {
    fn drop(&mut self) {
        if let Some(p) = self.0.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

impl Drop for McapRolloutWriter {
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            drop(w); // mcap's writer closes its file on drop, ignoring errors
            let _ = std::fs::remove_file(&self.tmp_path);
        }
    }
}

/// Writes rollouts of a [`ReachEnv`] to an MCAP file; see the [module docs](self) for
/// the channels. Log time is a synthetic clock advancing 0.1 s ([`TICK_NS`]) per step,
/// plus one tick between episodes for the next `/scene`.
///
/// Every failure is an [`EnvError::Output`] naming the file; nothing panics. The file is
/// written under a temporary name beside the requested one and renamed to it only by
/// [`Self::finish`], after the summary section (schemas, channels, statistics, chunk
/// indexes) and the footer: the requested path holds a complete file or whatever it held
/// before, never a partial one. A writer dropped without `finish` (an error, a panic
/// unwinding) removes its temporary file.
pub struct McapRolloutWriter {
    path: String,
    final_path: PathBuf,
    tmp_path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    ids: Ids,
    sequence: u32,
    /// Tick of the last message written, `None` before the first.
    tick: Option<u64>,
    open: Option<OpenEpisode>,
    next_episode: u64,
    stats: RolloutStats,
}

impl std::fmt::Debug for McapRolloutWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRolloutWriter")
            .field("path", &self.path)
            .field("open", &self.writer.is_some())
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn output_error(path: &str, message: impl std::fmt::Display) -> EnvError {
    EnvError::Output {
        path: path.to_string(),
        message: message.to_string(),
    }
}

impl McapRolloutWriter {
    /// Creates (or truncates) `path` and writes the header, the schemas and the channels.
    /// Errors with [`EnvError::Output`] naming the path if the file cannot be created.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let path_ref = path.as_ref();
        let path = path_ref.display().to_string();
        let name = path_ref
            .file_name()
            .ok_or_else(|| output_error(&path, "not a file name"))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".partial-{}", std::process::id()));
        let tmp_path = path_ref.with_file_name(tmp_name);
        let file = File::create(&tmp_path).map_err(|e| output_error(&path, e))?;
        let guard = TmpFile(Some(tmp_path.clone()));
        let options = mcap::WriteOptions::new()
            .library(format!(
                "silp-env/{} {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .compression_threads(0);
        let mut writer = options
            .create(BufWriter::new(file))
            .map_err(|e| output_error(&path, e))?;
        let mut channel = |topic: &str, name: &str, schema: Value| -> Result<u16> {
            let data = serde_json::to_vec(&schema).map_err(|e| output_error(&path, e))?;
            let schema_id = writer
                .add_schema(name, SCHEMA_ENCODING, &data)
                .map_err(|e| output_error(&path, e))?;
            writer
                .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
                .map_err(|e| output_error(&path, e))
        };
        let ids = Ids {
            description: channel(CHANNELS[0].0, CHANNELS[0].1, schema::string())?,
            scene: channel(CHANNELS[1].0, CHANNELS[1].1, schema::scene_update())?,
            arm: channel(CHANNELS[2].0, CHANNELS[2].1, schema::scene_update())?,
            tf: channel(CHANNELS[3].0, CHANNELS[3].1, schema::frame_transforms())?,
            ee: channel(CHANNELS[4].0, CHANNELS[4].1, schema::pose_in_frame())?,
            joints: channel(CHANNELS[5].0, CHANNELS[5].1, schema::joint_state())?,
            step: channel(CHANNELS[6].0, CHANNELS[6].1, schema::step())?,
            episode: channel(CHANNELS[7].0, CHANNELS[7].1, schema::episode())?,
        };
        log::debug!("mcap rollout: writing {path}");
        guard.keep();
        Ok(Self {
            path,
            final_path: path_ref.to_path_buf(),
            tmp_path,
            writer: Some(writer),
            ids,
            sequence: 0,
            tick: None,
            open: None,
            next_episode: 0,
            stats: RolloutStats::default(),
        })
    }

    /// The file being written.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// What has been written so far.
    pub fn stats(&self) -> RolloutStats {
        self.stats
    }

    /// Writes an MCAP metadata record `name` with string `entries` (e.g. task and seed).
    pub fn write_metadata(&mut self, name: &str, entries: &BTreeMap<String, String>) -> Result<()> {
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| output_error(&self.path, "the writer is finished"))?;
        writer
            .write_metadata(&Metadata {
                name: name.to_string(),
                metadata: entries.clone(),
            })
            .map_err(|e| output_error(&self.path, e))
    }

    /// Starts logging the episode `env` has just been reset to: writes its `/scene` (and,
    /// for the file's first episode, `/robot_description` with `env`'s robot) and returns
    /// the episode's index (0, 1, ...). An episode still open is closed first, as by
    /// [`Self::end_episode`]. Errors if `env` was never reset.
    pub fn begin_episode(&mut self, env: &ReachEnv) -> Result<u64> {
        let ep = *env
            .episode()
            .ok_or_else(|| output_error(&self.path, "begin_episode: the env was never reset"))?;
        self.end_episode()?;
        let tick = self.tick.map_or(0, |t| t + 1);
        let index = self.next_episode;
        if index == 0 {
            let urdf = env.robot().display_urdf();
            self.emit(self.ids.description, tick, &RosString { data: &urdf })?;
        }
        let cfg = env.config();
        let metadata = vec![
            KeyValue {
                key: "task",
                value: cfg.task.to_string(),
            },
            KeyValue {
                key: "episode",
                value: index.to_string(),
            },
        ];
        let ws = &cfg.workspace;
        let table = Aabb {
            min: [
                ws.min[0] - TABLE_MARGIN,
                ws.min[1] - TABLE_MARGIN,
                -TABLE_THICKNESS,
            ],
            max: [ws.max[0] + TABLE_MARGIN, ws.max[1] + TABLE_MARGIN, 0.0],
        };
        let goal_d = 2.0 * cfg.reward.success_radius;
        let entity = |id, cubes, spheres, lines| Entity {
            metadata: metadata.clone(),
            cubes,
            spheres,
            lines,
            ..Entity::new(tick, id)
        };
        let update = SceneUpdate {
            deletions: [],
            entities: vec![
                entity(
                    "table",
                    vec![Primitive::aabb(&table, TABLE_COLOR)],
                    vec![],
                    vec![],
                ),
                entity(
                    "obstacle",
                    vec![Primitive::aabb(&ep.obstacle, OBSTACLE_COLOR)],
                    vec![],
                    vec![],
                ),
                entity(
                    "goal",
                    vec![],
                    vec![Primitive::sphere(&ep.goal, goal_d, GOAL_COLOR)],
                    vec![],
                ),
                entity(
                    "start",
                    vec![],
                    vec![Primitive::sphere(&ep.start_ee, START_DIAMETER, START_COLOR)],
                    vec![],
                ),
                entity(
                    "workspace",
                    vec![],
                    vec![],
                    vec![Line::box_edges(ws, WORKSPACE_COLOR)],
                ),
            ],
        };
        self.emit(self.ids.scene, tick, &update)?;
        self.next_episode += 1;
        self.open = Some(OpenEpisode {
            index,
            steps: 0,
            collisions: 0,
            ret: 0.0,
            success: false,
            goal: ep.goal,
        });
        Ok(index)
    }

    /// Logs one step of the open episode: `info` is what [`ReachEnv::step`] returned (its
    /// `action`, the one the step executed, is the logged action) and `env` the state
    /// after it. Writes
    /// `/arm`, `/tf`, `/ee`, `/joint_states` and `/step`; when `info` ends the episode
    /// (terminated or truncated) also `/episode`. Errors if no episode is open.
    pub fn log_step(&mut self, env: &ReachEnv, info: &StepInfo) -> Result<()> {
        let mut open = self.open.ok_or_else(|| {
            output_error(&self.path, "log_step: no open episode (call begin_episode)")
        })?;
        let tick = self.tick.map_or(0, |t| t + 1);
        if info.scene_moved {
            if let Some(scene) = env.scene() {
                self.emit_moving_scene(tick, env, open.index, &scene.obstacle, &scene.goal)?;
                open.goal = scene.goal;
            }
        }
        let joints = env.joints();
        let ee = env.ee();
        let q6 = full_joints(&joints);
        open.steps += 1;
        open.collisions += u64::from(info.collided);
        open.ret += info.reward;
        open.success = info.success;

        let color = if info.collided {
            ARM_COLLIDED_COLOR
        } else {
            ARM_COLOR
        };
        let mut arm = Entity::new(tick, "arm");
        for shape in env.arm().placed_shapes(&joints) {
            match shape {
                PlacedShape::Capsule { a, b, radius } => arm.push_capsule(&a, &b, radius, color),
                PlacedShape::Cuboid { pose, half } => {
                    let t = pose.translation.vector;
                    arm.cubes.push(Primitive {
                        pose: Pose::new(&[t.x, t.y, t.z], &pose.rotation),
                        size: Vec3::from(&[2.0 * half[0], 2.0 * half[1], 2.0 * half[2]]),
                        color,
                    });
                }
            }
        }
        self.emit(
            self.ids.arm,
            tick,
            &SceneUpdate {
                deletions: [],
                entities: vec![arm],
            },
        )?;

        let robot = env.robot();
        let links = robot.link_names();
        let local = robot.link_transforms(&q6);
        let mut transforms = Vec::with_capacity(links.len());
        transforms.push(FrameTransform::new(tick, FRAME_ID, &links[0], &local[0]));
        for k in 1..links.len() {
            transforms.push(FrameTransform::new(
                tick,
                &links[k - 1],
                &links[k],
                &local[k],
            ));
        }
        self.emit(self.ids.tf, tick, &FrameTransforms { transforms })?;

        // The TCP frame is the product of the link transforms /tf just carried.
        let rot = local
            .get(..=robot.tcp_index())
            .map_or_else(gripper_down, |chain| {
                chain
                    .iter()
                    .fold(Isometry3::identity(), |acc, t| acc * t)
                    .rotation
            });
        let pose = PoseInFrame {
            timestamp: Time::at(tick),
            frame_id: FRAME_ID,
            pose: Pose::new(&ee, &rot),
        };
        self.emit(self.ids.ee, tick, &pose)?;

        let js = JointState {
            header: Header {
                stamp: RosTime::at(tick),
                frame_id: "",
            },
            name: robot.joint_names(),
            position: q6,
            velocity: [],
            effort: [],
        };
        self.emit(self.ids.joints, tick, &js)?;

        let step = StepRecord {
            episode: open.index,
            step: open.steps,
            reward: info.reward,
            collided: info.collided,
            success: info.success,
            terminated: info.terminated,
            truncated: info.truncated,
            action: info.action,
            ee,
            goal: open.goal,
        };
        self.emit(self.ids.step, tick, &step)?;
        self.stats.steps += 1;
        self.stats.collisions += u64::from(info.collided);
        self.open = Some(open);
        if info.terminated || info.truncated {
            self.end_episode()?;
        }
        Ok(())
    }

    /// Re-sends the `obstacle` and `goal` entities of `/scene` after a dynamic scenario
    /// moved them (same ids, so viewers replace them).
    fn emit_moving_scene(
        &mut self,
        tick: u64,
        env: &ReachEnv,
        episode: u64,
        obstacle: &Aabb,
        goal: &[f64; 3],
    ) -> Result<()> {
        let metadata = vec![
            KeyValue {
                key: "task",
                value: env.config().task.to_string(),
            },
            KeyValue {
                key: "episode",
                value: episode.to_string(),
            },
            KeyValue {
                key: "scenario",
                value: env.config().scenario.kind.to_string(),
            },
        ];
        let goal_d = 2.0 * env.config().reward.success_radius;
        let update = SceneUpdate {
            deletions: [],
            entities: vec![
                Entity {
                    metadata: metadata.clone(),
                    cubes: vec![Primitive::aabb(obstacle, OBSTACLE_COLOR)],
                    ..Entity::new(tick, "obstacle")
                },
                Entity {
                    metadata,
                    spheres: vec![Primitive::sphere(goal, goal_d, GOAL_COLOR)],
                    ..Entity::new(tick, "goal")
                },
            ],
        };
        self.emit(self.ids.scene, tick, &update)
    }

    /// Closes the open episode, writing its `/episode` summary at the tick of its last
    /// step. Does nothing when no episode is open (e.g. [`Self::log_step`] already closed
    /// it). Use it to stop an episode early.
    pub fn end_episode(&mut self) -> Result<()> {
        let Some(open) = self.open.take() else {
            return Ok(());
        };
        let tick = self.tick.unwrap_or(0);
        let record = EpisodeRecord {
            episode: open.index,
            steps: open.steps,
            success: open.success,
            collisions: open.collisions,
            ret: open.ret,
        };
        self.emit(self.ids.episode, tick, &record)?;
        self.stats.episodes += 1;
        self.stats.successes += u64::from(open.success);
        Ok(())
    }

    /// Closes any open episode, writes the summary section and footer, and flushes the
    /// file. Returns what was written.
    pub fn finish(mut self) -> Result<RolloutStats> {
        self.end_episode()?;
        let mut writer = self
            .writer
            .take()
            .ok_or_else(|| output_error(&self.path, "the writer is finished"))?;
        writer.finish().map_err(|e| output_error(&self.path, e))?;
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| output_error(&self.path, e.error()))?;
        file.sync_all().map_err(|e| output_error(&self.path, e))?;
        drop(file);
        std::fs::rename(&self.tmp_path, &self.final_path)
            .map_err(|e| output_error(&self.path, e))?;
        log::debug!("mcap rollout: closed {} ({:?})", self.path, self.stats);
        Ok(self.stats)
    }

    /// Writes `msg` as JSON on `channel` at `tick` and advances the clock to it.
    fn emit(&mut self, channel: u16, tick: u64, msg: &impl Serialize) -> Result<()> {
        let data = serde_json::to_vec(msg).map_err(|e| output_error(&self.path, e))?;
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| output_error(&self.path, "the writer is finished"))?;
        let time = tick.saturating_mul(TICK_NS);
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: time,
            publish_time: time,
        };
        writer
            .write_to_known_channel(&header, &data)
            .map_err(|e| output_error(&self.path, e))?;
        self.sequence = self.sequence.wrapping_add(1);
        self.tick = Some(tick);
        self.stats.messages += 1;
        Ok(())
    }
}

const TABLE_COLOR: Color = Color {
    r: 0.55,
    g: 0.45,
    b: 0.35,
    a: 1.0,
};
const OBSTACLE_COLOR: Color = Color {
    r: 0.2,
    g: 0.4,
    b: 0.9,
    a: 0.9,
};
const GOAL_COLOR: Color = Color {
    r: 0.1,
    g: 0.9,
    b: 0.2,
    a: 0.6,
};
const START_COLOR: Color = Color {
    r: 1.0,
    g: 0.85,
    b: 0.1,
    a: 0.9,
};
const START_DIAMETER: f64 = 0.03;
const WORKSPACE_COLOR: Color = Color {
    r: 0.6,
    g: 0.6,
    b: 0.6,
    a: 1.0,
};
/// The arm's colour, the one the display URDF gives it.
const ARM_COLOR: Color = Color {
    r: silp_kin::DISPLAY_RGBA[0],
    g: silp_kin::DISPLAY_RGBA[1],
    b: silp_kin::DISPLAY_RGBA[2],
    a: silp_kin::DISPLAY_RGBA[3],
};
const ARM_COLLIDED_COLOR: Color = Color {
    r: 0.9,
    g: 0.15,
    b: 0.1,
    a: 0.9,
};

/// The TCP orientation with the gripper down and no yaw: 180° about x (z ↦ −z).
fn gripper_down() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
}

// Message types. Field names and nesting are those of the Foxglove schemas
// (foxglove-sdk `schemas/jsonschema`) and of the `silp.*` schemas in [`schema`].

/// `time` / `duration`: `{sec, nsec}`.
#[derive(Clone, Copy, Debug, Serialize)]
struct Time {
    sec: u64,
    nsec: u64,
}

impl Time {
    fn at(tick: u64) -> Self {
        let ns = tick.saturating_mul(TICK_NS);
        Self {
            sec: ns / 1_000_000_000,
            nsec: ns % 1_000_000_000,
        }
    }
}

/// `foxglove.Vector3` and `foxglove.Point3`.
#[derive(Clone, Copy, Debug, Serialize)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

impl From<&[f64; 3]> for Vec3 {
    fn from(v: &[f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

/// `foxglove.Quaternion`.
#[derive(Clone, Copy, Debug, Serialize)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

/// `foxglove.Pose`.
#[derive(Clone, Copy, Debug, Serialize)]
struct Pose {
    position: Vec3,
    orientation: Quat,
}

impl Pose {
    fn new(p: &[f64; 3], q: &UnitQuaternion<f64>) -> Self {
        let c = q.coords; // (i, j, k, w)
        Self {
            position: Vec3::from(p),
            orientation: Quat {
                x: c[0],
                y: c[1],
                z: c[2],
                w: c[3],
            },
        }
    }
    fn at(p: &[f64; 3]) -> Self {
        Self::new(p, &UnitQuaternion::identity())
    }
}

/// `foxglove.Color`.
#[derive(Clone, Copy, Debug, Serialize)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

/// `foxglove.CubePrimitive` and `foxglove.SpherePrimitive` (same fields; sphere `size`
/// is the diameter per axis).
#[derive(Clone, Copy, Debug, Serialize)]
struct Primitive {
    pose: Pose,
    size: Vec3,
    color: Color,
}

impl Primitive {
    fn aabb(b: &Aabb, color: Color) -> Self {
        let size: [f64; 3] = std::array::from_fn(|k| b.max[k] - b.min[k]);
        Self {
            pose: Pose::at(&b.center()),
            size: Vec3::from(&size),
            color,
        }
    }
    fn sphere(c: &[f64; 3], diameter: f64, color: Color) -> Self {
        Self {
            pose: Pose::at(c),
            size: Vec3::from(&[diameter; 3]),
            color,
        }
    }
}

/// `foxglove.CylinderPrimitive`: axis along the local z, `size.z` the height.
#[derive(Clone, Copy, Debug, Serialize)]
struct Cylinder {
    pose: Pose,
    size: Vec3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

/// `foxglove.LinePrimitive`.
#[derive(Clone, Debug, Serialize)]
struct Line {
    /// `foxglove.LineType`: 0 strip, 1 loop, 2 list.
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vec3>,
    color: Color,
    colors: [Color; 0],
    indices: [u32; 0],
}

impl Line {
    /// The 12 edges of a box as a `LINE_LIST`.
    fn box_edges(b: &Aabb, color: Color) -> Self {
        let corner = |i: usize| -> [f64; 3] {
            std::array::from_fn(|k| {
                if (i >> k) & 1 == 1 {
                    b.max[k]
                } else {
                    b.min[k]
                }
            })
        };
        let mut points = Vec::with_capacity(24);
        for i in 0..8usize {
            for k in 0..3 {
                let j = i | (1 << k);
                if j != i {
                    points.push(Vec3::from(&corner(i)));
                    points.push(Vec3::from(&corner(j)));
                }
            }
        }
        Self {
            kind: 2,
            pose: Pose::at(&[0.0; 3]),
            thickness: 0.004,
            scale_invariant: false,
            points,
            color,
            colors: [],
            indices: [],
        }
    }
}

/// `foxglove.KeyValuePair`.
#[derive(Clone, Debug, Serialize)]
struct KeyValue {
    key: &'static str,
    value: String,
}

/// An always-empty primitive list (arrows, triangles, texts, models).
type Unused = [u8; 0];

/// `foxglove.SceneEntity`.
#[derive(Clone, Debug, Serialize)]
struct Entity {
    timestamp: Time,
    frame_id: &'static str,
    id: &'static str,
    /// Zero: the entity stays until replaced by one with the same id.
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: Unused,
    cubes: Vec<Primitive>,
    spheres: Vec<Primitive>,
    cylinders: Vec<Cylinder>,
    lines: Vec<Line>,
    triangles: Unused,
    texts: Unused,
    models: Unused,
}

impl Entity {
    fn new(tick: u64, id: &'static str) -> Self {
        Self {
            timestamp: Time::at(tick),
            frame_id: FRAME_ID,
            id,
            lifetime: Time { sec: 0, nsec: 0 },
            frame_locked: false,
            metadata: Vec::new(),
            arrows: [],
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: [],
            texts: [],
            models: [],
        }
    }

    /// A capsule as its two end spheres and, unless degenerate (a sphere), the
    /// cylinder between them.
    fn push_capsule(&mut self, a: &[f64; 3], b: &[f64; 3], r: f64, color: Color) {
        self.spheres.push(Primitive::sphere(a, 2.0 * r, color));
        let axis = Vector3::new(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
        let len = axis.norm();
        if len <= 1e-12 {
            return;
        }
        self.spheres.push(Primitive::sphere(b, 2.0 * r, color));
        // The cylinder's axis is its local z: rotate z onto a→b (antiparallel: 180° about x).
        let q = UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(gripper_down);
        let mid: [f64; 3] = std::array::from_fn(|k| 0.5 * (a[k] + b[k]));
        self.cylinders.push(Cylinder {
            pose: Pose::new(&mid, &q),
            size: Vec3 {
                x: 2.0 * r,
                y: 2.0 * r,
                z: len,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        });
    }
}

/// `foxglove.SceneUpdate` (never deletes: entities are replaced by id).
#[derive(Clone, Debug, Serialize)]
struct SceneUpdate {
    deletions: [u8; 0],
    entities: Vec<Entity>,
}

/// `foxglove.PoseInFrame`.
#[derive(Clone, Copy, Debug, Serialize)]
struct PoseInFrame {
    timestamp: Time,
    frame_id: &'static str,
    pose: Pose,
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in `parent_frame_id`.
#[derive(Clone, Debug, Serialize)]
struct FrameTransform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Vec3,
    rotation: Quat,
}

impl<'a> FrameTransform<'a> {
    fn new(tick: u64, parent: &'a str, child: &'a str, pose: &Isometry3<f64>) -> Self {
        let t = pose.translation.vector;
        let p = Pose::new(&[t.x, t.y, t.z], &pose.rotation);
        Self {
            timestamp: Time::at(tick),
            parent_frame_id: parent,
            child_frame_id: child,
            translation: p.position,
            rotation: p.orientation,
        }
    }
}

/// `foxglove.FrameTransforms`.
#[derive(Clone, Debug, Serialize)]
struct FrameTransforms<'a> {
    transforms: Vec<FrameTransform<'a>>,
}

/// ROS 2 `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Serialize)]
struct RosTime {
    sec: u64,
    nanosec: u64,
}

impl RosTime {
    fn at(tick: u64) -> Self {
        let t = Time::at(tick);
        Self {
            sec: t.sec,
            nanosec: t.nsec,
        }
    }
}

/// ROS 2 `std_msgs/msg/Header`.
#[derive(Clone, Copy, Debug, Serialize)]
struct Header {
    stamp: RosTime,
    frame_id: &'static str,
}

/// ROS 2 `sensor_msgs/msg/JointState` (no velocities or efforts: the env is kinematic).
#[derive(Clone, Copy, Debug, Serialize)]
struct JointState<'a> {
    header: Header,
    name: &'a [String],
    position: [f64; 6],
    velocity: [f64; 0],
    effort: [f64; 0],
}

/// ROS 2 `std_msgs/msg/String`.
#[derive(Clone, Copy, Debug, Serialize)]
struct RosString<'a> {
    data: &'a str,
}

/// `silp.Step`.
#[derive(Clone, Copy, Debug, Serialize)]
struct StepRecord {
    episode: u64,
    step: u64,
    reward: f64,
    collided: bool,
    success: bool,
    terminated: bool,
    truncated: bool,
    action: [f64; 3],
    ee: [f64; 3],
    goal: [f64; 3],
}

/// `silp.Episode`.
#[derive(Clone, Copy, Debug, Serialize)]
struct EpisodeRecord {
    episode: u64,
    steps: u64,
    success: bool,
    collisions: u64,
    #[serde(rename = "return")]
    ret: f64,
}

/// Hand-written JSON Schemas: the Foxglove ones cover the fields of
/// `foxglove-sdk/schemas/jsonschema/{SceneUpdate,PoseInFrame}.json` that these messages
/// fill (primitive lists silp leaves empty are typed as arrays only).
mod schema {
    use serde_json::{json, Value};

    fn number(desc: &str) -> Value {
        json!({"type": "number", "description": desc})
    }

    fn object(title: &str, desc: &str, props: Value) -> Value {
        let required: Vec<String> = props
            .as_object()
            .map(|m| m.keys().cloned().collect())
            .unwrap_or_default();
        json!({"title": title, "description": desc, "type": "object", "properties": props, "required": required})
    }

    pub(super) fn time() -> Value {
        json!({
            "type": "object",
            "title": "time",
            "properties": {
                "sec": {"type": "integer", "minimum": 0},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
            },
            "required": ["sec", "nsec"],
        })
    }

    fn duration() -> Value {
        json!({
            "type": "object",
            "title": "duration",
            "properties": {
                "sec": {"type": "integer"},
                "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
            },
            "required": ["sec", "nsec"],
        })
    }

    fn vector3(desc: &str) -> Value {
        object(
            "foxglove.Vector3",
            desc,
            json!({"x": number("x coordinate length"), "y": number("y coordinate length"), "z": number("z coordinate length")}),
        )
    }

    fn point3() -> Value {
        object(
            "foxglove.Point3",
            "A point representing a position in 3D space",
            json!({"x": number("x coordinate position"), "y": number("y coordinate position"), "z": number("z coordinate position")}),
        )
    }

    fn quaternion() -> Value {
        object(
            "foxglove.Quaternion",
            "Quaternion denoting orientation in 3D space",
            json!({"x": number("x value"), "y": number("y value"), "z": number("z value"), "w": number("w value")}),
        )
    }

    fn pose(desc: &str) -> Value {
        object(
            "foxglove.Pose",
            desc,
            json!({"position": vector3("Point denoting position in 3D space"), "orientation": quaternion()}),
        )
    }

    fn color(desc: &str) -> Value {
        object(
            "foxglove.Color",
            desc,
            json!({
                "r": number("Red value between 0 and 1"),
                "g": number("Green value between 0 and 1"),
                "b": number("Blue value between 0 and 1"),
                "a": number("Alpha value between 0 and 1"),
            }),
        )
    }

    fn array(items: Value, desc: &str) -> Value {
        json!({"type": "array", "items": items, "description": desc})
    }

    fn cube() -> Value {
        object(
            "foxglove.CubePrimitive",
            "A primitive representing a cube or rectangular prism",
            json!({
                "pose": pose("Position of the center of the cube and orientation of the cube"),
                "size": vector3("Size of the cube along each axis"),
                "color": color("Color of the cube"),
            }),
        )
    }

    fn sphere() -> Value {
        object(
            "foxglove.SpherePrimitive",
            "A primitive representing a sphere or ellipsoid",
            json!({
                "pose": pose("Position of the center of the sphere and orientation of the sphere"),
                "size": vector3("Size (diameter) of the sphere along each axis"),
                "color": color("Color of the sphere"),
            }),
        )
    }

    fn cylinder() -> Value {
        object(
            "foxglove.CylinderPrimitive",
            "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
            json!({
                "pose": pose("Position of the center of the cylinder and orientation of the cylinder. The flat face(s) are perpendicular to the z-axis."),
                "size": vector3("Size of the cylinder's bounding box"),
                "bottom_scale": number("0-1, ratio of the diameter of the cylinder's bottom face (min z) to the bottom of the bounding box"),
                "top_scale": number("0-1, ratio of the diameter of the cylinder's top face (max z) to the top of the bounding box"),
                "color": color("Color of the cylinder"),
            }),
        )
    }

    fn line() -> Value {
        object(
            "foxglove.LinePrimitive",
            "A primitive representing a series of points connected by lines",
            json!({
                "type": {
                    "title": "foxglove.LineType",
                    "description": "Drawing primitive to use for lines",
                    "oneOf": [
                        {"title": "LINE_STRIP", "const": 0},
                        {"title": "LINE_LOOP", "const": 1},
                        {"title": "LINE_LIST", "const": 2},
                    ],
                },
                "pose": pose("Origin of lines relative to reference frame"),
                "thickness": number("Line thickness"),
                "scale_invariant": {"type": "boolean", "description": "Whether `thickness` is in screen pixels (true) or world units (false)"},
                "points": array(point3(), "Points along the line"),
                "color": color("Solid color to use for the whole line. Ignored if `colors` is non-empty."),
                "colors": array(color("A color in RGBA format"), "Per-point colors (if non-empty, must have the same length as `points`)."),
                "indices": array(json!({"type": "integer", "minimum": 0}), "Indices into the `points` and `colors` attribute arrays"),
            }),
        )
    }

    fn entity() -> Value {
        let unused = |what: &str| json!({"type": "array", "description": format!("{what} (always empty in silp rollouts)")});
        object(
            "foxglove.SceneEntity",
            "A visual element in a 3D scene. An entity may be composed of multiple primitives which all share the same frame of reference.",
            json!({
                "timestamp": time(),
                "frame_id": {"type": "string", "description": "Frame of reference"},
                "id": {"type": "string", "description": "Identifier for the entity. A entity will replace any prior entity on the same topic with the same `id`."},
                "lifetime": duration(),
                "frame_locked": {"type": "boolean", "description": "Whether the entity should follow the frame specified in `frame_id` as it moves (true)"},
                "metadata": array(
                    object("foxglove.KeyValuePair", "A key with its associated value", json!({
                        "key": {"type": "string", "description": "Key"},
                        "value": {"type": "string", "description": "Value"},
                    })),
                    "Additional user-provided metadata associated with the entity. Keys must be unique.",
                ),
                "arrows": unused("Arrow primitives"),
                "cubes": array(cube(), "Cube primitives"),
                "spheres": array(sphere(), "Sphere primitives"),
                "cylinders": array(cylinder(), "Cylinder primitives"),
                "lines": array(line(), "Line primitives"),
                "triangles": unused("Triangle list primitives"),
                "texts": unused("Text primitives"),
                "models": unused("Model primitives"),
            }),
        )
    }

    /// `foxglove.SceneUpdate`.
    pub(super) fn scene_update() -> Value {
        let deletion = object(
            "foxglove.SceneEntityDeletion",
            "Command to remove previously published entities",
            json!({
                "timestamp": time(),
                "type": {
                    "title": "foxglove.SceneEntityDeletionType",
                    "description": "Type of deletion action to perform",
                    "oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}],
                },
                "id": {"type": "string", "description": "Identifier which must match if `type` is `MATCHING_ID`."},
            }),
        );
        object(
            "foxglove.SceneUpdate",
            "An update to the entities displayed in a 3D scene",
            json!({
                "deletions": array(deletion, "Scene entities to delete"),
                "entities": array(entity(), "Scene entities to add or replace"),
            }),
        )
    }

    /// `foxglove.PoseInFrame`.
    pub(super) fn pose_in_frame() -> Value {
        object(
            "foxglove.PoseInFrame",
            "A timestamped pose for an object or reference frame in 3D space",
            json!({
                "timestamp": time(),
                "frame_id": {"type": "string", "description": "Frame of reference for pose position and orientation"},
                "pose": pose("Pose in 3D space"),
            }),
        )
    }

    fn triple(desc: &str) -> Value {
        json!({"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "description": desc})
    }

    fn count(desc: &str) -> Value {
        json!({"type": "integer", "minimum": 0, "description": desc})
    }

    fn flag(desc: &str) -> Value {
        json!({"type": "boolean", "description": desc})
    }

    /// `sensor_msgs/msg/JointState` (ROS 2 field layout): the six joint angles after a step.
    pub(super) fn joint_state() -> Value {
        let stamp = object(
            "builtin_interfaces/msg/Time",
            "Time since the start of the log",
            json!({
                "sec": {"type": "integer", "minimum": 0},
                "nanosec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
            }),
        );
        let header = object(
            "std_msgs/msg/Header",
            "Stamp and frame of the message",
            json!({"stamp": stamp, "frame_id": {"type": "string", "description": "Unused (joint states have no frame)"}}),
        );
        let numbers =
            |desc: &str| json!({"type": "array", "items": {"type": "number"}, "description": desc});
        object(
            "sensor_msgs/msg/JointState",
            "The six joint angles of the arm after a step (the env is kinematic: no velocities or efforts)",
            json!({
                "header": header,
                "name": {"type": "array", "items": {"type": "string"}, "minItems": 6, "maxItems": 6, "description": "Joint names, URDF order"},
                "position": {"type": "array", "items": {"type": "number"}, "minItems": 6, "maxItems": 6, "description": "Joint angles (rad)"},
                "velocity": numbers("Always empty"),
                "effort": numbers("Always empty"),
            }),
        )
    }

    /// `std_msgs/msg/String`.
    pub(super) fn string() -> Value {
        object(
            "std_msgs/msg/String",
            "A string (here: the robot's URDF)",
            json!({"data": {"type": "string", "description": "The text"}}),
        )
    }

    /// `foxglove.FrameTransforms`.
    pub(super) fn frame_transforms() -> Value {
        let transform = object(
            "foxglove.FrameTransform",
            "A transform between two reference frames in 3D space",
            json!({
                "timestamp": time(),
                "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
                "child_frame_id": {"type": "string", "description": "Name of the child frame"},
                "translation": vector3("Translation component of the transform"),
                "rotation": quaternion(),
            }),
        );
        object(
            "foxglove.FrameTransforms",
            "An array of FrameTransform messages",
            json!({"transforms": array(transform, "Array of transforms")}),
        )
    }

    /// `silp.Step`: one transition.
    pub(super) fn step() -> Value {
        object(
            "silp.Step",
            "One environment transition",
            json!({
                "episode": count("Episode index (0-based)"),
                "step": {"type": "integer", "minimum": 1, "description": "Steps taken in the episode after this one (1-based)"},
                "reward": number("Reward of the transition"),
                "collided": flag("The commanded motion collided (or left the workspace) and was stepped back"),
                "success": flag("The TCP is within the success radius of the goal after the step"),
                "terminated": flag("The goal was reached (episode over)"),
                "truncated": flag("The step limit was hit without success"),
                "action": triple("Action the step executed, in [-1, 1]^3: the commanded one (clipped), or a random recovery action after a collision"),
                "ee": triple("TCP position after the step (m, base frame)"),
                "goal": triple("Goal position (m, base frame)"),
            }),
        )
    }

    /// `silp.Episode`: an episode's summary.
    pub(super) fn episode() -> Value {
        object(
            "silp.Episode",
            "Summary of one episode, logged at its end",
            json!({
                "episode": count("Episode index (0-based)"),
                "steps": count("Steps taken"),
                "success": flag("The last step reached the goal"),
                "collisions": count("Steps that collided"),
                "return": number("Undiscounted sum of rewards"),
            }),
        )
    }
}
