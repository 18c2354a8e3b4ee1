//! Writing JSON by hand: the messages are small and fixed in shape, and a serializer crate
//! would cost more to build than these few functions do to keep.

use std::fmt::Write;

use dsh_sim::Pose;

/// `x`, or `null` when it is not finite (JSON has no NaN or infinity).
pub fn number(out: &mut String, x: f64) {
    if x.is_finite() {
        // Display gives the shortest text that reads back as the same f64.
        let _ = write!(out, "{x}");
    } else {
        out.push_str("null");
    }
}

/// A range in metres to the millimetre: what P2OS gives an ARIA client for sonar and laser
/// alike, below the sensors' noise, and written with integer arithmetic (the shortest-float
/// formatting costs ten times more, and a recording writes a few hundred ranges per sample).
pub fn range(out: &mut String, x: f64) {
    fixed::<3>(out, x);
}

/// A coordinate or a quaternion's component, to 1e-9: as exact as a pose needs, and written
/// with integer arithmetic as `range` is.
pub fn coordinate(out: &mut String, x: f64) {
    fixed::<9>(out, x);
}

/// `x` rounded to `PLACES` decimals (at most 9), without trailing zeros; `null` when it is not
/// finite, and the shortest float when it is too large for the fixed point. The places are a
/// constant so that the divisions by the unit compile to multiplications.
fn fixed<const PLACES: u32>(out: &mut String, x: f64) {
    let places = PLACES.min(9);
    let unit = 10_u64.pow(places);
    let scaled = x * unit as f64;
    if !scaled.is_finite() || scaled.abs() >= 1e15 {
        return number(out, x);
    }
    // Half away from zero, as `f64::round` (a call into libm here, not an instruction).
    let n = (scaled + 0.5_f64.copysign(scaled)) as i64;
    if n < 0 {
        out.push('-');
    }
    let (whole, mut frac) = (n.unsigned_abs() / unit, n.unsigned_abs() % unit);
    integer(out, whole);
    if frac != 0 {
        let mut digits = places;
        while frac % 10 == 0 {
            frac /= 10;
            digits -= 1;
        }
        out.push('.');
        for _ in decimal_len(frac)..digits {
            out.push('0');
        }
        integer(out, frac);
    }
}

/// `n` in decimal. By hand: a sample writes hundreds of integers, and `core::fmt` takes several
/// times longer for each (it was a tenth of the writer's time).
pub fn integer(out: &mut String, mut n: u64) {
    let mut digits = [0_u8; 20];
    let mut i = digits.len();
    loop {
        i -= 1;
        digits[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    // ASCII digits: always UTF-8.
    out.push_str(std::str::from_utf8(&digits[i..]).unwrap_or_default());
}

/// How many decimal digits `n` has.
fn decimal_len(mut n: u64) -> u32 {
    let mut len = 1;
    while n >= 10 {
        n /= 10;
        len += 1;
    }
    len
}

/// `[a,b,...]` with `item` writing each element.
pub fn array<T>(
    out: &mut String,
    items: impl IntoIterator<Item = T>,
    mut item: impl FnMut(&mut String, T),
) {
    out.push('[');
    for (i, x) in items.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        item(out, x);
    }
    out.push(']');
}

/// `"key":`, after a comma unless it opens the object.
pub fn key(out: &mut String, key: &str) {
    if !out.ends_with('{') {
        out.push(',');
    }
    out.push('"');
    out.push_str(key);
    out.push_str("\":");
}

pub fn number_field(out: &mut String, name: &str, x: f64) {
    key(out, name);
    number(out, x);
}

pub fn str_field(out: &mut String, name: &str, value: &str) {
    key(out, name);
    dsh_core::write_json_str(out, value);
}

pub fn bool_field(out: &mut String, name: &str, value: bool) {
    key(out, name);
    out.push_str(if value { "true" } else { "false" });
}

/// Foxglove's time: whole seconds and nanoseconds.
pub fn stamp_field(out: &mut String, name: &str, t: f64) {
    let ns = nanos(t);
    key(out, name);
    out.push_str("{\"sec\":");
    integer(out, ns / 1_000_000_000);
    out.push_str(",\"nsec\":");
    integer(out, ns % 1_000_000_000);
    out.push('}');
}

/// Seconds as whole nanoseconds (an MCAP log time); 0 before the start.
pub fn nanos(t: f64) -> u64 {
    if t > 0.0 { (t * 1e9).round() as u64 } else { 0 }
}

/// `{"x":..,"y":..,"z":..}`.
pub fn vector(out: &mut String, x: f64, y: f64, z: f64) {
    out.push_str("{\"x\":");
    coordinate(out, x);
    out.push_str(",\"y\":");
    coordinate(out, y);
    out.push_str(",\"z\":");
    coordinate(out, z);
    out.push('}');
}

/// A rotation about +z as a quaternion.
pub fn turn(out: &mut String, theta: f64) {
    out.push_str("{\"x\":0,\"y\":0,\"z\":");
    coordinate(out, (theta / 2.0).sin());
    out.push_str(",\"w\":");
    coordinate(out, (theta / 2.0).cos());
    out.push('}');
}

/// A Foxglove pose of a planar pose.
pub fn pose(out: &mut String, p: &Pose) {
    out.push_str("{\"position\":");
    vector(out, p.x, p.y, 0.0);
    out.push_str(",\"orientation\":");
    turn(out, p.theta);
    out.push('}');
}

/// Standard base64 with padding (Foxglove's JSON encoding of bytes).
pub fn base64(out: &mut String, bytes: &[u8]) {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    out.reserve(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_standard_alphabet_and_padding() {
        for (bytes, text) in [
            (&b""[..], ""),
            (b"f", "Zg=="),
            (b"fo", "Zm8="),
            (b"foo", "Zm9v"),
            (b"foob", "Zm9vYg=="),
            (&[0xfb, 0xff, 0xbf][..], "+/+/"),
        ] {
            let mut out = String::new();
            base64(&mut out, bytes);
            assert_eq!(out, text);
        }
    }

    #[test]
    fn numbers_that_are_not_finite_are_null_and_ranges_are_to_the_millimetre() {
        let mut out = String::new();
        array(&mut out, [1.5, f64::NAN, f64::INFINITY], number);
        assert_eq!(out, "[1.5,null,null]");
        for (x, text) in [
            (1.234_567, "1.235"),
            (0.05, "0.05"),
            (4.999, "4.999"),
            (4.999_6, "5"),
            (-0.000_4, "0"),
            (-2.500_4, "-2.5"),
            (0.001, "0.001"),
            (32.767, "32.767"),
        ] {
            out.clear();
            range(&mut out, x);
            assert_eq!(out, text, "{x}");
            assert!((out.parse::<f64>().unwrap() - x).abs() <= 0.5e-3, "{x}");
        }
        out.clear();
        range(&mut out, f64::NAN);
        assert_eq!(out, "null");
    }

    #[test]
    fn integers_and_fixed_points_read_as_core_fmt_writes_them() {
        let mut out = String::new();
        for n in [0, 7, 10, 99, 100, 12_345, u64::MAX] {
            out.clear();
            integer(&mut out, n);
            assert_eq!(out, n.to_string());
        }
        // Against `{:.9}` with its trailing zeros trimmed, over many magnitudes and signs.
        let mut x = 1e-10_f64;
        while x < 1e5 {
            for v in [x, -x, x * 1.234_567_891_2, -x * 9.876_543_21] {
                out.clear();
                coordinate(&mut out, v);
                let mut expected = format!("{v:.9}");
                if expected.contains('.') {
                    expected = expected.trim_end_matches('0').trim_end_matches('.').into();
                }
                if expected == "-0" {
                    expected = "0".into();
                }
                assert_eq!(out, expected, "{v}");
            }
            x *= 3.7;
        }
        out.clear();
        coordinate(&mut out, f64::INFINITY);
        assert_eq!(out, "null");
        out.clear();
        coordinate(&mut out, 1e300);
        assert_eq!(
            out.parse::<f64>().unwrap(),
            1e300,
            "too large for the fixed point"
        );
    }

    #[test]
    fn stamps_split_seconds_and_nanoseconds() {
        let mut out = String::from("{");
        stamp_field(&mut out, "timestamp", 12.000_000_5);
        number_field(&mut out, "t", 0.25);
        out.push('}');
        assert_eq!(out, "{\"timestamp\":{\"sec\":12,\"nsec\":500},\"t\":0.25}");
    }
}
