//! Whole-path evaluation with best-policy keeping as a callback: every
//! `train.eval_every_env_steps` environment steps (printing MDP) the deployed policy plans
//! each selection part as `uv_print plan` does; each round is a row of `OUT/eval.csv` (and,
//! with several parts, one row per part in `OUT/eval_parts.csv`), and the best round so far
//! by `train.select` is kept in `OUT/best/` (policy, metadata, `eval.json` and the whole
//! agent in `checkpoint/`).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::{Callback, StepContext};
use crate::error::{io_err, Result};
use crate::params::EvalSelection;
use crate::record::append_row;

/// Whole-path evaluation of the deployed policy during training
/// (`train.eval_every_env_steps`, printing MDP): the rollout `uv_print plan` makes, from the
/// expert's first joints at rest, with the dense inference of planning.
#[derive(Debug)]
pub struct PathEval {
    /// The parts rolled out, by name: the training part, or the selection parts of a
    /// corpus run. Each evaluation's record is the worst over them (the largest of each
    /// error), and with more than one part every part's own row goes to
    /// `OUT/eval_parts.csv`.
    pub parts: Vec<(String, crate::env::print::PrintMdp)>,
    /// Environment steps between evaluations.
    pub every_env_steps: usize,
    /// Every evaluation, one row (`OUT/eval.csv`).
    pub csv: PathBuf,
    /// Where the best policy so far is kept (`OUT/best/policy.safetensors`, with its `.json`,
    /// `eval.json` and the whole agent at that moment in `checkpoint/`).
    pub best_policy: PathBuf,
    /// Metadata written beside the best policy (`episodes` set at each save).
    pub meta: crate::policy::PolicyMeta,
}

/// One whole-path evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvalRecord {
    /// Episodes finished when it ran.
    pub episode: usize,
    /// Environment steps taken when it ran.
    pub env_steps: usize,
    /// Seconds of training when it ran.
    pub wall_s: f64,
    /// Largest TCP position error over all reference points, mm.
    pub max_error_mm: f64,
    /// The same over the printed points only, mm.
    pub print_max_error_mm: f64,
    /// Root-mean-square TCP position error over all reference points, mm.
    pub rms_error_mm: f64,
    /// Largest tool-axis orientation error, degrees.
    pub max_orientation_error_deg: f64,
    /// The geometric mean over the evaluated parts of each one's `max_error_mm` (one part:
    /// its own). Absent in records written before session 10.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parts_geomean_max_error_mm: Option<f64>,
}

impl EvalRecord {
    /// The selection rule of `OUT/best` ([`EvalSelection`]): the lower maximum error over
    /// all points, or over the printed points (all points breaking a tie).
    pub fn better_than(&self, other: &EvalRecord, rule: EvalSelection) -> bool {
        match rule {
            EvalSelection::AllPoints => self.max_error_mm < other.max_error_mm,
            EvalSelection::PrintPoints => {
                (self.print_max_error_mm, self.max_error_mm)
                    < (other.print_max_error_mm, other.max_error_mm)
            }
            EvalSelection::PartsGeometricMean => {
                // a record without the figure (older runs) is beaten by any with one
                let g = |r: &EvalRecord| r.parts_geomean_max_error_mm.unwrap_or(f64::INFINITY);
                (g(self), self.max_error_mm) < (g(other), other.max_error_mm)
            }
        }
    }

    /// The worst of two records, error by error (counters and time from `self`).
    fn worst_with(self, part: &EvalRecord) -> EvalRecord {
        EvalRecord {
            max_error_mm: self.max_error_mm.max(part.max_error_mm),
            print_max_error_mm: self.print_max_error_mm.max(part.print_max_error_mm),
            rms_error_mm: self.rms_error_mm.max(part.rms_error_mm),
            max_orientation_error_deg: self
                .max_orientation_error_deg
                .max(part.max_orientation_error_deg),
            ..self
        }
    }
}

/// One whole-path evaluation when due, keeping the best policy; the trainer keeps the
/// settings and the records (its `eval`, `last_eval` and `best_eval`).
#[derive(Debug)]
pub struct BestPolicyEval<'a> {
    /// What to evaluate and where to write.
    pub eval: &'a PathEval,
    /// The last evaluation.
    pub last: &'a mut Option<EvalRecord>,
    /// The evaluation of the policy kept in `eval.best_policy`.
    pub best: &'a mut Option<EvalRecord>,
}

impl Callback for BestPolicyEval<'_> {
    fn on_step(&mut self, ctx: &mut StepContext<'_>) -> Result<()> {
        if !ctx.due(self.eval.every_env_steps) {
            return Ok(());
        }
        let Some(rec) = self.evaluate_parts(ctx)? else {
            return Ok(());
        };
        self.append_eval_row(&rec)?;
        let rule = ctx.params.train.select;
        if self.best.is_none_or(|b| rec.better_than(&b, rule)) {
            self.keep_best(&rec, ctx)?;
            *self.best = Some(rec);
        }
        *self.last = Some(rec);
        Ok(())
    }
}

impl BestPolicyEval<'_> {
    /// Plan every part with the deployed policy: the worst over the parts, with the
    /// geometric mean of their maximum errors (a part without expert joints is skipped;
    /// none evaluated: `None`). With several parts each one's row goes to
    /// `eval_parts.csv`.
    fn evaluate_parts(&self, ctx: &StepContext<'_>) -> Result<Option<EvalRecord>> {
        let ev = self.eval;
        let policy = ctx.agent.deployed_policy()?;
        let mut rec: Option<EvalRecord> = None;
        let (mut log_sum, mut evaluated) = (0.0f64, 0usize);
        for (name, mdp) in &ev.parts {
            let Some(q0) = mdp.task.expert_q.first() else {
                continue;
            };
            let r = crate::plan::rollout(mdp, Some(&policy), *q0);
            let part = EvalRecord {
                episode: ctx.episode,
                env_steps: ctx.env_steps,
                wall_s: ctx.wall_s(),
                max_error_mm: r.max_position_error_mm(),
                print_max_error_mm: r.max_position_error_where(&mdp.task.print),
                rms_error_mm: r.rms_position_error_mm(),
                max_orientation_error_deg: r.max_orientation_error_deg(),
                parts_geomean_max_error_mm: None,
            };
            log_sum += part.max_error_mm.max(1e-9).ln();
            evaluated += 1;
            if ev.parts.len() > 1 {
                self.append_part_row(name, &part)?;
            }
            rec = Some(match rec {
                None => part,
                Some(w) => w.worst_with(&part),
            });
        }
        Ok(rec.map(|mut rec| {
            rec.parts_geomean_max_error_mm = Some((log_sum / evaluated.max(1) as f64).exp());
            rec
        }))
    }

    /// One part's row of `eval_parts.csv` (beside `eval.csv`).
    fn append_part_row(&self, name: &str, part: &EvalRecord) -> Result<()> {
        append_row(
            &self.eval.csv.with_file_name("eval_parts.csv"),
            "episode,env_steps,part,max_error_mm,print_max_error_mm,rms_error_mm,max_orientation_error_deg",
            &format!(
                "{},{},{},{:.4},{:.4},{:.4},{:.4}",
                part.episode,
                part.env_steps,
                name,
                part.max_error_mm,
                part.print_max_error_mm,
                part.rms_error_mm,
                part.max_orientation_error_deg
            ),
        )
    }

    /// The evaluation's row of `eval.csv`.
    fn append_eval_row(&self, rec: &EvalRecord) -> Result<()> {
        append_row(
            &self.eval.csv,
            "episode,env_steps,wall_s,max_error_mm,print_max_error_mm,rms_error_mm,max_orientation_error_deg",
            &format!(
                "{},{},{:.3},{:.4},{:.4},{:.4},{:.4}",
                rec.episode,
                rec.env_steps,
                rec.wall_s,
                rec.max_error_mm,
                rec.print_max_error_mm,
                rec.rms_error_mm,
                rec.max_orientation_error_deg
            ),
        )
    }

    /// Keep the deployed policy as the best: its weights and metadata, `eval.json` and the
    /// whole agent (`checkpoint/`).
    fn keep_best(&self, rec: &EvalRecord, ctx: &StepContext<'_>) -> Result<()> {
        let ev = self.eval;
        if let Some(dir) = ev.best_policy.parent() {
            std::fs::create_dir_all(dir).map_err(|e| io_err(dir, "create", e))?;
        }
        ctx.agent.save_policy(&ev.best_policy)?;
        let meta = crate::policy::PolicyMeta {
            episodes: ctx.episode,
            ..ev.meta.clone()
        };
        crate::policy::write_meta(&meta, &ev.best_policy)?;
        let ej = ev.best_policy.with_file_name("eval.json");
        let text = serde_json::to_string_pretty(rec).map_err(|e| io_err(&ej, "write", e))?;
        std::fs::write(&ej, text).map_err(|e| io_err(&ej, "write", e))?;
        // the whole agent too, so that training can go on from the best policy
        // (`--resume OUT/best/checkpoint`): an actor alone does not fine-tune (docs/rl.md)
        let ckpt = ev.best_policy.with_file_name("checkpoint");
        ctx.save_checkpoint(&ckpt, "print")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(max_error_mm: f64, print_max_error_mm: f64) -> EvalRecord {
        EvalRecord {
            episode: 0,
            env_steps: 0,
            wall_s: 0.0,
            max_error_mm,
            print_max_error_mm,
            rms_error_mm: 0.0,
            max_orientation_error_deg: 0.0,
            parts_geomean_max_error_mm: None,
        }
    }

    #[test]
    fn selection_rules_rank_evaluations() {
        let (links_good, swaths_good) = (rec(2.9, 1.4), rec(5.0, 0.6));
        assert!(links_good.better_than(&swaths_good, EvalSelection::AllPoints));
        assert!(!swaths_good.better_than(&links_good, EvalSelection::AllPoints));
        assert!(swaths_good.better_than(&links_good, EvalSelection::PrintPoints));
        assert!(!links_good.better_than(&swaths_good, EvalSelection::PrintPoints));
        // equal on the swaths: all points decide; equal in everything: not better
        assert!(rec(3.0, 0.6).better_than(&swaths_good, EvalSelection::PrintPoints));
        assert!(!swaths_good.better_than(&swaths_good, EvalSelection::PrintPoints));
        // over parts: one part at 4 m and one at 1 mm beats 4.5 m and 5 mm, whose worst
        // part is barely worse
        let g = |max: f64, geomean: Option<f64>| EvalRecord {
            parts_geomean_max_error_mm: geomean,
            ..rec(max, max)
        };
        let (progress, stuck) = (g(4000.0, Some(63.2)), g(4500.0, Some(150.0)));
        assert!(progress.better_than(&stuck, EvalSelection::PartsGeometricMean));
        assert!(!stuck.better_than(&progress, EvalSelection::PartsGeometricMean));
        // a record without the figure loses to any with one
        assert!(stuck.better_than(&g(1.0, None), EvalSelection::PartsGeometricMean));
    }

    #[test]
    fn the_worst_of_two_records_takes_each_error_s_maximum() {
        let a = EvalRecord {
            episode: 7,
            rms_error_mm: 3.0,
            ..rec(2.0, 5.0)
        };
        let b = EvalRecord {
            episode: 9,
            max_orientation_error_deg: 1.5,
            ..rec(4.0, 1.0)
        };
        let w = a.worst_with(&b);
        assert_eq!(w.episode, 7);
        assert_eq!((w.max_error_mm, w.print_max_error_mm), (4.0, 5.0));
        assert_eq!((w.rms_error_mm, w.max_orientation_error_deg), (3.0, 1.5));
    }
}
