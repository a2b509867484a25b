//! Speed targets (1 torch thread): one SAC gradient step (256×256, batch 256) and a policy
//! rollout over a 2,000-point path (target ≤ 50 ms).
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use uv_rl::buffer::ReplayBuffer;
use uv_rl::env::print::{PrintMdp, PrintTask};
use uv_rl::nets::NetSpec;
use uv_rl::params::SacParams;
use uv_rl::policy::Policy;
use uv_rl::rng::Rng;
use uv_rl::sac::{Imitation, Sac};

fn bench(c: &mut Criterion) {
    tch::set_num_threads(1);
    tch::manual_seed(0);
    let spec = NetSpec {
        obs_dim: 34,
        act_dim: 6,
        hidden: vec![256, 256],
    };
    let mut agent = Sac::new(spec.clone(), SacParams::default()).expect("networks build");
    let mut buf = ReplayBuffer::new(34, 6, 10_000);
    let mut rng = Rng::new(0);
    for _ in 0..10_000 {
        let o: Vec<f32> = (0..34).map(|_| rng.normal() as f32).collect();
        let a: Vec<f32> = (0..6).map(|_| rng.range(-1.0, 1.0) as f32).collect();
        buf.push(&o, &a, -1.0, &o, false);
    }
    c.bench_function("sac_gradient_step_256x256_batch256", |b| {
        b.iter(|| {
            let batch = buf.sample(256, &mut rng);
            agent.update(&batch, Imitation::None, None)
        })
    });
    let dir = std::env::temp_dir().join("uv_rl_bench_policy.safetensors");
    agent.save_policy(&dir).expect("save");
    let policy = Policy::load(&dir, spec).expect("load");
    let (robot, tcp) = uv_rl::testing::robot();
    let (reference, _) = uv_rl::testing::synthetic_path(&robot, tcp, 2000);
    let task = Arc::new(PrintTask::new(robot.clone(), tcp, &reference, None).expect("task"));
    let mdp = PrintMdp {
        task: task.clone(),
        params: Default::default(),
    };
    let q0 = uv_rl::plan::initial_joints(&robot, tcp, &task, &[0.0, -1.57, 1.74, 0.0, 1.05, 0.0])
        .expect("ik");
    c.bench_function("policy_rollout_2000_points", |b| {
        b.iter(|| uv_rl::plan::rollout(&mdp, Some(&policy), q0))
    });
    let obs = vec![0.1f32; 34];
    c.bench_function("policy_inference_batch1", |b| b.iter(|| policy.act(&obs)));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
