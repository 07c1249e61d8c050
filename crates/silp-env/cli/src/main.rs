//! `silp-env`: roll out a policy into an MCAP file Foxglove opens, and check the task
//! samplers, reachability, random-action collision rate and collision backends.
//!
//! Logging goes to stderr, filtered by the `SILP_LOG` variable (e.g. `SILP_LOG=debug`).

mod env_args;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use env_args::EnvArgs;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use silp_env::mcap_log::McapRolloutWriter;
use silp_env::{
    reachable, Aabb, Contact, EnvConfig, EnvError, FilterOutcome, NativePolicy, RapierScene,
    ReachEnv, SamplerStats, TaskId, TASK1_GOAL, TASK1_START,
};
use silp_graph::{prm_actions, PrmConfig, PrmPlanner};

/// ChaCha stream of the policy's random numbers. The env's episode stream is stream 0 of
/// the same seed, so `--seed S` seeds both without the two sequences overlapping.
const POLICY_STREAM: u64 = 1;
/// ChaCha stream of the reachability points drawn by `check`.
const POINTS_STREAM: u64 = 2;

#[derive(Parser, Debug)]
#[command(
    name = "silp-env",
    version,
    about = "SILP reaching environment: MCAP rollouts and sanity checks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run episodes with a policy and write them to an MCAP file (JSON, Foxglove schemas).
    Rollout(RolloutArgs),
    /// Report sampler acceptance, reachability, random-action collision rate and the
    /// agreement of the fast collision check with a reference backend.
    Check(CheckArgs),
}

/// The policy that picks actions: `random`, `prm`, or a path to an `actor.safetensors`.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Policy {
    /// Uniform random actions in [-1, 1]^3.
    Random,
    /// The PRM baseline as a scripted expert: a roadmap of `--prm-samples` configurations
    /// per episode, A* from the start to a goal configuration, the path split into actions
    /// of at most 0.125 rad per joint; zero actions once the path is done or when none was found.
    Prm,
    /// A trained actor exported by `silp-train`, run natively (no Python).
    Actor(PathBuf),
}

fn parse_policy(s: &str) -> std::result::Result<Policy, String> {
    match s {
        "random" => Ok(Policy::Random),
        "prm" => Ok(Policy::Prm),
        p if p.ends_with(".safetensors") => Ok(Policy::Actor(PathBuf::from(p))),
        other => Err(format!(
            "unknown policy {other:?}; valid: random, prm, or a path to an actor .safetensors file"
        )),
    }
}

impl Policy {
    fn name(&self) -> String {
        match self {
            Policy::Random => "random".into(),
            Policy::Prm => "prm".into(),
            Policy::Actor(p) => p.display().to_string(),
        }
    }
}

/// What the PRM policy did over a rollout.
#[derive(Default)]
struct PrmTally {
    queries: u64,
    found: u64,
    seconds: Vec<f64>,
}

/// Per-episode action source.
enum Actor<'p> {
    Random,
    Script(std::collections::VecDeque<[f64; 3]>),
    Native(&'p mut NativePolicy),
}

impl<'p> Actor<'p> {
    fn start(
        policy: &Policy,
        native: Option<&'p mut NativePolicy>,
        env: &ReachEnv,
        args: &RolloutArgs,
        episode: u64,
        tally: &mut PrmTally,
    ) -> Result<Self> {
        Ok(match policy {
            Policy::Random => Actor::Random,
            Policy::Actor(_) => Actor::Native(native.context("actor policy not loaded")?),
            Policy::Prm => {
                let ep = env.episode().context("episode not started")?;
                let cfg = PrmConfig {
                    samples: usize::try_from(args.prm_samples)?,
                    k: args.prm_k,
                    seed: args.seed ^ episode,
                    ..PrmConfig::default()
                };
                let t0 = Instant::now();
                let prm = PrmPlanner::build(env.arm(), ep.obstacle, &cfg)?;
                let q = prm.query(&ep.start_joints, &ep.goal)?;
                tally.seconds.push(t0.elapsed().as_secs_f64());
                tally.queries += 1;
                let actions = match q.path() {
                    Some(path) => {
                        tally.found += 1;
                        prm_actions(&path.waypoints).into_iter().collect()
                    }
                    None => Default::default(),
                };
                Actor::Script(actions)
            }
        })
    }

    fn act(&mut self, rng: &mut ChaCha8Rng, env: &ReachEnv) -> Result<[f64; 3]> {
        Ok(match self {
            Actor::Random => std::array::from_fn(|_| rng.random_range(-1.0..=1.0)),
            Actor::Script(q) => q.pop_front().unwrap_or([0.0; 3]),
            Actor::Native(p) => p.act(&env.observation())?,
        })
    }
}

/// A collision backend to compare with the fast check.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The fast path alone (no comparison).
    Fast,
    /// parry's generic intersection tests, no pruning (`ArmCollision::check_parry`).
    Parry,
    /// The rapier collider world (`RapierScene`).
    Rapier,
}

impl Backend {
    fn name(self) -> &'static str {
        match self {
            Backend::Fast => "fast",
            Backend::Parry => "parry",
            Backend::Rapier => "rapier",
        }
    }
}

fn parse_task(s: &str) -> std::result::Result<TaskId, EnvError> {
    s.parse()
}

#[derive(clap::Args, Debug)]
struct RolloutArgs {
    #[command(flatten)]
    env: EnvArgs,
    /// Number of episodes to run.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: u64,
    /// Seed of the env's episode stream; the policy draws from another stream of the same seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Policy that picks the actions: random, prm, or a trained actor's .safetensors file.
    #[arg(long, value_parser = parse_policy, default_value = "random")]
    policy: Policy,
    /// Output MCAP file (created or overwritten).
    #[arg(long)]
    out: PathBuf,
    /// PRM policy: configurations sampled per roadmap (the paper's comparison used 100).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    prm_samples: u64,
    /// PRM policy: neighbours each node is connected to.
    #[arg(long, default_value_t = 10)]
    prm_k: usize,
}

#[derive(clap::Args, Debug)]
struct CheckArgs {
    /// Task to check: 1, 2 or 3 (all three when omitted).
    #[arg(long, value_parser = parse_task)]
    task: Option<TaskId>,
    /// Episodes sampled, and rolled out with random actions, per task.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: u64,
    /// Seed of the env's episode stream (other streams of the same seed drive actions and points).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Backend compared with the fast check on every visited configuration.
    #[arg(long, value_enum, default_value_t = Backend::Fast)]
    backend: Backend,
    /// Uniform points drawn per region for the reachability fractions.
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u64).range(1..))]
    points: u64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

fn progress(len: u64, what: &str) -> Result<ProgressBar> {
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
    )?
    .progress_chars("=> ");
    let bar = ProgressBar::new(len).with_style(style);
    bar.set_prefix(what.to_string());
    Ok(bar)
}

fn policy_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

fn rollout(args: &RolloutArgs) -> Result<()> {
    let cfg = args.env.config()?;
    let mut native = match &args.policy {
        Policy::Actor(p) => Some(NativePolicy::load(p)?),
        _ => None,
    };
    let mut env = ReachEnv::new(cfg.clone(), args.seed).context("building the environment")?;
    let mut rng = policy_rng(args.seed, POLICY_STREAM);
    // Every setting is checked before the output file is touched.
    silp_env::mcap_log::check_rollout_episodes(args.episodes)?;
    if matches!(args.policy, Policy::Prm) {
        PrmConfig {
            samples: usize::try_from(args.prm_samples)?,
            k: args.prm_k,
            ..PrmConfig::default()
        }
        .validate()?;
    }
    let mut log = McapRolloutWriter::create(&args.out)?;
    let meta: BTreeMap<String, String> = [
        ("task", cfg.task.to_string()),
        ("episodes", args.episodes.to_string()),
        ("seed", args.seed.to_string()),
        ("policy", args.policy.name()),
        ("scenario", cfg.scenario.kind.to_string()),
        ("safety_filter", cfg.safety_filter.is_some().to_string()),
        ("workspace_exit", cfg.workspace_exit.name().to_string()),
        (
            "collision_handling",
            cfg.collision_handling.name().to_string(),
        ),
        ("max_steps", cfg.max_steps.to_string()),
        ("success_radius", cfg.reward.success_radius.to_string()),
        ("silp_env_version", env!("CARGO_PKG_VERSION").to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    log.write_metadata("silp.rollout", &meta)?;
    let start = Instant::now();
    let bar = progress(args.episodes, "rollout")?;
    bar.set_message("episodes");
    let mut tally = PrmTally::default();
    let (mut projected, mut relaxed, mut backtracked) = (0u64, 0u64, 0u64);
    for episode in 0..args.episodes {
        env.reset(None)?;
        log.begin_episode(&env)?;
        let mut actor = Actor::start(
            &args.policy,
            native.as_mut(),
            &env,
            args,
            episode,
            &mut tally,
        )?;
        while !env.is_done() {
            let a = actor.act(&mut rng, &env)?;
            let info = env.step(&a)?;
            match info.filter.map(|f| f.outcome) {
                Some(FilterOutcome::Projected) => projected += 1,
                Some(FilterOutcome::Relaxed { .. }) => relaxed += 1,
                Some(FilterOutcome::Backtracked { .. }) => backtracked += 1,
                _ => {}
            }
            log.log_step(&env, &info)?;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let stats = log.finish()?;
    let rate = stats.successes as f64 / stats.episodes.max(1) as f64;
    println!(
        "{} episodes, {} steps, success rate {:.3} ({}/{}), {} collisions -> {} ({:.2} s)",
        stats.episodes,
        stats.steps,
        rate,
        stats.successes,
        stats.episodes,
        stats.collisions,
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    if let Some(f) = cfg.safety_filter {
        println!(
            "safety filter (margin {} m): {projected} actions projected, {relaxed} relaxed (infeasible QP fallback), {backtracked} scaled back by the exact check",
            f.margin
        );
    }
    if tally.queries > 0 {
        tally.seconds.sort_by(f64::total_cmp);
        println!(
            "PRM ({} samples, k = {}): path found in {}/{} episodes, median {:.2} ms per build + query",
            args.prm_samples,
            args.prm_k,
            tally.found,
            tally.queries,
            1e3 * tally.seconds[tally.seconds.len() / 2]
        );
    }
    Ok(())
}

/// What `check` measured for one task.
struct TaskReport {
    task: TaskId,
    sampler: SamplerStats,
    /// `(JSON key, table label, reachable points, points drawn)` per region.
    reach: Vec<(&'static str, &'static str, u64, u64)>,
    episodes: u64,
    steps: u64,
    collisions: u64,
    successes: u64,
    /// Configurations compared with the backend, collision-flag disagreements, and
    /// configurations whose first contact differs.
    agreement: Option<(u64, u64, u64)>,
}

fn ratio(a: u64, b: u64) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// Compares the fast check with a reference backend on configurations.
struct Comparer {
    backend: Backend,
    rapier: Option<RapierScene>,
    configs: u64,
    disagreements: u64,
    contact_mismatches: u64,
}

impl Comparer {
    fn new(backend: Backend) -> Self {
        Self {
            backend,
            rapier: None,
            configs: 0,
            disagreements: 0,
            contact_mismatches: 0,
        }
    }

    /// Called at the start of each episode.
    fn set_obstacle(&mut self, env: &ReachEnv, obstacle: &Aabb) {
        if self.backend != Backend::Rapier {
            return;
        }
        match &mut self.rapier {
            Some(scene) => scene.set_obstacle(obstacle),
            None => self.rapier = Some(RapierScene::new(env.arm(), obstacle)),
        }
    }

    fn compare(&mut self, env: &ReachEnv, joints: &[f64; 3], obstacle: &Aabb) {
        let reference: Contact = match (self.backend, &mut self.rapier) {
            (Backend::Fast, _) => return,
            (Backend::Parry, _) => env.arm().check_parry(joints, obstacle),
            (Backend::Rapier, Some(scene)) => scene.check(joints),
            (Backend::Rapier, None) => return,
        };
        let fast = env.arm().check(joints, obstacle);
        self.configs += 1;
        if fast.is_collision() != reference.is_collision() {
            self.disagreements += 1;
            log::warn!(
                "{} disagrees with the fast check at {joints:?} (obstacle {obstacle:?}): fast {fast:?}, {} {reference:?}",
                self.backend.name(),
                self.backend.name()
            );
        }
        if fast != reference {
            self.contact_mismatches += 1;
        }
    }
}

fn check_task(task: TaskId, args: &CheckArgs, bar: &ProgressBar) -> Result<TaskReport> {
    let cfg = EnvConfig {
        task,
        ..EnvConfig::default()
    };
    let workspace = cfg.workspace;
    let mut env = ReachEnv::new(cfg, args.seed).context("building the environment")?;
    let mut rng = policy_rng(args.seed, POLICY_STREAM);
    let mut cmp = Comparer::new(args.backend);
    let (mut steps, mut collisions, mut successes) = (0u64, 0u64, 0u64);
    bar.set_message(task.to_string());
    for _ in 0..args.episodes {
        env.reset(None)?;
        let obstacle = env
            .episode()
            .map(|e| e.obstacle)
            .context("reset left no episode")?;
        cmp.set_obstacle(&env, &obstacle);
        cmp.compare(&env, &env.joints(), &obstacle);
        while !env.is_done() {
            let a = Actor::Random.act(&mut rng, &env)?;
            let commanded = env.robot().step_joints(&env.joints(), &a);
            cmp.compare(&env, &commanded, &obstacle);
            let info = env.step(&a)?;
            steps += 1;
            collisions += u64::from(info.collided);
            successes += u64::from(info.success);
            if info.collided && info.recovery_action.is_some() {
                cmp.compare(&env, &env.joints(), &obstacle);
            }
        }
        bar.inc(1);
    }
    let regions: Vec<(&'static str, &'static str, Aabb)> = match task {
        TaskId::Task1 => vec![
            ("start_region", "task-1 start region", TASK1_START),
            ("goal_region", "task-1 goal region", TASK1_GOAL),
        ],
        _ => vec![("workspace", "workspace", workspace)],
    };
    let mut prng = policy_rng(args.seed, POINTS_STREAM);
    let mut reach = Vec::new();
    for (key, label, region) in regions {
        let mut ok = 0u64;
        for _ in 0..args.points {
            ok += u64::from(reachable(env.robot(), &region.sample(&mut prng))?);
        }
        reach.push((key, label, ok, args.points));
    }
    let agreement = (args.backend != Backend::Fast).then_some((
        cmp.configs,
        cmp.disagreements,
        cmp.contact_mismatches,
    ));
    Ok(TaskReport {
        task,
        sampler: env.sampler_stats(),
        reach,
        episodes: args.episodes,
        steps,
        collisions,
        successes,
        agreement,
    })
}

fn report_json(args: &CheckArgs, reports: &[TaskReport]) -> Value {
    let tasks: Vec<Value> = reports
        .iter()
        .map(|r| {
            let s = &r.sampler;
            let reach: serde_json::Map<String, Value> = r
                .reach
                .iter()
                .map(|(key, _, ok, n)| {
                    (
                        key.to_string(),
                        json!({"reachable": ok, "points": n, "fraction": ratio(*ok, *n)}),
                    )
                })
                .collect();
            json!({
                "task": r.task.to_string(),
                "sampler": {
                    "draws": s.draws,
                    "accepted": s.accepted,
                    "acceptance_rate": ratio(s.accepted, s.draws),
                    "order_rejected": s.order_rejected,
                    "start_unreachable": s.start_unreachable,
                    "start_colliding": s.start_colliding,
                    "goal_unreachable": s.goal_unreachable,
                    "goal_colliding": s.goal_colliding,
                    "start_at_goal": s.start_at_goal,
                },
                "reachability": reach,
                "random_actions": {
                    "episodes": r.episodes,
                    "steps": r.steps,
                    "collisions": r.collisions,
                    "collision_rate": ratio(r.collisions, r.steps),
                    "successes": r.successes,
                },
                "backend_agreement": r.agreement.map(|(configs, dis, mism)| json!({
                    "backend": args.backend.name(),
                    "configurations": configs,
                    "disagreements": dis,
                    "contact_mismatches": mism,
                })),
            })
        })
        .collect();
    json!({
        "seed": args.seed,
        "episodes": args.episodes,
        "points": args.points,
        "backend": args.backend.name(),
        "tasks": tasks,
    })
}

fn report_table(args: &CheckArgs, reports: &[TaskReport]) -> String {
    let mut rows: Vec<(String, Vec<String>)> = Vec::new();
    let mut row = |label: &str, f: &dyn Fn(&TaskReport) -> String| {
        rows.push((label.to_string(), reports.iter().map(f).collect()));
    };
    row("sampler draws", &|r| r.sampler.draws.to_string());
    row("sampler accepted", &|r| r.sampler.accepted.to_string());
    row("acceptance rate", &|r| {
        format!("{:.4}", ratio(r.sampler.accepted, r.sampler.draws))
    });
    row("rejected: not d2 > d1 > d3", &|r| {
        r.sampler.order_rejected.to_string()
    });
    row("rejected: start unreachable", &|r| {
        r.sampler.start_unreachable.to_string()
    });
    row("rejected: start colliding", &|r| {
        r.sampler.start_colliding.to_string()
    });
    row("rejected: goal unreachable", &|r| {
        r.sampler.goal_unreachable.to_string()
    });
    row("rejected: goal colliding", &|r| {
        r.sampler.goal_colliding.to_string()
    });
    row("rejected: start at goal", &|r| {
        r.sampler.start_at_goal.to_string()
    });
    let mut regions: Vec<&str> = Vec::new();
    for r in reports {
        for (_, label, _, _) in &r.reach {
            if !regions.contains(label) {
                regions.push(label);
            }
        }
    }
    for region in regions {
        row(&format!("reachable: {region}"), &|r| {
            r.reach
                .iter()
                .find(|(_, label, _, _)| *label == region)
                .map_or_else(
                    || "-".to_string(),
                    |(_, _, ok, n)| format!("{:.4}", ratio(*ok, *n)),
                )
        });
    }
    row("random actions: steps", &|r| r.steps.to_string());
    row("random actions: collisions", &|r| r.collisions.to_string());
    row("random actions: collision rate", &|r| {
        format!("{:.4}", ratio(r.collisions, r.steps))
    });
    row("random actions: successes", &|r| {
        format!("{}/{}", r.successes, r.episodes)
    });
    if args.backend != Backend::Fast {
        let b = args.backend.name();
        row(&format!("fast vs {b}: configurations"), &|r| {
            r.agreement.map_or(0, |a| a.0).to_string()
        });
        row(&format!("fast vs {b}: disagreements"), &|r| {
            r.agreement.map_or(0, |a| a.1).to_string()
        });
        row(&format!("fast vs {b}: first-contact mismatches"), &|r| {
            r.agreement.map_or(0, |a| a.2).to_string()
        });
    }
    let label_w = rows.iter().map(|(l, _)| l.len()).max().unwrap_or(0);
    let col_w = 10;
    let mut out = format!(
        "silp-env check: seed {}, {} episodes per task, {} points per region, backend {}\n",
        args.seed,
        args.episodes,
        args.points,
        args.backend.name()
    );
    out += &format!("{:label_w$}", "");
    for r in reports {
        out += &format!("  {:>col_w$}", r.task.to_string());
    }
    out.push('\n');
    for (label, cells) in rows {
        out += &format!("{label:label_w$}");
        for c in cells {
            out += &format!("  {c:>col_w$}");
        }
        out.push('\n');
    }
    out
}

fn check(args: &CheckArgs) -> Result<()> {
    let tasks = match args.task {
        Some(t) => vec![t],
        None => vec![TaskId::Task1, TaskId::Task2, TaskId::Task3],
    };
    let bar = progress(args.episodes * tasks.len() as u64, "check")?;
    let reports = tasks
        .iter()
        .map(|&t| check_task(t, args, &bar))
        .collect::<Result<Vec<_>>>()?;
    bar.finish_and_clear();
    if args.json {
        println!("{}", report_json(args, &reports));
    } else {
        print!("{}", report_table(args, &reports));
    }
    Ok(())
}

fn main() -> Result<()> {
    let _ = env_logger::try_init_from_env("SILP_LOG");
    let cli = Cli::parse();
    match &cli.command {
        Command::Rollout(args) => rollout(args),
        Command::Check(args) => check(args),
    }
}
