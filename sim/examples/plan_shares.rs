//! Plan times at other shares of the full model's limits than the shipped
//! rider's (the README's table against the Moto2 records).
//!
//! Run: `cargo run --release -p sim --example plan_shares`
use sim::lapsim;
use sim::race::setup::Race;

fn main() {
    println!("| plan | Sepang | Silverstone | Austin |");
    println!("|---|---|---|---|");
    let races: Vec<Race> = ["Sepang", "Silverstone", "Austin"]
        .iter()
        .map(|t| Race::new(t, 1).expect("race"))
        .collect();
    let row = |label: &str, f: &dyn Fn(&Race) -> lapsim::Envelope| {
        let times: Vec<String> = races
            .iter()
            .map(|r| format!("{:.2}", lapsim::plan(&f(r), &r.rider.line, 2.0).time))
            .collect();
        println!("| {label} | {} |", times.join(" | "));
    };
    row(
        "shipped (0.75 of the coasting limit, capped at 11 m/s^2)",
        &|r| r.envelope.clone(),
    );
    // The front-load rule with no look-ahead: the front keeps only the
    // load its own side force needs where the bike is (F_z,f >= F_y,f /
    // mu_f at the static split of the side force), so what this row saves
    // against the shipped plan is all the look-ahead costs.
    row("shipped, front-load rule at the current point only", &|r| {
        let mut e = r.envelope.clone();
        if let Some(k) = e.front_keep.as_mut() {
            k.window = 0.0;
        }
        e
    });
    for share in [0.75, 0.85, 0.9, 1.0] {
        for keep in [true, false] {
            let label = format!(
                "{share} of the coasting limit, no cap{}",
                if keep { "" } else { ", no front-load rule" }
            );
            row(&label, &|r| {
                let s = &r.rider.schedule;
                let mut e = r.envelope.clone().with_lateral_limit(
                    s.speeds
                        .iter()
                        .zip(&s.limit)
                        .map(|(v, a)| (*v, share * a))
                        .collect(),
                );
                if !keep {
                    e.front_keep = None;
                }
                e
            });
        }
    }
}
