//! What the GPS channels say of the ride on their own: the track in local
//! metres about the first fix, the ground speed, the course and its rate,
//! and the distance travelled, each at every sample (differences over
//! [`GPS_HALF_SPAN`] seconds either side, shorter at the ends). Used by the
//! plausibility gates and by the fallbacks for channels a logger lacks.

use crate::Telemetry;
use crate::gps::Reference;
use crate::timebase::median;

/// Half-span of the GPS differences (s).
pub const GPS_HALF_SPAN: f64 = 0.5;

/// The GPS track of a file.
#[derive(Clone, Debug, PartialEq)]
pub struct GpsTrack {
    /// Local east, north (m) about the first fix.
    pub xy: Vec<(f64, f64)>,
    /// Ground speed (m/s).
    pub speed: Vec<f64>,
    /// Course (rad, from east, counter-clockwise, unwrapped).
    pub course: Vec<f64>,
    /// Course rate (rad/s).
    pub course_rate: Vec<f64>,
    /// Distance travelled up to each sample (m).
    pub distance: Vec<f64>,
}

impl GpsTrack {
    /// The track of `tel`'s Time, GPS_Latitude and GPS_Longitude (`None`
    /// without them or with fewer than 3 samples).
    pub fn of(tel: &Telemetry) -> Option<GpsTrack> {
        let (t, lat, lon) = (
            tel.column("Time")?,
            tel.column("GPS_Latitude")?,
            tel.column("GPS_Longitude")?,
        );
        let n = t.len();
        if n < 3 {
            return None;
        }
        let step = median(&t.windows(2).map(|w| w[1] - w[0]).collect::<Vec<_>>())?;
        let k = ((GPS_HALF_SPAN / step).round() as usize).max(1);
        let r = Reference {
            lat: lat[0],
            lon: lon[0],
            alt: 0.0,
        };
        let xy: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let p = r.to_local(lat[i], lon[i], 0.0);
                (p.0, p.1)
            })
            .collect();
        let mut distance = vec![0.0; n];
        for i in 1..n {
            distance[i] = distance[i - 1] + (xy[i].0 - xy[i - 1].0).hypot(xy[i].1 - xy[i - 1].1);
        }
        let span = |i: usize| (i.saturating_sub(k), (i + k).min(n - 1));
        let mut speed = Vec::with_capacity(n);
        let mut course = Vec::with_capacity(n);
        for i in 0..n {
            let (a, b) = span(i);
            let dt = t[b] - t[a];
            let (vx, vy) = ((xy[b].0 - xy[a].0) / dt, (xy[b].1 - xy[a].1) / dt);
            speed.push(vx.hypot(vy));
            course.push(vy.atan2(vx));
        }
        for i in 1..n {
            let d = course[i] - course[i - 1];
            course[i] -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        }
        let course_rate = (0..n)
            .map(|i| {
                let (a, b) = span(i);
                (course[b] - course[a]) / (t[b] - t[a])
            })
            .collect();
        Some(GpsTrack {
            xy,
            speed,
            course,
            course_rate,
            distance,
        })
    }
}
