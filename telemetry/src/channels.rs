//! The logger channels of thesis Table 5.1, plus the GPS and IMU channels the
//! simulator adds, with their units and plausibility bounds (physical limits
//! of a racebike and its sensors, wider than the race's own minima and maxima).

/// One channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    /// Name as in Table 5.1.
    pub name: &'static str,
    /// Unit as logger exports write it.
    pub unit: &'static str,
    /// What it measures.
    pub description: &'static str,
    /// Smallest plausible value.
    pub min: f64,
    /// Largest plausible value.
    pub max: f64,
}

const fn ch(
    name: &'static str,
    unit: &'static str,
    description: &'static str,
    min: f64,
    max: f64,
) -> Channel {
    Channel {
        name,
        unit,
        description,
        min,
        max,
    }
}

/// Table 5.1, in its order.
pub const TABLE_5_1: [Channel; 20] = [
    ch("Time", "s", "race time", 0.0, 1e5),
    ch("NTime", "s", "lap time", 0.0, 1e4),
    ch("NLap", "#", "lap counter", 0.0, 1e3),
    ch(
        "vWhF",
        "km/h",
        "front circumferential wheel speed",
        -5.0,
        400.0,
    ),
    ch(
        "vWhR",
        "km/h",
        "rear circumferential wheel speed",
        -5.0,
        450.0,
    ),
    ch("aLean", "deg", "lean angle", -80.0, 80.0),
    ch(
        "cWheelFn",
        "1/s",
        "front wheel revolutions per second",
        -1.0,
        70.0,
    ),
    ch(
        "cWheelRn",
        "1/s",
        "rear wheel revolutions per second",
        -1.0,
        70.0,
    ),
    ch("xSuspF", "mm", "front suspension stroke", -10.0, 200.0),
    ch("xSuspR", "mm", "rear suspension stroke", -10.0, 100.0),
    ch("TPMS_FrontPres", "bar", "front tyre pressure", 0.0, 5.0),
    ch("TPMS_RearPres", "bar", "rear tyre pressure", 0.0, 5.0),
    ch("TEng", "degC", "engine coolant temperature", -20.0, 150.0),
    ch("nEngine720", "rpm", "engine speed", 0.0, 20000.0),
    ch("MRiderTrq", "N m", "engine torque", -100.0, 150.0),
    ch("rThrottle1", "%", "throttle position", -10.0, 110.0),
    ch("pBrakeF", "bar", "front brake pressure", -5.0, 60.0),
    ch("pBrakeR", "bar", "rear brake pressure", -5.0, 80.0),
    ch("aSteer", "deg", "steering angle", -45.0, 45.0),
    ch("X2_Pub_LastID", "#", "track section id", 0.0, 1e4),
];

/// Position channels the thesis uses besides Table 5.1 (Sec. 5.3).
pub const GPS: [Channel; 3] = [
    ch("GPS_Latitude", "deg", "GPS latitude (WGS84)", -90.0, 90.0),
    ch(
        "GPS_Longitude",
        "deg",
        "GPS longitude (WGS84)",
        -180.0,
        180.0,
    ),
    ch(
        "GPS_Altitude",
        "m",
        "altitude above sea level",
        -500.0,
        5000.0,
    ),
];

/// Accelerations and rates of the IMU fixed 0.1 m above C1, chassis axes.
pub const IMU: [Channel; 6] = [
    ch("IMU_AccX", "m/s^2", "IMU acceleration, x", -100.0, 100.0),
    ch("IMU_AccY", "m/s^2", "IMU acceleration, y", -100.0, 100.0),
    ch("IMU_AccZ", "m/s^2", "IMU acceleration, z", -100.0, 100.0),
    ch("IMU_RateX", "deg/s", "IMU rate, roll", -1000.0, 1000.0),
    ch("IMU_RateY", "deg/s", "IMU rate, pitch", -1000.0, 1000.0),
    ch("IMU_RateZ", "deg/s", "IMU rate, yaw", -1000.0, 1000.0),
];

/// Every known channel.
pub fn all() -> impl Iterator<Item = &'static Channel> {
    TABLE_5_1.iter().chain(GPS.iter()).chain(IMU.iter())
}

/// The channel called `name`.
pub fn find(name: &str) -> Option<&'static Channel> {
    all().find(|c| c.name == name)
}

/// Converts `value` from unit `from` to unit `to`, for the units logger
/// exports use; `None` when they measure different things. Temperatures
/// convert with their offsets.
pub fn convert(value: f64, from: &str, to: &str) -> Option<f64> {
    if normalise(from) == normalise(to) {
        return Some(value);
    }
    let (kf, of, df) = base(from)?;
    let (kt, ot, dt) = base(to)?;
    (df == dt).then(|| (value * kf + of - ot) / kt)
}

/// The conversion from unit `from` to unit `to` as scale and offset,
/// `to = scale * from + offset` (every telemetry conversion is affine);
/// resolved once per channel, not per value.
pub fn affine(from: &str, to: &str) -> Option<(f64, f64)> {
    let at0 = convert(0.0, from, to)?;
    let at1 = convert(1.0, from, to)?;
    Some((at1 - at0, at0))
}

/// A unit as loggers spell it, in one spelling: `°` -> `deg`, `N.m`/`Nm`
/// -> `N m`, `U/min`/`1/min` -> `rpm`, `²` -> `^2`, `sec` -> `s`, `hr` -> `h`,
/// and lower case (no telemetry unit is told apart by case alone: `G` is
/// standard gravity, never grams; `K` kelvin).
fn normalise(u: &str) -> String {
    u.trim()
        .replace('°', "deg")
        .replace("N.m", "N m")
        .replace("Nm", "N m")
        .replace("U/min", "rpm")
        .replace("1/min", "rpm")
        .replace('²', "^2")
        .replace("/sec", "/s")
        .replace("km/hr", "km/h")
        .to_lowercase()
}

/// Scale and offset to a base unit, and the base's name.
fn base(u: &str) -> Option<(f64, f64, &'static str)> {
    Some(match normalise(u).as_str() {
        "s" | "sec" => (1.0, 0.0, "s"),
        "ms" => (1e-3, 0.0, "s"),
        "min" => (60.0, 0.0, "s"),
        "#" | "-" | "" | "1" => (1.0, 0.0, "1"),
        "%" => (0.01, 0.0, "1"),
        "km/h" | "kph" | "kmh" => (1.0 / 3.6, 0.0, "m/s"),
        "m/s" => (1.0, 0.0, "m/s"),
        "mph" => (0.44704, 0.0, "m/s"),
        "ft/s" | "fps" => (0.3048, 0.0, "m/s"),
        "deg" => (std::f64::consts::PI / 180.0, 0.0, "rad"),
        "rad" => (1.0, 0.0, "rad"),
        "1/s" | "hz" => (1.0, 0.0, "1/s"),
        "rpm" => (1.0 / 60.0, 0.0, "1/s"),
        "mm" => (1e-3, 0.0, "m"),
        "cm" => (1e-2, 0.0, "m"),
        "m" => (1.0, 0.0, "m"),
        "in" => (0.0254, 0.0, "m"),
        "ft" => (0.3048, 0.0, "m"),
        "bar" => (1e5, 0.0, "Pa"),
        "mbar" | "hpa" => (1e2, 0.0, "Pa"),
        "kpa" => (1e3, 0.0, "Pa"),
        "pa" => (1.0, 0.0, "Pa"),
        "psi" => (6894.757293168361, 0.0, "Pa"),
        "degc" | "c" => (1.0, 273.15, "K"),
        "degf" | "f" => (5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0, "K"),
        "k" => (1.0, 0.0, "K"),
        "n m" => (1.0, 0.0, "N m"),
        "m/s^2" | "m/s/s" => (1.0, 0.0, "m/s^2"),
        "g" => (9.80665, 0.0, "m/s^2"),
        "deg/s" => (std::f64::consts::PI / 180.0, 0.0, "rad/s"),
        "rad/s" => (1.0, 0.0, "rad/s"),
        _ => return None,
    })
}
