//! Differences of sampled joint values.

use crate::Joints;

/// Joint velocities at the samples as central differences of the positions over the
/// times (one-sided at the ends): the velocities a controller interpolating the samples
/// would command, and the ones the evaluator checks.
pub fn central_velocities(q: &[Joints], t_s: &[f64]) -> Vec<Joints> {
    let n = q.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n.saturating_sub(1)));
            let dt = t_s[b] - t_s[a];
            std::array::from_fn(|j| {
                if dt > 0.0 {
                    (q[b][j] - q[a][j]) / dt
                } else {
                    0.0
                }
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn central_inside_one_sided_at_the_ends() {
        let q: Vec<Joints> = [0.0, 1.0, 4.0].iter().map(|&x| [x; 6]).collect();
        let v = central_velocities(&q, &[0.0, 1.0, 2.0]);
        assert_eq!(v[0][0], 1.0);
        assert_eq!(v[1][0], 2.0);
        assert_eq!(v[2][0], 3.0);
        assert_eq!(central_velocities(&q[..1], &[0.0])[0], [0.0; 6]);
    }
}
