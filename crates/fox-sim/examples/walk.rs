//! Run one gait and print a trace: `cargo run --example walk -- [8 params] [seed] [duration]`.
use fox_sim::{EpisodeConfig, GaitParams, run_episode};

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let params = if args.len() >= 8 {
        GaitParams::from_array(&args[..8]).unwrap()
    } else {
        GaitParams::HAND_TUNED
    };
    let seed = args.get(8).map(|s| *s as u64).unwrap_or(0);
    let config = EpisodeConfig {
        duration: args.get(9).copied().unwrap_or(12.0),
        record: std::env::var("TRACE").is_ok(),
        record_every: 25,
        ..EpisodeConfig::default()
    };
    let t0 = std::time::Instant::now();
    let r = run_episode(&params, seed, &config).unwrap();
    let el = t0.elapsed().as_secs_f64();
    if let Some(rec) = &r.recording {
        for i in 0..rec.t.len() {
            println!(
                "t={:6.2} st={} hip=({:6.3},{:5.3}) ang=[{:5.1} {:5.1} {:5.1} {:5.1}] c={:?} f=[{:5.1} {:5.1}] s=[{:.3} {:.3}] tau=[{:5.2} {:5.2} {:5.2} {:5.2}]",
                rec.t[i],
                rec.state[i],
                rec.hip[i][0],
                rec.hip[i][1],
                rec.angles_deg[i][0],
                rec.angles_deg[i][1],
                rec.angles_deg[i][2],
                rec.angles_deg[i][3],
                rec.contacts[i].map(|c| c as u8),
                rec.foot_forces[i][0],
                rec.foot_forces[i][1],
                rec.springs[i][0],
                rec.springs[i][1],
                rec.torques[i][0],
                rec.torques[i][1],
                rec.torques[i][2],
                rec.torques[i][3]
            );
        }
    }
    let mut rr = r.clone();
    rr.recording = None;
    println!("{rr:?}");
    println!(
        "wall {:.3} s, RTF {:.0}",
        el,
        (r.walked_time + r.release_time) / el
    );
}
