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
    let negative = read_sign(bytes, &mut i);
    let mut digits = Digits::default();
    digits.read_run(bytes, &mut i, false);
    if bytes.get(i) == Some(&b'.') {
        i += 1;
        digits.read_run(bytes, &mut i, true);
    }
    if digits.digits == 0 {
        return None;
    }
    if allow_exponent {
        if let Some((exponent, end)) = read_exponent(bytes, i) {
            digits.exp10 = digits.exp10.saturating_add(exponent);
            i = end;
        }
    }
    *pos = i;
    if let Some(v) = digits.exact(negative) {
        return Some(v);
    }
    slow_parse(&bytes[start..i])
}

/// Skips an optional `+` or `-` at `bytes[*i]`; true for `-`.
#[inline]
fn read_sign(bytes: &[u8], i: &mut usize) -> bool {
    match bytes.get(*i) {
        Some(&b) if b == b'+' || b == b'-' => {
            *i += 1;
            b == b'-'
        }
        _ => false,
    }
}

/// `[eE][+-]?digits` at `bytes[i]`: the signed exponent (saturating) and the index just
/// past it, or `None` when there is no exponent letter or no digit after it.
#[inline]
fn read_exponent(bytes: &[u8], i: usize) -> Option<(i32, usize)> {
    if !matches!(bytes.get(i), Some(&(b'e' | b'E'))) {
        return None;
    }
    let mut j = i + 1;
    let negative = read_sign(bytes, &mut j);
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
    (exp_digits > 0).then_some((if negative { -e } else { e }, j))
}

/// The digits of a number read so far: the decimal mantissa (wrapping once it has more
/// than 19 digits, which [`Digits::exact`] then refuses), its digit counts and the power
/// of ten it is scaled by.
#[derive(Debug, Default)]
struct Digits {
    mantissa: u64,
    /// Digits from the first non-zero one on.
    significant: u32,
    /// All digits, before and after the point.
    digits: u32,
    exp10: i32,
}

impl Digits {
    /// Reads a run of decimal digits at `bytes[*i]` into the mantissa; digits after the
    /// point (`fraction`) each lower the power of ten by one.
    #[inline]
    fn read_run(&mut self, bytes: &[u8], i: &mut usize, fraction: bool) {
        while let Some(&b) = bytes.get(*i) {
            if !b.is_ascii_digit() {
                break;
            }
            self.digits += 1;
            if self.mantissa != 0 || b != b'0' {
                self.significant += 1;
            }
            self.mantissa = self
                .mantissa
                .wrapping_mul(10)
                .wrapping_add(u64::from(b - b'0'));
            if fraction {
                self.exp10 -= 1;
            }
            *i += 1;
        }
    }

    /// Clinger's exact fast path: the value when mantissa and power of ten are both exact
    /// in an `f64` (≤ 19 significant digits, mantissa < 2^53, |exponent| ≤ 22), `None`
    /// otherwise.
    #[inline]
    fn exact(&self, negative: bool) -> Option<f64> {
        if self.significant <= 19
            && self.mantissa < (1u64 << 53)
            && (-22..=22).contains(&self.exp10)
        {
            // Both operands are exact, so one IEEE operation rounds correctly.
            #[allow(clippy::cast_precision_loss)]
            let m = self.mantissa as f64;
            let idx = self.exp10.unsigned_abs() as usize;
            let v = if self.exp10 < 0 {
                m / POW10[idx]
            } else {
                m * POW10[idx]
            };
            return Some(if negative { -v } else { v });
        }
        None
    }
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
