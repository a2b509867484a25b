//! The learned methods of `uv_print plan` (`sac`, `gail-sac`, `bc`) as `uv_methods`
//! planners: the policy file (default: the shipped one) loaded once, the pure policy rolled
//! out over the reference and timed like the other planners; `--refine` adds a separately
//! reported, bounded Jacobian correction.

use std::path::Path;

use uv_methods::{Learned, MethodId};

/// The planner of learned method `method` with `policy` (default: the shipped one);
/// `refine_max_deg`: also make the bounded correction.
pub fn learned_planner(
    method: MethodId,
    policy: Option<&Path>,
    refine_max_deg: Option<f64>,
) -> anyhow::Result<Learned> {
    let path = policy
        .map(Path::to_path_buf)
        .or_else(|| method.default_policy())
        .ok_or_else(|| anyhow::anyhow!("method {} takes no policy", method.name()))?;
    anyhow::ensure!(
        path.exists(),
        "no policy for --method {} at {} (train one: uv_print train --env print --algo {} --reference ref.json --out DIR, then --policy DIR/policy.safetensors)",
        method.name(),
        path.display(),
        method.train_algo()
    );
    let mut l = Learned::load(method, &path);
    if let Err(why) = &l.policy {
        // `why` names the file already
        anyhow::bail!("{why}");
    }
    l.refine_max_rad = refine_max_deg.map(f64::to_radians);
    Ok(l)
}
