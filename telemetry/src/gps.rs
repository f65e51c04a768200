//! Local metres <-> GPS latitude/longitude: a local tangent plane at a stated
//! reference point on the WGS84 ellipsoid (x east, y north), accurate to
//! millimetres over a circuit's few kilometres.

/// WGS84 semi-major axis, m.
const A: f64 = 6_378_137.0;
/// WGS84 first eccentricity squared.
const E2: f64 = 6.694_379_990_14e-3;

/// The geographic position of the local origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Latitude, deg.
    pub lat: f64,
    /// Longitude, deg.
    pub lon: f64,
    /// Altitude of the local z = 0, m.
    pub alt: f64,
}

impl Reference {
    /// Meridian and prime-vertical radii of curvature at the reference, m.
    fn radii(&self) -> (f64, f64) {
        let s = self.lat.to_radians().sin();
        let w = (1.0 - E2 * s * s).sqrt();
        (A * (1.0 - E2) / (w * w * w), A / w)
    }

    /// Latitude, longitude (deg) and altitude (m) of local (x east, y north, z up).
    pub fn to_geo(&self, x: f64, y: f64, z: f64) -> (f64, f64, f64) {
        let (m, n) = self.radii();
        let lat = self.lat + (y / m).to_degrees();
        let lon = self.lon + (x / (n * self.lat.to_radians().cos())).to_degrees();
        (lat, lon, self.alt + z)
    }

    /// Local (x east, y north, z up) of a latitude, longitude and altitude.
    pub fn to_local(&self, lat: f64, lon: f64, alt: f64) -> (f64, f64, f64) {
        let (m, n) = self.radii();
        (
            (lon - self.lon).to_radians() * n * self.lat.to_radians().cos(),
            (lat - self.lat).to_radians() * m,
            alt - self.alt,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_scale() {
        // Sepang International Circuit, approximately.
        let r = Reference {
            lat: 2.7606,
            lon: 101.7380,
            alt: 10.0,
        };
        let (lat, lon, alt) = r.to_geo(1200.0, -850.0, 3.0);
        let (x, y, z) = r.to_local(lat, lon, alt);
        assert!((x - 1200.0).abs() < 1e-9 && (y + 850.0).abs() < 1e-9 && (z - 3.0).abs() < 1e-12);
        // One degree of latitude near the equator is 110.6 km.
        let (lat1, _, _) = r.to_geo(0.0, 110_600.0, 0.0);
        assert!((lat1 - r.lat - 1.0).abs() < 2e-3);
    }
}
