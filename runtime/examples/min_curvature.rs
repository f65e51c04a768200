//! The minimum-curvature race line of each shipped circuit against the
//! TUMFTM race line shipped with it: lateral offset from the centre line at
//! the same s (rms and largest difference), each line's curvature
//! (integral of kappa^2), and the time to compute.
//!
//! `cargo run --release -p runtime --example min_curvature [MARGIN_M]`

use runtime::track::{self, Track, min_curvature};

fn main() {
    let margin: f64 = std::env::args()
        .nth(1)
        .map_or(min_curvature::MARGIN_M, |a| {
            a.parse().expect("a margin in m")
        });
    println!("circuit | rms offset difference, m | largest, m | int kappa^2 ours / TUMFTM's | ms");
    for (name, _) in track::BUILT_IN {
        let centre = track::load(name).unwrap();
        let t0 = std::time::Instant::now();
        let ours = min_curvature::race_line(&centre, margin).unwrap();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let theirs = track::race_line(name).unwrap();
        let spine = Track::new(&centre).unwrap();
        let (a, b) = (Track::new(&ours).unwrap(), Track::new(&theirs).unwrap());
        // Lateral place of each line every 2 m of the centre line.
        let offsets = |l: &Track| -> Vec<(f64, f64)> {
            let mut hint = None;
            (0..(l.length() / 2.0) as usize)
                .map(|i| {
                    let p = l.position(i as f64 * 2.0);
                    let (s, n) = spine.project(p.x, p.y, hint);
                    hint = Some(s);
                    (s, n)
                })
                .collect()
        };
        let (oa, ob) = (offsets(&a), offsets(&b));
        // TUMFTM's offset at each of ours' s, by the nearest s.
        let mut diffs = Vec::new();
        for &(s, n) in &oa {
            let j = ob
                .iter()
                .min_by(|x, y| {
                    let d = |q: f64| {
                        let d = (q - s).abs();
                        d.min(spine.length() - d)
                    };
                    d(x.0).total_cmp(&d(y.0))
                })
                .unwrap();
            diffs.push(n - j.1);
        }
        let rms = (diffs.iter().map(|d| d * d).sum::<f64>() / diffs.len() as f64).sqrt();
        let max = diffs.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let k2 = |l: &Track| {
            (0..(l.length() / 1.0) as usize)
                .map(|i| l.curvature(i as f64).powi(2))
                .sum::<f64>()
        };
        println!(
            "{name} | {rms:.2} | {max:.2} | {:.3} | {ms:.1}",
            k2(&a) / k2(&b)
        );
    }
}
