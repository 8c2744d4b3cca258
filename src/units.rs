//! Units policy: everything inside the crate is SI (m, kg, s, N, Pa, J/m², rad).
//!
//! Conversions happen only at boundaries (CLI flags, report labels), through the
//! helpers below, so that a value without a suffix in a name is always SI.

/// Kilometres per hour to metres per second (exact: 1 km/h = 1/3.6 m/s).
pub fn kmh_to_m_s(v_kmh: f64) -> f64 {
    v_kmh / 3.6
}

/// Millimetres to metres.
pub fn mm_to_m(x_mm: f64) -> f64 {
    x_mm * 1e-3
}

/// Degrees to radians.
pub fn deg_to_rad(a_deg: f64) -> f64 {
    a_deg.to_radians()
}

/// Radians to degrees.
pub fn rad_to_deg(a_rad: f64) -> f64 {
    a_rad.to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions() {
        assert_eq!(kmh_to_m_s(36.0), 10.0);
        assert_eq!(mm_to_m(60.0), 0.06);
        assert!((rad_to_deg(deg_to_rad(32.5)) - 32.5).abs() < 1e-12);
    }
}
