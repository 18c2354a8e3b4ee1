//! The one angle wrap: the simulator, the localization and the otos client's odometry all keep
//! headings in the same interval, computed the same way (seeded runs compare bit for bit).

use std::f64::consts::PI;

/// Wraps an angle into (-pi, pi].
#[inline]
pub fn normalize_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let r = a.rem_euclid(2.0 * PI);
    if r > PI { r - 2.0 * PI } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_half_open_range() {
        assert!((normalize_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(-PI) - PI).abs() < 1e-12);
        assert!((normalize_angle(0.25 - 4.0 * PI) - 0.25).abs() < 1e-12);
        assert_eq!(normalize_angle(0.25), 0.25);
    }
}
