//! Plan times and top speeds at other shares of the full model's limits
//! than the shipped rider's (the README's table against the Moto2
//! records), and the speed the shipped envelope reaches along a straight
//! from a corner exit (the README's "Sepang's 270 km/h").
//!
//! Run: `cargo run --release -p sim --example plan_shares`
use sim::lapsim;
use sim::race::setup::Race;

fn main() {
    // The straight-line acceleration of the shipped envelope from a corner
    // exit, integrated in distance (v dv/ds = a_x at no lateral
    // acceleration, midpoint rule, 1 cm steps): the speed after a straight
    // of each length. 608 and 715 m: Sepang's plan from the Turn 14 and
    // Turn 15 hairpins to its braking points; 968 m: Aragon's back
    // straight (the thesis's race).
    let races: Vec<Race> = ["Sepang", "Silverstone", "Austin"]
        .iter()
        .map(|t| Race::new(t, 1).expect("race"))
        .collect();
    let e = &races[0].envelope;
    println!("| exit | after 608 m | after 715 m | after 968 m |");
    println!("|---|---|---|---|");
    for exit_kmh in [70.0, 80.0, 90.0, 100.0] {
        let (mut v, mut s, ds) = (exit_kmh / 3.6, 0.0, 0.01);
        let mut at = Vec::new();
        for mark in [608.0, 715.0, 968.0] {
            while s < mark - 0.5 * ds {
                let half = v + 0.5 * ds * e.a_accel(v, 0.0) / v;
                v += ds * e.a_accel(half, 0.0) / half;
                s += ds;
            }
            at.push(format!("{:.1} km/h", v * 3.6));
        }
        println!("| {exit_kmh} km/h | {} |", at.join(" | "));
    }
    println!();
    println!("| plan | Sepang | Silverstone | Austin |");
    println!("|---|---|---|---|");
    let row = |label: &str, f: &dyn Fn(&Race) -> lapsim::Envelope| {
        let times: Vec<String> = races
            .iter()
            .map(|r| {
                let p = lapsim::plan(&f(r), &r.rider.line, 2.0);
                let top = p.v.iter().cloned().fold(0.0, f64::max) * 3.6;
                format!("{:.2} s, {top:.1} km/h", p.time)
            })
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
    // The front-load rule with the drive's yaw moment: the drive force at
    // the rear contact, outside the CoG in a leaned bike, takes side force
    // off the front (`FrontKeep::yaw_lever`), so the same rule leaves more
    // drive out of a corner. The rider's rule does not count it (README,
    // "The drive's yaw moment").
    row(
        "shipped, front-load rule with the drive's yaw moment",
        &|r| {
            let mut e = r.envelope.clone();
            let lever = e.drive_yaw_lever;
            if let Some(k) = e.front_keep.as_mut() {
                k.yaw_lever = lever;
            }
            e
        },
    );
    // The braking the plan allows (rider_decel_max, 9.0 m/s^2 of total
    // deceleration, drag included): Moto2's braking peaks are 8-12 m/s^2
    // (Fig. 1.1, Sec. 5.3).
    for decel in [10.0, 11.0] {
        row(&format!("shipped, braking to {decel} m/s^2"), &|r| {
            let mut e = r.envelope.clone();
            e.decel_max = decel;
            e
        });
    }
    for share in [0.75, 0.85, 0.9, 1.0] {
        for keep in [true, false] {
            let label = format!(
                "{share} of the coasting limit, no cap{}",
                if keep { "" } else { ", no front-load rule" }
            );
            row(&label, &|r| {
                let mut e = uncapped(r, share);
                if !keep {
                    e.front_keep = None;
                }
                e
            });
        }
    }
    row(
        "1 of the coasting limit, no cap, no front-load rule, braking to 11 m/s^2",
        &|r| {
            let mut e = uncapped(r, 1.0);
            e.front_keep = None;
            e.decel_max = 11.0;
            e
        },
    );
}

/// The race's envelope cornering at `share` of the full model's coasting
/// limit, with neither the 11 m/s^2 cap nor the steady limit.
fn uncapped(r: &Race, share: f64) -> lapsim::Envelope {
    let s = &r.rider.schedule;
    r.envelope.clone().with_lateral_limit(
        s.speeds
            .iter()
            .zip(&s.limit)
            .map(|(v, a)| (*v, share * a))
            .collect(),
    )
}
