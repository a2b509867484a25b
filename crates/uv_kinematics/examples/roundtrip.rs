//! A kinematics round trip on the shipped robot: FK of a joint vector, then every IK
//! solution of that pose, each checked by FK again.
//!
//! `cargo run -p uv_kinematics --example roundtrip -- 10 -80 100 20 45 -30`

use uv_kinematics::{default_robot_params_path, load_robot, IkOptions, Kinematics};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let q_deg: [f64; 6] = if args.len() == 6 {
        [args[0], args[1], args[2], args[3], args[4], args[5]]
    } else {
        [10.0, -80.0, 100.0, 20.0, 45.0, -30.0]
    };
    let robot = load_robot(default_robot_params_path())?;
    let tcp = robot.frame("tcp")?;
    let q_rad = q_deg.map(f64::to_radians);
    let tcp_in_base = robot.fk(&q_rad, tcp);
    println!(
        "q = {q_deg:?} deg -> tcp at {:?} m",
        tcp_in_base.translation.vector.as_slice()
    );
    let sols = Kinematics::new(&robot)?.solve(tcp, &tcp_in_base, &IkOptions::default())?;
    for s in sols.iter() {
        let back = robot.fk(&s.q_rad, tcp);
        let err_m = (back.translation.vector - tcp_in_base.translation.vector).norm();
        let deg: Vec<String> = s
            .q_rad
            .iter()
            .map(|q| format!("{:8.3}", q.to_degrees()))
            .collect();
        println!(
            "{:16} S={} [{}]  err {:.1e} m",
            s.config.to_string(),
            s.config.kuka_status(),
            deg.join(" "),
            err_m
        );
    }
    Ok(())
}
