//! Byte-level helpers shared by the parsers: decimal numbers without allocation.

/// Exact powers of ten representable in an `f64` (10^0 ..= 10^22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Reads a decimal number starting at `bytes[*pos]`: `[+-]? digits [. digits]` or
/// `[+-]? . digits` (so `B0.`, `-.5`, `+3` all read), followed by `[eE][+-]?digits` when
/// `allow_exponent` (G-code has no exponent: `E` is a word letter there).
///
/// On success `*pos` is just past the number. Returns `None` (and leaves `*pos`) when there
/// is no digit. The result is correctly rounded: the common case (≤ 19 significant digits,
/// mantissa < 2^53, |exponent| ≤ 22) is Clinger's exact fast path, everything else falls
/// back to the standard library's parser on the same bytes.
#[inline]
pub(crate) fn parse_number(bytes: &[u8], pos: &mut usize, allow_exponent: bool) -> Option<f64> {
    let start = *pos;
    let mut i = start;
    let mut negative = false;
    if let Some(&b) = bytes.get(i) {
        if b == b'+' || b == b'-' {
            negative = b == b'-';
            i += 1;
        }
    }
    let mut mantissa: u64 = 0;
    let mut significant: u32 = 0;
    let mut digits: u32 = 0;
    let mut exp10: i32 = 0;
    while let Some(&b) = bytes.get(i) {
        if !b.is_ascii_digit() {
            break;
        }
        digits += 1;
        if mantissa != 0 || b != b'0' {
            significant += 1;
        }
        mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(b - b'0'));
        i += 1;
    }
    if bytes.get(i) == Some(&b'.') {
        i += 1;
        while let Some(&b) = bytes.get(i) {
            if !b.is_ascii_digit() {
                break;
            }
            digits += 1;
            if mantissa != 0 || b != b'0' {
                significant += 1;
            }
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(b - b'0'));
            exp10 -= 1;
            i += 1;
        }
    }
    if digits == 0 {
        return None;
    }
    if allow_exponent {
        if let Some(&(b'e' | b'E')) = bytes.get(i) {
            let mut j = i + 1;
            let mut exp_negative = false;
            if let Some(&b) = bytes.get(j) {
                if b == b'+' || b == b'-' {
                    exp_negative = b == b'-';
                    j += 1;
                }
            }
            let mut e: i32 = 0;
            let mut exp_digits = 0;
            while let Some(&b) = bytes.get(j) {
                if !b.is_ascii_digit() {
                    break;
                }
                e = e.saturating_mul(10).saturating_add(i32::from(b - b'0'));
                exp_digits += 1;
                j += 1;
            }
            if exp_digits > 0 {
                exp10 = exp10.saturating_add(if exp_negative { -e } else { e });
                i = j;
            }
        }
    }
    *pos = i;
    if significant <= 19 && mantissa < (1u64 << 53) && (-22..=22).contains(&exp10) {
        // Both operands are exact, so one IEEE operation rounds correctly.
        #[allow(clippy::cast_precision_loss)]
        let m = mantissa as f64;
        let idx = exp10.unsigned_abs() as usize;
        let v = if exp10 < 0 {
            m / POW10[idx]
        } else {
            m * POW10[idx]
        };
        return Some(if negative { -v } else { v });
    }
    slow_parse(&bytes[start..i])
}

/// The standard library's correctly rounded parser (it accepts `+5`, `5.` and `.5`), for
/// the rare long numbers.
#[cold]
fn slow_parse(text: &[u8]) -> Option<f64> {
    std::str::from_utf8(text).ok()?.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num(s: &str, exp: bool) -> Option<(f64, usize)> {
        let mut p = 0;
        parse_number(s.as_bytes(), &mut p, exp).map(|v| (v, p))
    }

    #[test]
    fn reads_cnc_number_forms() {
        assert_eq!(num("0.", false), Some((0.0, 2)));
        assert_eq!(num("-.5", false), Some((-0.5, 3)));
        assert_eq!(num("+3Y", false), Some((3.0, 2)));
        assert_eq!(num("16.339 ", false), Some((16.339, 6)));
        assert_eq!(num("1E5", false), Some((1.0, 1)));
        assert_eq!(num("1E5", true), Some((1e5, 3)));
        assert_eq!(num("2.5e-3,", true), Some((2.5e-3, 6)));
        assert_eq!(num("1e", true), Some((1.0, 1)));
        assert_eq!(num("-", false), None);
        assert_eq!(num(".", false), None);
        assert_eq!(num("x", false), None);
    }

    #[test]
    fn long_numbers_fall_back_and_round_correctly() {
        let s = "123456789012345678901234.5";
        assert_eq!(num(s, false).map(|v| v.0), s.parse().ok());
        let s = "0.1000000000000000055511151231257827";
        assert_eq!(num(s, false).map(|v| v.0), Some(0.1));
        let s = "1e400";
        assert_eq!(num(s, true).map(|v| v.0), Some(f64::INFINITY));
    }

    proptest::proptest! {
        /// Property: for every finite f64 printed with up to 9 decimals, the fast parser
        /// returns exactly what the standard library returns.
        #[test]
        fn agrees_with_std(v in -1.0e6f64..1.0e6, decimals in 0usize..10) {
            let s = format!("{v:.decimals$}");
            let want: f64 = s.parse().unwrap();
            let got = num(&s, false).map(|g| g.0);
            proptest::prop_assert_eq!(got, Some(want));
        }
    }
}
