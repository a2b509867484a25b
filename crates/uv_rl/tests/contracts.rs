#![allow(clippy::unwrap_used)]
//! Contract tests (one contract each, 1 torch thread): environment checker on both
//! environments, seeded determinism, SAC learns a toy task, save/load round trip (also the
//! policy alone), the discriminator separates expert from random samples.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use uv_rl::env::print::{PrintEnv, PrintMdp, PrintTask};
use uv_rl::env::reacher::ReacherEnv;
use uv_rl::env::toy::ToyEnv;
use uv_rl::env::{check_env, Env};
use uv_rl::nets::NetSpec;
use uv_rl::params::{ExpertParams, RlParams};
use uv_rl::policy::Policy;
use uv_rl::sac::Sac;
use uv_rl::train::{evaluate, omega, Algo, Trainer};

/// libtorch's generator and thread pool are process-wide: torch tests run one at a time.
static TORCH: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn lock() -> std::sync::MutexGuard<'static, ()> {
    let g = TORCH.lock().unwrap_or_else(|e| e.into_inner());
    tch::set_num_threads(1);
    g
}

fn small(params: &mut RlParams) {
    params.sac.hidden = vec![64, 64];
    params.sac.batch_size = 64;
    params.sac.learning_starts = 300;
}

fn print_task(n: usize) -> Arc<PrintTask> {
    let (robot, tcp) = uv_rl::testing::robot();
    let (reference, traj) = uv_rl::testing::synthetic_path(&robot, tcp, n);
    Arc::new(PrintTask::new(robot, tcp, &reference, Some(&traj)).unwrap())
}

#[test]
fn env_checker_passes_on_both_environments() {
    let _g = lock();
    let (robot, tcp) = uv_rl::testing::robot();
    let mut reacher = ReacherEnv::new(robot, tcp, Default::default(), 0);
    let r = check_env(&mut reacher, 5, 300).unwrap();
    assert_eq!((r.obs_dim, r.act_dim), (15, 6));
    assert!(
        r.episodes >= 5 && r.reward_min >= 0.0 && r.reward_max <= 1.0,
        "{r:?}"
    );
    let mut print = PrintEnv::new(print_task(200), Default::default(), 0).unwrap();
    let r = check_env(&mut print, 5, 300).unwrap();
    assert_eq!((r.obs_dim, r.act_dim), (34, 6));
    assert!(r.episodes >= 5 && r.reward_max <= 0.0, "{r:?}");
}

#[test]
fn the_expert_action_tracks_the_synthetic_path_exactly() {
    let task = print_task(200);
    let mdp = PrintMdp {
        task: task.clone(),
        params: Default::default(),
    };
    let demos =
        uv_rl::expert::print_demos(&mdp, &task.expert_q, &ExpertParams::default(), 1).unwrap();
    assert_eq!(demos.len(), 199 * 5);
    // only a few perturbed at-rest copies need more than the correction bound
    assert!(
        demos.clipped * 100 < demos.len(),
        "{} clipped",
        demos.clipped
    );
    // replaying the unperturbed expert labels reproduces the expert's joints
    let mut env = PrintEnv::new(
        task.clone(),
        uv_rl::params::PrintMdpParams {
            horizon: 0,
            start_noise_rad: 0.0,
            p_start_at_rest: 1.0,
            ..Default::default()
        },
        0,
    )
    .unwrap();
    env.reset(Some(0));
    for i in 0..199 {
        let a = mdp.action_towards(env.state(), &task.expert_q[i + 1]);
        let st = env.step(&a);
        assert!(env.last_errors.0 < 1e-6, "step {i}: {:?}", env.last_errors);
        assert!(!st.terminated);
    }
}

#[test]
fn same_seed_gives_identical_first_1000_rewards() {
    let _g = lock();
    let run = || {
        let mut p = RlParams::default();
        small(&mut p);
        let envs: Vec<Box<dyn Env>> = vec![Box::new(
            PrintEnv::new(print_task(120), p.print.clone(), 0).unwrap(),
        )];
        let mut t = Trainer::new(Algo::Sac, p, envs, None, 11).unwrap();
        t.step_rewards = Some(Vec::new());
        while t.env_steps < 1000 {
            t.step().unwrap();
        }
        t.step_rewards.unwrap()
    };
    let (a, b) = (run(), run());
    assert_eq!(a.len(), 1000);
    assert_eq!(a, b);
}

#[test]
fn sac_solves_the_toy_task() {
    let _g = lock();
    let mut p = RlParams::default();
    small(&mut p);
    p.sac.learning_starts = 500;
    let envs: Vec<Box<dyn Env>> = vec![Box::new(ToyEnv::new(0))];
    let mut t = Trainer::new(Algo::Sac, p, envs, None, 3).unwrap();
    let stop = AtomicBool::new(false);
    t.run(150, &stop, &mut |_, _| Ok(())).unwrap();
    let (reward, _) = evaluate(&t.agent, &mut ToyEnv::new(99), 20, 1000);
    // random actions return about −10; the optimum about −1.2 on average
    assert!(reward > -2.5, "toy return {reward}");
}

#[test]
fn checkpoint_and_policy_round_trip() {
    let _g = lock();
    let mut p = RlParams::default();
    small(&mut p);
    p.sac.learning_starts = 100;
    let (robot, tcp) = uv_rl::testing::robot();
    let mut demo_env = ReacherEnv::new(robot.clone(), tcp, p.reacher.clone(), 0);
    let demos = uv_rl::expert::reacher_demos(&mut demo_env, 5, 0);
    let envs: Vec<Box<dyn Env>> = vec![Box::new(ReacherEnv::new(robot, tcp, p.reacher.clone(), 0))];
    let mut t = Trainer::new(Algo::GailSac, p.clone(), envs, Some(demos), 5).unwrap();
    while t.env_steps < 300 {
        t.step().unwrap();
    }
    let dir = std::env::temp_dir().join(format!("uv_rl_ckpt_{}", std::process::id()));
    t.save_checkpoint(&dir, "reacher").unwrap();
    let obs: Vec<Vec<f32>> = (0..4)
        .map(|k| (0..15).map(|i| ((i * 7 + k) % 5) as f32 * 0.1).collect())
        .collect();
    let before = t.agent.act_batch(&obs, true);
    let spec = NetSpec {
        obs_dim: 15,
        act_dim: 6,
        hidden: vec![64, 64],
    };
    let mut fresh = Sac::new(spec.clone(), p.sac.clone()).unwrap();
    assert_ne!(fresh.act_batch(&obs, true), before);
    fresh.load(&dir).unwrap();
    assert_eq!(fresh.act_batch(&obs, true), before);
    // the policy alone, through the same builder
    let policy = Policy::load(&dir.join("actor.safetensors"), spec).unwrap();
    for (o, a) in obs.iter().zip(&before) {
        // batch 1 vs batch 4 may take different kernels: equal to float rounding
        for (x, y) in policy.act(o).iter().zip(a) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
        // the dense inference copy and libtorch agree
        for (x, y) in policy.act(o).iter().zip(policy.act_torch(o)) {
            assert!((x - y).abs() < 1e-5, "dense {x} vs libtorch {y}");
        }
    }
    // resume
    let envs: Vec<Box<dyn Env>> = vec![Box::new(ReacherEnv::new(
        uv_rl::testing::robot().0,
        tcp,
        p.reacher.clone(),
        0,
    ))];
    let mut demo_env = ReacherEnv::new(uv_rl::testing::robot().0, tcp, p.reacher.clone(), 0);
    let demos = uv_rl::expert::reacher_demos(&mut demo_env, 5, 0);
    let mut t2 = Trainer::new(Algo::GailSac, p, envs, Some(demos), 6).unwrap();
    let st = t2.load_checkpoint(&dir).unwrap();
    assert_eq!((t2.episode, t2.env_steps), (st.episode, 300));
    assert_eq!(t2.agent.act_batch(&obs, true), before);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn discriminator_separates_expert_from_random_samples() {
    let _g = lock();
    let (robot, tcp) = uv_rl::testing::robot();
    let mut env = ReacherEnv::new(robot, tcp, Default::default(), 0);
    let demos = uv_rl::expert::reacher_demos(&mut env, 20, 0);
    tch::manual_seed(0);
    let spec = NetSpec {
        obs_dim: 15,
        act_dim: 6,
        hidden: vec![64, 64],
    };
    let mut disc = uv_rl::gail::GailDiscriminator::new(&spec, 1e-3).unwrap();
    let mut rng = uv_rl::rng::Rng::new(1);
    let random_like = |obs: &tch::Tensor| obs.size()[0];
    for _ in 0..400 {
        let (eo, ea) = demos.sample(128, &mut rng);
        let (po, _) = demos.sample(128, &mut rng);
        let pa = tch::Tensor::rand([random_like(&po), 6], (tch::Kind::Float, tch::Device::Cpu))
            * 2.0
            - 1.0;
        disc.update(&eo, &ea, &po, &pa, 0.0);
    }
    let (eo, ea) = demos.sample(512, &mut rng);
    let pa = tch::Tensor::rand([512, 6], (tch::Kind::Float, tch::Device::Cpu)) * 2.0 - 1.0;
    let de = disc
        .probability(&eo, &ea)
        .mean(tch::Kind::Float)
        .double_value(&[]);
    let dp = disc
        .probability(&eo, &pa)
        .mean(tch::Kind::Float)
        .double_value(&[]);
    assert!(de > 0.8 && dp < 0.2, "D(expert) {de}, D(random) {dp}");
}

#[test]
fn planning_notes_a_reference_with_coarser_steps_than_the_policy_was_trained_on() {
    let task = print_task(50);
    let (trained_deg, trained_mm) = (task.max_rotation_step_deg(), task.max_step_mm());
    assert!(
        trained_deg > 0.0 && trained_mm > 0.0,
        "the synthetic path moves and turns"
    );
    let mut meta = uv_rl::policy::PolicyMeta {
        spec: NetSpec {
            obs_dim: 34,
            act_dim: 6,
            hidden: vec![8],
        },
        env: "print".into(),
        algo: "gail-sac".into(),
        print: Default::default(),
        recipe: "test".into(),
        seed: 0,
        episodes: 0,
        reference: "synthetic".into(),
        max_rotation_step_deg: Some(trained_deg),
        max_step_mm: Some(trained_mm),
        checkpoint: None,
    };
    let notes = |m: &uv_rl::policy::PolicyMeta| uv_rl::plan::reference_step_notes(&task, m);
    // the reference it was trained on: no note; an older file without the figures: none
    assert!(notes(&meta).is_empty());
    let json = serde_json::to_string(&meta).unwrap();
    assert_eq!(
        serde_json::from_str::<uv_rl::policy::PolicyMeta>(&json).unwrap(),
        meta
    );
    let older = uv_rl::policy::PolicyMeta {
        max_rotation_step_deg: None,
        max_step_mm: None,
        checkpoint: None,
        ..meta.clone()
    };
    assert!(notes(&older).is_empty());
    let json = serde_json::to_string(&older).unwrap();
    assert!(!json.contains("max_rotation_step_deg") && !json.contains("max_step_mm"));
    // trained on finer steps than this reference has: one note per figure, naming the point
    // with the largest step and both values
    meta.max_rotation_step_deg = Some(trained_deg / 4.0);
    meta.max_step_mm = Some(trained_mm / 4.0);
    let n = notes(&meta);
    assert_eq!(n.len(), 2, "{n:?}");
    let at = |v: &[f64]| {
        (1..task.len())
            .max_by(|a, b| v[*a].total_cmp(&v[*b]))
            .unwrap()
    };
    let i_rot = at(&task.rot_step_rad);
    let steps: Vec<f64> = (0..task.len()).map(|i| task.step_m(i)).collect();
    let i_step = at(&steps);
    assert!(
        n[0].contains(&format!("{trained_deg:.2}°"))
            && n[0].contains(&format!("{:.2}°", trained_deg / 4.0))
            && n[0].contains(&format!("point {i_rot}")),
        "{}",
        n[0]
    );
    assert!(
        n[1].contains(&format!("{trained_mm:.2} mm"))
            && n[1].contains(&format!("{:.2} mm", trained_mm / 4.0))
            && n[1].contains(&format!("point {i_step}")),
        "{}",
        n[1]
    );
}

#[test]
fn turn_points_include_the_expert_s_large_corrections_when_asked() {
    let task = print_task(120);
    let label = |mdp: &PrintMdp, i: usize| {
        mdp.action_towards(
            &mdp.expert_state(&task.expert_q, i - 1, true),
            &task.expert_q[i],
        )
        .iter()
        .fold(0.0f64, |m, a| m.max(f64::from(a.abs())))
    };
    let mut mdp = PrintMdp {
        task: task.clone(),
        params: uv_rl::params::PrintMdpParams {
            turn_min_deg: 1e9,
            ..Default::default()
        },
    };
    // no step turns by 1e9°, and the correction criterion is off by default
    assert!(mdp.turn_points().is_empty());
    let largest = (1..task.len()).map(|i| label(&mdp, i)).fold(0.0, f64::max);
    assert!(largest > 0.0, "the synthetic expert needs some correction");
    mdp.params.turn_min_correction = largest / 2.0;
    let turns = mdp.turn_points();
    assert!(!turns.is_empty());
    for i in 1..task.len() {
        assert_eq!(
            turns.contains(&i),
            label(&mdp, i) > largest / 2.0,
            "point {i}: label {}",
            label(&mdp, i)
        );
    }
    // out of range is a params error naming the field
    let e = RlParams::from_yaml_str("x.yaml", "print:\n  turn_min_correction: 2\n").unwrap_err();
    assert!(
        e.to_string()
            .starts_with("x.yaml: print.turn_min_correction = 2 must be in [0, 1]"),
        "{e}"
    );
}

#[test]
fn omega_follows_eq_27() {
    assert!((omega(0, 200) - 1.0 / (1.0 + (-5.0f64).exp())).abs() < 1e-12);
    assert!((omega(100, 200) - 0.5).abs() < 1e-12);
    assert_eq!(omega(201, 200), 0.0);
}

#[test]
fn whole_path_evaluation_logs_every_round_and_keeps_the_best_policy() {
    let _g = lock();
    let mut p = RlParams::default();
    small(&mut p);
    p.sac.actor_ema = 0.99;
    let task = print_task(150);
    let mdp = PrintMdp {
        task: task.clone(),
        params: p.print.clone(),
    };
    let demos = uv_rl::expert::print_demos(&mdp, &task.expert_q, &p.expert, 1).unwrap();
    let envs: Vec<Box<dyn Env>> = vec![Box::new(
        PrintEnv::new(task.clone(), p.print.clone(), 0).unwrap(),
    )];
    let mut t = Trainer::new(Algo::BcSac, p.clone(), envs, Some(demos), 4).unwrap();
    let dir = std::env::temp_dir().join(format!("uv_rl_eval_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    let best = dir.join("best").join("policy.safetensors");
    t.eval = Some(uv_rl::train::PathEval {
        parts: vec![("synthetic".into(), mdp.clone())],
        every_env_steps: 100,
        csv: dir.join("eval.csv"),
        best_policy: best.clone(),
        meta: uv_rl::policy::PolicyMeta {
            spec: t.agent.spec.clone(),
            env: "print".into(),
            algo: "bc-sac".into(),
            print: p.print.clone(),
            recipe: "test".into(),
            seed: 4,
            episodes: 0,
            reference: "synthetic".into(),
            max_rotation_step_deg: Some(task.max_rotation_step_deg()),
            max_step_mm: Some(task.max_step_mm()),
            checkpoint: None,
        },
    });
    while t.env_steps < 1000 {
        t.step().unwrap();
    }
    // learning starts at 300 env steps: rounds at 300, 400, …, 1000
    let rows: Vec<Vec<f64>> = std::fs::read_to_string(dir.join("eval.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 8);
    assert_eq!(
        rows.iter().map(|r| r[1] as usize).collect::<Vec<_>>(),
        (3..=10).map(|k| k * 100).collect::<Vec<_>>()
    );
    let b = t.best_eval.unwrap();
    let min = rows.iter().map(|r| r[3]).fold(f64::INFINITY, f64::min);
    assert!((b.max_error_mm - min).abs() < 1e-3, "{b:?} vs {min}");
    // the kept file is that policy: planning with it gives the logged figure again
    let policy = uv_rl::policy::PrintPolicy::load(&best).unwrap();
    assert_eq!(policy.meta.episodes, b.episode);
    let r = uv_rl::plan::rollout(&mdp, Some(&policy.policy), task.expert_q[0]);
    assert!((r.max_position_error_mm() - b.max_error_mm).abs() < 1e-9);
    // and training can resume from it
    let envs: Vec<Box<dyn Env>> = vec![Box::new(PrintEnv::new(task, p.print.clone(), 0).unwrap())];
    let demos = uv_rl::expert::print_demos(&mdp, &mdp.task.expert_q, &p.expert, 1).unwrap();
    let mut t2 = Trainer::new(Algo::BcSac, p, envs, Some(demos), 5).unwrap();
    let st = t2
        .load_checkpoint(&dir.join("best").join("checkpoint"))
        .unwrap();
    assert_eq!(st.episode, b.episode);
    let resumed = t2.agent.deployed_policy().unwrap();
    let o = mdp.observe(&mdp.expert_state(&mdp.task.expert_q, 10, true));
    assert_eq!(resumed.act(&o), policy.policy.act(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_corpus_job_trains_on_every_part_and_evaluates_each_selection_part() {
    let _g = lock();
    let (robot, tcp) = uv_rl::testing::robot();
    let part = |name: &str, n: usize| {
        let (reference, expert) = uv_rl::testing::synthetic_path(&robot, tcp, n);
        uv_rl::job::PrintJob {
            reference,
            reference_name: name.into(),
            expert,
            window: None,
        }
    };
    let mut p = RlParams::default();
    small(&mut p);
    p.print.observation = uv_rl::params::Observation::Relative;
    p.train.eval_every_env_steps = 200;
    p.train.select = uv_rl::params::EvalSelection::PartsGeometricMean;
    p.dagger.every_env_steps = 200;
    p.dagger.horizon = 0;
    let dir = std::env::temp_dir().join(format!("uv_rl_corpus_{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let job = uv_rl::job::Job {
        env: uv_rl::job::EnvKind::Print,
        algo: Algo::GailSac,
        episodes: 400,
        seed: 2,
        params: p,
        params_name: "test".into(),
        out: dir.clone(),
        resume: None,
        init_actor: None,
        print: vec![part("short", 60), part("long", 140)],
        select: vec![part("sel_a", 80), part("sel_b", 100)],
        progress: false,
        reseed: false,
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let s = uv_rl::job::run(&job, robot.clone(), tcp, &stop).unwrap();
    // learning starts at 300 env steps: at least one evaluation at 400
    assert!(s.env_steps >= 400, "{s:?}");
    let table = |f: &str| -> Vec<Vec<String>> {
        std::fs::read_to_string(dir.join(f))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(str::to_owned).collect())
            .collect()
    };
    let parts = table("eval_parts.csv");
    let evals = table("eval.csv");
    assert!(!evals.is_empty());
    assert_eq!(parts.len(), 2 * evals.len());
    for (k, e) in evals.iter().enumerate() {
        let (a, b) = (&parts[2 * k], &parts[2 * k + 1]);
        assert_eq!((a[2].as_str(), b[2].as_str()), ("sel_a", "sel_b"));
        // the evaluation's figure is the worst part's
        let worst = a[3].parse::<f64>().unwrap().max(b[3].parse().unwrap());
        assert!(
            (e[3].parse::<f64>().unwrap() - worst).abs() < 1e-3,
            "{e:?} {a:?} {b:?}"
        );
    }
    let best: uv_rl::train::EvalRecord =
        serde_json::from_str(&std::fs::read_to_string(dir.join("best/eval.json")).unwrap())
            .unwrap();
    let g = best.parts_geomean_max_error_mm.unwrap();
    assert!(g <= best.max_error_mm + 1e-12, "{best:?}");
    let meta = uv_rl::policy::PrintPolicy::load(&dir.join("policy.safetensors"))
        .unwrap()
        .meta;
    assert_eq!(meta.reference, "short + long");
    assert_eq!(meta.print.observation, uv_rl::params::Observation::Relative);
    std::fs::remove_dir_all(&dir).ok();
}
