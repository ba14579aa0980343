//! MCAP logs of a run (DESIGN §6), written incrementally so that Foxglove opens them and draws
//! the arms, the object and the wrench arrows, and plots every signal.
//!
//! [`McapLog`] is a [`SampleSink`]: the simulator hands it one [`Sample`] per log period. The
//! file is chunked (zstd) and indexed, with a summary section; it is finished by
//! [`SampleSink::finish`], or on drop — so an early return, an error or a panic unwinding
//! through the run still leaves a complete, readable file.
//!
//! **Never a lost or half-written file under the target's name.** The log is written to a
//! temporary file beside the target and renamed over it when finished (also after an error or
//! an interrupt: the finished log of what ran): a second run on the same path replaces the
//! first one's log only once its own is complete, and a run killed half-way leaves the old file
//! and a `.<name>.<pid>-<n>.partial` file whose complete chunks a reader can still recover. A
//! failed write reports the OS error (`No space left on device (os error 28)`), and
//! [`McapLog::is_complete`] says whether the summary and footer were written.
//!
//! **A writer thread.** [`SampleSink::record`] checks the sample, copies the numbers the
//! messages need (a few kB, into a recycled buffer) and returns; a thread of the log encodes
//! the JSON, compresses and writes, batches of instants at a time, while the simulation goes on. Finishing (or dropping) the
//! log waits for that thread, so every recorded instant is in the file when `finish` returns.
//!
//! Messages are JSON (`message_encoding = "json"`); schemas are JSON Schema
//! (`encoding = "jsonschema"`). `/tf`, `/scene`, `/joints` and `/robot_description/arm{i}` use
//! Foxglove's well-known schemas, so Foxglove's 3D panel draws the arms (from their URDFs), the
//! object and the arrows with nothing to set up; the others are ours (`closedchain.*`), with
//! flat numeric arrays and named scalars because Foxglove's plots cannot index nested arrays.
//!
//! **Time.** Every message's log time and publish time is the simulated time in ns, and every
//! message carries the same instant as `timestamp: {sec, nsec}` (in each transform and entity
//! for `/tf` and `/scene`).
//!
//! **No silent NaN.** serde_json writes NaN and ±∞ as `null`; this writer refuses them:
//! [`SampleSink::record`] returns an error naming the topic and the field, writes nothing of
//! that instant, and the file stays valid up to the previous one.
//!
//! **Frames.** Arm `i` (1-based) has its frames prefixed `arm{i}/`; its URDF, published on
//! `/robot_description/arm{i}` with its link and joint names prefixed the same way, is drawn on
//! those frames. `world` is the fixed frame; `object` is the object's CoM frame.
//!
//! # Topics
//!
//! `k` arms, `N` joints in all; `[f; n]` and `[v; ω]` are linear first, world axes. Grasp and
//! arm numbers in names are 1-based. The fields of the own topics (`closedchain.*`) are the
//! tables of [`fields`], from which their messages and schemas are written and Python's
//! `read_log` reads them back; this table is their documentation (a test checks that it names
//! every field).
//!
//! | Topic | Schema | Field | Type | Meaning |
//! |---|---|---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | `transforms[]` | `FrameTransform` | `{timestamp, parent_frame_id, child_frame_id, translation {x,y,z} (m), rotation {x,y,z,w}}`: the pose of the child frame in the parent frame |
//! | | | | | per arm: `world → arm{i}/<base link>` (the arm's base pose), then `arm{i}/<parent link> → arm{i}/<link>` for every other link of its URDF tree (joint motion included) |
//! | | | | | last: `world → object` (object CoM frame) |
//! | `/scene` | `foxglove.SceneUpdate` | `deletions` | `[]` | always empty |
//! | | | `entities[0]` | `SceneEntity` | id `object`, frame `object`, frame-locked: a cube of the object's box size (0.1 m if it has none) |
//! | | | `entities[1]` | `SceneEntity` | id `desired`, frame `world`: a translucent green cube at the reference pose and its axes (arrows x red, y green, z blue) |
//! | | | `entities[2]` | `SceneEntity` | id `wrenches`, frame `world`: per grasp, an arrow from the tool point along the total force `f_ci` on the object (orange), then one along its internal part (magenta); length 0.01 m/N (metadata `force_scale_m_per_N`) |
//! | `/joint_states` | `closedchain.JointStates` | `name` | `string[N]` | `arm{i}/<joint>`, arms in order, base to tip |
//! | | | `position` | `number[N]` | `q`, rad or m |
//! | | | `velocity` | `number[N]` | `q̇`, rad/s or m/s |
//! | | | `effort_commanded` | `number[N]` | `τ` the controller asked for, N·m or N |
//! | | | `effort_applied` | `number[N]` | `τ` applied to the truth (after saturation) |
//! | `/object` | `closedchain.ObjectState` | `position` | `number[3]` | object CoM, m |
//! | | | `orientation` | `{x,y,z,w}` | object orientation (quaternion, `w ≥ 0`) |
//! | | | `twist` | `number[6]` | `[v; ω]` of the CoM, m/s, rad/s |
//! | | | `desired_position` | `number[3]` | reference position, m |
//! | | | `desired_orientation` | `{x,y,z,w}` | reference orientation |
//! | | | `desired_twist` | `number[6]` | reference `[v; ω]` |
//! | | | `pose_error` | `number[6]` | `[p_d − p; log(R_d Rᵀ)]`, m, rad |
//! | | | `error_position_m` | `number` | `‖pose_error[0..3]‖`, m |
//! | | | `error_rotation_rad` | `number` | `‖pose_error[3..6]‖`, rad |
//! | `/wrenches` | `closedchain.Wrenches` | `total` | `number[6k]` | `f = ΦY + Ψε`: per grasp `[f; n]` on the object at the tool point, N, N·m |
//! | | | `motion` | `number[6k]` | motion-inducing part `ΦY` |
//! | | | `internal` | `number[6k]` | internal part `Ψε` |
//! | | | `eps` | `number[6(k−1)]` | `ε = M f` of the true wrenches |
//! | | | `eps_desired` | `number[6(k−1)]` | `ε_d` |
//! | | | `eps_error_norm` | `number` | `‖ε − ε_d‖` |
//! | | | `grasp{i}_force_x`, `_y`, `_z` | `number` | total force on the object at grasp `i`, N |
//! | | | `grasp{i}_moment_x`, `_y`, `_z` | `number` | total moment at grasp `i`, N·m |
//! | | | `grasp{i}_force_norm`, `grasp{i}_moment_norm` | `number` | their norms |
//! | | | `grasp{i}_internal_force_norm`, `grasp{i}_internal_moment_norm` | `number` | norms of the internal part at grasp `i` |
//! | `/diagnostics` | `closedchain.Diagnostics` | `grasp_error_m` | `number` | largest grasp translation error, m |
//! | | | `grasp_error_rad` | `number` | largest grasp rotation error, rad |
//! | | | `a_qdot_norm` | `number` | `‖A q̇‖` (eq. 38) |
//! | | | `energy_balance` | `number` | `E(t) − E(0) − ∫τᵀq̇ dt`, J |
//! | | | `energy` | `number` | `E(t)`, J |
//! | | | `schur_condition` | `number` | lower bound of cond(A D⁻¹ Aᵀ) |
//! | | | `control_step_ns` | `number` | wall time of the last control step, ns |
//! | | | `torque_limit_violations` | `integer` | joints whose commanded torque exceeded the effort limit |
//! | | | `torque_ratio` | `number` | largest `|τ_j| / limit_j` of the applied torques |
//! | | | `friction_margins` | `number[m]` | per declared contact (grasp, then contact order): `μ f_n − ‖f_t‖` of the most favourable split of the true wrench, N (`chain::optimal::FrictionMargins`); `[]` without contacts |
//! | | | `optimal_infeasible_steps` | `integer` | control steps so far whose `optimal` internal-force program was infeasible |
//! | `/joints` | `foxglove.JointStates` | `timestamp` | `time` | the instant |
//! | | | `joints[]` | `JointState` | `{name: arm{i}/<joint>, position: q, velocity: q̇, effort: τ applied}`, arms in order, base to tip |
//! | `/robot_description/arm{i}` | `foxglove.RobotDescription` | `url`, `format`, `data` | `string` | once, at log time 0: `""`, `"urdf"`, the arm's URDF (base64) with its link and joint names prefixed `arm{i}/`; for each arm whose URDF is among the attachments |
//!
//! Every `closedchain.*` and `/joints` message also has `timestamp: {sec, nsec}` (sim time) at
//! the top level; `/tf` and `/scene` carry it in each transform and each entity, as their schemas
//! define.
//!
//! The file also holds a metadata record `scenario` (keys `toml`: the scenario text,
//! `closedchain_version`, `arms`: which model each `arm{i}/` prefix is), and each attachment
//! the caller gives (the URDFs, media type `application/xml`), so a log replays on its own.

mod encode;
pub mod fields;
mod file;
mod json;
mod layout;
mod robot_description;
mod schemas;
mod snapshot;

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use mcap::records::{MessageHeader, Metadata};

use crate::chain::ClosedChainModel;
pub use crate::io::log_error::LogError;
use crate::io::sample::{Sample, SampleSink};
use encode::Messages;
use fields::{DIAGNOSTICS_TOPIC, JOINT_STATES_TOPIC, OBJECT_TOPIC, WRENCHES_TOPIC};
use file::Destination;
pub use file::{refuse_overwriting_inputs, same_file};
use layout::{Layout, prefix};
use snapshot::Snapshot;

/// The topics with one message per instant, in the order they are declared in the file:
/// `(topic, schema name)`.
/// The own topics (`closedchain.*`) are [`fields::OWN_TOPICS`], whose tables list their fields.
pub const TOPICS: [(&str, &str); 7] = [
    ("/tf", "foxglove.FrameTransforms"),
    ("/scene", "foxglove.SceneUpdate"),
    (JOINT_STATES_TOPIC.topic, JOINT_STATES_TOPIC.schema),
    (OBJECT_TOPIC.topic, OBJECT_TOPIC.schema),
    (WRENCHES_TOPIC.topic, WRENCHES_TOPIC.schema),
    (DIAGNOSTICS_TOPIC.topic, DIAGNOSTICS_TOPIC.schema),
    ("/joints", "foxglove.JointStates"),
];

/// Arm `i`'s (1-based) URDF is published once, at log time 0, on `{ROBOT_DESCRIPTION_TOPIC}{i}`
/// (`/robot_description/arm1`, …) with this schema.
pub const ROBOT_DESCRIPTION_TOPIC: &str = "/robot_description/arm";
/// Schema of the robot descriptions.
pub const ROBOT_DESCRIPTION_SCHEMA: &str = "foxglove.RobotDescription";

/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Media type of the attachments (URDFs).
pub const ATTACHMENT_MEDIA_TYPE: &str = "application/xml";
/// Name of the metadata record that holds the scenario.
pub const SCENARIO_METADATA: &str = "scenario";
/// Length of the force arrows in `/scene` per newton of force, m/N.
pub const FORCE_SCALE_M_PER_N: f64 = 0.01;
/// Edge length of the cube drawn for an object without a box size, m.
pub const DEFAULT_OBJECT_SIZE_M: f64 = 0.1;

pub(crate) const TF: usize = 0;
pub(crate) const SCENE: usize = 1;
pub(crate) const JOINT_STATES: usize = 2;
pub(crate) const OBJECT: usize = 3;
pub(crate) const WRENCHES: usize = 4;
pub(crate) const DIAGNOSTICS: usize = 5;
pub(crate) const JOINTS: usize = 6;

/// Instants handed to the writer thread at once: few, so that little is left to encode when the
/// run ends (handing a batch over costs no system call, see [`POLL`]).
const BATCH: usize = 2;
/// Full batches that may wait for the writer thread; beyond that, `record` waits.
const QUEUE: usize = 16;
/// How long the writer thread sleeps when no batch is waiting. It polls instead of blocking on
/// the queue, so that handing a batch over never has to wake it (a system call on the
/// simulation's side, about as costly as copying the batch); finishing wakes it at once.
const POLL: std::time::Duration = std::time::Duration::from_micros(100);
/// Empty polls in a row (20 ms) after which the writer thread blocks on the queue instead.
const IDLE_POLLS: u32 = 200;

/// Up to [`BATCH`] instants; the batches go back and forth between the two threads.
#[derive(Debug)]
struct Batch {
    instants: Vec<Snapshot>,
    len: usize,
}

impl Batch {
    fn new(layout: &Layout) -> Box<Self> {
        Box::new(Self { instants: (0..BATCH).map(|_| Snapshot::new(layout)).collect(), len: 0 })
    }
}

/// Simulated time → ns; it must be finite, ≥ 0 and fit a `u32` of seconds.
fn time_ns(t: f64) -> Result<u64, String> {
    if !(t.is_finite() && (0.0..4.0e9).contains(&t)) {
        return Err(format!("sample time {t} s must be finite, ≥ 0 and < 4e9 s"));
    }
    Ok((t * 1e9).round() as u64)
}

/// What went wrong on the writer thread, for the simulation's side to report.
#[derive(Debug, Default)]
struct Failure {
    /// The first unreported failure: an instant that could not be encoded or written.
    message: Mutex<Option<LogError>>,
    /// Writing failed: nothing more can be written.
    broken: AtomicBool,
}

impl Failure {
    fn set(&self, message: LogError) {
        let mut m = self.message.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        m.get_or_insert(message);
    }

    /// The unreported failure, now reported.
    fn take(&self) -> Option<LogError> {
        self.message.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take()
    }
}

/// What the writer thread writes to: the file (a test gives a writer that fails).
trait Output: Write + Seek + Send {}
impl<T: Write + Seek + Send> Output for T {}

/// A finished-or-not MCAP log of a run; see the [module documentation](self) for its topics.
pub struct McapLog {
    path: PathBuf,
    /// The temporary file and the target it is renamed over when finished.
    destination: Destination,
    /// The summary and footer were written and the file is in place.
    complete: bool,
    layout: Arc<Layout>,
    /// Batches for the writer thread; `None` once finished.
    queue: Option<SyncSender<Box<Batch>>>,
    /// Batches the writer thread is done with, to refill.
    recycled: Receiver<Box<Batch>>,
    /// The batch being filled.
    filling: Option<Box<Batch>>,
    worker: Option<JoinHandle<Result<(), LogError>>>,
    failure: Arc<Failure>,
    /// Messages encoded on this side to name the bad field of a non-finite instant.
    check: Messages,
    recorded: u64,
}

impl std::fmt::Debug for McapLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("path", &self.path)
            .field("finished", &self.queue.is_none())
            .field("instants", &self.recorded)
            .finish()
    }
}

impl McapLog {
    /// Creates (truncates) the file at `path` and writes its header, the `scenario` metadata
    /// record (`scenario_text` under key `toml`), one attachment per `(name, bytes)` (media
    /// type `application/xml`: the URDFs), the schemas and channels of every topic for
    /// `model` (the truth model the samples will come from), and each arm's URDF found among
    /// the attachments on `/robot_description/arm{i}`; starts the writer thread.
    ///
    /// Errors name the path and the reason ([`LogError::Io`] with the OS error when the file
    /// cannot be created or written).
    pub fn create(
        path: impl AsRef<Path>,
        model: &ClosedChainModel,
        scenario_text: &str,
        attachments: &[(String, Vec<u8>)],
    ) -> Result<Self, LogError> {
        let path = path.as_ref().to_path_buf();
        let (destination, file) =
            Destination::open(&path).map_err(|e| LogError::io(&path, None, "cannot create the file", &e))?;
        Self::start(destination, Box::new(file), model, scenario_text, attachments)
    }

    /// [`McapLog::create`] on an opened destination and the writer of its file; on an error the
    /// temporary file is removed (the target is left as it was).
    fn start(
        mut destination: Destination,
        output: Box<dyn Output>,
        model: &ClosedChainModel,
        scenario_text: &str,
        attachments: &[(String, Vec<u8>)],
    ) -> Result<Self, LogError> {
        match Self::start_writing(&destination, output, model, scenario_text, attachments) {
            Ok(parts) => Ok(Self::from_parts(destination, parts)),
            Err(e) => {
                destination.discard();
                Err(e)
            }
        }
    }

    fn start_writing(
        destination: &Destination,
        output: Box<dyn Output>,
        model: &ClosedChainModel,
        scenario_text: &str,
        attachments: &[(String, Vec<u8>)],
    ) -> Result<Parts, LogError> {
        let path = destination.target.clone();
        let fail = |what: &str, e: &(dyn std::error::Error + 'static)| LogError::io(&path, None, what, e);
        let unencodable =
            |what: &str, e: &dyn std::fmt::Display| LogError::unwritable(&path, None, format!("{what}: {e}"));
        let layout = Layout::new(model).map_err(|e| unencodable("cannot encode the model's names", &e))?;
        let file = output;
        // zstd level 1 on the writer thread alone: smaller and faster than the default level
        // with zstd's own worker threads, which would compete with the simulation for cores.
        let mut writer = mcap::WriteOptions::new()
            .profile("")
            .compression(Some(mcap::Compression::Zstd))
            .compression_level(1)
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(|e| fail("cannot write the header", &e))?;

        let arms = model
            .arms()
            .iter()
            .enumerate()
            .map(|(i, a)| format!("{} = {} (base {}, tip {})", prefix(i), a.name(), a.base_link(), a.tip_link()))
            .collect::<Vec<_>>()
            .join("; ");
        let metadata = BTreeMap::from([
            ("toml".to_owned(), scenario_text.to_owned()),
            ("closedchain_version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
            ("arms".to_owned(), arms),
        ]);
        writer
            .write_metadata(&Metadata { name: SCENARIO_METADATA.to_owned(), metadata })
            .map_err(|e| fail("cannot write the scenario metadata", &e))?;
        for (name, data) in attachments {
            writer
                .attach(&mcap::Attachment {
                    log_time: 0,
                    create_time: 0,
                    name: name.clone(),
                    media_type: ATTACHMENT_MEDIA_TYPE.to_owned(),
                    data: Cow::Borrowed(data),
                })
                .map_err(|e| fail(&format!("cannot attach '{name}'"), &e))?;
        }

        let mut channels = [0u16; TOPICS.len()];
        for (i, (topic, schema_name)) in TOPICS.iter().enumerate() {
            let schema = match i {
                TF => schemas::frame_transforms(),
                SCENE => schemas::scene_update(),
                JOINTS => schemas::foxglove_joint_states(),
                own => schemas::own_topic(fields::OWN_TOPICS[own - JOINT_STATES], model.dof(), model.k()),
            };
            let bytes = serde_json::to_vec(&schema)
                .map_err(|e| unencodable(&format!("cannot encode the schema of {topic}"), &e))?;
            let schema_id = writer
                .add_schema(schema_name, SCHEMA_ENCODING, &bytes)
                .map_err(|e| fail(&format!("cannot write the schema of {topic}"), &e))?;
            channels[i] = writer
                .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
                .map_err(|e| fail(&format!("cannot write the channel {topic}"), &e))?;
        }
        // Each arm's URDF, once (see `robot_description`): Foxglove's 3D panel draws the arms
        // from these and `/tf`.
        let descriptions = robot_description::arm_descriptions(model.arms(), attachments);
        if descriptions.iter().any(Option::is_some) {
            let bytes = serde_json::to_vec(&schemas::robot_description())
                .map_err(|e| unencodable("cannot encode the robot description schema", &e))?;
            let schema_id = writer
                .add_schema(ROBOT_DESCRIPTION_SCHEMA, SCHEMA_ENCODING, &bytes)
                .map_err(|e| fail("cannot write the robot description schema", &e))?;
            for (i, urdf) in descriptions.iter().enumerate() {
                let Some(urdf) = urdf else { continue };
                let topic = format!("{ROBOT_DESCRIPTION_TOPIC}{}", i + 1);
                let channel = writer
                    .add_channel(schema_id, &topic, MESSAGE_ENCODING, &BTreeMap::new())
                    .map_err(|e| fail(&format!("cannot write the channel {topic}"), &e))?;
                let header = MessageHeader { channel_id: channel, sequence: 0, log_time: 0, publish_time: 0 };
                writer
                    .write_to_known_channel(&header, &robot_description::message(urdf))
                    .map_err(|e| fail(&format!("cannot write {topic}"), &e))?;
            }
        }
        // The schemas and channels are compressed now, in a chunk of their own, rather than
        // with the last messages when the run is over (where the simulation waits for it).
        writer.flush().map_err(|e| fail("cannot write the schemas and channels", &e))?;
        let layout = Arc::new(layout);
        let (queue, batches) = mpsc::sync_channel(QUEUE);
        let (recycle, recycled) = mpsc::sync_channel(QUEUE + 2);
        // Every batch that can be in flight (the queue's, the one being written, the one being
        // filled) is made now: recording never allocates, and the simulation does not pay for
        // the pages on its first instants.
        for _ in 0..QUEUE + 1 {
            // The channel holds QUEUE + 2: these fit.
            let _ = recycle.try_send(Batch::new(&layout));
        }
        let first = Batch::new(&layout);
        let failure = Arc::new(Failure::default());
        let thread =
            Writer { writer, path: path.clone(), channels, sequence: [0; TOPICS.len()], messages: Messages::new() };
        let worker = {
            let (layout, failure) = (Arc::clone(&layout), Arc::clone(&failure));
            std::thread::Builder::new()
                .name("closedchain-mcap".to_owned())
                .spawn(move || thread.run(&layout, &batches, &recycle, &failure))
                .map_err(|e| fail("cannot start the writer thread", &e))?
        };
        Ok(Parts { layout, queue, recycled, first, worker, failure })
    }

    fn from_parts(destination: Destination, p: Parts) -> Self {
        let Parts { layout, queue, recycled, first, worker, failure } = p;
        Self {
            path: destination.target.clone(),
            destination,
            complete: false,
            layout,
            queue: Some(queue),
            recycled,
            filling: Some(first),
            worker: Some(worker),
            failure,
            check: Messages::new(),
            recorded: 0,
        }
    }

    /// The file being written: the target path (the log is written beside it and renamed over
    /// it when finished).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// True once [`SampleSink::finish`] has run (or the writer failed to finish).
    pub fn is_finished(&self) -> bool {
        self.queue.is_none()
    }

    /// True once the log is finished with its summary section and footer and is in place at
    /// [`McapLog::path`]: only then is it complete. False before [`SampleSink::finish`] and
    /// after a write that failed (the file then holds what was written, without its footer).
    pub fn is_complete(&self) -> bool {
        self.complete
    }
}

/// What [`McapLog::start_writing`] makes: everything of a log but its destination.
struct Parts {
    layout: Arc<Layout>,
    queue: SyncSender<Box<Batch>>,
    recycled: Receiver<Box<Batch>>,
    first: Box<Batch>,
    worker: JoinHandle<Result<(), LogError>>,
    failure: Arc<Failure>,
}

impl SampleSink for McapLog {
    /// Checks the sample and hands a copy of it to the writer thread. On a non-finite value
    /// nothing of the instant is written and the error names the topic and field; an instant
    /// the writer thread could not write is reported by the next call.
    fn record(&mut self, model: &ClosedChainModel, sample: &Sample<'_>) -> Result<(), LogError> {
        let here = |e: String| LogError::instant(&self.path, sample.time, e);
        let closed = |why: &str| LogError::unwritable(&self.path, Some(sample.time), why);
        let Some(queue) = &self.queue else { return Err(closed("the log is already finished")) };
        if let Some(e) = self.failure.take() {
            return Err(e);
        }
        if self.failure.broken.load(Ordering::Acquire) {
            return Err(closed("the log can no longer be written (see the earlier error)"));
        }
        self.layout.check(model, sample).map_err(here)?;
        let ns = time_ns(sample.time).map_err(here)?;
        let mut batch = match self.filling.take() {
            Some(batch) => batch,
            None => self.recycled.try_recv().unwrap_or_else(|_| Batch::new(&self.layout)),
        };
        let snapshot = &mut batch.instants[batch.len];
        let copied = snapshot.copy_from(&self.layout, sample, ns);
        if let Err(e) = copied {
            self.filling = Some(batch);
            return Err(here(e));
        }
        if !snapshot.all_finite()
            && let Err(e) = {
                snapshot.place_frames(&self.layout);
                self.check.encode(&self.layout, snapshot)
            }
        {
            self.filling = Some(batch);
            return Err(here(e));
        }
        batch.len += 1;
        self.recorded += 1;
        if batch.len < BATCH {
            self.filling = Some(batch);
            return Ok(());
        }
        queue.send(batch).map_err(|_| closed("the writer thread has stopped"))
    }

    /// Waits for the writer thread to write every recorded instant, the last chunk, the
    /// summary section and the footer, and to flush the file; then renames it over the target
    /// (also when writing failed: the file then holds what could be written, and the error
    /// says why). Idempotent: later calls do nothing.
    fn finish(&mut self) -> Result<(), LogError> {
        let Some(queue) = self.queue.take() else { return Ok(()) };
        if let Some(batch) = self.filling.take().filter(|b| b.len > 0) {
            // Fails only when the thread has stopped, which joining reports.
            let _ = queue.send(batch);
        }
        drop(queue);
        if let Some(worker) = &self.worker {
            worker.thread().unpark();
        }
        let finished = match self.worker.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(LogError::unwritable(&self.path, None, "the writer thread panicked")),
            None => Ok(()),
        };
        let finished = match self.failure.take() {
            Some(e) => Err(e),
            None => finished,
        };
        let placed = self.destination.commit().map_err(|e| {
            LogError::io(
                &self.path,
                None,
                format!("cannot rename {} into place", self.destination.writing().display()),
                &e,
            )
        });
        self.complete = finished.is_ok() && placed.is_ok();
        finished.and(placed)
    }
}

impl Drop for McapLog {
    /// Finishes the file if [`SampleSink::finish`] was not called (early return, error, panic).
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// The writer thread's side: the MCAP writer and the messages of the instant being written.
struct Writer {
    writer: mcap::Writer<BufWriter<Box<dyn Output>>>,
    path: PathBuf,
    channels: [u16; TOPICS.len()],
    sequence: [u32; TOPICS.len()],
    messages: Messages,
}

impl Writer {
    /// Writes every instant that arrives until the queue closes, then finishes the file.
    fn run(
        mut self,
        layout: &Layout,
        batches: &Receiver<Box<Batch>>,
        recycle: &SyncSender<Box<Batch>>,
        failure: &Failure,
    ) -> Result<(), LogError> {
        let mut idle = 0;
        loop {
            let mut batch = match batches.try_recv() {
                Ok(batch) => batch,
                Err(TryRecvError::Empty) if idle < IDLE_POLLS => {
                    idle += 1;
                    std::thread::park_timeout(POLL);
                    continue;
                }
                // Nothing for a while (no simulation running): block until the next batch.
                Err(TryRecvError::Empty) => match batches.recv() {
                    Ok(batch) => batch,
                    Err(_) => break,
                },
                Err(TryRecvError::Disconnected) => break,
            };
            idle = 0;
            for snapshot in &mut batch.instants[..batch.len] {
                if !failure.broken.load(Ordering::Acquire) {
                    snapshot.place_frames(layout);
                    self.write(layout, snapshot, failure);
                }
            }
            batch.len = 0;
            // A full recycling queue only means this batch is freed.
            let _ = recycle.try_send(batch);
        }
        let path = self.path.clone();
        let fail = |what: &str, e: &(dyn std::error::Error + 'static)| LogError::io(&path, None, what, e);
        if failure.broken.load(Ordering::Acquire) {
            return Err(LogError::unwritable(
                &path,
                None,
                "the summary and footer were not written (an earlier write failed)",
            ));
        }
        self.writer.finish().map_err(|e| fail("cannot finish the file (its summary and footer)", &e))?;
        self.writer.into_inner().into_inner().map_err(|e| fail("cannot flush the file", e.error()))?;
        Ok(())
    }

    /// Encodes all topics of one instant, then writes them (nothing of it when one cannot be
    /// encoded).
    fn write(&mut self, layout: &Layout, s: &Snapshot, failure: &Failure) {
        if let Err(e) = self.messages.encode(layout, s) {
            failure.set(LogError::instant(&self.path, s.time, e));
            return;
        }
        for (topic, (name, _)) in TOPICS.iter().enumerate() {
            let header = MessageHeader {
                channel_id: self.channels[topic],
                sequence: self.sequence[topic],
                log_time: s.ns,
                publish_time: s.ns,
            };
            if let Err(e) = self.writer.write_to_known_channel(&header, &self.messages.buffers[topic]) {
                failure.set(LogError::io(&self.path, Some(s.time), format!("cannot write {name}"), &e));
                failure.broken.store(true, Ordering::Release);
                return;
            }
            self.sequence[topic] = self.sequence[topic].wrapping_add(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use std::io::Cursor;
    use std::sync::atomic::AtomicU64;

    use super::*;
    use crate::io::scenario::Scenario;

    /// A disk that fills up: accepts `budget` bytes, then fails every write with ENOSPC.
    struct FillingDisk {
        inner: Cursor<Vec<u8>>,
        written: Arc<AtomicU64>,
        budget: Arc<AtomicU64>,
    }

    impl Write for FillingDisk {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let w = self.written.load(Ordering::SeqCst);
            if w + buf.len() as u64 > self.budget.load(Ordering::SeqCst) {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            self.written.fetch_add(buf.len() as u64, Ordering::SeqCst);
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FillingDisk {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    #[test]
    fn a_disk_that_fills_up_mid_run_gives_the_os_error_and_an_incomplete_log() {
        let sc = Scenario::default_scenario().expect("default scenario");
        let target = std::env::temp_dir().join(format!("cc-log-enospc-{}.mcap", std::process::id()));
        let (destination, _file) = Destination::open(&target).expect("open");
        let (written, budget) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(u64::MAX)));
        let disk = FillingDisk { inner: Cursor::new(Vec::new()), written: written.clone(), budget: budget.clone() };
        let mut log = McapLog::start(destination, Box::new(disk), &sc.truth, &sc.text, &[]).expect("header fits");
        // The header and schemas are written; the disk is full from the next chunk on.
        budget.store(written.load(Ordering::SeqCst), Ordering::SeqCst);
        let stop = AtomicBool::new(false);
        let summary = crate::io::run::run(&sc, Some(6.0), Some(&mut log), &stop, &mut |_| {});
        let stop = summary.stopped.expect("the run reports the full disk");
        let os = match &stop {
            crate::io::run::RunStop::Log { source, .. } | crate::io::run::RunStop::LogUnfinished(source) => {
                source.os_code()
            }
            other => panic!("not a log error: {other}"),
        };
        assert_eq!(os, Some(28), "{stop}");
        let reason = stop.to_string();
        assert!(reason.contains("No space left on device"), "the OS error is lost: {reason}");
        assert!(reason.contains(&target.display().to_string()), "{reason}");
        assert!(log.is_finished() && !log.is_complete(), "a log without its footer is not complete");
        let _ = std::fs::remove_file(&target);
    }

    #[test]
    fn a_finished_log_is_complete_and_in_place() {
        let sc = Scenario::default_scenario().expect("default scenario");
        let target = std::env::temp_dir().join(format!("cc-log-complete-{}.mcap", std::process::id()));
        let mut log = McapLog::create(&target, &sc.truth, &sc.text, &[]).expect("create");
        assert!(!log.is_complete() && !target.exists(), "the target appears before the log is finished");
        log.finish().expect("finish");
        assert!(log.is_complete() && target.exists());
        let _ = std::fs::remove_file(&target);
    }
}
