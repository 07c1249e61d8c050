//! MCAP rollouts: what `McapRolloutWriter` writes is read back by the `mcap` crate with
//! the same channels, schemas, encodings and message counts, and every payload is JSON.

#![allow(
    clippy::unwrap_used,
    reason = "a test should stop at the first surprise"
)]

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use silp_env::mcap_log::{
    McapRolloutWriter, RolloutStats, CHANNELS, MESSAGE_ENCODING, SCHEMA_ENCODING, TICK_NS,
    TOPIC_ARM, TOPIC_EE, TOPIC_EPISODE, TOPIC_JOINT_STATES, TOPIC_ROBOT_DESCRIPTION, TOPIC_SCENE,
    TOPIC_STEP, TOPIC_TF,
};
use silp_env::{EnvConfig, EnvError, ReachEnv, TaskId};

/// A fresh path under the temp dir, removed on drop.
struct TempFile(PathBuf);

impl TempFile {
    fn new(tag: &str) -> Self {
        static N: AtomicU64 = AtomicU64::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        Self(std::env::temp_dir().join(format!("silp-mcap-{tag}-{}-{n}.mcap", std::process::id())))
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs `episodes` random-action episodes of `task` into `path`; returns the writer's
/// stats and the per-episode step counts.
fn write_rollout(
    path: &PathBuf,
    task: TaskId,
    episodes: usize,
    max_steps: u32,
) -> (RolloutStats, Vec<u64>) {
    let cfg = EnvConfig {
        task,
        max_steps,
        ..EnvConfig::default()
    };
    let mut env = ReachEnv::new(cfg, 11).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut log = McapRolloutWriter::create(path).unwrap();
    let mut lengths = Vec::new();
    for e in 0..episodes {
        env.reset(None).unwrap();
        assert_eq!(log.begin_episode(&env).unwrap(), e as u64);
        let mut n = 0;
        while !env.is_done() {
            let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-1.0..=1.0));
            let info = env.step(&a).unwrap();
            log.log_step(&env, &info).unwrap();
            n += 1;
        }
        lengths.push(n);
    }
    (log.finish().unwrap(), lengths)
}

/// Sorted keys of a JSON object.
fn keys(v: &Value) -> Vec<&str> {
    let mut k: Vec<&str> = v
        .as_object()
        .map(|m| m.keys().map(String::as_str).collect())
        .unwrap_or_default();
    k.sort_unstable();
    k
}

#[test]
fn rollout_reads_back_with_its_channels_schemas_and_counts() {
    let file = TempFile::new("roundtrip");
    let (stats, lengths) = write_rollout(&file.0, TaskId::Task2, 3, 12);
    let steps: u64 = lengths.iter().sum();
    assert_eq!(stats.episodes, 3);
    assert_eq!(stats.steps, steps);
    assert_eq!(stats.messages, 1 + 2 * 3 + 5 * steps);

    let bytes = std::fs::read(&file.0).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("finish() writes a summary section");
    let mut topics: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let s = c.schema.as_ref().expect("every channel has a schema");
            (
                c.topic.clone(),
                s.name.clone(),
                s.encoding.clone(),
                c.message_encoding.clone(),
            )
        })
        .collect();
    topics.sort();
    let mut want: Vec<(String, String, String, String)> = CHANNELS
        .iter()
        .map(|(t, s)| {
            (
                t.to_string(),
                s.to_string(),
                SCHEMA_ENCODING.to_string(),
                MESSAGE_ENCODING.to_string(),
            )
        })
        .collect();
    want.sort();
    assert_eq!(topics, want);
    assert_eq!((SCHEMA_ENCODING, MESSAGE_ENCODING), ("jsonschema", "json"));
    for s in summary.schemas.values() {
        let schema: Value = serde_json::from_slice(&s.data).unwrap();
        assert_eq!(
            schema["title"],
            s.name.as_str(),
            "schema title names the schema"
        );
        assert_eq!(schema["type"], "object");
    }
    let expected: HashMap<&str, u64> = HashMap::from([
        (TOPIC_ROBOT_DESCRIPTION, 1),
        (TOPIC_SCENE, 3),
        (TOPIC_EPISODE, 3),
        (TOPIC_ARM, steps),
        (TOPIC_TF, steps),
        (TOPIC_EE, steps),
        (TOPIC_JOINT_STATES, steps),
        (TOPIC_STEP, steps),
    ]);
    let stats_rec = summary.stats.as_ref().expect("statistics record");
    assert_eq!(stats_rec.message_count, stats.messages);
    for (id, n) in &stats_rec.channel_message_counts {
        assert_eq!(Some(n), expected.get(summary.channels[id].topic.as_str()));
    }
    assert!(
        !summary.chunk_indexes.is_empty(),
        "chunk indexes let indexed readers seek"
    );

    let mut counts: HashMap<String, u64> = HashMap::new();
    let mut last_time = 0;
    let mut step_msgs = Vec::new();
    let mut episode_msgs = Vec::new();
    let robot = silp_kin::RobotModel::default();
    // The TCP position the last /tf gives, by chaining its transforms from `base`.
    let mut tf_tcp: Option<(u64, [f64; 3])> = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time >= last_time, "log time never goes back");
        assert_eq!(m.log_time % TICK_NS, 0);
        last_time = m.log_time;
        let topic = m.channel.topic.clone();
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        let want_keys: &[&str] = match topic.as_str() {
            "/scene" | "/arm" => &["deletions", "entities"],
            "/ee" => &["frame_id", "pose", "timestamp"],
            "/joint_states" => &["effort", "header", "name", "position", "velocity"],
            "/tf" => &["transforms"],
            "/robot_description" => &["data"],
            "/step" => &[
                "action",
                "collided",
                "ee",
                "episode",
                "goal",
                "reward",
                "step",
                "success",
                "terminated",
                "truncated",
            ],
            "/episode" => &["collisions", "episode", "return", "steps", "success"],
            other => panic!("unexpected topic {other}"),
        };
        assert_eq!(keys(&v), want_keys, "keys of a {topic} message");
        match topic.as_str() {
            "/scene" => {
                let ids: Vec<&str> = v["entities"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| e["id"].as_str().unwrap())
                    .collect();
                assert_eq!(ids, ["table", "obstacle", "goal", "start", "workspace"]);
                for e in v["entities"].as_array().unwrap() {
                    assert_eq!(e["frame_id"], "base");
                    let t = &e["timestamp"];
                    assert_eq!(
                        t["sec"].as_u64().unwrap() * 1_000_000_000 + t["nsec"].as_u64().unwrap(),
                        m.log_time
                    );
                }
                assert!(
                    v["entities"][0]["cubes"][0]["pose"]["position"]["z"]
                        .as_f64()
                        .unwrap()
                        < 0.0,
                    "table below z = 0"
                );
                assert_eq!(
                    v["entities"][4]["lines"][0]["points"]
                        .as_array()
                        .unwrap()
                        .len(),
                    24
                );
            }
            "/arm" => {
                let e = &v["entities"][0];
                assert_eq!(e["id"], "arm");
                let shapes = ["cubes", "spheres", "cylinders"]
                    .iter()
                    .map(|k| e[k].as_array().unwrap().len())
                    .sum::<usize>();
                assert!(shapes > 0);
            }
            "/ee" => {
                let q = &v["pose"]["orientation"];
                let (x, y, z, w) = (
                    q["x"].as_f64().unwrap(),
                    q["y"].as_f64().unwrap(),
                    q["z"].as_f64().unwrap(),
                    q["w"].as_f64().unwrap(),
                );
                // The rotated z axis (third column of R) must point down.
                let zz = 1.0 - 2.0 * (x * x + y * y);
                assert!((zz + 1.0).abs() < 1e-9, "gripper points down: R_zz = {zz}");
                assert!((x * x + y * y + z * z + w * w - 1.0).abs() < 1e-9);
                let (at, tcp) = tf_tcp.expect("/tf before /ee");
                assert_eq!(at, m.log_time);
                for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                    let ee = v["pose"]["position"][axis].as_f64().unwrap();
                    assert!((ee - tcp[k]).abs() < 1e-9, "/tf chain ends at /ee");
                }
            }
            "/joint_states" => {
                let names: Vec<&str> = v["name"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|n| n.as_str().unwrap())
                    .collect();
                assert_eq!(names, robot.joint_names());
                assert_eq!(v["position"].as_array().unwrap().len(), 6);
                let stamp = &v["header"]["stamp"];
                assert_eq!(
                    stamp["sec"].as_u64().unwrap() * 1_000_000_000
                        + stamp["nanosec"].as_u64().unwrap(),
                    m.log_time
                );
            }
            "/robot_description" => {
                let urdf = v["data"].as_str().unwrap();
                assert_eq!(urdf, robot.display_urdf());
                assert!(!urdf.contains("capsule"));
            }
            "/tf" => {
                // One transform per link, each from its parent (`base` for the root);
                // chained from `base` they put the TCP where /ee says.
                let ts = v["transforms"].as_array().unwrap();
                assert_eq!(ts.len(), robot.link_names().len());
                let mut parent = "base".to_string();
                let mut pose = nalgebra::Isometry3::<f64>::identity();
                for (t, link) in ts.iter().zip(robot.link_names()) {
                    assert_eq!(t["parent_frame_id"], parent.as_str());
                    assert_eq!(t["child_frame_id"], link.as_str());
                    let (tr, q) = (&t["translation"], &t["rotation"]);
                    let f = |v: &Value, k: &str| v[k].as_f64().unwrap();
                    pose *= nalgebra::Isometry3::from_parts(
                        nalgebra::Translation3::new(f(tr, "x"), f(tr, "y"), f(tr, "z")),
                        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                            f(q, "w"),
                            f(q, "x"),
                            f(q, "y"),
                            f(q, "z"),
                        )),
                    );
                    parent = link.clone();
                }
                assert_eq!(parent, "tcp");
                let p = pose.translation.vector;
                tf_tcp = Some((m.log_time, [p.x, p.y, p.z]));
            }
            "/step" => step_msgs.push(v),
            "/episode" => episode_msgs.push(v),
            _ => {}
        }
        *counts.entry(topic).or_default() += 1;
    }
    for (topic, n) in &expected {
        assert_eq!(
            counts.get(*topic).copied().unwrap_or(0),
            *n,
            "messages on {topic}"
        );
    }
    // Steps count 1..=len within each episode; the episode summaries match them.
    let mut i = 0;
    for (e, &len) in lengths.iter().enumerate() {
        let mut ret = 0.0;
        let mut coll = 0;
        for k in 1..=len {
            let s = &step_msgs[i];
            assert_eq!(
                (s["episode"].as_u64(), s["step"].as_u64()),
                (Some(e as u64), Some(k))
            );
            ret += s["reward"].as_f64().unwrap();
            coll += u64::from(s["collided"].as_bool().unwrap());
            i += 1;
        }
        let ep = &episode_msgs[e];
        assert_eq!(ep["steps"].as_u64(), Some(len));
        assert_eq!(ep["collisions"].as_u64(), Some(coll));
        assert!((ep["return"].as_f64().unwrap() - ret).abs() < 1e-9);
    }
}

#[test]
fn clock_advances_a_tenth_of_a_second_per_step_and_a_tick_between_episodes() {
    let file = TempFile::new("clock");
    let (_, lengths) = write_rollout(&file.0, TaskId::Task1, 2, 5);
    let bytes = std::fs::read(&file.0).unwrap();
    let times: BTreeMap<&str, Vec<u64>> = [TOPIC_SCENE, TOPIC_STEP, TOPIC_EPISODE]
        .into_iter()
        .map(|t| {
            let v = mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(|m| m.unwrap())
                .filter(|m| m.channel.topic == t)
                .map(|m| m.log_time)
                .collect();
            (t, v)
        })
        .collect();
    let (l0, l1) = (lengths[0], lengths[1]);
    let scene1 = (l0 + 1) * TICK_NS;
    assert_eq!(times[TOPIC_SCENE], [0, scene1]);
    assert_eq!(times[TOPIC_STEP][0], TICK_NS);
    assert_eq!(times[TOPIC_STEP][l0 as usize], scene1 + TICK_NS);
    assert_eq!(times[TOPIC_EPISODE], [l0 * TICK_NS, scene1 + l1 * TICK_NS]);
    assert_eq!(TICK_NS, 100_000_000);
}

#[test]
fn episode_stopped_early_is_closed_by_finish() {
    let file = TempFile::new("early");
    let mut env = ReachEnv::new(EnvConfig::default(), 4).unwrap();
    let mut log = McapRolloutWriter::create(&file.0).unwrap();
    env.reset(None).unwrap();
    log.begin_episode(&env).unwrap();
    for _ in 0..3 {
        let info = env.step(&[0.2, 0.1, -0.1]).unwrap();
        log.log_step(&env, &info).unwrap();
    }
    let stats = log.finish().unwrap();
    assert_eq!(
        (stats.episodes, stats.steps, stats.messages),
        (1, 3, 3 + 5 * 3)
    );
    let bytes = std::fs::read(&file.0).unwrap();
    let ep: Vec<Value> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == TOPIC_EPISODE)
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(ep.len(), 1);
    assert_eq!(ep[0]["steps"].as_u64(), Some(3));
}

#[test]
fn misuse_is_an_output_error_not_a_panic() {
    let file = TempFile::new("misuse");
    let mut env = ReachEnv::new(EnvConfig::default(), 4).unwrap();
    let mut log = McapRolloutWriter::create(&file.0).unwrap();
    assert!(
        matches!(log.begin_episode(&env), Err(EnvError::Output { .. })),
        "env never reset"
    );
    env.reset(None).unwrap();
    let info = env.step(&[0.0; 3]).unwrap();
    let err = log.log_step(&env, &info).unwrap_err();
    assert!(
        matches!(&err, EnvError::Output { path, .. } if path.contains("silp-mcap-misuse")),
        "{err}"
    );
    assert_eq!(log.finish().unwrap().messages, 0);
}

#[test]
fn unwritable_path_is_an_output_error_naming_it() {
    let path = "/nonexistent/dir/x.mcap";
    let err = McapRolloutWriter::create(path).unwrap_err();
    match &err {
        EnvError::Output { path: p, .. } => assert_eq!(p, path),
        other => panic!("expected EnvError::Output, got {other:?}"),
    }
    assert!(err.to_string().contains(path), "{err}");
}

/// Files in the temp folder whose name mentions `tag` (the writer's temporary file too).
fn files_tagged(tag: &str) -> Vec<String> {
    std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.contains(tag))
        .collect()
}

#[test]
fn the_requested_path_holds_a_complete_file_or_what_it_held_before() {
    let tag = format!("silp-mcap-atomic-{}", std::process::id());
    let file = TempFile(std::env::temp_dir().join(format!("{tag}.mcap")));
    std::fs::write(&file.0, b"the previous file").unwrap();
    // A writer dropped before finish (an error mid-rollout) leaves the old file and no
    // temporary one.
    {
        let mut env = ReachEnv::new(EnvConfig::default(), 4).unwrap();
        let mut log = McapRolloutWriter::create(&file.0).unwrap();
        env.reset(None).unwrap();
        log.begin_episode(&env).unwrap();
        let info = env.step(&[0.2, 0.1, -0.1]).unwrap();
        log.log_step(&env, &info).unwrap();
        assert_eq!(
            files_tagged(&tag).len(),
            2,
            "the old file and the temporary one"
        );
        assert_eq!(std::fs::read(&file.0).unwrap(), b"the previous file");
    }
    assert_eq!(std::fs::read(&file.0).unwrap(), b"the previous file");
    assert_eq!(files_tagged(&tag), vec![format!("{tag}.mcap")]);
    // finish renames the complete file into place.
    let (stats, lengths) = write_rollout(&file.0, TaskId::Task2, 2, 5);
    assert_eq!(stats.episodes, 2);
    let bytes = std::fs::read(&file.0).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(
        summary.stats.unwrap().message_count,
        stats.messages,
        "{lengths:?}"
    );
    assert_eq!(files_tagged(&tag), vec![format!("{tag}.mcap")]);
}
