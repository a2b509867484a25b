//! GA and PSO baselines (paper §5.4, Eq. 28–30).
//!
//! As in the paper, the joint path is first obtained by inverse kinematics (our MOVE
//! planner) and then optimised in joint space against the fitness of Eq. 28:
//!
//! f = w1·E_cartesian + w2·E_joint-smooth + w3·E_cartesian-smooth, with
//! * E_cartesian (Eq. 29) = mean_i ( ‖p_i − p_i^ref‖² [mm²] + λ·‖log(R_iᵀ R_i^ref)‖_F² [rad²] ),
//! * E_joint-smooth (Eq. 30) = mean_i Σ_j (q_{i+1,j} − 2q_{i,j} + q_{i−1,j})² [rad²],
//! * E_cartesian-smooth (not defined in the paper; our reading) =
//!   mean_i ‖p_{i+1} − 2p_i + p_{i−1}‖² [mm²], the TCP path's second difference.
//!
//! Means instead of the paper's sums keep the weights independent of the path length.
//! The paper does not say what the metaheuristics' decision variables are; optimising
//! 6 × N joint values directly is far beyond a GA/PSO budget, so the decision vector is
//! a correction of the IK path by `control_points` knots per joint, linearly
//! interpolated along the path and bounded by ±`max_correction_deg`. Seeded, deterministic.

use nalgebra::Isometry3;
use uv_kinematics::{FrameId, Joints, Robot, N_JOINTS};

use uv_core::SplitMix64;

pub use crate::params::{FitnessParams, GaParams, PsoParams};

/// The Eq. 28 objective over a seed joint path.
#[derive(Debug)]
pub struct Fitness<'a> {
    robot: &'a Robot,
    tcp: FrameId,
    targets: &'a [Isometry3<f64>],
    seed: &'a [Joints],
    p: FitnessParams,
    dim: usize,
    bound_rad: f64,
}

impl<'a> Fitness<'a> {
    pub fn new(
        robot: &'a Robot,
        tcp: FrameId,
        targets: &'a [Isometry3<f64>],
        seed: &'a [Joints],
        p: FitnessParams,
    ) -> Self {
        let k = p.control_points.max(2);
        Fitness {
            robot,
            tcp,
            targets,
            seed,
            dim: k * N_JOINTS,
            bound_rad: p.max_correction_deg.to_radians(),
            p: FitnessParams {
                control_points: k,
                ..p
            },
        }
    }

    /// Length of the decision vector.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Bound of every decision variable (rad).
    pub fn bound_rad(&self) -> f64 {
        self.bound_rad
    }

    /// The joint path for decision vector `x` (seed + interpolated correction).
    pub fn path(&self, x: &[f64]) -> Vec<Joints> {
        let n = self.seed.len();
        let k = self.p.control_points;
        (0..n)
            .map(|i| {
                let u = if n > 1 {
                    i as f64 / (n - 1) as f64 * (k - 1) as f64
                } else {
                    0.0
                };
                let a = (u.floor() as usize).min(k - 2);
                let t = u - a as f64;
                std::array::from_fn(|j| {
                    self.seed[i][j]
                        + (1.0 - t) * x[a * N_JOINTS + j]
                        + t * x[(a + 1) * N_JOINTS + j]
                })
            })
            .collect()
    }

    /// Eq. 28 for decision vector `x` (lower is better).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let q = self.path(x);
        self.eval_path(&q)
    }

    /// Eq. 28 for a whole joint path.
    pub fn eval_path(&self, q: &[Joints]) -> f64 {
        let n = q.len();
        if n == 0 {
            return 0.0;
        }
        let mut e_cart = 0.0;
        let mut pos_mm = Vec::with_capacity(n);
        for (qi, t) in q.iter().zip(self.targets) {
            let pose = self.robot.fk(qi, self.tcp);
            let dp = (pose.translation.vector - t.translation.vector) * 1000.0;
            let rot = (pose.rotation.inverse() * t.rotation).scaled_axis();
            // ‖log(R)‖_F² = 2θ² for a rotation by θ
            e_cart += dp.norm_squared() + self.p.lambda * 2.0 * rot.norm_squared();
            pos_mm.push(pose.translation.vector * 1000.0);
        }
        let mut e_joint = 0.0;
        let mut e_cs = 0.0;
        for i in 1..n.saturating_sub(1) {
            for j in 0..N_JOINTS {
                let d = q[i + 1][j] - 2.0 * q[i][j] + q[i - 1][j];
                e_joint += d * d;
            }
            e_cs += (pos_mm[i + 1] - 2.0 * pos_mm[i] + pos_mm[i - 1]).norm_squared();
        }
        let nf = n as f64;
        self.p.w_cartesian * e_cart / nf
            + self.p.w_joint_smooth * e_joint / nf
            + self.p.w_cartesian_smooth * e_cs / nf
    }
}

/// Result of a metaheuristic run.
#[derive(Debug, Clone)]
pub struct Optimised {
    pub path: Vec<Joints>,
    pub fitness: f64,
    pub seed_fitness: f64,
    pub evaluations: usize,
    /// Best fitness after each generation / iteration.
    pub history: Vec<f64>,
}

/// The first GA population / PSO swarm: member 0 is the unmodified IK path (all offsets
/// zero), the others uniform offsets within ±0.2 of the bound `b` in each of `d` dimensions.
fn initial_population(rng: &mut SplitMix64, n: usize, d: usize, b: f64) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| {
            if i == 0 {
                vec![0.0; d]
            } else {
                (0..d).map(|_| rng.range(-b, b) * 0.2).collect()
            }
        })
        .collect()
}

/// Real-coded GA: tournament selection, blend (BLX-0.5) crossover, Gaussian mutation,
/// elitism. Individual 0 of the first population is the unmodified IK path.
pub fn run_ga(f: &Fitness<'_>, p: &GaParams) -> Optimised {
    let mut rng = SplitMix64::new(p.seed);
    let d = f.dim();
    let b = f.bound_rad();
    let np = p.population.max(2);
    let mut pop = initial_population(&mut rng, np, d, b);
    let mut fit: Vec<f64> = pop.iter().map(|x| f.eval(x)).collect();
    let seed_fitness = fit[0];
    let mut evaluations = np;
    let mut history = Vec::with_capacity(p.generations);
    for _ in 0..p.generations {
        let mut order: Vec<usize> = (0..np).collect();
        order.sort_by(|&a, &c| fit[a].total_cmp(&fit[c]));
        let mut next: Vec<Vec<f64>> = order
            .iter()
            .take(p.elites.min(np))
            .map(|&i| pop[i].clone())
            .collect();
        let pick = |rng: &mut SplitMix64| -> usize {
            let mut best = rng.index(np);
            for _ in 1..p.tournament.max(1) {
                let c = rng.index(np);
                if fit[c] < fit[best] {
                    best = c;
                }
            }
            best
        };
        while next.len() < np {
            let a = pick(&mut rng);
            let c = pick(&mut rng);
            let mut child: Vec<f64> = if rng.uniform() < p.crossover_rate {
                (0..d)
                    .map(|k| {
                        let (lo, hi) = (pop[a][k].min(pop[c][k]), pop[a][k].max(pop[c][k]));
                        let span = hi - lo;
                        rng.range(lo - 0.5 * span, hi + 0.5 * span + 1e-15)
                    })
                    .collect()
            } else {
                pop[a].clone()
            };
            for v in child.iter_mut() {
                if rng.uniform() < p.mutation_rate {
                    *v += rng.normal() * p.mutation_sigma * b;
                }
                *v = v.clamp(-b, b);
            }
            next.push(child);
        }
        pop = next;
        fit = pop.iter().map(|x| f.eval(x)).collect();
        evaluations += np;
        history.push(fit.iter().copied().fold(f64::INFINITY, f64::min));
    }
    let best = (0..np)
        .min_by(|&a, &c| fit[a].total_cmp(&fit[c]))
        .unwrap_or(0);
    Optimised {
        path: f.path(&pop[best]),
        fitness: fit[best],
        seed_fitness,
        evaluations,
        history,
    }
}

/// Global-best PSO with inertia weight; particle 0 starts at the unmodified IK path.
pub fn run_pso(f: &Fitness<'_>, p: &PsoParams) -> Optimised {
    let mut rng = SplitMix64::new(p.seed);
    let d = f.dim();
    let b = f.bound_rad();
    let np = p.particles.max(1);
    let mut x = initial_population(&mut rng, np, d, b);
    let mut v: Vec<Vec<f64>> = (0..np)
        .map(|_| (0..d).map(|_| rng.range(-b, b) * 0.05).collect())
        .collect();
    let mut fx: Vec<f64> = x.iter().map(|xi| f.eval(xi)).collect();
    let seed_fitness = fx[0];
    let mut pbest = x.clone();
    let mut pfit = fx.clone();
    let mut g = (0..np)
        .min_by(|&a, &c| pfit[a].total_cmp(&pfit[c]))
        .unwrap_or(0);
    let mut gbest = pbest[g].clone();
    let mut gfit = pfit[g];
    let mut evaluations = np;
    let mut history = Vec::with_capacity(p.iterations);
    let vmax = 0.5 * b;
    for _ in 0..p.iterations {
        for i in 0..np {
            for k in 0..d {
                let r1 = rng.uniform();
                let r2 = rng.uniform();
                v[i][k] = (p.inertia * v[i][k]
                    + p.cognitive * r1 * (pbest[i][k] - x[i][k])
                    + p.social * r2 * (gbest[k] - x[i][k]))
                    .clamp(-vmax, vmax);
                x[i][k] = (x[i][k] + v[i][k]).clamp(-b, b);
            }
            fx[i] = f.eval(&x[i]);
            evaluations += 1;
            if fx[i] < pfit[i] {
                pfit[i] = fx[i];
                pbest[i] = x[i].clone();
            }
        }
        g = (0..np)
            .min_by(|&a, &c| pfit[a].total_cmp(&pfit[c]))
            .unwrap_or(g);
        if pfit[g] < gfit {
            gfit = pfit[g];
            gbest = pbest[g].clone();
        }
        history.push(gfit);
    }
    Optimised {
        path: f.path(&gbest),
        fitness: gfit,
        seed_fitness,
        evaluations,
        history,
    }
}
