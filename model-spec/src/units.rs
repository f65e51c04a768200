//! Physical units of spec quantities: parses `"180 kg"`, `"-22 deg"`,
//! `"11 kg m^2"` into an SI value and a dimension, so that every number in a
//! spec carries its unit and is converted to SI exactly once, on load.

use std::fmt;

/// Exponents of the base dimensions (kg, m, s, rad, K).
///
/// Angles get their own base dimension although the radian is SI-dimensionless:
/// that way a length used where an angle belongs is caught as an inconsistent
/// unit instead of being silently read as radians.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Dim {
    /// Exponent of the kilogram.
    pub kg: i8,
    /// Exponent of the metre.
    pub m: i8,
    /// Exponent of the second.
    pub s: i8,
    /// Exponent of the radian.
    pub rad: i8,
    /// Exponent of the kelvin.
    pub kelvin: i8,
}

impl Dim {
    /// Dimensionless.
    pub const ONE: Dim = Dim {
        kg: 0,
        m: 0,
        s: 0,
        rad: 0,
        kelvin: 0,
    };
    /// Mass, kg.
    pub const MASS: Dim = Dim {
        kg: 1,
        m: 0,
        s: 0,
        rad: 0,
        kelvin: 0,
    };
    /// Length, m.
    pub const LENGTH: Dim = Dim {
        kg: 0,
        m: 1,
        s: 0,
        rad: 0,
        kelvin: 0,
    };
    /// Plane angle, rad.
    pub const ANGLE: Dim = Dim {
        kg: 0,
        m: 0,
        s: 0,
        rad: 1,
        kelvin: 0,
    };
    /// Moment of inertia, kg m^2.
    pub const INERTIA: Dim = Dim {
        kg: 1,
        m: 2,
        s: 0,
        rad: 0,
        kelvin: 0,
    };
    /// Acceleration, m/s^2.
    pub const ACCELERATION: Dim = Dim {
        kg: 0,
        m: 1,
        s: -2,
        rad: 0,
        kelvin: 0,
    };

    /// The dimension raised to the power `n`.
    pub fn pow(self, n: i8) -> Dim {
        Dim {
            kg: self.kg * n,
            m: self.m * n,
            s: self.s * n,
            rad: self.rad * n,
            kelvin: self.kelvin * n,
        }
    }

    /// The dimension of a product.
    pub fn times(self, o: Dim) -> Dim {
        Dim {
            kg: self.kg + o.kg,
            m: self.m + o.m,
            s: self.s + o.s,
            rad: self.rad + o.rad,
            kelvin: self.kelvin + o.kelvin,
        }
    }

    /// The dimension of a square root, if every exponent is even.
    pub fn sqrt(self) -> Option<Dim> {
        let e = [self.kg, self.m, self.s, self.rad, self.kelvin];
        e.iter().all(|x| x % 2 == 0).then_some(Dim {
            kg: self.kg / 2,
            m: self.m / 2,
            s: self.s / 2,
            rad: self.rad / 2,
            kelvin: self.kelvin / 2,
        })
    }

    /// A dimension from exponents of kg, m, s and rad.
    pub const fn of_exponents(kg: i8, m: i8, s: i8, rad: i8) -> Dim {
        Dim {
            kg,
            m,
            s,
            rad,
            kelvin: 0,
        }
    }

    /// Parses a unit expression into its dimension (scale discarded), for
    /// code that states the dimension it expects as text, e.g. `"N/m"`.
    pub fn of(unit: &str) -> Dim {
        parse_unit(unit)
            .map(|(_, d)| d)
            .unwrap_or_else(|e| panic!("bad unit literal `{unit}`: {e}"))
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (sym, e) in [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("rad", self.rad),
            ("K", self.kelvin),
        ] {
            match e {
                0 => {}
                1 => parts.push(sym.to_string()),
                _ => parts.push(format!("{sym}^{e}")),
            }
        }
        if parts.is_empty() {
            write!(f, "1 (dimensionless)")
        } else {
            write!(f, "{}", parts.join(" "))
        }
    }
}

/// A quantity converted to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// Value in SI units (rad for angles).
    pub si: f64,
    /// Dimension of the value.
    pub dim: Dim,
}

/// Why a quantity string could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum UnitError {
    /// The text does not start with a number.
    NoNumber,
    /// A unit symbol that this reader does not know.
    UnknownUnit(String),
    /// An exponent that is not a small integer.
    BadExponent(String),
}

impl fmt::Display for UnitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            UnitError::NoNumber => {
                write!(f, "expected a number followed by a unit, e.g. \"180 kg\"")
            }
            UnitError::UnknownUnit(u) => write!(
                f,
                "unknown unit `{u}` (known: kg g m cm mm km s ms min h deg rad rpm N kN Pa kPa hPa bar W kW K, with ^n and /)"
            ),
            UnitError::BadExponent(e) => write!(f, "bad unit exponent `{e}`"),
        }
    }
}

/// Scale to SI and dimension of one unit symbol.
fn unit_symbol(sym: &str) -> Option<(f64, Dim)> {
    let l = Dim::LENGTH;
    Some(match sym {
        "kg" => (1.0, Dim::MASS),
        "g" => (1e-3, Dim::MASS),
        "m" => (1.0, l),
        "cm" => (1e-2, l),
        "mm" => (1e-3, l),
        "km" => (1e3, l),
        "s" => (1.0, Dim { s: 1, ..Dim::ONE }),
        "ms" => (1e-3, Dim { s: 1, ..Dim::ONE }),
        "min" => (60.0, Dim { s: 1, ..Dim::ONE }),
        "h" => (3600.0, Dim { s: 1, ..Dim::ONE }),
        "rad" => (1.0, Dim::ANGLE),
        "deg" => (std::f64::consts::PI / 180.0, Dim::ANGLE),
        "N" => (1.0, Dim::of_exponents(1, 1, -2, 0)),
        "kN" => (1e3, Dim::of_exponents(1, 1, -2, 0)),
        "Pa" => (1.0, Dim::of_exponents(1, -1, -2, 0)),
        "hPa" => (1e2, Dim::of_exponents(1, -1, -2, 0)),
        "kPa" => (1e3, Dim::of_exponents(1, -1, -2, 0)),
        "bar" => (1e5, Dim::of_exponents(1, -1, -2, 0)),
        "W" => (1.0, Dim::of_exponents(1, 2, -3, 0)),
        "kW" => (1e3, Dim::of_exponents(1, 2, -3, 0)),
        // Revolutions per minute, as an angular rate.
        "rpm" => (
            2.0 * std::f64::consts::PI / 60.0,
            Dim::of_exponents(0, 0, -1, 1),
        ),
        "K" => (
            1.0,
            Dim {
                kelvin: 1,
                ..Dim::ONE
            },
        ),
        "1" => (1.0, Dim::ONE),
        _ => return None,
    })
}

/// Parses a unit expression such as `kg m^2`, `m/s^2` or `kg*mm^2`.
///
/// Factors are separated by spaces or `*`; everything after one `/` is in the
/// denominator. An empty expression is dimensionless.
pub fn parse_unit(text: &str) -> Result<(f64, Dim), UnitError> {
    let mut scale = 1.0;
    let mut dim = Dim::ONE;
    let (num, den) = match text.split_once('/') {
        Some((n, d)) => (n, Some(d)),
        None => (text, None),
    };
    for (part, sign) in [(num, 1i8), (den.unwrap_or(""), -1i8)] {
        for factor in part
            .split(|c: char| c.is_whitespace() || c == '*')
            .filter(|f| !f.is_empty())
        {
            let (sym, exp) = match factor.split_once('^') {
                Some((s, e)) => {
                    let e: i8 = e
                        .parse()
                        .map_err(|_| UnitError::BadExponent(e.to_string()))?;
                    (s, e)
                }
                None => (factor, 1),
            };
            let (s, d) = unit_symbol(sym).ok_or_else(|| UnitError::UnknownUnit(sym.to_string()))?;
            let e = exp * sign;
            scale *= s.powi(e as i32);
            dim = dim.times(d.pow(e));
        }
    }
    Ok((scale, dim))
}

/// Parses `"<number> <unit>"` into SI.
pub fn parse_quantity(text: &str) -> Result<Quantity, UnitError> {
    let t = text.trim();
    let split = t.find(|c: char| c.is_whitespace()).unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let value: f64 = num.parse().map_err(|_| UnitError::NoNumber)?;
    if !value.is_finite() {
        return Err(UnitError::NoNumber);
    }
    let (scale, dim) = parse_unit(unit.trim())?;
    Ok(Quantity {
        si: value * scale,
        dim,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converts_to_si() {
        let q = parse_quantity("-22 deg").unwrap();
        assert!((q.si - (-22.0f64).to_radians()).abs() < 1e-15);
        assert_eq!(q.dim, Dim::ANGLE);
        let q = parse_quantity("102 mm").unwrap();
        assert!((q.si - 0.102).abs() < 1e-15);
        let q = parse_quantity("1500 kg cm^2").unwrap();
        assert!((q.si - 0.15).abs() < 1e-15);
        assert_eq!(q.dim, Dim::INERTIA);
        let q = parse_quantity("9.81 m/s^2").unwrap();
        assert_eq!(q.dim, Dim::ACCELERATION);
        assert_eq!(
            parse_quantity("12 furlong"),
            Err(UnitError::UnknownUnit("furlong".into()))
        );
        assert_eq!(parse_quantity("kg"), Err(UnitError::NoNumber));
        let q = parse_quantity("14800 rpm").unwrap();
        assert!((q.si - 14800.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
        assert_eq!(q.dim, Dim::of("rad/s"));
        assert_eq!(parse_quantity("180 kN/m").unwrap().si, 180e3);
        assert_eq!(parse_quantity("2 bar").unwrap().dim, Dim::of("N/m^2"));
        assert_eq!(parse_quantity("288.15 K").unwrap().dim.kelvin, 1);
        let q = parse_quantity("14800 rpm").unwrap();
        assert!((q.si - 14800.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
        assert_eq!(q.dim, Dim::of("rad/s"));
        assert_eq!(parse_quantity("180 kN/m").unwrap().si, 180e3);
        assert_eq!(parse_quantity("2 bar").unwrap().dim, Dim::of("N/m^2"));
    }
}
