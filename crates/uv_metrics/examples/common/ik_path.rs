//! Shared by the uv_metrics examples (`#[path]`-included, not an example of its own).

use uv_kinematics::{FrameId, IkOptions, Robot, N_JOINTS};
use uv_toolpath::reference::ReferencePath;

/// A joint path through `reference` (its poses in `base_link`): at each point the closed-form
/// IK solution nearest (squared distance) to the previous point's, starting from `start`; a
/// point without a solution keeps the previous joints.
pub fn nearest_ik_path(
    robot: &Robot,
    tcp: FrameId,
    reference: &ReferencePath,
    start: [f64; N_JOINTS],
) -> Result<Vec<[f64; N_JOINTS]>, Box<dyn std::error::Error>> {
    let kin = uv_kinematics::Kinematics::new(robot)?;
    let mut prev = start;
    let mut qs: Vec<[f64; N_JOINTS]> = Vec::with_capacity(reference.points.len());
    for target in reference.poses_in_base() {
        let sols = kin.solve(tcp, &target, &IkOptions::default())?;
        let dist = |q: &[f64; N_JOINTS]| {
            q.iter()
                .zip(&prev)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        };
        if let Some(best) = sols
            .iter()
            .min_by(|a, b| dist(&a.q_rad).total_cmp(&dist(&b.q_rad)))
        {
            prev = best.q_rad;
        }
        qs.push(prev);
    }
    Ok(qs)
}
