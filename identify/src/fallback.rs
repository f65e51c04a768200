//! Channels a logger may lack, each with a stated stand-in from channels it
//! has, and its measured cost on the coefficients (README, "Channels a
//! logger may lack"; `bike-aim/tests/it/fallbacks.rs` measures it by
//! removing the channel from a simulated race). A channel without an
//! honest stand-in is refused, with what it is needed for: the suspension
//! strokes (pitch and the wheel loads depend on them directly; a static
//! stroke moves lift by 0.6) and the vertical acceleration (the lift is the
//! vertical balance; a steady-turn estimate, g cos(lean) + |a_lat
//! sin(lean)|, moved lift by 2.4 and roll by 0.11).

use runtime::bike::Bike;
use runtime::forces::tyre::TyreParams;
use runtime::geometry::StaticGeometry;
use telemetry::Telemetry;
use telemetry::gates::LAP_MIN_S;
use telemetry::gps_track::GpsTrack;
use telemetry::timebase::laps_from_beacons;

/// One stand-in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fallback {
    /// The channel it stands in for.
    pub channel: &'static str,
    /// The channels it is made from.
    pub from: &'static [&'static str],
    /// How, in words (for the user and the report).
    pub how: &'static str,
}

/// Every stand-in, in the order they are made.
pub const FALLBACKS: [Fallback; 5] = [
    Fallback {
        channel: "NLap",
        from: &["Time", "GPS_Latitude", "GPS_Longitude"],
        how: "lap counter from the GPS track's crossings of a start/finish line through the first fix, across its course",
    },
    Fallback {
        channel: "NTime",
        from: &["Time", "NLap"],
        how: "lap time from the lap counter's steps",
    },
    Fallback {
        channel: "cWheelFn",
        from: &["vWhF"],
        how: "front wheel revolutions from the front wheel speed over the tyre's effective rolling radius under the static load, r0 - deflection / 3 (the tyre model's r_e)",
    },
    Fallback {
        channel: "cWheelRn",
        from: &["vWhR"],
        how: "rear wheel revolutions from the rear wheel speed over the tyre's effective rolling radius under the static load, r0 - deflection / 3",
    },
    Fallback {
        channel: "aSteer",
        from: &["Time"],
        how: "steering angle 0 (straight ahead): at speed a racebike steers within a degree or two, and the kinematic estimate from the GPS path's curvature is wrong even in sign (counter-steer, tyre slip); the measured cost is in the README",
    },
];

/// The stand-in for `channel`, if there is one.
pub fn fallback_for(channel: &str) -> Option<&'static Fallback> {
    FALLBACKS.iter().find(|f| f.channel == channel)
}

/// The channels of `missing` that can stand in, given that the file has
/// every channel of `required` but `missing` (a stand-in may be made from
/// another stand-in made before it).
pub fn covered(missing: &[String]) -> Vec<String> {
    let have =
        |c: &str, made: &[String]| !missing.iter().any(|m| m == c) || made.iter().any(|m| m == c);
    let mut made: Vec<String> = Vec::new();
    for f in &FALLBACKS {
        if missing.iter().any(|m| m == f.channel) && f.from.iter().all(|c| have(c, &made)) {
            made.push(f.channel.to_string());
        }
    }
    made
}

/// Adds the stand-ins for `missing` (all [`covered`]) to `tel`, in the
/// channels' units; returns a note per stand-in.
pub fn fill(tel: &mut Telemetry, missing: &[String], bike: &Bike) -> Vec<String> {
    let model = &bike.model;
    let mut notes = Vec::new();
    // The static wheel loads and the tyres' effective rolling radii under them.
    let geo = StaticGeometry::of(model);
    let weight = geo.mass * model.params().g;
    let rolling = |t: &TyreParams, load: f64| t.r0 - load / t.c_z / 3.0;
    let r_front = rolling(&bike.tyre_v, geo.front_share * weight);
    let r_rear = rolling(&bike.tyre_h, (1.0 - geo.front_share) * weight);
    let track = GpsTrack::of(tel);
    for f in FALLBACKS
        .iter()
        .filter(|f| missing.iter().any(|m| m == f.channel))
    {
        let values = match (f.channel, &track) {
            ("NLap", Some(tr)) => gps_laps(tel, tr),
            ("NTime", _) => lap_time(tel),
            ("cWheelFn", _) => revolutions(tel, "vWhF", r_front),
            ("cWheelRn", _) => revolutions(tel, "vWhR", r_rear),
            ("aSteer", _) => vec![0.0; col(tel, "Time").len()],
            _ => continue,
        };
        let unit = telemetry::channels::find(f.channel).map_or("", |c| c.unit);
        tel.names.push(f.channel.into());
        tel.units.push(unit.into());
        tel.columns.push(values);
        notes.push(format!("{} missing: stand-in = {}", f.channel, f.how));
    }
    notes
}

fn col<'a>(tel: &'a Telemetry, name: &str) -> &'a [f64] {
    tel.column(name)
        .expect("a stand-in's channels are present (checked by `covered`)")
}

/// Revolutions per second of a wheel of rolling radius `r` at wheel speed
/// `speed` (km/h).
fn revolutions(tel: &Telemetry, speed: &str, r: f64) -> Vec<f64> {
    col(tel, speed)
        .iter()
        .map(|v| v / 3.6 / (std::f64::consts::TAU * r))
        .collect()
}

/// Laps counted at the crossings of the line through the first fix across
/// its course, in the course's direction, near the fix (within 50 m) and
/// at least 20 s apart; a crossing in the file's last 20 s starts no lap
/// (a lap of under 20 s is none, as for the lap gates).
fn gps_laps(tel: &Telemetry, tr: &GpsTrack) -> Vec<f64> {
    let t = col(tel, "Time");
    let (h, p0) = ((tr.course[0].cos(), tr.course[0].sin()), tr.xy[0]);
    let along = |i: usize| (tr.xy[i].0 - p0.0) * h.0 + (tr.xy[i].1 - p0.1) * h.1;
    let across = |i: usize| ((tr.xy[i].0 - p0.0) * h.1 - (tr.xy[i].1 - p0.1) * h.0).abs();
    let mut lap = 1.0;
    let mut last = t[0];
    let mut out = Vec::with_capacity(t.len());
    for i in 0..t.len() {
        let end = t[t.len() - 1];
        if i > 0
            && along(i - 1) < 0.0
            && along(i) >= 0.0
            && across(i) < 50.0
            && t[i] - last > LAP_MIN_S
            && end - t[i] > LAP_MIN_S
        {
            lap += 1.0;
            last = t[i];
        }
        out.push(lap);
    }
    out
}

/// Time since the lap counter last stepped (the first lap from the start).
fn lap_time(tel: &Telemetry) -> Vec<f64> {
    laps_from_beacons(col(tel, "Time"), &tel.lap_beacons()).1
}
